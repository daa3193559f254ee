// pixel_varying.glsl: the vertex stage of per-pixel shading, shared by the G-buffer pass so
// both rasterize the same pixels with the same interpolated values.
// WGSL passes a struct from stage to stage; GLSL's counterpart is an interface block, declared
// "out" in the vertex stage and "in" in the fragment stage (backends/gl.py compiles each stage
// with VERTEX_STAGE or FRAGMENT_STAGE defined).

#ifdef VERTEX_STAGE
out PixelVarying {
    vec3 p_view;
    vec3 n_view;  // interpolated, not unit: the fragment stage re-normalises
} pixel_out;

void vs_per_pixel() {
    vec4 p_view = view_position(p_local);
    gl_Position = clip_position(p_view);
    pixel_out.p_view = p_view.xyz;
    pixel_out.n_view = view_normal(n_local);
}
#else
in PixelVarying {
    vec3 p_view;
    vec3 n_view;
} pixel_in;
#endif
