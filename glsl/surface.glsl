// surface.glsl: what lighting needs to know about the point being shaded.

// All in view space. n_view is unit, or zero where the mesh's normal was zero (then only
// emission and ambient light the point, as in reference.py).
struct Surface {
    vec3 p_view;  // P
    vec3 n_view;  // N, facing the side being lit
    vec3 v_view;  // V, towards the eye
};

// V: normalize(-P) for a local viewer (zero at the eye itself), else the eye at infinity on +z.
vec3 view_vector(vec3 p_view) {
    if (frame.local_viewer != 0u) {
        return normalize_or_zero(-p_view);
    }
    return vec3(0.0, 0.0, 1.0);
}

Surface make_surface(vec3 p_view, vec3 n_view) {
    return Surface(p_view, normalize_or_zero(n_view), view_vector(p_view));
}
