// light_directional.glsl: a light at infinity (position.w = 0), lights.items[0, directional_end).

// L = normalize(position.xyz), the same everywhere; nothing attenuates it.
// normalize_per_light is normalize_or_zero (only the WGSL's benchmark variants approximate it).
Incident directional_light(Light light, Surface s) {
    return Incident(normalize_per_light(light.position.xyz), 1.0);
}

vec3 sum_directional_lights(Surface s, Material m) {
    vec3 total = vec3(0.0);
    for (uint i = 0u; i < directional_end(); i = i + 1u) {
        Light light = lights.items[i];
        total = total + light_contribution(light, directional_light(light, s), s, m);
    }
    return total;
}
