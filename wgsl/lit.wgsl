// lit.wgsl: the whole equation for the lit models (docs/spec.md section 2):
//   colour = e_m + a_m a_s + sum over lights of light_contribution
// Emission and global ambient are never attenuated. Alpha is the material's.

fn shade_lit(s: Surface, m: Material) -> vec4<f32> {
    let rgb = m.emission + m.ambient * frame.global_ambient + sum_lights(s, m);
    return vec4<f32>(rgb, m.alpha);
}

// Per vertex, OpenGL clamps the colour before it is interpolated (docs/spec.md section 3).
fn vertex_value_lit(s: Surface, m: Material) -> vec4<f32> {
    return clamp(shade_lit(s, m), vec4<f32>(0.0), vec4<f32>(1.0));
}
