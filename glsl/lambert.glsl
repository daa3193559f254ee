// lambert.glsl: the Lambert model, docs/spec.md section 2 with the specular term dropped.

vec3 contribution_lambert(Light light, Incident incident, Surface s, Material m) {
    float n_dot_l = dot(s.n_view, incident.l_view);
    return incident.attenuation_times_spot * ambient_and_diffuse(light, n_dot_l, m);
}
