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
from ..errors import MissingDependency, SceneError
from ..geometry.builtin import build_builtin
from ..geometry.mesh import Mesh, first_nonfinite, first_out_of_range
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


PIP_NAMES = {"charset_normalizer": "charset-normalizer", "PIL": "Pillow", "yaml": "PyYAML", "cv2": "opencv-python"}
"""pip's name of a module, where it is not the module's own."""

_TEXT_FORMATS = {".obj": "OBJ", ".off": "OFF"}
_SNIFF_BYTES = 1 << 16


def _not_this_format(path: Path) -> str | None:
    """Why the file cannot be the format its extension names, from its first bytes; None when
    it may be (trimesh then reads it). Without this, trimesh's reason for a file of random
    bytes is its last attempt's, such as a missing optional text-encoding module."""
    size = path.stat().st_size
    if size == 0:
        return "is empty"
    with path.open("rb") as file:
        head = file.read(_SNIFF_BYTES)
    suffix = path.suffix.lower()
    if suffix == ".stl":
        if len(head) >= 84:
            count = int(np.frombuffer(head[80:84], dtype="<u4")[0])
            if size == 84 + 50 * count:
                return None  # binary STL: 80-byte header, triangle count, 50 bytes a triangle
            binary = f"as binary STL its header promises {count} triangles ({84 + 50 * count} bytes), not {size} bytes"
        else:
            binary = f"{size} bytes is shorter than a binary STL's 84-byte header"
        if head.lstrip().startswith(b"solid") and b"\0" not in head:
            return None  # ASCII STL
        return f"is not an STL file: {binary}, and as ASCII STL it does not start with 'solid'"
    if suffix == ".ply" and not (head.startswith(b"ply\n") or head.startswith(b"ply\r\n")):
        return "is not a PLY file: it does not start with the line 'ply'"
    if suffix in _TEXT_FORMATS and b"\0" in head:
        return f"is not an {_TEXT_FORMATS[suffix]} file: {_TEXT_FORMATS[suffix]} is text, and byte {head.index(0)} is 0"
    return None


def _raw_problem(tm: Any) -> str | None:
    """What is wrong with one mesh as the file holds it (trimesh loaded with process=False, so
    nothing is merged or dropped yet): the checks Mesh makes, said in the file's terms, with
    vertices and triangles counted from 1 in the order read."""
    positions = np.asarray(tm.vertices, dtype=np.float64).reshape(-1, 3)
    indices = np.asarray(tm.faces, dtype=np.int64).reshape(-1, 3)
    found = first_nonfinite(positions)
    if found is not None:
        row, col, rows = found
        more = f" ({rows} vertices hold NaN or Inf)" if rows > 1 else ""
        return f"vertex {row + 1} is {_kind(positions[row, col])}: {_point(positions[row])}{more}"
    outside = first_out_of_range(indices, len(positions))
    if outside is not None:
        t, c = outside
        return f"triangle {t + 1} refers to vertex {int(indices[t, c]) + 1}, but there are {len(positions)} vertices"
    if "vertex_normals" in tm._cache:  # read from the file (trimesh would otherwise compute them)
        normals = np.asarray(tm.vertex_normals, dtype=np.float64).reshape(-1, 3)
        found = first_nonfinite(normals)
        if found is not None:
            row, col, _ = found
            return f"the normal of vertex {row + 1} is {_kind(normals[row, col])}: {_point(normals[row])}"
    return None


def _kind(value: float) -> str:
    return "NaN" if np.isnan(value) else ("Inf" if value > 0 else "-Inf")


def _point(row: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:g}" for v in row) + ")"


def _missing_module(error: ImportError, shown: str) -> MissingDependency:
    module = error.name or str(error)
    top = module.split(".")[0]
    return MissingDependency(
        f"reading {shown} needs the Python module {top!r} (an optional dependency of trimesh), which is not "
        f"installed here: pip install {PIP_NAMES.get(top, top)}"
    )


def _load_mesh_file(source: MeshFile, base_dir: str | Path | None) -> Mesh:
    """Read a file with trimesh (OBJ, PLY, STL, OFF, glTF, ...). A scene of several meshes
    (glTF) is concatenated into one, each moved by its node transform. Each mesh is checked as
    read (NaN, Inf, indices out of range: trimesh would drop such vertices silently), then
    trimesh merges vertices by position (and normal, when the file has normals), so an STL
    triangle soup becomes a connected mesh that smooth normals can use. Errors are under
    ``path``; a missing optional module of trimesh is a MissingDependency."""
    path = Path(source.path).expanduser()
    if not path.is_absolute() and base_dir is not None:
        path = Path(base_dir) / path
    shown = repr(str(path))
    if not path.exists():
        raise SceneError("path", f"{shown} does not exist")
    if not path.is_file():
        raise SceneError("path", f"{shown} is not a file")
    try:
        wrong = _not_this_format(path)
    except OSError as error:
        raise SceneError("path", f"{shown} cannot be read: {error.strerror or error}") from None
    if wrong is not None:
        raise SceneError("path", f"{shown} {wrong}")
    import trimesh  # imported here: it takes a while, and only file meshes need it

    try:
        scene = trimesh.load_scene(str(path), process=False)
        meshes = {name: tm for name, tm in scene.geometry.items() if hasattr(tm, "faces") and len(tm.faces)}
        for name, tm in meshes.items():
            problem = _raw_problem(tm)
            if problem is not None:
                where = f"mesh {name!r}: " if len(scene.geometry) > 1 else ""
                raise SceneError("path", f"{shown}: {where}{problem}")
            tm.process()  # what load_scene's default process=True does: merge vertices
        parts = _scene_parts(scene)
    except SceneError:
        raise
    except ImportError as error:
        raise _missing_module(error, shown) from None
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
