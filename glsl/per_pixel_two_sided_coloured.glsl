// per_pixel_two_sided_coloured.glsl: per_pixel_two_sided.glsl with a colour material, which
// colours the back material too (GL_FRONT_AND_BACK).

#ifdef FRAGMENT_STAGE
layout(location = 0) out vec4 fragment_colour;

void fs_per_pixel_two_sided_coloured() {
    if (two_sided_enabled() && !is_front(gl_FrontFacing)) {
        fragment_colour = shade_surface(
            make_surface(pixel_in.p_view, -pixel_in.n_view), coloured_material(object_.back, pixel_in.colour)
        );
        return;
    }
    fragment_colour = shade_surface(
        make_surface(pixel_in.p_view, pixel_in.n_view), coloured_material(object_.front, pixel_in.colour)
    );
}
#endif
