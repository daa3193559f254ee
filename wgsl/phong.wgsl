// phong.wgsl: Phong's reflection-vector highlight (Phong 1975; the lecture's "Phong").

// R = 2 dot(N, L) N - L.
fn reflect_vector(n: vec3<f32>, l: vec3<f32>) -> vec3<f32> {
    return 2.0 * dot(n, l) * n - l;
}

// f max(dot(R, V), 0)^shininess.
// specular_power is safe_pow (a benchmark variant may approximate it).
fn specular_phong(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, shininess: f32) -> f32 {
    return specular_gate(dot(n, l)) * specular_power(dot(reflect_vector(n, l), v), shininess);
}

fn contribution_phong(light: Light, incident: Incident, s: Surface, m: Material) -> vec3<f32> {
    let n_dot_l = dot(s.n_view, incident.l_view);
    let highlight = specular_phong(s.n_view, incident.l_view, s.v_view, m.shininess);
    return incident.attenuation_times_spot * (ambient_and_diffuse(light, n_dot_l, m) + highlight * (m.specular * light.specular));
}
