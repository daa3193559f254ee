// lights.wgsl: the contract every light kind implements, and what they share.
//
// One function per kind, <kind>_light(light, surface) -> Incident, says where the light comes
// from and how much of it arrives; the reflection model (light_contribution, in the dispatch)
// says what the surface does with it. sum_<kind>_lights loops over the kind's range of
// lights.items (layout.py sorts lights by kind), bounded by the dispatch's directional_end(),
// point_end() and spot_end(): override constants the pipeline sets (the compiler then knows
// the trip count), or the uniform's fields in the all-features variant. The variant holds the
// files of the kinds its scene has, and the generated sum_lights calls just those.

struct Incident {
    l_view: vec3<f32>,  // L: unit, from P towards the light
    attenuation_times_spot: f32,  // att * spot (docs/spec.md section 2): scales all three terms
}

// L and d for a positional light. At d = 0 the direction is undefined; reference.py takes
// L = N (the light touches the lit side), and so does this.
struct TowardsLight {
    l_view: vec3<f32>,
    distance: f32,
}

// normalize_per_light is normalize_or_zero (a benchmark variant may approximate it).
fn towards_light(position_view: vec3<f32>, s: Surface) -> TowardsLight {
    let to_light = position_view - s.p_view;
    let d = length(to_light);
    return TowardsLight(select(s.n_view, normalize_per_light(to_light), d > 0.0), d);
}
