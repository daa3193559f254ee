// per_pixel_coloured.wgsl: per_pixel.wgsl with a colour material: the front material's terms
// the mode names take the interpolated vertex colour.

@fragment
fn fs_per_pixel_coloured(in: ColouredPixelVarying) -> @location(0) vec4<f32> {
    return shade_surface(make_surface(in.p_view, in.n_view), coloured_material(object.front, in.colour));
}
