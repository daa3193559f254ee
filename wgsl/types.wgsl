// types.wgsl: every struct and constant the shaders share with the CPU.
// GENERATED from wgpu_lighting/shading/layout.py - do not edit; regenerate with
//     python -m wgpu_lighting.shaders.generated
// tests/shaders/test_generated_shaders.py fails when this file and the declaration differ.
// The @N comments are byte offsets; the same bytes serve the GLSL std140 blocks.

const MAX_LIGHTS: u32 = 8u;
const MAX_TOON_BANDS: u32 = 8u;
const MODEL_LAMBERT: u32 = 0u;
const MODEL_PHONG: u32 = 1u;
const MODEL_BLINN_PHONG: u32 = 2u;
const MODEL_TOON: u32 = 3u;
const LIGHT_DIRECTIONAL: u32 = 0u;
const LIGHT_POINT: u32 = 1u;
const LIGHT_SPOT: u32 = 2u;
const TILE_SIZE: u32 = 16u;  // pixels per tile side; the compute passes run a workgroup per tile
const VERTEX_CHECK_WORKGROUP_SIZE: u32 = 64u;  // cs_vertex_values, a vertex each

// glMaterial: the colours one side of a surface reflects.
struct Material {
    emission: vec3<f32>,  // @0 e_m
    alpha: f32,  // @12 the fragment's alpha (docs/spec.md section 2: the diffuse material's alpha)
    ambient: vec3<f32>,  // @16 a_m
    shininess: f32,  // @28 the specular exponent
    diffuse: vec3<f32>,  // @32 d_m
    _pad0: f32,  // @44
    specular: vec3<f32>,  // @48 s_m
    _pad1: f32,  // @60
}

// glLight, moved into view space on the CPU in float64.
struct Light {
    position: vec4<f32>,  // @0 view space: xyz = position (w = 1) or unit direction TO the light (w = 0)
    spot_direction: vec3<f32>,  // @16 view space, unit: the cone's axis
    cos_cutoff: f32,  // @28 cos(spot_cutoff); -1 for non-spots
    attenuation: vec3<f32>,  // @32 k0, k1, k2
    spot_exponent: f32,  // @44
    ambient: vec3<f32>,  // @48 a_l
    kind: u32,  // @60 LIGHT_DIRECTIONAL, LIGHT_POINT or LIGHT_SPOT (the index in LIGHT_KINDS)
    diffuse: vec3<f32>,  // @64 d_l
    _pad0: f32,  // @76
    specular: vec3<f32>,  // @80 s_l
    _pad1: f32,  // @92
}

// The scene's lights sorted by kind, one contiguous range per kind.
struct Lights {
    directional_end: u32,  // @0 items[0, directional_end) are directional
    point_end: u32,  // @4 items[directional_end, point_end) are point lights
    spot_end: u32,  // @8 items[point_end, spot_end) are spots; spot_end = light count
    toon_light: u32,  // @12 where the scene's first light is: toon takes its intensity from it
    items: array<Light, 8>,  // @16
}

// Per frame: camera projection and scene-wide lighting options.
struct Frame {
    clip_from_view: mat4x4<f32>,  // @0 this API's projection (WebGPU: depth zero_to_one)
    global_ambient: vec3<f32>,  // @64 a_s
    local_viewer: u32,  // @76 1: V = normalize(-P); 0: V = (0, 0, 1)
    model: u32,  // @80 MODEL_CODES; read only by the all-features variant
    two_sided: u32,  // @84 1: back faces use the back material; read only by the all-features variant
    _pad0: u32,  // @88
    _pad1: u32,  // @92
}

struct ToonBand {
    colour: vec3<f32>,  // @0
    threshold: f32,  // @12 this band is picked when intensity > threshold (the last band: always)
}

// Toon shading (docs/spec.md section 4): the first band whose threshold the intensity exceeds.
struct Toon {
    band_count: u32,  // @0
    _pad0: u32,  // @4
    _pad1: u32,  // @8
    _pad2: u32,  // @12
    bands: array<ToonBand, 8>,  // @16
}

// Per object: where it is and what it is made of.
struct Object {
    view_from_local: mat4x4<f32>,  // @0 model-view, multiplied in float64 on the CPU
    normal_matrix: mat3x3<f32>,  // @64 view-space normals: sign(det) * cofactor of view_from_local's 3x3
    front: Material,  // @112
    back: Material,  // @176 two-sided lighting's back material (= front when the object has none)
    mirrored: u32,  // @240 1 when det(view_from_local) < 0: the winding, so front_facing, is flipped
    object_index: u32,  // @244 the object's index in scene.objects (G-buffer)
    _pad0: u32,  // @248
    _pad1: u32,  // @252
}

// Per frame, the compute passes of the deferred and tiled paths (backends/wgpu/light_paths.py).
struct Deferred {
    background: vec4<f32>,  // @0 written where the G-buffer holds no object
    width: u32,  // @16 the image size in pixels
    height: u32,  // @20
    light_count: u32,  // @24 lights in light_list (the many-light storage buffer)
    tiles_x: u32,  // @28 tiles per row (tiled path)
    tile_capacity: u32,  // @32 entries reserved per tile in tile_lights (= light_count)
    _pad0: u32,  // @36
    _pad1: u32,  // @40
    _pad2: u32,  // @44
}
