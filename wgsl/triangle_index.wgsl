// triangle_index.wgsl: which triangle of its mesh each pixel shows, for the per-vertex reference
// (verify/crosscheck.py lights the triangle's three vertices and interpolates them at the pixel).
// WGSL has no primitive index without an extension, and Chromium's SwiftShader adapter lacks
// "primitive-index", so the mesh is drawn unindexed, three vertices a triangle in index-buffer
// order: the vertex index divided by three is the triangle's index in the mesh.
// The clip position is the G-buffer pass's expression, so the same pixels win the depth test.

struct TriangleVarying {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(flat) triangle: u32,
}

@vertex
fn vs_triangle_index(v: VertexInput, @builtin(vertex_index) vertex: u32) -> TriangleVarying {
    return TriangleVarying(clip_position(view_position(v.p_local)), vertex / 3u);
}

// x = triangle + 1, y = object index + 1 (both exact in f32 below 2^24); 0 where nothing is drawn.
@fragment
fn fs_triangle_index(in: TriangleVarying) -> @location(0) vec4<f32> {
    return vec4<f32>(f32(in.triangle + 1u), f32(object.object_index + 1u), 0.0, 1.0);
}
