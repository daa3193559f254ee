// per_pixel_coloured.glsl: per_pixel.glsl with a colour material: the front material's terms
// the mode names take the interpolated vertex colour.

#ifdef FRAGMENT_STAGE
layout(location = 0) out vec4 fragment_colour;

void fs_per_pixel_coloured() {
    fragment_colour = shade_surface(
        make_surface(pixel_in.p_view, pixel_in.n_view), coloured_material(object_.front, pixel_in.colour)
    );
}
#endif
