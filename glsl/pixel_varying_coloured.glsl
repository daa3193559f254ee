// pixel_varying_coloured.glsl: the vertex stage of per-pixel shading with a colour material:
// pixel_varying.glsl's, plus the vertex colour, interpolated like the position and the normal.

#ifdef VERTEX_STAGE
out ColouredPixelVarying {
    vec3 p_view;
    vec3 n_view;
    vec3 colour;
} pixel_out;

void vs_per_pixel_coloured() {
    vec4 p_view = view_position(p_local);
    gl_Position = clip_position(p_view);
    pixel_out.p_view = p_view.xyz;
    pixel_out.n_view = view_normal(n_local);
    pixel_out.colour = colour;
}
#else
in ColouredPixelVarying {
    vec3 p_view;
    vec3 n_view;
    vec3 colour;
} pixel_in;
#endif
