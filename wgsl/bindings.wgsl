// bindings.wgsl: every @group/@binding and the vertex input, grouped by update rate.
// GENERATED from wgpu_lighting/shading/layout.py (BINDINGS) - do not edit; regenerate with
//     python -m wgpu_lighting.shaders.generated
// The structs are in types.wgsl (generated from the same file).

// group 0: per frame (written when the camera, the lights or the lighting options change)
@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<uniform> lights: Lights;
@group(0) @binding(2) var<uniform> toon: Toon;

// group 1: per object, one OBJECT_STRIDE slot each, chosen by a dynamic offset
@group(1) @binding(0) var<uniform> object: Object;

// The vertex buffer: interleaved local-space position and normal (24 bytes a vertex).
struct VertexInput {
    @location(0) p_local: vec3<f32>,
    @location(1) n_local: vec3<f32>,
}
