// approx_schlick.wgsl: the schlick_specular approximation (benchmark only: wgpu only, the GLSL
// port keeps the exact power). Only variants with approximation "schlick_specular" hold it.

// Schlick 1994, "An inexpensive BRDF model for physically-based rendering" (CGF 13(3)):
// x^n ~ x / (n - n x + x) on [0, 1], one division instead of pow's exp2(n log2 x). Same rules
// as safe_pow at the edges (x clamped to [0, 1], x^0 = 1); much wider lobes at high n.
fn schlick_power(x: f32, n: f32) -> f32 {
    let t = clamp(x, 0.0, 1.0);
    return select(t / (n - n * t + t), 1.0, n == 0.0);
}
