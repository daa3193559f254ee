// forward_list.wgsl: the forward path with lights from the storage list (light_list.wgsl)
// instead of the Lights uniform, so one render pass draws any number of them. The entry points
// are per_pixel(_two_sided).wgsl's or per_vertex(_two_sided).wgsl's (Gouraud: the vertex stage
// reads the list; its bindings are read-only storage, which vertex stages may bind). The
// dispatch's sum_lights forwards here, which spans the whole list (in list order: sorted by
// kind, as the uniform, so the sum is the forward path's).

// group 2: x = the number of lights in light_list (wgpu_lighting/backends/wgpu/light_paths.py writes it)
@group(2) @binding(0) var<uniform> forward_light_count: vec4<u32>;

fn sum_forward_listed_lights(s: Surface, m: Material) -> vec3<f32> {
    light_span = LightSpan(0u, forward_light_count.x, false);
    return sum_listed_lights(s, m);
}

// The forward span is never indexed: the list index is the span's.
fn light_span_index(i: u32) -> u32 {
    return light_span.first + i;
}
