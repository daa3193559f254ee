"""Render a built-in scene with WebGPU (lavapipe by default) and save it as a PNG.

python examples/render_builtin.py [SCENE] [OUT.png]
"""

import sys

from PIL import Image

from wgpu_lighting.backends.wgpu.renderer import Renderer
from wgpu_lighting.scene.library import get_scene, scene_names

name = sys.argv[1] if len(sys.argv) > 1 else "default"
out = sys.argv[2] if len(sys.argv) > 2 else f"{name}.png"

renderer = Renderer()  # owns the device; reuse it for every frame
image = renderer.render(get_scene(name), size=(320, 240))  # H x W x 4 uint8, top row first
Image.fromarray(image).save(out)
print(f"rendered {name!r} on {renderer.description} -> {out} ({image.shape[1]}x{image.shape[0]})")
print("other built-in scenes:", ", ".join(scene_names()))
