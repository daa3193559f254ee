// light_spot.glsl: a positional light limited to a cone, lights.items[point_end, spot_end).

// 0 outside the cone (dot(-L, axis) < cos(cutoff); the edge itself is inside), else
// max(dot(-L, axis), 0)^spot_exponent: OpenGL 2.1 spec section 2.14.1.
// WGSL's select(f, t, c) is GLSL's c ? t : f: the operands swap places.
float spot_effect(vec3 l_view, Light light) {
    float cos_angle = dot(-l_view, light.spot_direction);
    return cos_angle >= light.cos_cutoff ? safe_pow(cos_angle, light.spot_exponent) : 0.0;
}

Incident spot_light(Light light, Surface s) {
    TowardsLight towards = towards_light(light.position.xyz, s);
    float attenuation_times_spot = attenuation(towards.distance, light.attenuation) * spot_effect(towards.l_view, light);
    return Incident(towards.l_view, attenuation_times_spot);
}

vec3 sum_spot_lights(Surface s, Material m) {
    vec3 total = vec3(0.0);
    for (uint i = point_end(); i < spot_end(); i = i + 1u) {
        Light light = lights.items[i];
        total = total + light_contribution(light, spot_light(light, s), s, m);
    }
    return total;
}
