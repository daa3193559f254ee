"""What PyGLM's import costs the first image (issue 27): the 16k peers scene's first frame in
fresh processes, alternating three ways of starting:

- ``shipped``: as the Renderer starts (PyGLM imported on a thread while wgpu-native enumerates the
  adapters and opens the device, backends/wgpu/device.py);
- ``preimported``: PyGLM imported before the clock starts, so its cost is taken out;
- ``inline``: no thread (the first frame's view matrix imports it where it is needed).

The precompiled cffi declarations are on in all three, as in the command line. Prints the medians
of each span (start to Renderer(), the first frame, the total) and the machine's load.

Run: .venv/bin/python benchmarks/pyglm_cost.py [--runs N]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

_WORKER = r"""
import json, sys, time
import numpy as np
mode = sys.argv[1]
if mode == "preimported":
    from pyglm import glm
start = time.perf_counter()
from wgpu_lighting.backends.wgpu import device
device.precompiled_ffi.install(default=True)
if mode == "inline":
    device.HOST_MATRICES_MODULE = "sys"  # already imported: the thread has nothing to do
from wgpu_lighting.backends.wgpu.renderer import Renderer
from wgpu_lighting.apps.bench.peers import peers_scene, user_uv_sphere
scene = peers_scene(user_uv_sphere(64, 128))
renderer = Renderer()
opened = time.perf_counter()
renderer.render(scene, (512, 512))
done = time.perf_counter()
spans = {"to Renderer()": opened - start, "first frame": done - opened, "total": done - start}
print(json.dumps({name: seconds * 1e3 for name, seconds in spans.items()}))
"""
MODES = ("shipped", "preimported", "inline")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=15)
    args = parser.parse_args()
    from wgpu_lighting.apps.bench.peers import worker_environment

    runs: dict[str, list[dict[str, float]]] = {mode: [] for mode in MODES}
    loads = [os.getloadavg()[0]]
    with tempfile.TemporaryDirectory() as bytecode:
        env = worker_environment(bytecode)
        here = os.path.dirname(os.path.abspath(__file__))

        def once(mode: str) -> dict[str, float]:
            done = subprocess.run(
                [sys.executable, "-c", _WORKER, mode], env=env, capture_output=True, text=True, cwd=here, timeout=300
            )
            if done.returncode != 0:
                raise RuntimeError(done.stderr[-2000:])
            return json.loads(done.stdout.strip().splitlines()[-1])

        for mode in MODES:
            once(mode)  # warm-up: compiles the bytecode
        for _ in range(args.runs):
            for mode in MODES:
                runs[mode].append(once(mode))
            loads.append(os.getloadavg()[0])
    print(
        f"PyGLM's cost to the first image, 16k peers scene, medians of {args.runs} alternating fresh processes; "
        f"1-minute load {min(loads):.1f}-{max(loads):.1f}"
    )
    spans = list(runs[MODES[0]][0])
    print("| start | " + " | ".join(spans) + " |")
    print("|---|" + "---|" * len(spans))
    for mode in MODES:
        print(
            f"| {mode} | " + " | ".join(f"{statistics.median(r[s] for r in runs[mode]):.1f} ms" for s in spans) + " |"
        )


if __name__ == "__main__":
    main()
