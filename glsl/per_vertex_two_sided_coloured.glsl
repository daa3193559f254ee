// per_vertex_two_sided_coloured.glsl: the vertex stage of per_vertex_two_sided.glsl with a
// colour material, on both sides' materials (GL_FRONT_AND_BACK); the fragment stage is
// per_vertex_two_sided.glsl's fs_per_vertex_two_sided.

#ifdef VERTEX_STAGE
void vs_per_vertex_two_sided_coloured() {
    vec4 p_view = view_position(p_local);
    vec3 n_view = view_normal(n_local);
    vec4 front = vertex_value(make_surface(p_view.xyz, n_view), coloured_material(object_.front, colour));
    vec4 back = front;
    if (two_sided_enabled()) {
        back = vertex_value(make_surface(p_view.xyz, -n_view), coloured_material(object_.back, colour));
    }
    gl_Position = clip_position(p_view);
    vertex_out.front = front;
    vertex_out.back = back;
}
#endif
