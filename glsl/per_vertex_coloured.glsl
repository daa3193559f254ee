// per_vertex_coloured.glsl: the vertex stage of per_vertex.glsl with a colour material: each
// vertex is lit with its own colour in the terms the mode names (the fragment stage is
// per_vertex.glsl's fs_per_vertex).

#ifdef VERTEX_STAGE
void vs_per_vertex_coloured() {
    vec4 p_view = view_position(p_local);
    Surface s = make_surface(p_view.xyz, view_normal(n_local));
    gl_Position = clip_position(p_view);
    vertex_out.value = vertex_value(s, coloured_material(object_.front, colour));
}
#endif
