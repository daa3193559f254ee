// surface.wgsl: what lighting needs to know about the point being shaded.

// All in view space. n_view is unit, or zero where the mesh's normal was zero (then only
// emission and ambient light the point, as in reference.py).
struct Surface {
    p_view: vec3<f32>,  // P
    n_view: vec3<f32>,  // N, facing the side being lit
    v_view: vec3<f32>,  // V, towards the eye
}

// V: normalize(-P) for a local viewer (zero at the eye itself), else the eye at infinity on +z.
fn view_vector(p_view: vec3<f32>) -> vec3<f32> {
    if (frame.local_viewer != 0u) {
        return normalize_or_zero(-p_view);
    }
    return vec3<f32>(0.0, 0.0, 1.0);
}

fn make_surface(p_view: vec3<f32>, n_view: vec3<f32>) -> Surface {
    return Surface(p_view, normalize_or_zero(n_view), view_vector(p_view));
}
