"""Benchmark of the WebGPU renderer: start-up split, steady frames, specialised vs all-features.

Run: .venv/bin/python benchmarks/bench_renderer.py [--frames N]
Prints medians of several runs; docs/renderer.md holds the figures of one run.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

T0 = time.perf_counter()
import wgpu  # noqa: E402
import numpy as np  # noqa: E402

from wgpu_lighting import device as device_module  # noqa: E402
from wgpu_lighting.renderer import Renderer  # noqa: E402
from wgpu_lighting.scene import BuiltinMesh, DirectionalLight, Material, Scene, SceneObject  # noqa: E402
from wgpu_lighting.variants import ShaderKey  # noqa: E402

SIZE = (512, 512)


def sphere_scene(segments: int, rings: int) -> Scene:
    obj = SceneObject(BuiltinMesh.of("uv_sphere", segments=segments, rings=rings),
                      material=Material(diffuse=(0.8, 0.2, 0.2), specular=(0.6, 0.6, 0.6), shininess=40.0))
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=30)
    args = parser.parse_args()
    import_s = time.perf_counter() - T0

    t = time.perf_counter()
    adapter = device_module.choose_adapter()
    adapter_s = time.perf_counter() - t
    t = time.perf_counter()
    features = [f for f in device_module.OPTIONAL_FEATURES if f in adapter.features]
    dev = adapter.request_device_sync(required_features=features, label="bench device")
    gpu = device_module.Gpu(adapter, dev, device_module.describe(adapter), adapter.info["backend_type"], frozenset(features))
    renderer = Renderer(gpu=gpu)
    device_s = time.perf_counter() - t
    small = sphere_scene(128, 64)
    t = time.perf_counter()
    renderer.pipeline(ShaderKey.for_scene(small))
    pipeline_s = time.perf_counter() - t
    t = time.perf_counter()
    renderer.render(small, SIZE)
    first_s = time.perf_counter() - t

    print(f"adapter: {gpu.description}; features: {sorted(gpu.features)}")
    print(f"python {platform.python_version()}, wgpu {wgpu.__version__}, numpy {np.__version__}, "
          f"{platform.machine()} with {__import__('os').cpu_count()} CPUs")
    print(f"start-up: import {import_s * 1e3:.0f} ms, adapter {adapter_s * 1e3:.0f} ms, device {device_s * 1e3:.0f} ms, "
          f"pipeline {pipeline_s * 1e3:.0f} ms, first frame {first_s * 1e3:.0f} ms, "
          f"total (without import) {(adapter_s + device_s + pipeline_s + first_s) * 1e3:.0f} ms")

    for segments, rings in ((128, 64), (512, 256)):
        scene = sphere_scene(segments, rings)
        triangles = len(__import__("wgpu_lighting.geometry", fromlist=["resolve_mesh"]).resolve_mesh(scene.objects[0]).indices)
        for frequency in ("per_pixel", "per_vertex"):
            wall, gpu_ms = steady(renderer, scene.with_lighting(frequency=frequency), args.frames)
            print(f"steady {SIZE[0]}x{SIZE[1]} {triangles:7d} triangles {frequency:10s}: wall {wall:6.2f} ms, GPU {gpu_ms:6.2f} ms (median of {args.frames})")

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
    print(f"one directional light, blinn_phong per_pixel, 16k triangles: specialised wall {sw:.2f} ms GPU {sg:.2f} ms; "
          f"all-features wall {gw:.2f} ms GPU {gg:.2f} ms; all-features / specialised = {gw / sw:.2f} (wall), {gg / sg:.2f} (GPU)")


if __name__ == "__main__":
    main()
