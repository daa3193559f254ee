// per_pixel_two_sided_coloured.wgsl: per_pixel_two_sided.wgsl with a colour material, which
// colours the back material too (GL_FRONT_AND_BACK).

@fragment
fn fs_per_pixel_two_sided_coloured(in: ColouredPixelVarying, @builtin(front_facing) front_facing: bool) -> @location(0) vec4<f32> {
    if (two_sided_enabled() && !is_front(front_facing)) {
        return shade_surface(make_surface(in.p_view, -in.n_view), coloured_material(object.back, in.colour));
    }
    return shade_surface(make_surface(in.p_view, in.n_view), coloured_material(object.front, in.colour));
}
