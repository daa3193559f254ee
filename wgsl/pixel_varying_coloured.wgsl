// pixel_varying_coloured.wgsl: the vertex stage of per-pixel shading with a colour material:
// pixel_varying.wgsl's, plus the vertex colour, interpolated like the position and the normal.

struct ColouredPixelVarying {
    @builtin(position) clip: vec4<f32>,
    @location(0) p_view: vec3<f32>,
    @location(1) n_view: vec3<f32>,
    @location(2) colour: vec3<f32>,
}

@vertex
fn vs_per_pixel_coloured(v: ColouredVertexInput) -> ColouredPixelVarying {
    let p_view = view_position(v.p_local);
    return ColouredPixelVarying(clip_position(p_view), p_view.xyz, view_normal(v.n_local), v.colour);
}
