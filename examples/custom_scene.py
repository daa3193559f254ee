"""Build a scene in code: a shiny teapot and a matte torus, a warm spot light and a cool
directional light, then render it per pixel and per vertex and compare with the float64
reference on exactly the pixels the GPU shaded.

    python examples/custom_scene.py [OUT_PREFIX]
"""

import sys

import wgpu_lighting as wl

prefix = sys.argv[1] if len(sys.argv) > 1 else "custom"


def translate(x, y, z):
    return ((1, 0, 0, x), (0, 1, 0, y), (0, 0, 1, z), (0, 0, 0, 1))


porcelain = wl.Material(ambient=(0.1, 0.1, 0.2), diffuse=(0.2, 0.35, 0.9), specular=(1, 1, 1), shininess=64)
clay = wl.Material(ambient=(0.2, 0.1, 0.05), diffuse=(0.8, 0.45, 0.2), specular=(0.1, 0.1, 0.1), shininess=4)

scene = wl.Scene(
    objects=(
        wl.SceneObject(wl.BuiltinMesh.of("teapot", tessellation=10), model=translate(-0.9, 0, 0), material=porcelain),
        wl.SceneObject(
            wl.BuiltinMesh.of("torus", major_radius=0.6, minor_radius=0.25), model=translate(1.1, 0, 0), material=clay
        ),
    ),
    lights=(
        wl.SpotLight(
            position=(0.5, 3, 3),
            spot_direction=(-0.15, -0.7, -0.7),
            spot_cutoff=35,
            spot_exponent=6,
            attenuation=(1, 0.05, 0.01),
            diffuse=(1, 0.9, 0.7),
            specular=(1, 0.9, 0.7),
        ),
        wl.DirectionalLight(direction=(-1, 0.5, 0.3), diffuse=(0.25, 0.3, 0.45), specular=(0.2, 0.2, 0.3)),
    ),
    camera=wl.Camera(eye=(0.3, 1.6, 4.6), target=(0.1, 0, 0)),
    lighting=wl.Lighting(model="blinn_phong", frequency="per_pixel"),
    background=(0.05, 0.05, 0.07, 1),
)

size = (400, 240)
for frequency in ("per_pixel", "per_vertex"):
    frame = wl.render(scene.with_lighting(frequency=frequency), size)
    frame.save(f"{prefix}_{frequency}.png")
    print(f"{frequency}: wrote {prefix}_{frequency}.png; GPU {frame.timing.gpu_ms:.2f} ms")

# Accuracy, the project's way: the float64 reference shades the G-buffer's own pixels, and the
# judge measures the GPU's image against it (wgpu-lighting compare does the same).
judged = wl.compare(scene, backends=["wgpu"], size=size).report.runs["wgpu"].vs_reference
print(
    f"per_pixel against the float64 reference: max error {judged.max_abs * 255:.2f}/255 over {judged.compared} pixels"
)
