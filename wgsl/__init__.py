"""The WGSL sources, importable as wgpu_lighting.wgsl so an installed wheel finds them."""
