// lambert.wgsl: the Lambert model, docs/spec.md section 2 with the specular term dropped.

fn contribution_lambert(light: Light, incident: Incident, s: Surface, m: Material) -> vec3<f32> {
    let n_dot_l = dot(s.n_view, incident.l_view);
    return incident.attenuation_times_spot * ambient_and_diffuse(light, n_dot_l, m);
}
