// per_pixel.glsl: Phong shading, one-sided: light every fragment with the front material.
// No clamp here: an RGBA8 target clamps on write (docs/spec.md section 3: "the result is
// clamped"), and a float target keeps the raw sum, which is what float output is for.

#ifdef FRAGMENT_STAGE
layout(location = 0) out vec4 fragment_colour;

void fs_per_pixel() {
    fragment_colour = shade_surface(make_surface(pixel_in.p_view, pixel_in.n_view), object_.front);
}
#endif
