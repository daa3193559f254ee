// all_features.wgsl: the model dispatch of the all-features variant, which holds every model
// and picks one at run time from frame.model (and two-sidedness from frame.two_sided), as an
// uber-shader would. The benchmark compares it with the specialised variants; scenes never
// need it. Specialised variants get these functions from the generated <dispatch> instead.

fn light_contribution(light: Light, incident: Incident, s: Surface, m: Material) -> vec3<f32> {
    switch frame.model {
        case MODEL_LAMBERT: { return contribution_lambert(light, incident, s, m); }
        case MODEL_PHONG: { return contribution_phong(light, incident, s, m); }
        default: { return contribution_blinn_phong(light, incident, s, m); }
    }
}

fn shade_surface(s: Surface, m: Material) -> vec4<f32> {
    if (frame.model == MODEL_TOON) {
        return shade_toon(s, m);
    }
    return shade_lit(s, m);
}

fn vertex_value(s: Surface, m: Material) -> vec4<f32> {
    if (frame.model == MODEL_TOON) {
        return vertex_value_toon(s, m);
    }
    return vertex_value_lit(s, m);
}

fn colour_from_vertex_value(value: vec4<f32>) -> vec4<f32> {
    if (frame.model == MODEL_TOON) {
        return colour_from_toon_value(value);
    }
    return value;
}

fn two_sided_enabled() -> bool {
    return frame.two_sided != 0u;
}
