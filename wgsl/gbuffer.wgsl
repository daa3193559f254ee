// gbuffer.wgsl: what the per-pixel pass shades, written out so the float64 reference can be
// evaluated on exactly those pixels (tests/shading/test_accuracy.py). Both targets are rgba32float and
// cleared to zero, so w = 0 means "no object here".

struct GBuffer {
    @location(0) position_object: vec4<f32>,  // xyz = P (view space), w = object index + 1
    @location(1) normal_facing: vec4<f32>,    // xyz = N re-normalised, before any two-sided flip;
                                              // w = +1 front face, -1 back face
}

@fragment
fn fs_gbuffer(in: PixelVarying, @builtin(front_facing) front_facing: bool) -> GBuffer {
    let facing = select(-1.0, 1.0, is_front(front_facing));
    return GBuffer(
        vec4<f32>(in.p_view, f32(object.object_index + 1u)),
        vec4<f32>(normalize_or_zero(in.n_view), facing),
    );
}
