// toon.glsl: the lecture's toon shading (docs/spec.md section 4).
// intensity = dot(L, N) of the scene's first light (direction only: no attenuation, no spot);
// the colour is the first band whose threshold the intensity exceeds.

vec3 toon_band(float intensity) {
    uint last = toon.band_count - 1u;
    for (uint i = 0u; i < last; i = i + 1u) {
        if (intensity > toon.bands[i].threshold) {
            return toon.bands[i].colour;
        }
    }
    return toon.bands[last].colour;
}

// A directional light's position is the direction towards it; a point or spot light's is where
// it is (L = N at d = 0).
float toon_intensity(Surface s) {
    Light light = lights.items[lights.toon_light];
    vec3 l_view = normalize_or_zero(light.position.xyz);
    if (light.kind != LIGHT_DIRECTIONAL) {
        l_view = towards_light(light.position.xyz, s).l_view;
    }
    return dot(l_view, s.n_view);
}

vec4 shade_toon(Surface s, Material m) {
    return vec4(toon_band(toon_intensity(s)), m.alpha);
}

// Per vertex the lecture interpolates the intensity, not the colour; bands are picked per
// fragment. The value carried is (intensity, 0, 0, alpha).
vec4 vertex_value_toon(Surface s, Material m) {
    return vec4(toon_intensity(s), 0.0, 0.0, m.alpha);
}

vec4 colour_from_toon_value(vec4 value) {
    return vec4(toon_band(value.x), value.w);
}
