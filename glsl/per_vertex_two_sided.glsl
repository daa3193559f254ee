// per_vertex_two_sided.glsl: Gouraud shading, two-sided, as OpenGL did it: each vertex is lit
// for both sides (front material with N, back material with -N); the fragment picks one by
// the facing of its triangle.

#ifdef VERTEX_STAGE
out VertexValues {
    vec4 front;
    vec4 back;
} vertex_out;

void vs_per_vertex_two_sided() {
    vec4 p_view = view_position(p_local);
    vec3 n_view = view_normal(n_local);
    vec4 front = vertex_value(make_surface(p_view.xyz, n_view), object_.front);
    vec4 back = front;
    if (two_sided_enabled()) {
        back = vertex_value(make_surface(p_view.xyz, -n_view), object_.back);
    }
    gl_Position = clip_position(p_view);
    vertex_out.front = front;
    vertex_out.back = back;
}
#else
in VertexValues {
    vec4 front;
    vec4 back;
} vertex_in;

layout(location = 0) out vec4 fragment_colour;

void fs_per_vertex_two_sided() {
    fragment_colour = colour_from_vertex_value(is_front(gl_FrontFacing) ? vertex_in.front : vertex_in.back);
}
#endif
