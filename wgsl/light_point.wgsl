// light_point.wgsl: a positional light shining in every direction, lights.items[directional_end, point_end).

fn point_light(light: Light, s: Surface) -> Incident {
    let towards = towards_light(light.position.xyz, s);
    return Incident(towards.l_view, attenuation(towards.distance, light.attenuation));
}

fn sum_point_lights(s: Surface, m: Material) -> vec3<f32> {
    var total = vec3<f32>(0.0);
    for (var i = directional_end(); i < point_end(); i = i + 1u) {
        let light = lights.items[i];
        total = total + light_contribution(light, point_light(light, s), s, m);
    }
    return total;
}
