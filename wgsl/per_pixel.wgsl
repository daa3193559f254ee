// per_pixel.wgsl: Phong shading, one-sided: light every fragment with the front material.
// No clamp here: an rgba8unorm target clamps on write (docs/spec.md section 3: "the result is
// clamped"), and a float target keeps the raw sum, which is what float output is for.

@fragment
fn fs_per_pixel(in: PixelVarying) -> @location(0) vec4<f32> {
    return shade_surface(make_surface(in.p_view, in.n_view), object.front);
}
