// per_pixel_two_sided.wgsl: Phong shading, two-sided: back faces use the back material and
// the negated normal (docs/spec.md section 1).

@fragment
fn fs_per_pixel_two_sided(in: PixelVarying, @builtin(front_facing) front_facing: bool) -> @location(0) vec4<f32> {
    if (two_sided_enabled() && !is_front(front_facing)) {
        return shade_surface(make_surface(in.p_view, -in.n_view), object.back);
    }
    return shade_surface(make_surface(in.p_view, in.n_view), object.front);
}
