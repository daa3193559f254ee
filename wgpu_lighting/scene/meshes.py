"""The mesh a scene object draws: built-in, read from a file (trimesh), or given; with the
normals its ``normals`` field asks for.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .. import checks
from ..errors import SceneError
from ..geometry.builtin import build_builtin
from ..geometry.mesh import Mesh
from ..geometry.normal_matrix import is_mirrored, normal_matrix
from ..geometry.normals import flat_shaded, vertex_normals
from .model import NORMAL_SOURCES, BuiltinMesh, MeshFile, SceneObject

# --- Resolving a scene object's mesh ----------------------------------------------------------


def _scene_parts(scene: Any) -> list[tuple[np.ndarray, np.ndarray, np.ndarray | None]]:
    """(positions, indices, normals or None) of every triangle mesh placed in a trimesh Scene,
    moved by its node transform; normals by the normal matrix, and the winding reversed under a
    mirroring transform so that counter-clockwise still faces outwards."""
    parts = []
    for node in scene.graph.nodes_geometry:
        world_from_node, geometry_name = scene.graph[node]
        tm = scene.geometry[geometry_name]
        if not hasattr(tm, "faces") or len(tm.faces) == 0:
            continue  # point clouds and paths have nothing to draw
        world_from_node = np.asarray(world_from_node, dtype=np.float64)
        positions = np.asarray(tm.vertices, dtype=np.float64) @ world_from_node[:3, :3].T + world_from_node[:3, 3]
        indices = np.asarray(tm.faces, dtype=np.int64)
        normals = None
        # trimesh keeps normals read from the file in its cache, and would compute them otherwise
        if "vertex_normals" in tm._cache:
            normals = np.asarray(tm.vertex_normals, dtype=np.float64) @ normal_matrix(world_from_node).T
        if is_mirrored(world_from_node):
            indices = indices[:, ::-1]
        parts.append((positions, indices, normals))
    return parts


def _concatenate(parts: list[tuple[np.ndarray, np.ndarray, np.ndarray | None]], name: str) -> Mesh:
    """One Mesh from several parts; normals are kept only when every part has them."""
    offsets = np.cumsum([0] + [len(p) for p, _, _ in parts[:-1]])
    positions = np.vstack([p for p, _, _ in parts])
    indices = np.vstack([i + offset for (_, i, _), offset in zip(parts, offsets, strict=True)])
    part_normals = [n for _, _, n in parts if n is not None]
    normals = np.vstack(part_normals) if len(part_normals) == len(parts) else None
    return Mesh(positions, indices, normals, name)


def _load_mesh_file(source: MeshFile, base_dir: str | Path | None) -> Mesh:
    """Read a file with trimesh (OBJ, PLY, STL, OFF, glTF, ...). A scene of several meshes
    (glTF) is concatenated into one, each moved by its node transform. trimesh merges vertices
    by position (and normal, when the file has normals), so an STL triangle soup becomes a
    connected mesh that smooth normals can use. Errors are under ``path``."""
    path = Path(source.path).expanduser()
    if not path.is_absolute() and base_dir is not None:
        path = Path(base_dir) / path
    shown = repr(str(path))
    if not path.exists():
        raise SceneError("path", f"{shown} does not exist")
    if not path.is_file():
        raise SceneError("path", f"{shown} is not a file")
    import trimesh  # imported here: it takes a while, and only file meshes need it

    try:
        parts = _scene_parts(trimesh.load_scene(str(path)))
    except Exception as error:  # trimesh raises many kinds; to a user they all mean the same
        raise SceneError("path", f"{shown} cannot be read: {error}") from None
    if not parts:
        raise SceneError("path", f"{shown} cannot be read: it holds no triangles")
    try:
        return _concatenate(parts, path.stem or "mesh")
    except SceneError as error:
        raise SceneError("path", f"{shown} cannot be read: {error}") from None


def _given_normals(mesh: Mesh) -> Mesh:
    """The mesh's own normals, renormalised; a zero one (or none at all) is replaced by the
    uniform vertex normal there."""
    if mesh.normals is None:
        return mesh.with_normals(vertex_normals(mesh.positions, mesh.indices, "uniform"))
    length = np.linalg.norm(mesh.normals, axis=1)
    if np.all(np.abs(length - 1.0) <= 1e-12):
        return mesh
    normals = mesh.normals / np.where(length > 0.0, length, 1.0)[:, None]
    zero = length == 0.0
    if zero.any():
        normals[zero] = vertex_normals(mesh.positions, mesh.indices, "uniform")[zero]
    return mesh.with_normals(normals)


AveragedNormals = Callable[[Mesh, str], Mesh]
"""Computes a mesh's averaged vertex normals with a weighting (``uniform``, ``area``,
``angle``) elsewhere than in numpy: the wgpu backend passes its compute-shader version
(backends.wgpu.gpu_normals), so this module needs no GPU."""


def _with_normals(mesh: Mesh, source: str, averaged: AveragedNormals | None = None) -> Mesh:
    """Apply a SceneObject.normals choice (see scene.SceneObject) to a mesh; with ``averaged``,
    averaged vertex normals are computed by it instead of in numpy."""
    if source == "given" and (mesh.normals is not None or averaged is None):
        return _given_normals(mesh)
    if source == "face":
        return flat_shaded(mesh)
    weighting = "uniform" if source == "given" else source  # a mesh without normals: the lecture's
    if averaged is not None:
        return averaged(mesh, weighting)
    return mesh.with_normals(vertex_normals(mesh.positions, mesh.indices, weighting))


@functools.lru_cache(maxsize=16)
def _builtin_with_normals(spec: BuiltinMesh, source: str, averaged: AveragedNormals | None = None) -> Mesh:
    return _with_normals(build_builtin(spec.name, spec.params), source, averaged)


def resolve_mesh(
    obj: SceneObject, base_dir: str | Path | None = None, *, averaged_normals: AveragedNormals | None = None
) -> Mesh:
    """The mesh a SceneObject draws, with the normals its ``normals`` field asks for.

    A BuiltinMesh is built (and cached with its normals), a MeshFile is read (a relative path
    against ``base_dir``, else the working directory), a Mesh is taken as is. Errors are
    SceneErrors under ``mesh`` (``mesh.params.segmnts``, ``mesh.path``). ``averaged_normals``
    computes averaged vertex normals (on a GPU, say) for a mesh that came without normals or an
    object that asks for ``uniform``, ``area`` or ``angle``; pass the same callable each time,
    since built-in meshes are cached by it."""
    checks.choice("normals", obj.normals, NORMAL_SOURCES)
    source = obj.mesh
    try:
        if isinstance(source, BuiltinMesh):
            return _builtin_with_normals(source, obj.normals, averaged_normals)
        mesh = _load_mesh_file(source, base_dir) if isinstance(source, MeshFile) else source
    except SceneError as error:
        raise error.under("mesh") from None
    return _with_normals(mesh, obj.normals, averaged_normals)
