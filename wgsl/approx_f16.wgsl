// approx_f16.wgsl: the f16 approximation (benchmark only: wgpu only). Needs the shader-f16
// feature and `enable f16;` as the module's first line, which variants.py writes only into the
// variants that hold this file.

// IEEE 754-2008 binary16 (WGSL's f16, 11-bit significand): the highlight's cosine and power
// in half precision. Near x = 1 a rounding step of 2^-11 in x becomes n 2^-11 relative in x^n.
fn power_f16(x: f32, n: f32) -> f32 {
    let base = f16(clamp(x, 0.0, 1.0));
    return select(f32(pow(base, f16(n))), 1.0, n == 0.0);
}
