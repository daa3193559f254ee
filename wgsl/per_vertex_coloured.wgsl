// per_vertex_coloured.wgsl: the vertex stage of per_vertex.wgsl with a colour material: each
// vertex is lit with its own colour in the terms the mode names (the fragment stage is
// per_vertex.wgsl's fs_per_vertex).

@vertex
fn vs_per_vertex_coloured(v: ColouredVertexInput) -> VertexValue {
    let p_view = view_position(v.p_local);
    let s = make_surface(p_view.xyz, view_normal(v.n_local));
    return VertexValue(clip_position(p_view), vertex_value(s, coloured_material(object.front, v.colour)));
}
