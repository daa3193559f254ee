"""The GLSL 330 twin of ../wgsl/, file for file: data, read through wgpu_lighting.shaders.

A package only so that an installed wheel and an editable checkout find the files alike."""
