// lights.glsl: the contract every light kind implements, and what they share.
//
// One function per kind, <kind>_light(light, surface) -> Incident, says where the light comes
// from and how much of it arrives; the reflection model (light_contribution, in the dispatch)
// says what the surface does with it. sum_<kind>_lights loops over the kind's range of
// lights.items (layout.py sorts lights by kind), bounded by the dispatch's directional_end(),
// point_end() and spot_end(): the WGSL's override constants, here the uniform's fields (GLSL
// 330 has no override; variants._light_layout_declarations). GLSL needs a declaration before a
// call, so light_contribution, normalize_per_light and the range ends are declared here and
// defined by the dispatch.

struct Incident {
    vec3 l_view;  // L: unit, from P towards the light
    float attenuation_times_spot;  // att * spot (docs/spec.md section 2): scales all three terms
};

// L and d for a positional light. At d = 0 the direction is undefined; reference.py takes
// L = N (the light touches the lit side), and so does this.
struct TowardsLight {
    vec3 l_view;
    float distance;
};

vec3 normalize_per_light(vec3 v);
uint directional_end();
uint point_end();
uint spot_end();

// normalize_per_light is normalize_or_zero (only the WGSL's benchmark variants approximate it).
TowardsLight towards_light(vec3 position_view, Surface s) {
    vec3 to_light = position_view - s.p_view;
    float d = length(to_light);
    return TowardsLight(d > 0.0 ? normalize_per_light(to_light) : s.n_view, d);
}

vec3 light_contribution(Light light, Incident incident, Surface s, Material m);
