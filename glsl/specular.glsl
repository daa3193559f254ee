// specular.glsl: what the highlight models (phong, blinn_phong) share.

// f = 1 if dot(N, L) > 0 else 0: no highlight from a light behind, or grazing, the surface.
float specular_gate(float n_dot_l) {
    return n_dot_l > 0.0 ? 1.0 : 0.0;
}
