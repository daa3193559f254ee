// types.glsl: every struct the shaders share with the CPU, as GLSL (wgsl/types.wgsl's twin).
// The structs nested in the uniform blocks are here; the blocks themselves are in bindings.glsl.
// Regenerate with `python -m wgpu_lighting.shaders.generated`; tests/shaders/test_generated_shaders.py fails when this
// file and wgpu_lighting/shading/layout.py differ. The byte offsets are std140's, equal to WGSL's.
// ---- generated from wgpu_lighting/shading/layout.py below this line: do not edit ----
#define MAX_LIGHTS 8
#define MAX_TOON_BANDS 8
#define MODEL_LAMBERT 0u
#define MODEL_PHONG 1u
#define MODEL_BLINN_PHONG 2u
#define MODEL_TOON 3u
#define LIGHT_DIRECTIONAL 0u
#define LIGHT_POINT 1u
#define LIGHT_SPOT 2u

struct Material {
    vec3 emission;
    float alpha;
    vec3 ambient;
    float shininess;
    vec3 diffuse;
    float _pad0;
    vec3 specular;
    float _pad1;
};

struct Light {
    vec4 position;
    vec3 spot_direction;
    float cos_cutoff;
    vec3 attenuation;
    float spot_exponent;
    vec3 ambient;
    uint kind;
    vec3 diffuse;
    float _pad0;
    vec3 specular;
    float _pad1;
};

struct ToonBand {
    vec3 colour;
    float threshold;
};
