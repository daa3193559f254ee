"""The WGSL sources: data, read through wgpu_lighting.shaders (see README.md beside this file).

A package only so that an installed wheel and an editable checkout find the files alike."""
