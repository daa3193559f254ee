// reflection.glsl: what every lit reflection model (lambert, phong, blinn_phong) shares.
//
//   symbol   meaning (all view space)                    where
//   P        surface point                               Surface.p_view
//   N        unit normal, facing the lit side            Surface.n_view
//   V        unit vector towards the eye                 Surface.v_view
//   L        unit vector towards the light               Incident.l_view
//   H        half vector normalize(L + V)                blinn_phong.glsl
//   R        L reflected about N                         phong.glsl
//   NdotL    dot(N, L)
//
// Each model file defines contribution_<model>(light, incident, surface, material) -> rgb,
// one light's att * spot * (a_m a_l + diffuse + specular) (docs/spec.md section 2).

// The highlight's power (phong, blinn_phong), defined by the dispatch (safe_pow); GLSL needs a
// declaration before a call.
float specular_power(float x, float n);

// Lambert's cosine law.
float diffuse_lambert(float n_dot_l) {
    return max(n_dot_l, 0.0);
}

// The terms every model has: a_m a_l + max(N.L, 0) d_m d_l.
vec3 ambient_and_diffuse(Light light, float n_dot_l, Material m) {
    return m.ambient * light.ambient + diffuse_lambert(n_dot_l) * (m.diffuse * light.diffuse);
}
