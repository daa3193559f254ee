"""Vertex normals computed on the GPU by ``wgsl/normals.wgsl``, equal to
:func:`wgpu_lighting.geometry.vertex_normals` within float32 rounding.

Two compute passes: one invocation per triangle writes its unit face normal, area and corner
angles; one invocation per vertex sums the weighted face normals around it and normalises. The
corners around each vertex come from a CSR adjacency list built here with numpy
(:func:`vertex_adjacency`), so the gather needs no float atomics.

Same rules as the CPU (weightings, degenerate triangles, the largest-adjacent-face fallback),
with thresholds float32 can honour: a triangle is degenerate at a flatness of
max(geometry.DEGENERATE_FLATNESS, FLATNESS_NOISE), a sum has cancelled below
max(geometry.CANCELLED, (k + 4) u) of its weights (k faces, u = 2^-24), and ties between
adjacent faces' areas are decided on float32 areas. Accuracy: an angle error of at most about
2 u times the vertex's condition number, 1e-7 to 5e-7 rad on smooth meshes
(``tests/backends/wgpu/test_gpu_normals.py`` has the error model).

Entry points: :func:`gpu_vertex_normals` (an array) and :func:`with_gpu_normals` (a Mesh), which a
renderer calls when a mesh comes without normals and the ``gpu_normals`` option is on.

The parameters' bytes and the workgroup size are :data:`layout.NORMALS_PARAMS
<wgpu_lighting.shading.layout.NORMALS_PARAMS>` and ``layout.NORMALS_WORKGROUP_SIZE``, which also
generate their WGSL in ``normals.wgsl``.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, field
from typing import Union

import numpy as np
import wgpu

from ... import checks, geometry
from ...errors import RenderError, SceneError
from ...geometry.mesh import Mesh
from ...shaders import shader_text
from ...shading import layout
from .device import Gpu, open_gpu

WEIGHTINGS = geometry.WEIGHTINGS
WEIGHTING_CODES = {"uniform": 0, "area": 1, "angle": 2}
"""The WGSL ``WEIGHTING`` override constant's value for each weighting."""

FLATNESS_NOISE = 2.0**-20
"""The flatness (doubled area over longest edge squared) float32 cannot tell from zero. Exactly
collinear points keep some after the edges and the cross product are rounded: at most 2 u
(u = 2^-24) over 200 000 random collinear triangles far from the origin; this is 16 u. The GPU
calls a triangle degenerate at or below max(this, geometry.DEGENERATE_FLATNESS), so triangles
flatter than 1e-6 count as degenerate there and not on the CPU: float32 cannot give them a
normal (its error would be about u / flatness)."""

MeshLike = Union[Mesh, "tuple[np.ndarray, np.ndarray]"]


def load_wgsl() -> str:
    return shader_text("wgsl", "normals")


# ------------------------------------------------------------------------------------------
# CPU-side preparation: adjacency and positions.


def vertex_adjacency(indices: np.ndarray, vertex_count: int) -> tuple[np.ndarray, np.ndarray]:
    """The corners around each vertex as CSR: vertex v owns ``corners[offsets[v]:offsets[v+1]]``.

    A corner ``c = 3 t + k`` is corner k of triangle t, so it names both the triangle (``c // 3``)
    and which of its angles belongs to v. Within a vertex the corners are in increasing order.
    """
    corner_vertex = np.ascontiguousarray(indices, dtype=np.uint32).reshape(-1)
    counts = np.bincount(corner_vertex, minlength=vertex_count)
    offsets = np.zeros(vertex_count + 1, dtype=np.uint32)
    np.cumsum(counts, out=offsets[1:])
    # One sort of the keys (vertex << 32 | corner) is a stable sort by vertex, and costs the same
    # whatever the triangle order: argsort(kind="stable") is 2x faster on a mesh that is already
    # in order but 5x slower on shuffled triangles.
    keys = (corner_vertex.astype(np.uint64) << np.uint64(32)) | np.arange(len(corner_vertex), dtype=np.uint64)
    keys.sort()
    return offsets, keys.astype(np.uint32)  # the low 32 bits: the corner


def split_positions(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """float64 positions as a float32 pair hi + lo, after moving the bounding box's centre to the
    origin and scaling by a power of two into [-0.5, 0.5].

    Normals do not change under translation and uniform scaling (area weights all scale by the
    same factor); the power of two is exact, keeps tiny and huge meshes clear of float32
    denormals (flushed to zero on llvmpipe) and overflow, and hi + lo keeps each edge accurate
    to float32 rounding of the edge itself, wherever the mesh sits.
    """
    p = np.asarray(positions, dtype=np.float64)
    # First into (-1, 1), so that neither the centre nor the extent can overflow (1e308 is legal).
    biggest = float(np.abs(p).max())
    p = np.ldexp(p, -math.frexp(biggest)[1]) if biggest > 0 else p
    low, high = p.min(axis=0), p.max(axis=0)
    extent = float((high - low).max())
    exponent = math.frexp(extent)[1] if extent > 0 else 0
    local = np.ldexp(p - 0.5 * (low + high), -exponent)
    hi = local.astype(np.float32)
    lo = (local - hi).astype(np.float32)
    return hi, lo


# ------------------------------------------------------------------------------------------
# Pipelines, one set per device.


@dataclass
class _Kernels:
    bind_group_layout: wgpu.GPUBindGroupLayout
    pipeline_layout: wgpu.GPUPipelineLayout
    module: wgpu.GPUShaderModule
    face_pass: wgpu.GPUComputePipeline
    vertex_passes: dict = field(default_factory=dict)


_KERNELS: weakref.WeakKeyDictionary[wgpu.GPUDevice, _Kernels] = weakref.WeakKeyDictionary()

# binding: (buffer binding type, what it holds), in the order of wgsl/normals.wgsl.
_BINDINGS = (
    (wgpu.BufferBindingType.uniform, "params"),
    (wgpu.BufferBindingType.read_only_storage, "position_hi"),
    (wgpu.BufferBindingType.read_only_storage, "position_lo"),
    (wgpu.BufferBindingType.read_only_storage, "indices"),
    (wgpu.BufferBindingType.storage, "face_normal_area"),
    (wgpu.BufferBindingType.storage, "corner_angle"),
    (wgpu.BufferBindingType.read_only_storage, "adjacency_offsets"),
    (wgpu.BufferBindingType.read_only_storage, "adjacency_corners"),
    (wgpu.BufferBindingType.storage, "vertex_normal"),
)


def _kernels(device: wgpu.GPUDevice) -> _Kernels:
    kernels = _KERNELS.get(device)
    if kernels is None:
        bgl = device.create_bind_group_layout(
            label="normals bind group layout",
            entries=[
                {"binding": i, "visibility": wgpu.ShaderStage.COMPUTE, "buffer": {"type": kind}}
                for i, (kind, _) in enumerate(_BINDINGS)
            ],
        )
        pipeline_layout = device.create_pipeline_layout(label="normals pipeline layout", bind_group_layouts=[bgl])
        module = device.create_shader_module(label="normals.wgsl", code=load_wgsl())
        face = device.create_compute_pipeline(
            label="normals face pass", layout=pipeline_layout, compute={"module": module, "entry_point": "face_pass"}
        )
        kernels = _KERNELS[device] = _Kernels(bgl, pipeline_layout, module, face)
    return kernels


def _vertex_pass(kernels: _Kernels, device: wgpu.GPUDevice, weighting: str) -> wgpu.GPUComputePipeline:
    pipeline = kernels.vertex_passes.get(weighting)
    if pipeline is None:
        pipeline = device.create_compute_pipeline(
            label=f"normals vertex pass ({weighting})",
            layout=kernels.pipeline_layout,
            compute={
                "module": kernels.module,
                "entry_point": "vertex_pass",
                "constants": {"WEIGHTING": WEIGHTING_CODES[weighting]},
            },
        )
        kernels.vertex_passes[weighting] = pipeline
    return pipeline


_row_cap: int | None = None
"""Tests narrow the dispatch rows with this, to run the 2D path on small meshes."""


def _grid(count: int, limit: int) -> tuple[int, int, int]:
    """Workgroups (x, y) covering ``count`` invocations, at most ``limit`` per dimension, and the
    invocations in one row of x (the shader's ``*_row``)."""
    groups = -(-count // layout.NORMALS_WORKGROUP_SIZE)
    x = min(groups, limit, _row_cap or limit)
    y = -(-groups // x)
    if y > limit:
        raise RenderError(f"{count} elements need {groups} workgroups, beyond a {limit} x {limit} dispatch")
    return x, y, x * layout.NORMALS_WORKGROUP_SIZE


# ------------------------------------------------------------------------------------------
# The public functions.


def _as_mesh(mesh_or_positions_indices: MeshLike) -> Mesh:
    if isinstance(mesh_or_positions_indices, Mesh):
        return mesh_or_positions_indices
    try:
        positions, indices = mesh_or_positions_indices
    except (TypeError, ValueError):
        raise SceneError("mesh", "expected a Mesh or a (positions, indices) pair") from None
    return Mesh(positions, indices, name="mesh")


def _buffer_sizes(n_vertices: int, n_triangles: int) -> dict[str, int]:
    """Bytes of each storage buffer, by binding name."""
    return {
        "position_hi": 12 * n_vertices,
        "position_lo": 12 * n_vertices,
        "indices": 12 * n_triangles,
        "face_normal_area": 16 * n_triangles,
        "corner_angle": 12 * n_triangles,
        "adjacency_offsets": 4 * (n_vertices + 1),
        "adjacency_corners": 12 * n_triangles,
        "vertex_normal": 16 * n_vertices,
    }


def _check_sizes(mesh: Mesh, sizes: dict[str, int], limits: dict) -> None:
    largest = min(limits["max-storage-buffer-binding-size"], limits["max-buffer-size"])
    for name, size in sizes.items():
        if size > largest:
            raise RenderError(
                f"{mesh.name}: {name} needs {size} bytes, beyond this device's storage binding limit of "
                f"{largest} bytes ({mesh.vertex_count} vertices, {mesh.triangle_count} triangles)"
            )


def gpu_vertex_normals(
    mesh_or_positions_indices: MeshLike, weighting: str = "uniform", gpu: Gpu | None = None
) -> np.ndarray:
    """Unit vertex normals (N, 3) float64, as :func:`geometry.vertex_normals` computes them with
    the same ``weighting`` (same degenerate triangles, same fallback), but on the GPU in float32.

    ``mesh_or_positions_indices`` is a :class:`Mesh` (its normals are ignored) or a
    ``(positions, indices)`` pair, validated as a Mesh. ``gpu`` defaults to :func:`open_gpu`.
    Raises RenderError when a buffer would pass the device's storage binding limit (128 MiB on
    lavapipe: about 8 million triangles or vertices).
    """
    mesh = _as_mesh(mesh_or_positions_indices)
    checks.choice("weighting", weighting, WEIGHTINGS)
    gpu = gpu or open_gpu()
    device = gpu.device
    n_vertices, n_triangles = mesh.vertex_count, mesh.triangle_count
    sizes = _buffer_sizes(n_vertices, n_triangles)
    _check_sizes(mesh, sizes, device.limits)
    dispatch_limit = device.limits["max-compute-workgroups-per-dimension"]
    tri_x, tri_y, tri_row = _grid(n_triangles, dispatch_limit)
    vert_x, vert_y, vert_row = _grid(n_vertices, dispatch_limit)

    params = layout.NORMALS_PARAMS.zeros()
    params["fallback_normal"][:3] = geometry.FALLBACK_NORMAL
    params["triangle_count"], params["vertex_count"] = n_triangles, n_vertices
    params["triangle_row"], params["vertex_row"] = tri_row, vert_row
    params["degenerate_flatness"] = max(geometry.DEGENERATE_FLATNESS, FLATNESS_NOISE)
    params["cancelled"] = geometry.CANCELLED
    hi, lo = split_positions(mesh.positions)
    offsets, corners = vertex_adjacency(mesh.indices, n_vertices)
    uploads = {
        "params": params.tobytes(),
        "position_hi": hi,
        "position_lo": lo,
        "indices": mesh.indices,
        "adjacency_offsets": offsets,
        "adjacency_corners": corners,
    }
    sizes["params"] = layout.NORMALS_PARAMS.size

    kernels = _kernels(device)
    vertex_pass = _vertex_pass(kernels, device, weighting)
    buffers: dict[str, wgpu.GPUBuffer] = {}
    try:
        for kind, name in _BINDINGS:
            if name in uploads:
                usage = wgpu.BufferUsage.UNIFORM if kind == wgpu.BufferBindingType.uniform else wgpu.BufferUsage.STORAGE
                buffers[name] = device.create_buffer_with_data(label=f"normals {name}", data=uploads[name], usage=usage)
            else:
                usage = wgpu.BufferUsage.STORAGE | (wgpu.BufferUsage.COPY_SRC if name == "vertex_normal" else 0)
                buffers[name] = device.create_buffer(label=f"normals {name}", size=sizes[name], usage=usage)
        readback = buffers["readback"] = device.create_buffer(
            label="normals readback",
            size=sizes["vertex_normal"],
            usage=wgpu.BufferUsage.MAP_READ | wgpu.BufferUsage.COPY_DST,
        )
        bind_group = device.create_bind_group(
            label="normals bind group",
            layout=kernels.bind_group_layout,
            entries=[{"binding": i, "resource": {"buffer": buffers[name]}} for i, (_, name) in enumerate(_BINDINGS)],
        )
        encoder = device.create_command_encoder(label="normals encoder")
        compute = encoder.begin_compute_pass(label="normals compute pass")
        compute.set_bind_group(0, bind_group)
        # Each dispatch is its own usage scope: the vertex pass sees every face the face pass wrote.
        compute.set_pipeline(kernels.face_pass)
        compute.dispatch_workgroups(tri_x, tri_y)
        compute.set_pipeline(vertex_pass)
        compute.dispatch_workgroups(vert_x, vert_y)
        compute.end()
        encoder.copy_buffer_to_buffer(buffers["vertex_normal"], 0, readback, 0, sizes["vertex_normal"])
        device.queue.submit([encoder.finish()])
        readback.map_sync(wgpu.MapMode.READ)
        try:
            n_local = np.frombuffer(readback.read_mapped(), dtype=np.float32).reshape(n_vertices, 4)
        finally:
            readback.unmap()
    finally:
        # The buffers are per call and can be large: free them now, not when Python collects them.
        for buffer in buffers.values():
            buffer.destroy()
    return n_local[:, :3].astype(np.float64)


def with_gpu_normals(mesh: Mesh, weighting: str = "uniform", gpu: Gpu | None = None) -> Mesh:
    """``mesh`` with its normals computed on the GPU (replacing any it had): what a renderer
    uses in place of ``geometry.vertex_normals`` when asked to compute normals on the GPU."""
    return mesh.with_normals(gpu_vertex_normals(mesh, weighting, gpu))


__all__ = ["WEIGHTINGS", "gpu_vertex_normals", "load_wgsl", "split_positions", "vertex_adjacency", "with_gpu_normals"]
