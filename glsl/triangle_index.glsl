// triangle_index.glsl: which triangle of its mesh each pixel shows, for the per-vertex reference.
// GLSL 330 has gl_PrimitiveID (gbuffer.glsl writes it), but GLSL ES 3.00 does not, so WebGL2
// draws the mesh unindexed, three vertices a triangle in index-buffer order, and the vertex
// index divided by three is the triangle's index in the mesh, as in the WGSL twin.

#ifdef VERTEX_STAGE
out TriangleVarying {
    flat uint triangle;
} triangle_out;

void vs_triangle_index() {
    gl_Position = clip_position(view_position(p_local));
    triangle_out.triangle = uint(gl_VertexID) / 3u;
}
#else
in TriangleVarying {
    flat uint triangle;
} triangle_in;

layout(location = 0) out vec4 fragment_colour;  // x = triangle + 1, y = object index + 1

void fs_triangle_index() {
    fragment_colour = vec4(float(triangle_in.triangle + 1u), float(object_.object_index + 1u), 0.0, 1.0);
}
#endif
