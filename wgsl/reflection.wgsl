// reflection.wgsl: what every lit reflection model (lambert, phong, blinn_phong) shares.
//
//   symbol   meaning (all view space)                    where
//   P        surface point                               Surface.p_view
//   N        unit normal, facing the lit side            Surface.n_view
//   V        unit vector towards the eye                 Surface.v_view
//   L        unit vector towards the light               Incident.l_view
//   H        half vector normalize(L + V)                blinn_phong.wgsl
//   R        L reflected about N                         phong.wgsl
//   NdotL    dot(N, L)
//
// Each model file defines contribution_<model>(light, incident, surface, material) -> rgb,
// one light's att * spot * (a_m a_l + diffuse + specular) (docs/spec.md section 2).

// Lambert's cosine law.
fn diffuse_lambert(n_dot_l: f32) -> f32 {
    return max(n_dot_l, 0.0);
}

// The terms every model has: a_m a_l + max(N.L, 0) d_m d_l.
fn ambient_and_diffuse(light: Light, n_dot_l: f32, m: Material) -> vec3<f32> {
    return m.ambient * light.ambient + diffuse_lambert(n_dot_l) * (m.diffuse * light.diffuse);
}
