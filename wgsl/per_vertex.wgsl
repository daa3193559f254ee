// per_vertex.wgsl: Gouraud shading, one-sided: light at the vertex, interpolate the clamped
// colour (or toon's intensity: see vertex_value in the dispatch).

struct VertexValue {
    @builtin(position) clip: vec4<f32>,
    @location(0) value: vec4<f32>,
}

@vertex
fn vs_per_vertex(v: VertexInput) -> VertexValue {
    let p_view = view_position(v.p_local);
    let s = make_surface(p_view.xyz, view_normal(v.n_local));
    return VertexValue(clip_position(p_view), vertex_value(s, object.front));
}

@fragment
fn fs_per_vertex(in: VertexValue) -> @location(0) vec4<f32> {
    return colour_from_vertex_value(in.value);
}
