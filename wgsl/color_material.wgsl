// color_material.wgsl: glColorMaterial with glEnable(GL_COLOR_MATERIAL): the colour array (one
// RGB a vertex, the mesh's colours) and the material terms it replaces (docs/spec.md section 1).
// The dispatch's color_material_terms() names the terms of the scene's mode, a constant, so the
// compiler keeps only the replacements that mode makes.

const COLOUR_EMISSION: u32 = 1u;
const COLOUR_AMBIENT: u32 = 2u;
const COLOUR_DIFFUSE: u32 = 4u;
const COLOUR_SPECULAR: u32 = 8u;

// The vertex buffer with the colour array: the interleaved position and normal of VertexInput
// (buffer 0), and the colours in a buffer of their own (buffer 1, 12 bytes a vertex).
struct ColouredVertexInput {
    @location(0) p_local: vec3<f32>,
    @location(1) n_local: vec3<f32>,
    @location(2) colour: vec3<f32>,
}

// m with the terms of the scene's mode replaced by the colour; applied to whichever side's
// material is lit (GL_FRONT_AND_BACK, glColorMaterial's default face).
fn coloured_material(m: Material, colour: vec3<f32>) -> Material {
    let terms = color_material_terms();
    var coloured = m;
    if ((terms & COLOUR_EMISSION) != 0u) {
        coloured.emission = colour;
    }
    if ((terms & COLOUR_AMBIENT) != 0u) {
        coloured.ambient = colour;
    }
    if ((terms & COLOUR_DIFFUSE) != 0u) {
        coloured.diffuse = colour;
    }
    if ((terms & COLOUR_SPECULAR) != 0u) {
        coloured.specular = colour;
    }
    return coloured;
}
