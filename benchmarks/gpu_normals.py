"""Vertex normals on the GPU for a mesh that comes without them.

A bumpy sphere is built here from nothing but positions and triangles, its normals are computed
by the two compute passes of wgsl/normals.wgsl, and the result and its time are compared with
the float64 numpy computation in wgpu_lighting.geometry. It drives the backend's internals, so it
lives with the other timing scripts rather than in examples/ (which use the public API alone).

    python benchmarks/gpu_normals.py [subdivisions]
"""

from __future__ import annotations

import sys
import time

import numpy as np

from wgpu_lighting import geometry
from wgpu_lighting.backends.wgpu.device import open_gpu
from wgpu_lighting.backends.wgpu.gpu_normals import gpu_vertex_normals, with_gpu_normals
from wgpu_lighting.geometry.mesh import Mesh


def bumpy_sphere(subdivisions: int) -> Mesh:
    """An icosphere whose radius ripples with direction, stripped of its normals."""
    sphere = geometry.icosphere(1.0, subdivisions)
    d = sphere.positions
    radius = 1.0 + 0.1 * np.sin(6 * d[:, 0]) * np.sin(5 * d[:, 1]) * np.sin(4 * d[:, 2])
    return Mesh(d * radius[:, None], sphere.indices, normals=None, name="bumpy sphere")


def angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.einsum("ij,ij->i", a, b))


def main() -> None:
    subdivisions = int(sys.argv[1]) if len(sys.argv) > 1 else 6
    mesh = bumpy_sphere(subdivisions)
    gpu = open_gpu()
    print(f"{mesh.name}: {mesh.vertex_count} vertices, {mesh.triangle_count} triangles, on {gpu.description}")
    gpu_vertex_normals(mesh, "uniform", gpu)  # the first call compiles the pipelines
    for weighting in geometry.WEIGHTINGS:
        start = time.perf_counter()
        n_gpu = gpu_vertex_normals(mesh, weighting, gpu)
        gpu_ms = 1e3 * (time.perf_counter() - start)
        start = time.perf_counter()
        n_cpu = geometry.vertex_normals(mesh.positions, mesh.indices, weighting)
        cpu_ms = 1e3 * (time.perf_counter() - start)
        error = angle_between(n_gpu, n_cpu)
        print(
            f"  {weighting:7s}  GPU {gpu_ms:7.1f} ms  numpy {cpu_ms:7.1f} ms  "
            f"max angle {error.max():.2e} rad  max component diff {np.abs(n_gpu - n_cpu).max():.2e}"
        )
    lit = with_gpu_normals(mesh, "angle", gpu)
    print(f"with_gpu_normals: a Mesh with normals {lit.normals.shape}, ready to draw")


if __name__ == "__main__":
    main()
