// light_list.wgsl: lights from a storage list, any number of them (the deferred, tiled and
// forward_list paths; the forward path's uniform holds MAX_LIGHTS). The list is sorted by kind, as the
// uniform is, so visiting it in order sums in the forward path's order. Which part of it a
// pixel (or vertex) visits is light_span (light_span.wgsl): every light (deferred.wgsl,
// forward_list.wgsl), or its tile's list (tiled.wgsl). Its bindings are read-only, so a vertex
// stage may read them too (forward_list per_vertex); light_span_index, which maps the span to a
// list index, is tile_list.wgsl's (through the read_write tile lists) or forward_list.wgsl's.

// group 3: the many-light lists (wgpu_lighting/backends/wgpu/light_paths.py)
@group(3) @binding(0) var<storage, read> light_list: array<Light>;
// view-space bounding sphere of each light's reach: xyz = centre, w = radius (< 0: unbounded)
@group(3) @binding(1) var<storage, read> light_bounds: array<vec4<f32>>;

// The kind dispatch a mixed list needs: the same <kind>_light functions the forward loops call.
// layout.py packs no other kind; WGSL wants a default, so it shares the point light's case.
fn incident_light(light: Light, s: Surface) -> Incident {
    switch light.kind {
        case LIGHT_DIRECTIONAL: { return directional_light(light, s); }
        case LIGHT_POINT, default: { return point_light(light, s); }
        case LIGHT_SPOT: { return spot_light(light, s); }
    }
}

fn listed_light(i: u32) -> Light {
    return light_list[light_span_index(i)];
}

fn sum_listed_lights(s: Surface, m: Material) -> vec3<f32> {
    var total = vec3<f32>(0.0);
    for (var i = 0u; i < light_span.count; i = i + 1u) {
        let light = listed_light(i);
        total = total + light_contribution(light, incident_light(light, s), s, m);
    }
    return total;
}
