// per_vertex_two_sided_coloured.wgsl: the vertex stage of per_vertex_two_sided.wgsl with a
// colour material, on both sides' materials (GL_FRONT_AND_BACK); the fragment stage is
// per_vertex_two_sided.wgsl's fs_per_vertex_two_sided.

@vertex
fn vs_per_vertex_two_sided_coloured(v: ColouredVertexInput) -> VertexValues {
    let p_view = view_position(v.p_local);
    let n_view = view_normal(v.n_local);
    let front = vertex_value(make_surface(p_view.xyz, n_view), coloured_material(object.front, v.colour));
    var back = front;
    if (two_sided_enabled()) {
        back = vertex_value(make_surface(p_view.xyz, -n_view), coloured_material(object.back, v.colour));
    }
    return VertexValues(clip_position(p_view), front, back);
}
