// bindings.glsl: the uniform blocks (WGSL's @group/@binding variables) and the vertex input.
// GLSL 330 cannot name a binding point in the shader (that is GLSL 420), so backends/gl.py binds
// FrameBlock, LightsBlock, ToonBlock, ObjectBlock to points 0-3 from the API, in
// layout.BINDINGS order. WGSL's per-object dynamic offset is glBindBufferRange on ObjectBlock.
// The instance names are WGSL's variable names, except object -> object_ (layout.GLSL_INSTANCE_NAMES).
// ---- generated from wgpu_lighting/shading/layout.py below this line: do not edit ----
layout(std140) uniform FrameBlock {
    mat4 clip_from_view;
    vec3 global_ambient;
    uint local_viewer;
    uint model;
    uint two_sided;
    uint _pad0;
    uint _pad1;
} frame;

layout(std140) uniform LightsBlock {
    uint directional_end;
    uint point_end;
    uint spot_end;
    uint toon_light;
    Light items[8];
} lights;

layout(std140) uniform ToonBlock {
    uint band_count;
    uint _pad0;
    uint _pad1;
    uint _pad2;
    ToonBand bands[8];
} toon;

layout(std140) uniform ObjectBlock {
    mat4 view_from_local;
    mat3 normal_matrix;
    Material front;
    Material back;
    uint mirrored;
    uint object_index;
    uint _pad0;
    uint _pad1;
} object_;

#ifdef VERTEX_STAGE
// The vertex buffer: interleaved local-space position and normal (24 bytes a vertex).
layout(location = 0) in vec3 p_local;
layout(location = 1) in vec3 n_local;
#endif
