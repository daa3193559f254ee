// per_vertex.glsl: Gouraud shading, one-sided: light at the vertex, interpolate the clamped
// colour (or toon's intensity: see vertex_value in the dispatch).

#ifdef VERTEX_STAGE
out VertexValue {
    vec4 value;
} vertex_out;

void vs_per_vertex() {
    vec4 p_view = view_position(p_local);
    Surface s = make_surface(p_view.xyz, view_normal(n_local));
    gl_Position = clip_position(p_view);
    vertex_out.value = vertex_value(s, object_.front);
}
#else
in VertexValue {
    vec4 value;
} vertex_in;

layout(location = 0) out vec4 fragment_colour;

void fs_per_vertex() {
    fragment_colour = colour_from_vertex_value(vertex_in.value);
}
#endif
