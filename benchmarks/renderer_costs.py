"""Benchmark of the WebGPU renderer: start-up split, steady frames, specialised vs all-features.

Run: .venv/bin/python benchmarks/renderer_costs.py [--frames N] [--processes N]
Prints medians; docs/renderer.md holds the figures of one run. The machine is shared, so every
comparison alternates its two sides in one run: start-up in fresh processes (with and without
device.preparse_ffi_types, WGPU_LIGHTING_NO_PREPARSE=1), steady frames in rounds (with and
without Renderer.cull_hidden_faces). CPU is the process's CPU time over the frame (lavapipe's
threads included), steadier than wall time under load.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time

T0 = time.perf_counter()
import numpy as np  # noqa: E402
import wgpu  # noqa: E402

from wgpu_lighting.backends.wgpu import device as device_module  # noqa: E402
from wgpu_lighting.backends.wgpu.renderer import Renderer  # noqa: E402
from wgpu_lighting.scene.model import BuiltinMesh, DirectionalLight, Material, Scene, SceneObject  # noqa: E402
from wgpu_lighting.shaders.variants import ShaderKey  # noqa: E402

SIZE = (512, 512)


def sphere_scene(segments: int, rings: int) -> Scene:
    obj = SceneObject(
        BuiltinMesh.of("uv_sphere", segments=segments, rings=rings),
        material=Material(diffuse=(0.8, 0.2, 0.2), specular=(0.6, 0.6, 0.6), shininess=40.0),
    )
    return Scene(objects=(obj,), lights=(DirectionalLight(direction=(0.4, 0.6, 1.0)),))


def steady(renderer: Renderer, scene: Scene, frames: int, **options) -> tuple[float, float]:
    for _ in range(3):
        renderer.render(scene, SIZE, **options)
    wall, gpu = [], []
    for _ in range(frames):
        renderer.render(scene, SIZE, **options)
        wall.append(renderer.last_timing.wall_ms)
        gpu.append(renderer.last_timing.gpu_ms or float("nan"))
    return statistics.median(wall), statistics.median(gpu)


def steady_samples(renderer: Renderer, scene: Scene, frames: int, **options) -> list[tuple[float, float, float]]:
    """(wall, GPU, CPU) ms of each of ``frames`` frames, after one warm-up frame."""
    renderer.render(scene, SIZE, **options)
    out = []
    for _ in range(frames):
        cpu = time.process_time()
        renderer.render(scene, SIZE, **options)
        out.append(
            (
                renderer.last_timing.wall_ms,
                renderer.last_timing.gpu_ms or float("nan"),
                (time.process_time() - cpu) * 1e3,
            )
        )
    return out


def alternate(renderer: Renderer, scene: Scene, frames: int, rounds: int = 5) -> dict[bool, tuple[float, ...]]:
    """Medians (wall, GPU, CPU) with culling off and on, alternating rounds of ``frames``."""
    samples: dict[bool, list] = {False: [], True: []}
    for _ in range(rounds):
        for cull in (False, True):
            renderer.cull_hidden_faces = cull
            samples[cull] += steady_samples(renderer, scene, frames)
    renderer.cull_hidden_faces = True
    return {cull: tuple(statistics.median(s[i] for s in rows) for i in range(3)) for cull, rows in samples.items()}


def startup() -> dict[str, float]:
    """One process's start-up split, seconds (run in a fresh interpreter: --startup-only)."""
    out = {"import": time.perf_counter() - T0}
    t = time.perf_counter()
    adapter = device_module.choose_adapter()
    out["adapter"] = time.perf_counter() - t
    t = time.perf_counter()
    features = [f for f in device_module.OPTIONAL_FEATURES if f in adapter.features]
    dev = adapter.request_device_sync(required_features=features, label="bench device")
    gpu = device_module.Gpu(
        adapter, dev, device_module.describe(adapter), adapter.info["backend_type"], frozenset(features)
    )
    renderer = Renderer(gpu=gpu)
    out["device"] = time.perf_counter() - t
    small = sphere_scene(128, 64)
    t = time.perf_counter()
    renderer.pipeline(ShaderKey.for_scene(small), cull="back")
    out["pipeline"] = time.perf_counter() - t
    t = time.perf_counter()
    renderer.render(small, SIZE)
    out["first_frame"] = time.perf_counter() - t
    out["total"] = out["adapter"] + out["device"] + out["pipeline"] + out["first_frame"]
    return out


def startup_processes(count: int) -> dict[str, dict[str, float]]:
    """Median start-up split (ms) over ``count`` fresh processes each, alternating before/after."""
    runs: dict[str, list] = {"before": [], "after": []}
    for _ in range(count):
        for name in ("before", "after"):
            env = dict(os.environ)
            if name == "before":
                env["WGPU_LIGHTING_NO_PREPARSE"] = "1"
            else:
                env.pop("WGPU_LIGHTING_NO_PREPARSE", None)
            done = subprocess.run(
                [sys.executable, __file__, "--startup-only"], env=env, check=True, capture_output=True, text=True
            )
            runs[name].append(json.loads(done.stdout.strip().splitlines()[-1]))
    return {name: {k: statistics.median(r[k] for r in rows) * 1e3 for k in rows[0]} for name, rows in runs.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=10, help="frames per round (5 alternating rounds)")
    parser.add_argument("--processes", type=int, default=7, help="fresh processes per start-up variant")
    parser.add_argument("--startup-only", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.startup_only:
        print(json.dumps(startup()))
        return

    print(
        f"python {platform.python_version()}, wgpu {wgpu.__version__}, numpy {np.__version__}, "
        f"{platform.machine()} with {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}"
    )
    split = startup_processes(args.processes)
    for name, text in (
        ("before", "one cffi parse a type string (WGPU_LIGHTING_NO_PREPARSE=1)"),
        ("after", "preparse_ffi_types"),
    ):
        s = split[name]
        print(
            f"start-up {name:6s} ({text}), median of {args.processes} processes: import {s['import']:.0f} ms, "
            f"adapter {s['adapter']:.0f} ms, device {s['device']:.0f} ms, pipeline {s['pipeline']:.0f} ms, "
            f"first frame {s['first_frame']:.0f} ms, total (without import) {s['total']:.0f} ms"
        )

    renderer = Renderer()
    print(f"adapter: {renderer.gpu.description}; features: {sorted(renderer.gpu.features)}")
    from wgpu_lighting.scene.meshes import resolve_mesh

    for segments, rings in ((128, 64), (512, 256)):
        scene = sphere_scene(segments, rings)
        triangles = len(resolve_mesh(scene.objects[0]).indices)
        for frequency in ("per_pixel", "per_vertex"):
            result = alternate(renderer, scene.with_lighting(frequency=frequency), args.frames)
            for cull in (False, True):
                wall, gpu_ms, cpu = result[cull]
                print(
                    f"steady {SIZE[0]}x{SIZE[1]} {triangles:7d} triangles {frequency:10s} "
                    f"{'culled' if cull else 'no cull'}: wall {wall:6.2f} ms, GPU {gpu_ms:6.2f} ms, CPU {cpu:6.2f} ms"
                )

    scene = sphere_scene(128, 64)
    runs = []
    for _ in range(5):
        special = steady(renderer, scene, args.frames)
        general = steady(renderer, scene, args.frames, all_features=True)
        runs.append((special, general))
    sw = statistics.median(r[0][0] for r in runs)
    sg = statistics.median(r[0][1] for r in runs)
    gw = statistics.median(r[1][0] for r in runs)
    gg = statistics.median(r[1][1] for r in runs)
    print(
        "one directional light, blinn_phong per_pixel, 16k triangles, culled: "
        f"specialised wall {sw:.2f} ms GPU {sg:.2f} ms; all-features wall {gw:.2f} ms GPU {gg:.2f} ms; "
        f"all-features / specialised = {gw / sw:.2f} (wall), {gg / sg:.2f} (GPU)"
    )
    print(f"load average at the end {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
