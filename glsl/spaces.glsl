// spaces.glsl: the coordinate spaces, and the two transforms every vertex stage shares.
//
//   local        the mesh's own coordinates (the vertex buffer)
//   world        the scene's; never seen by the GPU: view_from_local = view_from_world *
//                world_from_local is multiplied on the CPU in float64, so an object far from
//                the origin does not lose its digits to float32 cancellation
//   view (eye)   camera at the origin looking down -z, +y up, right-handed;
//                all lighting happens here (docs/spec.md section 2)
//   clip         clip_from_view * p_view. OpenGL maps view depth to z_ndc in [-1, 1]
//                (WebGPU: [0, 1]); layout.pack_frame builds the projection for the API
//   NDC          clip.xyz / clip.w
//   framebuffer  pixels, origin at the BOTTOM left, +y up (WebGPU: top left, +y down), so
//                backends/gl.py flips rows on readback; pixel centres at half-integers in both
//
// Winding: counter-clockwise triangles as seen by the camera are front faces. A mirroring
// view_from_local (det < 0) reverses the winding, so object_.mirrored flips the rasterizer's
// answer back (see is_front).

vec4 view_position(vec3 p_local) {
    return object_.view_from_local * vec4(p_local, 1.0);
}

// Every vertex stage (colour, G-buffer, per vertex, per pixel) calls this one expression, so
// they rasterize exactly the same pixels and the G-buffer describes the pixels that were shaded.
vec4 clip_position(vec4 p_view) {
    return frame.clip_from_view * p_view;
}

// n_view, not yet normalised: the normal matrix is sign(det) * cofactor (docs/spec.md section 5),
// which has the direction of the inverse transpose but not its scale.
vec3 view_normal(vec3 n_local) {
    return object_.normal_matrix * n_local;
}

// Whether the fragment sees the side its normal points to (the rasterizer's winding,
// corrected for mirroring model-view matrices).
bool is_front(bool front_facing) {
    return front_facing != (object_.mirrored != 0u);
}
