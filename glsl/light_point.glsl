// light_point.glsl: a positional light shining in every direction, lights.items[directional_end, point_end).

Incident point_light(Light light, Surface s) {
    TowardsLight towards = towards_light(light.position.xyz, s);
    return Incident(towards.l_view, attenuation(towards.distance, light.attenuation));
}

vec3 sum_point_lights(Surface s, Material m) {
    vec3 total = vec3(0.0);
    for (uint i = directional_end(); i < point_end(); i = i + 1u) {
        Light light = lights.items[i];
        total = total + light_contribution(light, point_light(light, s), s, m);
    }
    return total;
}
