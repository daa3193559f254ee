// light_spot.wgsl: a positional light limited to a cone, lights.items[point_end, spot_end).

// 0 outside the cone (dot(-L, axis) < cos(cutoff); the edge itself is inside), else
// max(dot(-L, axis), 0)^spot_exponent: OpenGL 2.1 spec section 2.14.1.
fn spot_effect(l_view: vec3<f32>, light: Light) -> f32 {
    let cos_angle = dot(-l_view, light.spot_direction);
    return select(0.0, safe_pow(cos_angle, light.spot_exponent), cos_angle >= light.cos_cutoff);
}

fn spot_light(light: Light, s: Surface) -> Incident {
    let towards = towards_light(light.position.xyz, s);
    let attenuation_times_spot = attenuation(towards.distance, light.attenuation) * spot_effect(towards.l_view, light);
    return Incident(towards.l_view, attenuation_times_spot);
}

fn sum_spot_lights(s: Surface, m: Material) -> vec3<f32> {
    var total = vec3<f32>(0.0);
    for (var i = point_end(); i < spot_end(); i = i + 1u) {
        let light = lights.items[i];
        total = total + light_contribution(light, spot_light(light, s), s, m);
    }
    return total;
}
