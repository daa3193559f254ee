// spaces.wgsl: the coordinate spaces, and the two transforms every vertex stage shares.
//
//   local        the mesh's own coordinates (the vertex buffer)
//   world        the scene's; never seen by the GPU: view_from_local = view_from_world *
//                world_from_local is multiplied on the CPU in float64, so an object far from
//                the origin does not lose its digits to float32 cancellation
//   view (eye)   camera at the origin looking down -z, +y up, right-handed (as OpenGL);
//                all lighting happens here (docs/spec.md section 2)
//   clip         clip_from_view * p_view. WebGPU maps view depth to z_ndc in [0, 1]
//                (OpenGL: [-1, 1]); layout.pack_frame builds the projection for the API
//   NDC          clip.xyz / clip.w
//   framebuffer  pixels, origin at the TOP left, +y down (OpenGL: bottom left, +y up);
//                pixel centres at half-integers in both
//
// Winding: counter-clockwise triangles in framebuffer space (as seen by the camera) are front
// faces. A mirroring view_from_local (det < 0) reverses the winding, so object.mirrored flips
// the rasterizer's answer back (see is_front).

fn view_position(p_local: vec3<f32>) -> vec4<f32> {
    return object.view_from_local * vec4<f32>(p_local, 1.0);
}

// Every vertex stage (colour, G-buffer, per vertex, per pixel) calls this one expression, so
// they rasterize exactly the same pixels and the G-buffer describes the pixels that were shaded.
fn clip_position(p_view: vec4<f32>) -> vec4<f32> {
    return frame.clip_from_view * p_view;
}

// n_view, not yet normalised: the normal matrix is sign(det) * cofactor (docs/spec.md section 5),
// which has the direction of the inverse transpose but not its scale.
fn view_normal(n_local: vec3<f32>) -> vec3<f32> {
    return object.normal_matrix * n_local;
}

// Whether the fragment sees the side its normal points to (the rasterizer's winding,
// corrected for mirroring model-view matrices).
fn is_front(front_facing: bool) -> bool {
    return front_facing != (object.mirrored != 0u);
}
