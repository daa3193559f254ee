// per_vertex_two_sided.wgsl: Gouraud shading, two-sided, as OpenGL did it: each vertex is lit
// for both sides (front material with N, back material with -N); the fragment picks one by
// the facing of its triangle.

struct VertexValues {
    @builtin(position) clip: vec4<f32>,
    @location(0) front: vec4<f32>,
    @location(1) back: vec4<f32>,
}

@vertex
fn vs_per_vertex_two_sided(v: VertexInput) -> VertexValues {
    let p_view = view_position(v.p_local);
    let n_view = view_normal(v.n_local);
    let front = vertex_value(make_surface(p_view.xyz, n_view), object.front);
    var back = front;
    if (two_sided_enabled()) {
        back = vertex_value(make_surface(p_view.xyz, -n_view), object.back);
    }
    return VertexValues(clip_position(p_view), front, back);
}

@fragment
fn fs_per_vertex_two_sided(in: VertexValues, @builtin(front_facing) front_facing: bool) -> @location(0) vec4<f32> {
    return colour_from_vertex_value(select(in.back, in.front, is_front(front_facing)));
}
