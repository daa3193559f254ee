// light_directional.wgsl: a light at infinity (position.w = 0), lights.items[0, directional_end).

// L = normalize(position.xyz), the same everywhere; nothing attenuates it.
// normalize_per_light is normalize_or_zero (a benchmark variant may approximate it).
fn directional_light(light: Light, s: Surface) -> Incident {
    return Incident(normalize_per_light(light.position.xyz), 1.0);
}

fn sum_directional_lights(s: Surface, m: Material) -> vec3<f32> {
    var total = vec3<f32>(0.0);
    for (var i = 0u; i < directional_end(); i = i + 1u) {
        let light = lights.items[i];
        total = total + light_contribution(light, directional_light(light, s), s, m);
    }
    return total;
}
