"""Build a scene in code: a shiny teapot and a matte torus, a warm spot light and a cool
directional light, then render it per pixel and per vertex and compare with the float64
reference on exactly the pixels the GPU shaded.

    python examples/custom_scene.py [OUT_PREFIX]
"""

import sys

import numpy as np
from PIL import Image

from wgpu_lighting.backends.wgpu.renderer import Renderer
from wgpu_lighting.scene.model import (
    BuiltinMesh,
    Camera,
    DirectionalLight,
    Lighting,
    Material,
    Scene,
    SceneObject,
    SpotLight,
)
from wgpu_lighting.shading import reference

prefix = sys.argv[1] if len(sys.argv) > 1 else "custom"


def translate(x, y, z):
    return ((1, 0, 0, x), (0, 1, 0, y), (0, 0, 1, z), (0, 0, 0, 1))


porcelain = Material(ambient=(0.1, 0.1, 0.2), diffuse=(0.2, 0.35, 0.9), specular=(1, 1, 1), shininess=64)
clay = Material(ambient=(0.2, 0.1, 0.05), diffuse=(0.8, 0.45, 0.2), specular=(0.1, 0.1, 0.1), shininess=4)

scene = Scene(
    objects=(
        SceneObject(BuiltinMesh.of("teapot", tessellation=10), model=translate(-0.9, 0, 0), material=porcelain),
        SceneObject(
            BuiltinMesh.of("torus", major_radius=0.6, minor_radius=0.25), model=translate(1.1, 0, 0), material=clay
        ),
    ),
    lights=(
        SpotLight(
            position=(0.5, 3, 3),
            spot_direction=(-0.15, -0.7, -0.7),
            spot_cutoff=35,
            spot_exponent=6,
            attenuation=(1, 0.05, 0.01),
            diffuse=(1, 0.9, 0.7),
            specular=(1, 0.9, 0.7),
        ),
        DirectionalLight(direction=(-1, 0.5, 0.3), diffuse=(0.25, 0.3, 0.45), specular=(0.2, 0.2, 0.3)),
    ),
    camera=Camera(eye=(0.3, 1.6, 4.6), target=(0.1, 0, 0)),
    lighting=Lighting(model="blinn_phong", frequency="per_pixel"),
    background=(0.05, 0.05, 0.07, 1),
)

renderer = Renderer()
size = (400, 240)
for frequency in ("per_pixel", "per_vertex"):
    image = renderer.render(scene.with_lighting(frequency=frequency), size)
    Image.fromarray(image).save(f"{prefix}_{frequency}.png")
    print(f"{frequency}: wrote {prefix}_{frequency}.png; GPU {renderer.last_timing.gpu_ms:.2f} ms")

# Accuracy, the project's way: shade the G-buffer's own pixels with the float64 reference.
gbuffer = renderer.render_gbuffer(scene, size)
image = renderer.render(scene, size).astype(np.float64) / 255
expected = reference.shade_gbuffer(scene, gbuffer)
worst = float(np.abs(image - expected)[gbuffer.covered].max())
print(
    f"per_pixel against the float64 reference: max error {worst * 255:.2f}/255 over {int(gbuffer.covered.sum())} pixels"
)
