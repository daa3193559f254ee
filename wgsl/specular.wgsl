// specular.wgsl: what the highlight models (phong, blinn_phong) share.

// f = 1 if dot(N, L) > 0 else 0: no highlight from a light behind, or grazing, the surface.
fn specular_gate(n_dot_l: f32) -> f32 {
    return select(0.0, 1.0, n_dot_l > 0.0);
}
