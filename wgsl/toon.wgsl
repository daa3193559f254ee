// toon.wgsl: the lecture's toon shading (docs/spec.md section 4).
// intensity = dot(L, N) of the scene's first light (direction only: no attenuation, no spot);
// the colour is the first band whose threshold the intensity exceeds.

fn toon_band(intensity: f32) -> vec3<f32> {
    let last = toon.band_count - 1u;
    for (var i = 0u; i < last; i = i + 1u) {
        if (intensity > toon.bands[i].threshold) {
            return toon.bands[i].colour;
        }
    }
    return toon.bands[last].colour;
}

// A directional light's position is the direction towards it; a point or spot light's is where
// it is (L = N at d = 0).
fn toon_intensity(s: Surface) -> f32 {
    let light = lights.items[lights.toon_light];
    var l_view = normalize_or_zero(light.position.xyz);
    if (light.kind != LIGHT_DIRECTIONAL) {
        l_view = towards_light(light.position.xyz, s).l_view;
    }
    return dot(l_view, s.n_view);
}

fn shade_toon(s: Surface, m: Material) -> vec4<f32> {
    return vec4<f32>(toon_band(toon_intensity(s)), m.alpha);
}

// Per vertex the lecture interpolates the intensity, not the colour; bands are picked per
// fragment. The value carried is (intensity, 0, 0, alpha).
fn vertex_value_toon(s: Surface, m: Material) -> vec4<f32> {
    return vec4<f32>(toon_intensity(s), 0.0, 0.0, m.alpha);
}

fn colour_from_toon_value(value: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(toon_band(value.x), value.w);
}
