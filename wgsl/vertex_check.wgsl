// vertex_check.wgsl: the per-vertex lighting of vs_per_vertex(_two_sided), run as a compute
// pass over the vertex buffer so a test can read the values the vertex stage computes.

// The vertex buffer itself, bound as storage: 6 floats a vertex (p_local, n_local).
@group(2) @binding(0) var<storage, read> vertex_data: array<f32>;
// Two values a vertex: [2 i] front, [2 i + 1] back (= front for one-sided lighting).
@group(2) @binding(1) var<storage, read_write> vertex_values: array<vec4<f32>>;

@compute @workgroup_size(VERTEX_CHECK_WORKGROUP_SIZE)
fn cs_vertex_values(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if (i >= arrayLength(&vertex_data) / 6u) {
        return;
    }
    let p_local = vec3<f32>(vertex_data[6u * i], vertex_data[6u * i + 1u], vertex_data[6u * i + 2u]);
    let n_local = vec3<f32>(vertex_data[6u * i + 3u], vertex_data[6u * i + 4u], vertex_data[6u * i + 5u]);
    let p_view = view_position(p_local);
    let n_view = view_normal(n_local);
    let front = vertex_value(make_surface(p_view.xyz, n_view), object.front);
    var back = front;
    if (two_sided_enabled()) {
        back = vertex_value(make_surface(p_view.xyz, -n_view), object.back);
    }
    vertex_values[2u * i] = front;
    vertex_values[2u * i + 1u] = back;
}
