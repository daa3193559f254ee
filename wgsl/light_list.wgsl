// light_list.wgsl: lights from a storage list, any number of them (the deferred, tiled and
// forward_list paths; the forward path's uniform holds MAX_LIGHTS). The list is sorted by kind, as the
// uniform is, so visiting it in order sums in the forward path's order. Which part of it a
// pixel visits is light_span (light_span.wgsl): every light (deferred.wgsl, forward_list.wgsl),
// or its tile's list (tiled.wgsl).

// group 3: the many-light lists (wgpu_lighting/many_lights.py)
@group(3) @binding(0) var<storage, read> light_list: array<Light>;
// view-space bounding sphere of each light's reach: xyz = centre, w = radius (< 0: unbounded)
@group(3) @binding(1) var<storage, read> light_bounds: array<vec4<f32>>;
// tile t lists its lights at [t * tile_capacity, t * tile_capacity + tile_light_count[t])
@group(3) @binding(2) var<storage, read_write> tile_lights: array<u32>;
@group(3) @binding(3) var<storage, read_write> tile_light_count: array<u32>;

// The kind dispatch a mixed list needs: the same <kind>_light functions the forward loops call.
fn incident_light(light: Light, s: Surface) -> Incident {
    switch light.kind {
        case 0u: { return directional_light(light, s); }
        case 2u: { return spot_light(light, s); }
        default: { return point_light(light, s); }
    }
}

fn listed_light(i: u32) -> Light {
    if (light_span.indexed) {
        return light_list[tile_lights[light_span.first + i]];
    }
    return light_list[light_span.first + i];
}

fn sum_listed_lights(s: Surface, m: Material) -> vec3<f32> {
    var total = vec3<f32>(0.0);
    for (var i = 0u; i < light_span.count; i = i + 1u) {
        let light = listed_light(i);
        total = total + light_contribution(light, incident_light(light, s), s, m);
    }
    return total;
}
