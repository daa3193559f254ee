"""Render a built-in scene with WebGPU (lavapipe by default) and save it as a PNG.

python examples/render_builtin.py [SCENE] [OUT.png]
"""

import sys

import wgpu_lighting as wl

name = sys.argv[1] if len(sys.argv) > 1 else "default"
out = sys.argv[2] if len(sys.argv) > 2 else f"{name}.png"

renderer = wl.Renderer()  # owns the device: reuse it for every frame (wl.render keeps one per backend)
image = renderer.render(wl.get_scene(name), size=(320, 240))  # H x W x 4 uint8, top row first
wl.render(name, size=(320, 240)).save(out)  # the same, through the shared renderer, as a Frame
print(f"rendered {name!r} on {renderer.description} -> {out} ({image.shape[1]}x{image.shape[0]})")
print("other built-in scenes:", ", ".join(sorted(wl.SCENES)))
