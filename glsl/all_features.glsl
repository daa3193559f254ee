// all_features.glsl: the model dispatch of the all-features variant, which holds every model
// and picks one at run time from frame.model (and two-sidedness from frame.two_sided), as an
// uber-shader would. The benchmark compares it with the specialised variants; scenes never
// need it. Specialised variants get these functions from the generated <dispatch> instead.

vec3 light_contribution(Light light, Incident incident, Surface s, Material m) {
    switch (frame.model) {
        case MODEL_LAMBERT: return contribution_lambert(light, incident, s, m);
        case MODEL_PHONG: return contribution_phong(light, incident, s, m);
        default: return contribution_blinn_phong(light, incident, s, m);
    }
}

vec4 shade_surface(Surface s, Material m) {
    if (frame.model == MODEL_TOON) {
        return shade_toon(s, m);
    }
    return shade_lit(s, m);
}

vec4 vertex_value(Surface s, Material m) {
    if (frame.model == MODEL_TOON) {
        return vertex_value_toon(s, m);
    }
    return vertex_value_lit(s, m);
}

vec4 colour_from_vertex_value(vec4 value) {
    if (frame.model == MODEL_TOON) {
        return colour_from_toon_value(value);
    }
    return value;
}

bool two_sided_enabled() {
    return frame.two_sided != 0u;
}
