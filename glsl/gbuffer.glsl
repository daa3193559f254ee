// gbuffer.glsl: what the per-pixel pass shades, written out so the float64 reference can be
// evaluated on exactly those pixels. The targets are RGBA32F and cleared to zero, so w = 0
// means "no object here".
// One output more than WGSL: gl_PrimitiveID, the triangle's index in its draw (WGSL has no
// primitive index without an extension). crosscheck.py needs it for per-vertex references:
// the reference lights the triangle's three vertices and interpolates them at the pixel.

#ifdef FRAGMENT_STAGE
layout(location = 0) out vec4 position_object;  // xyz = P (view space), w = object index + 1
layout(location = 1) out vec4 normal_facing;    // xyz = N re-normalised, before any two-sided flip;
                                                // w = +1 front face, -1 back face
layout(location = 2) out vec4 triangle_index;   // x = gl_PrimitiveID + 1 (exact in f32 below 2^24)

void fs_gbuffer() {
    float facing = is_front(gl_FrontFacing) ? 1.0 : -1.0;
    position_object = vec4(pixel_in.p_view, float(object_.object_index + 1u));
    normal_facing = vec4(normalize_or_zero(pixel_in.n_view), facing);
    triangle_index = vec4(float(gl_PrimitiveID + 1), 0.0, 0.0, 1.0);
}
#endif
