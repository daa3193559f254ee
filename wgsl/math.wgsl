// math.wgsl: the guarded versions of two built-ins whose edge cases differ on llvmpipe
// (docs/spec.md section 7), with reference.py's names and rules.

// x^e with x^0 = 1 for every x >= 0, including 0: llvmpipe's pow(0, 0) is 0 and pow of a
// negative base is NaN, so clamp the base and test the exponent.
fn safe_pow(base: f32, exponent: f32) -> f32 {
    return select(pow(max(base, 0.0), exponent), 1.0, exponent == 0.0);
}

// v / |v|, or zero for the zero vector (normalize(0) is NaN). Dividing by the largest
// component first keeps |v|^2 out of the denormal range, which llvmpipe flushes to zero, so
// tiny scenes still get unit vectors.
fn normalize_or_zero(v: vec3<f32>) -> vec3<f32> {
    let largest = max(max(abs(v.x), abs(v.y)), abs(v.z));
    if (largest == 0.0) {
        return vec3<f32>(0.0);
    }
    let u = v / largest;
    return u / length(u);
}
