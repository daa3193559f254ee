// blinn_phong.glsl: Blinn's half-vector highlight (Blinn 1977), OpenGL's fixed-function one.

// H = normalize(L + V); zero when V = -L (normalize would give NaN).
// normalize_per_light is normalize_or_zero (only the WGSL's benchmark variants approximate it).
vec3 half_vector(vec3 l, vec3 v) {
    return normalize_per_light(l + v);
}

// f max(dot(N, H), 0)^shininess.
// specular_power is safe_pow (only the WGSL's benchmark variants approximate it).
float specular_blinn_phong(vec3 n, vec3 l, vec3 v, float shininess) {
    return specular_gate(dot(n, l)) * specular_power(dot(n, half_vector(l, v)), shininess);
}

vec3 contribution_blinn_phong(Light light, Incident incident, Surface s, Material m) {
    float n_dot_l = dot(s.n_view, incident.l_view);
    float highlight = specular_blinn_phong(s.n_view, incident.l_view, s.v_view, m.shininess);
    return incident.attenuation_times_spot * (ambient_and_diffuse(light, n_dot_l, m) + highlight * (m.specular * light.specular));
}
