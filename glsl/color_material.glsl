// color_material.glsl: glColorMaterial with glEnable(GL_COLOR_MATERIAL): the colour array (one
// RGB a vertex, the mesh's colours) and the material terms it replaces (docs/spec.md section 1).
// The dispatch's color_material_terms() names the terms of the scene's mode, a constant, so the
// compiler keeps only the replacements that mode makes.

const uint COLOUR_EMISSION = 1u;
const uint COLOUR_AMBIENT = 2u;
const uint COLOUR_DIFFUSE = 4u;
const uint COLOUR_SPECULAR = 8u;

#ifdef VERTEX_STAGE
// The colour array, in a buffer of its own (12 bytes a vertex) beside p_local and n_local.
layout(location = 2) in vec3 colour;
#endif

// m with the terms of the scene's mode replaced by the colour; applied to whichever side's
// material is lit (GL_FRONT_AND_BACK, glColorMaterial's default face).
Material coloured_material(Material m, vec3 colour) {
    uint terms = color_material_terms();
    Material coloured = m;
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
