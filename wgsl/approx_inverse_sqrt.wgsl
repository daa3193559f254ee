// approx_inverse_sqrt.wgsl: the inverse_sqrt approximation (benchmark only: wgpu only).

// v / |v| as v * inverseSqrt(dot(v, v)) (the WGSL built-in; GPUs have rsqrt in hardware): no
// rescale and no division. Zero for the zero vector, as normalize_or_zero; unlike it, a |v|^2
// flushed to zero (|v| < ~1e-19) gives zero too. One select, no early return (wgsl/README.md).
fn normalize_inverse_sqrt(v: vec3<f32>) -> vec3<f32> {
    let length_squared = dot(v, v);
    return select(vec3<f32>(0.0), v * inverseSqrt(length_squared), length_squared > 0.0);
}
