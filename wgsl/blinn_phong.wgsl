// blinn_phong.wgsl: Blinn's half-vector highlight (Blinn 1977), OpenGL's fixed-function one.

// H = normalize(L + V); zero when V = -L (normalize would give NaN).
// normalize_per_light is normalize_or_zero (a benchmark variant may approximate it).
fn half_vector(l: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    return normalize_per_light(l + v);
}

// f max(dot(N, H), 0)^shininess.
// specular_power is safe_pow (a benchmark variant may approximate it).
fn specular_blinn_phong(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, shininess: f32) -> f32 {
    return specular_gate(dot(n, l)) * specular_power(dot(n, half_vector(l, v)), shininess);
}

fn contribution_blinn_phong(light: Light, incident: Incident, s: Surface, m: Material) -> vec3<f32> {
    let n_dot_l = dot(s.n_view, incident.l_view);
    let highlight = specular_blinn_phong(s.n_view, incident.l_view, s.v_view, m.shininess);
    return incident.attenuation_times_spot * (ambient_and_diffuse(light, n_dot_l, m) + highlight * (m.specular * light.specular));
}
