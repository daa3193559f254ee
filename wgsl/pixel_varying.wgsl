// pixel_varying.wgsl: the vertex stage of per-pixel shading, shared by the G-buffer pass so
// both rasterize the same pixels with the same interpolated values.

struct PixelVarying {
    @builtin(position) clip: vec4<f32>,
    @location(0) p_view: vec3<f32>,
    @location(1) n_view: vec3<f32>,  // interpolated, not unit: the fragment stage re-normalises
}

@vertex
fn vs_per_pixel(v: VertexInput) -> PixelVarying {
    let p_view = view_position(v.p_local);
    return PixelVarying(clip_position(p_view), p_view.xyz, view_normal(v.n_local));
}
