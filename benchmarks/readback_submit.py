"""What the empty submit in wgpu-py 0.32's map_async(MapMode.READ) costs a frame (issue 13).

wgpu-py submits an empty command buffer before mapping a MAP_READ buffer for reading, a
workaround for wgpu-native reading zeros otherwise (wgpu-native issue 305, wgpu-py issue 808).
Its only way around is the mode string "READ_NOSYNC", which wgpu-py marks "for internal use";
``queue.read_buffer`` and ``queue.read_texture`` avoid the submit by copying into a new
temporary buffer each call, which costs more than the submit. So the Renderer keeps
``map_sync(MapMode.READ)``, and this script measures what that keeps: the peers scene's
steady frame with the Renderer's map_sync as it is and swapped for the internal mode (a
measurement only), in alternating rounds, medians; and one empty submit alone.

Run: .venv/bin/python benchmarks/readback_submit.py [--rows R --cols C --rounds N --frames N]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np
import wgpu.backends.wgpu_native._api as wgpu_native

from wgpu_lighting.apps.bench.peers import peers_scene, user_uv_sphere
from wgpu_lighting.backends.wgpu.renderer import Renderer


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rows", type=int, default=64)
    parser.add_argument("--cols", type=int, default=128)
    parser.add_argument("--rounds", type=int, default=8)
    parser.add_argument("--frames", type=int, default=20)
    args = parser.parse_args()
    renderer = Renderer()
    scene = peers_scene(user_uv_sphere(args.rows, args.cols))
    for _ in range(5):
        renderer.render(scene, (512, 512))
    as_shipped = wgpu_native.GPUBuffer.map_sync

    def without_the_submit(buffer, mode, offset=0, size=None):
        return buffer.map_async("READ_NOSYNC", offset, size).sync_wait()

    modes = {"map_sync(READ) (shipped)": as_shipped, "READ_NOSYNC (internal)": without_the_submit}
    frames: dict[str, list[float]] = {name: [] for name in modes}
    images = {}
    loads = [os.getloadavg()[0]]
    try:
        for _ in range(args.rounds):
            for name, map_sync in modes.items():
                wgpu_native.GPUBuffer.map_sync = map_sync
                for _ in range(args.frames):
                    start = time.perf_counter()
                    images[name] = renderer.render(scene, (512, 512))
                    frames[name].append((time.perf_counter() - start) * 1e3)
            loads.append(os.getloadavg()[0])
    finally:
        wgpu_native.GPUBuffer.map_sync = as_shipped
    device = renderer.device
    submits = []
    for _ in range(200):
        start = time.perf_counter()
        device.queue.submit([device.create_command_encoder().finish()])
        submits.append((time.perf_counter() - start) * 1e3)
    a, b = images.values()
    print(
        f"{2 * args.rows * args.cols:,} triangles, 512x512, {args.rounds} alternating rounds x {args.frames} frames, "
        f"load {min(loads):.1f}-{max(loads):.1f}; images equal: {np.array_equal(a, b)}"
    )
    for name, times in frames.items():
        print(f"- {name}: median frame {statistics.median(times):.2f} ms")
    print(f"- one empty submit alone: {statistics.median(submits) * 1e3:.0f} us")


if __name__ == "__main__":
    main()
