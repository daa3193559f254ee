// phong.glsl: Phong's reflection-vector highlight (Phong 1975; the lecture's "Phong").

// R = 2 dot(N, L) N - L.
vec3 reflect_vector(vec3 n, vec3 l) {
    return 2.0 * dot(n, l) * n - l;
}

// f max(dot(R, V), 0)^shininess.
// specular_power is safe_pow (only the WGSL's benchmark variants approximate it).
float specular_phong(vec3 n, vec3 l, vec3 v, float shininess) {
    return specular_gate(dot(n, l)) * specular_power(dot(reflect_vector(n, l), v), shininess);
}

vec3 contribution_phong(Light light, Incident incident, Surface s, Material m) {
    float n_dot_l = dot(s.n_view, incident.l_view);
    float highlight = specular_phong(s.n_view, incident.l_view, s.v_view, m.shininess);
    return incident.attenuation_times_spot * (ambient_and_diffuse(light, n_dot_l, m) + highlight * (m.specular * light.specular));
}
