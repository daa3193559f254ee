"""Where the Renderer's start-up goes (issue 13): the peers benchmark's start-up (numpy loaded, to
the first image of the 16k seamed sphere at 512x512) cut into spans, in fresh processes.

Run: .venv/bin/python benchmarks/startup_spans.py [--runs N] [--before TREE] [--rows R --cols C]

Each process times, one after the other: importing wgpu; importing the Renderer (the rest of
wgpu_lighting); importing wgpu-py's native backend (the cffi declarations: parsed by pycparser,
or since issue 13 loaded precompiled); the wgpu instance and adapters; Renderer() (device,
layouts, buffers); making the mesh; the cull decision (topology.solidity, cached for the frame);
the first frame (shader module, pipeline, upload, llvmpipe's JIT, readback); and a second frame.
``--before TREE`` alternates the processes with a source tree of an earlier commit (a ``git
archive``), so both sides share the machine's load. Bytecode is cached (after one warm-up process a
side), as for installed packages. Prints the median of each span.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

_SPANS = r"""
import json, sys, time
import numpy as np
spans, t = {}, [time.perf_counter()]
def span(name):
    now = time.perf_counter(); spans[name] = (now - t[0]) * 1e3; t[0] = now
import wgpu
span("import wgpu")
from wgpu_lighting.backends.wgpu import device
from wgpu_lighting.backends.wgpu.renderer import Renderer
from wgpu_lighting.apps.bench.peers import peers_scene, user_uv_sphere
span("import wgpu_lighting")
if hasattr(device, "precompiled_ffi"):  # on, as in the command line (opt-in since issue 24)
    import inspect  # a tree from before issue 24 installs them by default, and its install() takes no switch
    if "default" in inspect.signature(device.precompiled_ffi.install).parameters:
        device.precompiled_ffi.install(default=True)
    else:
        device.precompiled_ffi.install()
device.preparse_ffi_types()  # imports wgpu-py's backend when install() did not
span("wgpu-py native backend (cffi declarations)")
wgpu.gpu.enumerate_adapters_sync()
span("instance and adapters")
renderer = Renderer()
span("Renderer() (device, layouts, buffers)")
scene = peers_scene(user_uv_sphere(int(sys.argv[1]), int(sys.argv[2])))
span("mesh and scene")
from wgpu_lighting.geometry.topology import solidity
solidity(scene.objects[0].mesh)
span("cull decision (solidity)")
renderer.render(scene, (512, 512))
span("first frame")
renderer.render(scene, (512, 512))
span("second frame")
print(json.dumps(spans))
"""


def run_once(rows: int, cols: int, bytecode: str, tree: str = "") -> dict[str, float]:
    from wgpu_lighting.apps.bench.peers import worker_environment  # bytecode cached, as installed

    env = worker_environment(bytecode, tree)
    done = subprocess.run(  # cwd: not the source tree's root, which would shadow ``tree`` on sys.path
        [sys.executable, "-c", _SPANS, str(rows), str(cols)],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
        cwd=os.path.dirname(os.path.abspath(__file__)),
    )
    if done.returncode != 0:
        raise RuntimeError(done.stderr[-2000:])
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--rows", type=int, default=64)
    parser.add_argument("--cols", type=int, default=128)
    parser.add_argument("--before", metavar="TREE", help="alternate with this source tree's Renderer")
    args = parser.parse_args()
    sides = {"after": ""} | ({"before": args.before} if args.before else {})
    runs: dict[str, list[dict[str, float]]] = {side: [] for side in sides}
    loads = [os.getloadavg()[0]]
    with tempfile.TemporaryDirectory() as bytecode:
        for tree in sides.values():
            run_once(args.rows, args.cols, bytecode, tree)  # warm-up: compiles the bytecode
        for _ in range(args.runs):
            for side, tree in sides.items():
                runs[side].append(run_once(args.rows, args.cols, bytecode, tree))
            loads.append(os.getloadavg()[0])
    names = list(runs["after"][0])
    print(
        f"start-up spans, {2 * args.rows * args.cols:,}-triangle seamed sphere, 512x512; medians of {args.runs} "
        f"fresh processes a side, alternating; 1-minute load {min(loads):.1f}-{max(loads):.1f}"
    )
    print()
    print("| span | " + " | ".join(sides) + " |")
    print("|---|" + "---|" * len(sides))
    for name in names:
        cells = [f"{statistics.median(r[name] for r in runs[side]):.0f} ms" for side in sides]
        print(f"| {name} | " + " | ".join(cells) + " |")
    totals = [
        f"**{statistics.median(sum(v for k, v in r.items() if k != 'second frame') for r in runs[side]):.0f} ms**"
        for side in sides
    ]
    print("| **to the first image** | " + " | ".join(totals) + " |")


if __name__ == "__main__":
    main()
