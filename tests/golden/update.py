"""Regenerate the reference PNGs of tests/golden/test_golden.py on lavapipe:

    .venv/bin/python tests/golden/update.py

Run it only when a change to a scene or a shader is meant to change these pictures, look at
the new PNGs, and commit them with that change.
"""

from pathlib import Path

from wgpu_lighting import atomic
from wgpu_lighting.backends.wgpu.renderer import Renderer
from wgpu_lighting.scene.library import get_scene

FOLDER = Path(__file__).resolve().parent
SIZE = (96, 96)
SCENES = ("default", "lights_all_kinds", "two_sided", "teapot_toon", "coarse_sphere_per_vertex")

if __name__ == "__main__":
    renderer = Renderer("vulkan")
    if "llvmpipe" not in renderer.description:
        raise SystemExit(f"golden images are made on lavapipe, not {renderer.description}")
    for name in SCENES:
        path = atomic.write_png(FOLDER / f"{name}.png", renderer.render(get_scene(name), SIZE))
        print(f"wrote {path.relative_to(FOLDER.parent.parent)}")
