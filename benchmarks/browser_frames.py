"""Time per frame through the browser against wgpu-native and moderngl (issue 15).

One scene, one size, every backend drawing the same frames in alternating rounds (so machine
load falls on all of them alike): wall time from the Python call to the returned RGBA8 array,
readback included. For the browser backends also the part spent inside the page (draw and
readback on SwiftShader, the ``page`` span of its ``Timing``); the rest is Playwright's transfer of the pixels
as base64. Medians over every frame after the warm-up ones; the adapters, versions and load
are printed with the figures. ``--gbuffer`` times the G-buffer plan too (compare draws it beside
the colour one: the browsers' two passes, the G-buffer's and the triangles', in one round trip).

Run: .venv/bin/python benchmarks/browser_frames.py [--scene NAME --size WxH --rounds N --frames N --gbuffer]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np

from wgpu_lighting.backends import get_renderer
from wgpu_lighting.frame import plan_frame
from wgpu_lighting.scene.library import get_scene

BACKENDS = ("wgpu", "moderngl", "browser-webgpu", "browser-webgl2")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scene", default="lights_all_kinds")
    parser.add_argument("--size", default="512x512")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--frames", type=int, default=5, help="frames per backend per round")
    parser.add_argument("--warm-up", type=int, default=3)
    parser.add_argument("--gbuffer", action="store_true", help="time the G-buffer plan too (what compare draws)")
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.lower().split("x"))
    scene = get_scene(args.scene).with_lighting(frequency="per_pixel")
    renderers = {name: get_renderer(name) for name in BACKENDS}
    images = {}
    for name, renderer in renderers.items():
        for _ in range(args.warm_up):
            images[name] = renderer.render(scene, (width, height))
    gbuffer_plan = plan_frame(scene, (width, height), outputs=("gbuffer",))
    if args.gbuffer:
        for renderer in renderers.values():
            renderer.render(gbuffer_plan)  # its variants compiled before the clock starts
    wall: dict[str, list[float]] = {name: [] for name in BACKENDS}
    gbuffer_wall: dict[str, list[float]] = {name: [] for name in BACKENDS}
    page: dict[str, list[float]] = {name: [] for name in BACKENDS}
    loads = [os.getloadavg()[0]]
    for _ in range(args.rounds):
        for name, renderer in renderers.items():
            for _ in range(args.frames):
                start = time.perf_counter()
                images[name] = renderer.render(scene, (width, height))
                wall[name].append((time.perf_counter() - start) * 1e3)
                spans = renderer.last_timing.spans  # the browsers' "page": the draw and readback inside it
                if "page" in spans:
                    page[name].append(spans["page"])
                if args.gbuffer:
                    start = time.perf_counter()
                    renderer.render(gbuffer_plan)
                    gbuffer_wall[name].append((time.perf_counter() - start) * 1e3)
        loads.append(os.getloadavg()[0])
    print(f"scene {args.scene} (per pixel, {len(scene.lights)} lights), {width}x{height}, readback every frame")
    load = f"1-minute load {min(loads):.1f}-{max(loads):.1f}"
    print(f"{args.rounds} rounds x {args.frames} frames per backend, alternating; {load}")
    cpu = platform.processor() or platform.machine()
    print(f"machine: {cpu}, {os.cpu_count()} cores, Python {platform.python_version()}")
    base = statistics.median(wall["wgpu"])
    print(f"{'backend':<16} {'per frame':>10} {'x wgpu':>8} {'in the page':>12}  adapter")
    for name in BACKENDS:
        median = statistics.median(wall[name])
        inside = f"{statistics.median(page[name]):.1f} ms" if page[name] else "-"
        print(f"{name:<16} {median:>7.1f} ms {median / base:>7.2f}x {inside:>12}  {renderers[name].description}")
    if args.gbuffer:
        base = statistics.median(gbuffer_wall["wgpu"])
        print(f"{'G-buffer plan':<16} {'per frame':>10} {'x wgpu':>8}")
        for name in BACKENDS:
            median = statistics.median(gbuffer_wall[name])
            print(f"{name:<16} {median:>7.1f} ms {median / base:>7.2f}x")
    # raw images, silhouettes included (two sub-pixel grids move them): `compare` judges properly
    reference = images["wgpu"].astype(int)
    for name in BACKENDS[1:]:
        differs = np.abs(images[name].astype(int) - reference).max(axis=-1)
        share = (differs > 1).mean() * 100
        print(f"{name} against wgpu, raw: {share:.3f}% of pixels above 1/255 (at most {differs.max()}/255)")


if __name__ == "__main__":
    main()
