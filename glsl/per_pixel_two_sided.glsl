// per_pixel_two_sided.glsl: Phong shading, two-sided: back faces use the back material and
// the negated normal (docs/spec.md section 1).

#ifdef FRAGMENT_STAGE
layout(location = 0) out vec4 fragment_colour;

void fs_per_pixel_two_sided() {
    if (two_sided_enabled() && !is_front(gl_FrontFacing)) {
        fragment_colour = shade_surface(make_surface(pixel_in.p_view, -pixel_in.n_view), object_.back);
        return;
    }
    fragment_colour = shade_surface(make_surface(pixel_in.p_view, pixel_in.n_view), object_.front);
}
#endif
