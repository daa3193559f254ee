// lit.glsl: the whole equation for the lit models (docs/spec.md section 2):
//   colour = e_m + a_m a_s + sum over lights of light_contribution
// Emission and global ambient are never attenuated. Alpha is the material's.

// sum_lights is defined by the dispatch, which follows; GLSL needs a declaration before a call.
vec3 sum_lights(Surface s, Material m);

vec4 shade_lit(Surface s, Material m) {
    vec3 rgb = m.emission + m.ambient * frame.global_ambient + sum_lights(s, m);
    return vec4(rgb, m.alpha);
}

// Per vertex, OpenGL clamps the colour before it is interpolated (docs/spec.md section 3).
vec4 vertex_value_lit(Surface s, Material m) {
    return clamp(shade_lit(s, m), vec4(0.0), vec4(1.0));
}
