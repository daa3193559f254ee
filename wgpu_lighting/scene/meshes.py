"""The mesh a scene object draws: built-in, read from a file (trimesh), or given; with the
normals its ``normals`` field asks for.
"""

from __future__ import annotations

import functools
import os
import re
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .. import checks, inputs
from ..errors import InvertedWindingWarning, MissingDependency, SceneError
from ..geometry.builtin import build_builtin
from ..geometry.mesh import Mesh, first_nonfinite, first_out_of_range
from ..geometry.normal_matrix import is_mirrored, normal_matrix
from ..geometry.normals import flat_shaded, vertex_normals
from ..geometry.topology import solidity
from .model import NORMAL_SOURCES, BuiltinMesh, MeshFile, SceneObject

# --- Resolving a scene object's mesh ----------------------------------------------------------


Part = tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None]
"""(positions, indices, normals or None, vertex colours or None) of one mesh in a file."""


def _scene_parts(scene: Any) -> list[Part]:
    """(positions, indices, normals or None, colours or None) of every triangle mesh placed in
    a trimesh Scene, moved by its node transform; normals by the normal matrix, and the winding
    reversed under a mirroring transform so that counter-clockwise still faces outwards."""
    parts = []
    for node in scene.graph.nodes_geometry:
        world_from_node, geometry_name = scene.graph[node]
        tm = scene.geometry[geometry_name]
        if not hasattr(tm, "faces") or len(tm.faces) == 0:
            continue  # point clouds and paths have nothing to draw
        world_from_node = np.asarray(world_from_node, dtype=np.float64)
        moved = not np.array_equal(world_from_node, np.identity(4))  # most files: one mesh, not moved
        positions = np.asarray(tm.vertices, dtype=np.float64)
        if moved:
            positions = positions @ world_from_node[:3, :3].T + world_from_node[:3, 3]
        indices = np.asarray(tm.faces, dtype=np.int64)
        normals = None
        # trimesh keeps normals read from the file in its cache, and would compute them otherwise
        if "vertex_normals" in tm._cache:
            normals = np.asarray(tm.vertex_normals, dtype=np.float64)
            if moved:
                normals = normals @ normal_matrix(world_from_node).T
        if is_mirrored(world_from_node):
            indices = indices[:, ::-1]
        parts.append((positions, indices, normals, vertex_colours(tm)))
    return parts


def vertex_colours(tm: Any) -> np.ndarray | None:
    """(N, 3) RGB in [0, 1] per vertex of a trimesh mesh, or None: the file's vertex colours
    (a PLY's red/green/blue, an OBJ's or glTF's COLOR_0), or its texture baked to them, one
    texel a vertex at the vertex's UV (``visual.to_color()``: what glColorMaterial can draw, a
    colour per vertex; detail between the vertices is lost, so a coarse mesh looks blurred)."""
    visual: Any = getattr(tm, "visual", None)
    kind = getattr(visual, "kind", None)
    if kind == "texture":
        material = getattr(visual, "material", None)
        image = getattr(material, "image", None) or getattr(material, "baseColorTexture", None)  # MTL, glTF
        if getattr(visual, "uv", None) is None or image is None:
            return None  # a material without an image (a base colour factor): material = "from_file" reads it
        visual = visual.to_color()
        kind = visual.kind
    if kind != "vertex":
        return None  # face colours would need the vertices split per face; none of ours have them
    rgba = np.asarray(visual.vertex_colors)
    if len(rgba) != len(tm.vertices):
        return None
    return np.asarray(rgba[:, :3], dtype=np.float64) / 255.0


def _concatenate(parts: list[Part], name: str) -> Mesh:
    """One Mesh from several parts; normals are kept only when every part has them, colours
    when any part has them (white for the others: GL's current colour where no array is)."""
    if len(parts) == 1:  # Mesh copies the arrays itself: no stacking copy first
        positions, indices, normals, colours = parts[0]
        return Mesh(positions, indices, normals, name, colours)
    offsets = np.cumsum([0] + [len(p) for p, _, _, _ in parts[:-1]])
    positions = np.vstack([p for p, _, _, _ in parts])
    indices = np.vstack([i + offset for (_, i, _, _), offset in zip(parts, offsets, strict=True)])
    part_normals = [n for _, _, n, _ in parts if n is not None]
    normals = np.vstack(part_normals) if len(part_normals) == len(parts) else None
    colours = None
    if any(c is not None for _, _, _, c in parts):
        colours = np.vstack([np.ones_like(p) if c is None else c for p, _, _, c in parts])
    return Mesh(positions, indices, normals, name, colours)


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


_OBJ_ZERO_INDEX = re.compile(rb"(?m)^[ \t]*f[ \t][^\n]*?(?<=[ \t/])-?0+(?=[ \t/\r\n]|\Z)")
"""A face line (``f ...``) with an index of 0 in any of its v/vt/vn slots."""


def _obj_zero_index(path: Path) -> str | None:
    """Where an OBJ face uses index 0, which names no vertex (OBJ counts from 1, and from -1
    backwards), or None. trimesh reads 0 as the last vertex, silently."""
    with path.open("rb") as file:
        text = file.read()
    found = _OBJ_ZERO_INDEX.search(text)
    if found is None:
        return None
    line = text.count(b"\n", 0, found.start()) + 1
    end = text.find(b"\n", found.end())
    face = text[found.start() : end if end >= 0 else len(text)].decode("utf-8", "replace").strip()
    shown = face if len(face) <= 60 else face[:57] + "..."
    return f"line {line} ({shown!r}): index 0 names no vertex (OBJ counts from 1, and from -1 back from the last)"


GLTF_COMPRESSIONS = {
    "KHR_draco_mesh_compression": "a Draco decoder",
    "EXT_meshopt_compression": "a meshoptimizer decoder",
}
"""glTF extensions that compress the vertex data, and what reading them needs: trimesh has
neither, and reads such a file's accessors (which have no buffer view) as zeros, so the mesh
would collapse to one point."""


def _gltf_json(path: Path) -> Any:
    """The JSON part of a .gltf (the whole file) or a .glb (its first chunk), or None when it
    cannot be parsed here (trimesh then says what is wrong)."""
    import json

    try:
        with path.open("rb") as file:
            if path.suffix.lower() == ".glb":
                header = file.read(20)  # magic, version, length; then the JSON chunk's length and type
                if len(header) < 20 or header[:4] != b"glTF" or header[16:20] != b"JSON":
                    return None
                length = int(np.frombuffer(header[12:16], dtype="<u4")[0])
                if length > MAX_NAMED_FILE_BYTES:
                    return None
                text = file.read(length)
            else:
                text = file.read(MAX_NAMED_FILE_BYTES)
        return json.loads(text)
    except (OSError, ValueError):
        return None


def _undecodable_gltf(path: Path) -> str | None:
    """Why a glTF cannot be drawn here (its vertex data compressed by an extension we have no
    decoder for: :data:`GLTF_COMPRESSIONS`), or None. An extension in ``extensionsRequired``
    is refused; one only in ``extensionsUsed`` only when some accessor has no uncompressed
    data (no ``bufferView``), since such a file may carry an uncompressed fallback."""
    if path.suffix.lower() not in (".gltf", ".glb"):
        return None
    document = _gltf_json(path)
    if not isinstance(document, dict):
        return None
    required = document.get("extensionsRequired") or []
    used = document.get("extensionsUsed") or []
    accessors = document.get("accessors") or []
    no_data = any(isinstance(a, dict) and "bufferView" not in a and "sparse" not in a for a in accessors)
    for extension, decoder in GLTF_COMPRESSIONS.items():
        if (isinstance(required, list) and extension in required) or (
            isinstance(used, list) and extension in used and no_data
        ):
            return (
                f"cannot be read: its vertex data is compressed with the glTF extension {extension}, "
                f"which needs {decoder}, and trimesh (our glTF reader) has none; "
                "export it again without mesh compression"
            )
    return None


RESTART = -1
"""The index that ends one strip of a PLY ``tristrips`` list and starts the next."""

STRIP_ELEMENT = "tristrips"
"""The PLY element some exporters (Stanford's zipper, Cyberware's) write instead of ``face``:
each item a list of vertex indices read as triangle strips; trimesh reads it but ignores it."""


def strip_triangles(strip: np.ndarray) -> np.ndarray:
    """The triangles, shape (n, 3), of one index list holding triangle strips separated by
    :data:`RESTART`: OpenGL's rule (GL 2.1 section 2.6.1), triangle i is (i, i+1, i+2) for even
    i and (i+1, i, i+2) for odd i, counted from each restart, so every triangle keeps the first
    one's winding. Triangles repeating an index (the stitches between strips) are dropped:
    they have no area."""
    strip = np.asarray(strip, dtype=np.int64).reshape(-1)
    breaks = np.flatnonzero(strip == RESTART)
    triangles = []
    for run in np.split(strip, breaks):
        run = run[run != RESTART]
        if len(run) < 3:
            continue
        tri = np.stack([run[:-2], run[1:-1], run[2:]], axis=1)
        tri[1::2, :2] = tri[1::2, 1::-1]
        triangles.append(tri)
    if not triangles:
        return np.zeros((0, 3), dtype=np.int64)
    tri = np.vstack(triangles)
    return tri[(tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 2] != tri[:, 0])]


def _ply_lists(data: Any, name: str) -> list[np.ndarray]:
    """A list property of a PLY element as trimesh's reader keeps it: a dict of arrays (one
    row a list, or an object array when lengths differ) from ASCII, a structured array with
    fields (count, values) from binary."""
    column = data[name]
    if getattr(column, "dtype", None) is not None and column.dtype.names:
        column = column[column.dtype.names[1]]
    return [np.asarray(row) for row in column]


def _with_strips(tm: Any, trimesh: Any) -> Any:
    """``tm`` with the triangles of its PLY ``tristrips`` element added to its faces (trimesh
    turns a PLY without ``face`` into a point cloud); ``tm`` itself when it has none."""
    raw = getattr(tm, "metadata", {}).get("_ply_raw", {})
    strips = raw.get(STRIP_ELEMENT, {}).get("data")
    if strips is None or "vertex_indices" not in _field_names(strips):
        return tm
    triangles = [strip_triangles(row) for row in _ply_lists(strips, "vertex_indices")]
    faces = np.vstack([np.asarray(getattr(tm, "faces", np.zeros((0, 3))), dtype=np.int64).reshape(-1, 3), *triangles])
    vertex = raw.get("vertex", {}).get("data")
    normals = None
    if vertex is not None and all(k in _field_names(vertex) for k in ("nx", "ny", "nz")):
        normals = np.column_stack([np.asarray(vertex[k], dtype=np.float64).reshape(-1) for k in ("nx", "ny", "nz")])
    return trimesh.Trimesh(
        vertices=tm.vertices, faces=faces, vertex_normals=normals, process=False, metadata=tm.metadata
    )


def _field_names(data: Any) -> tuple[str, ...]:
    names = getattr(getattr(data, "dtype", None), "names", None)
    return tuple(names) if names else tuple(data.keys())


def _ply_elements(path: Path) -> tuple[str, list[tuple[str, int]]]:
    """(format, [(element, count), ...]) from a PLY header, for messages."""
    elements: list[tuple[str, int]] = []
    form = ""
    with path.open("rb") as file:
        for raw_line in file:
            words = raw_line.decode("ascii", "replace").split()
            if words[:1] == ["format"] and len(words) > 1:
                form = words[1]
            elif words[:1] == ["element"] and len(words) > 2:
                elements.append((words[1], int(words[2]) if words[2].isdigit() else -1))
            elif words[:1] == ["end_header"]:
                break
    return form, elements


def _ply_unread(path: Path, shown: str, error: Exception | None) -> SceneError | None:
    """Why a PLY file gave no triangles (``error`` None) or failed in trimesh, in the file's
    terms: which of its elements we do not read, or a binary list trimesh cannot read. None
    when the header says nothing more than trimesh did."""
    try:
        form, elements = _ply_elements(path)
    except OSError:
        return None
    listed = ", ".join(f"{name} ({count})" for name, count in elements)
    if error is not None:
        strips = [count for name, count in elements if name == STRIP_ELEMENT]
        if form.startswith("binary") and strips and strips[0] > 1:
            return SceneError(
                "path",
                f"{shown} cannot be read: its {strips[0]} binary '{STRIP_ELEMENT}' lists may differ in length, "
                f"which trimesh's binary PLY reader does not support ({error}); save it as ASCII PLY, "
                "as one strip with -1 restarts, or with 'face' triangles",
            )
        return None
    return SceneError(
        "path",
        f"{shown} cannot be read: it holds no triangles: its elements are {listed or 'none'}, "
        f"and we read triangles only from 'face' and '{STRIP_ELEMENT}'",
    )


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
    why = inputs.refusal(path)  # a FIFO would block trimesh's open(), a device never end
    if why is not None:
        raise SceneError("path", f"{shown} {why}")
    try:
        wrong = _not_this_format(path)
    except OSError as error:
        raise SceneError("path", f"{shown} cannot be read: {error.strerror or error}") from None
    if wrong is None and path.suffix.lower() == ".obj":
        wrong = _obj_zero_index(path)
    if wrong is not None:
        raise SceneError("path", f"{shown} {wrong}")
    undecodable = _undecodable_gltf(path)
    if undecodable is not None:
        raise SceneError("path", f"{shown} {undecodable}")
    stat = path.stat()
    return _read_mesh_file(str(path.absolute()), stat.st_size, stat.st_mtime_ns, shown)


def _load_trimesh_scene(trimesh: Any, path: Path, shown: str) -> Any:
    """``trimesh.load_scene(path, process=False)``, with the files the mesh file names (a glTF's
    buffers and images, an OBJ's mtllib, an MTL's map_Kd) read only when they are regular files:
    trimesh's own resolver opens whatever is named, and a FIFO there blocks forever. trimesh
    treats a resolver's error as a missing material or texture and goes on, so a refused file is
    remembered and reported here, naming the file that names it."""
    resolver = _regular_files_resolver(trimesh)(str(path))
    try:
        scene = trimesh.load_scene(str(path), process=False, resolver=resolver)
    except Exception:
        if not resolver.refused and not resolver.missing:
            raise
        if not resolver.refused:  # a glTF without its buffer fails, and trimesh's reason is the bare name
            raise SceneError("path", f"{shown} names {resolver.missing[0]!r}, which is not beside it") from None
    if resolver.refused:
        name, why = resolver.refused[0]
        raise SceneError("path", f"{shown} names {name!r}, which {why}")
    return scene


@functools.cache
def _regular_files_resolver(trimesh: Any) -> type:
    """A trimesh FilePathResolver (same names, same folder rule) that opens only regular files,
    without blocking, and records what it refused. Made once trimesh is imported."""

    class RegularFilesResolver(trimesh.resolvers.FilePathResolver):
        def __init__(self, source: str) -> None:
            super().__init__(source)
            self.refused: list[tuple[str, str]] = []
            self.missing: list[str] = []  # a missing MTL or texture is no error (trimesh goes on); a buffer is

        def get(self, name: str) -> bytes:
            candidates = (name.strip(), name.strip().lstrip("/"), os.path.split(name)[-1])
            for candidate in candidates:
                try:
                    where = self.absolute(candidate)
                except ValueError:  # outside the mesh file's folder: trimesh's rule, kept
                    continue
                except RuntimeError:  # pathlib's "symlink loop" (Python < 3.13)
                    self.refused.append((name, "is a symbolic link loop"))
                    raise FileNotFoundError(name) from None
                if not os.path.lexists(where):
                    continue
                try:
                    return inputs.read_regular(where, MAX_NAMED_FILE_BYTES, "MAX_NAMED_FILE_BYTES")
                except SceneError as error:
                    self.refused.append((name, error.rule))
                    raise FileNotFoundError(name) from None
            self.missing.append(name)
            return super().get(name)  # trimesh's own error for a name that is not there

    return RegularFilesResolver


MAX_NAMED_FILE_BYTES = 1 << 30
"""The largest file a mesh file names (a glTF buffer, a texture, an MTL) that is read: bigger
than any model this draws at interactive speed, and small enough that a sparse file or a
mistaken name cannot take the machine's memory."""


@functools.lru_cache(maxsize=8)
def _read_mesh_file(resolved: str, size: int, mtime_ns: int, shown: str) -> Mesh:
    """The mesh in a file, read once per content: a command that checks every object's mesh
    before drawing (cli.scene_to_draw) and the renderer that draws it share one read. The file's
    size and modification time are in the key, so an edited file is read again; the Mesh's
    arrays are read-only, so sharing it is safe."""
    path = Path(resolved)
    import trimesh  # imported here: it takes a while, and only file meshes need it

    try:
        scene = _load_trimesh_scene(trimesh, path, shown)
        for name, tm in list(scene.geometry.items()):
            scene.geometry[name] = _with_strips(tm, trimesh)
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
        if path.suffix.lower() == ".ply":
            said = _ply_unread(path, shown, error)
            if said is not None:
                raise said from None
        raise SceneError("path", f"{shown} cannot be read: {_reason(error)}") from None
    if not parts:
        said = _ply_unread(path, shown, None) if path.suffix.lower() == ".ply" else None
        raise said or SceneError("path", f"{shown} cannot be read: it holds no triangles")
    try:
        return _concatenate(parts, path.stem or "mesh")
    except SceneError as error:
        raise SceneError("path", f"{shown} cannot be read: {error}") from None


def _reason(error: Exception) -> str:
    """trimesh's error as a reason: its message, unless that is empty or only a name (a KeyError
    says ``'x'``: a key the file lacks), then what kind of error it was too."""
    text = str(error)
    if isinstance(error, KeyError):
        return f"trimesh looked for {text} in it and found nothing there (KeyError)"
    if not text.strip():
        return f"trimesh failed with {type(error).__name__} and no message"
    return text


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


def mesh_key(obj: SceneObject, base_dir: str | Path | None) -> tuple:
    """What a renderer's mesh cache keys ``resolve_mesh(obj, base_dir)`` by. BuiltinMesh and
    MeshFile are frozen values (a file's path depends on ``base_dir``); a Mesh hashes by
    identity (eq=False), which is what we want: its arrays are read-only, so one Mesh is one upload."""
    where = base_dir if not isinstance(obj.mesh, Mesh) else None
    return (obj.mesh, obj.normals, where)


def resolve_mesh(
    obj: SceneObject,
    base_dir: str | Path | None = None,
    *,
    averaged_normals: AveragedNormals | None = None,
    where: str | None = None,
) -> Mesh:
    """The mesh a SceneObject draws, with the normals its ``normals`` field asks for.

    A BuiltinMesh is built (and cached with its normals), a MeshFile is read (a relative path
    against ``base_dir``, else the working directory), a Mesh is taken as is. Errors are
    SceneErrors under ``mesh`` (``mesh.params.segmnts``, ``mesh.path``). ``averaged_normals``
    computes averaged vertex normals (on a GPU, say) for a mesh that came without normals or an
    object that asks for ``uniform``, ``area`` or ``angle``; pass the same callable each time,
    since built-in meshes are cached by it. A mesh that will look dark for its winding
    (:func:`winding_problem`) gives an InvertedWindingWarning that starts with ``where``
    (``objects[0]``; by default the object's or the mesh's name)."""
    checks.choice("normals", obj.normals, NORMAL_SOURCES)
    source = obj.mesh
    try:
        if isinstance(source, BuiltinMesh):
            drawn = _builtin_with_normals(source, obj.normals, averaged_normals)
        else:
            mesh = _load_mesh_file(source, base_dir) if isinstance(source, MeshFile) else source
    except SceneError as error:
        raise error.under("mesh") from None
    if not isinstance(source, BuiltinMesh):
        drawn = _with_normals(mesh, obj.normals, averaged_normals)
    warn_if_inward(drawn, where if where is not None else repr(obj.name or drawn.name), stacklevel=3)
    return drawn


INWARD_ADVICE = "flip the winding, or set lighting.two_sided = true"


def winding_problem(mesh: Mesh) -> str | None:
    """Why ``mesh`` (with the normals it is drawn with) will look dark, or None: closed pieces
    wound clockwise seen from outside whose normals follow the winding (inwards), so the
    lights are behind every visible surface. Found once per Mesh (topology.solidity, the
    cull decision's cache)."""
    found = solidity(mesh)
    if not found.inward:
        return None
    some = "" if found.inward == found.pieces else f"{found.inward} of its {found.pieces} closed pieces: "
    return (
        f"{some}its triangles wind clockwise seen from outside (inward normals); the scene will look dark — "
        f"{INWARD_ADVICE}"
    )


def warn_if_inward(mesh: Mesh, where: str = "", stacklevel: int = 2) -> None:
    """An :class:`~wgpu_lighting.errors.InvertedWindingWarning` when :func:`winding_problem`
    finds one, its message prefixed by ``where`` (``objects[0]``)."""
    problem = winding_problem(mesh)
    if problem is not None:
        warnings.warn(f"{where}: {problem}" if where else problem, InvertedWindingWarning, stacklevel=stacklevel + 1)


# --- What a framing and a material need from a file -------------------------------------------


def local_positions(obj: SceneObject, base_dir: str | Path | None = None) -> np.ndarray:
    """The vertex positions of the mesh ``obj`` draws, in its local space, without computing
    normals or warning about winding (what scene.framing needs for a bounding sphere). Errors
    are under ``mesh``, as :func:`resolve_mesh`'s."""
    source = obj.mesh
    try:
        if isinstance(source, BuiltinMesh):
            return build_builtin(source.name, source.params).positions
        if isinstance(source, MeshFile):
            return _load_mesh_file(source, base_dir).positions
    except SceneError as error:
        raise error.under("mesh") from None
    return source.positions


def file_mesh(source: MeshFile, base_dir: str | Path | None = None) -> Mesh:
    """The mesh in a file as read (its own normals and vertex colours, before a SceneObject's
    normals choice), read once per content as for drawing it; errors are SceneErrors under
    ``path``. What a scene made for a mesh file (scene.mesh_scene) decides its colours by."""
    return _load_mesh_file(source, base_dir)


def _unit_colour(values: Any) -> tuple[float, float, float]:
    """The RGB of a colour trimesh holds as uint8 (0-255) or floats (0-1)."""
    rgb = np.asarray(values, dtype=np.float64).reshape(-1)[:3]
    if np.asarray(values).dtype.kind in "ui":
        rgb = rgb / 255.0
    return float(rgb[0]), float(rgb[1]), float(rgb[2])


def _file_material(trimesh_material: Any) -> dict[str, Any] | None:
    """Material fields from one trimesh material: an MTL's Ka, Kd, Ks, Ns (SimpleMaterial; the
    values as written when trimesh kept them, else its 8-bit copies) or glTF's base colour factor
    as the diffuse colour (PBRMaterial; metallic and roughness have no glMaterial term). None
    when it holds neither."""
    kind = type(trimesh_material).__name__
    if kind == "PBRMaterial":
        factor = getattr(trimesh_material, "baseColorFactor", None)
        return None if factor is None else {"diffuse": _unit_colour(factor)}
    if kind != "SimpleMaterial":
        return None
    written = {k.lower(): v for k, v in (getattr(trimesh_material, "kwargs", None) or {}).items()}
    fields: dict[str, Any] = {}
    for key, name in (("ka", "ambient"), ("kd", "diffuse"), ("ks", "specular")):
        if key in written:
            fields[name] = tuple(float(c) for c in np.asarray(written[key], dtype=np.float64).reshape(-1)[:3])
        elif getattr(trimesh_material, name, None) is not None:
            fields[name] = _unit_colour(getattr(trimesh_material, name))
    shininess = written.get("ns", getattr(trimesh_material, "glossiness", None))
    if shininess is not None:
        fields["shininess"] = float(np.asarray(shininess, dtype=np.float64).reshape(-1)[0])
    return fields or None


@functools.lru_cache(maxsize=8)
def _read_file_materials(resolved: str, size: int, mtime_ns: int) -> tuple[tuple[str, str, Any], ...]:
    """(mesh name, material name, fields or None) for each triangle mesh in a file, read once per
    content like the mesh itself."""
    import trimesh

    scene = _load_trimesh_scene(trimesh, Path(resolved), repr(resolved))
    found = []
    for name, tm in scene.geometry.items():
        if not hasattr(tm, "faces") or len(tm.faces) == 0:
            continue
        material = getattr(getattr(tm, "visual", None), "material", None)
        found.append((str(name), str(getattr(material, "name", None) or ""), _file_material(material)))
    return tuple(found)


def file_material(source: MeshFile, base_dir: str | Path | None = None) -> dict[str, Any]:
    """The Material fields the mesh file names (``material = "from_file"`` in a scene file): an
    OBJ's MTL Ka/Kd/Ks/Ns as ambient/diffuse/specular/shininess, a glTF's base colour factor as
    the diffuse colour. A SceneError under ``path`` names the file when it holds no material, or
    several different ones (one scene object has one material)."""
    mesh = _load_mesh_file(source, base_dir)  # the file's own checks and messages first, as for drawing it
    path = Path(source.path).expanduser()
    if not path.is_absolute() and base_dir is not None:
        path = Path(base_dir) / path
    stat = path.stat()
    shown = repr(str(path))
    try:
        parts = _read_file_materials(str(path.absolute()), stat.st_size, stat.st_mtime_ns)
    except ImportError as error:
        raise _missing_module(error, shown) from None
    found = [fields for _, _, fields in parts if fields is not None]
    if not found and mesh.colours is not None:
        # a texture (or vertex colours) and no glMaterial colours: glColorMaterial's case
        raise SceneError(
            "path",
            f'{shown} holds vertex colours or a texture, not material colours, for material = "from_file"; '
            'draw them with lighting.color_material = "ambient_and_diffuse" and write the material instead',
        )
    if not found:
        hint = (
            " (an OBJ names its MTL with mtllib and usemtl; is the .mtl beside it?)"
            if path.suffix.lower() == ".obj"
            else ""
        )
        raise SceneError(
            "path", f'{shown} holds no material for material = "from_file"{hint}; write the material instead'
        )
    if len(found) < len(parts):
        bare = ", ".join(mesh_name for mesh_name, _, fields in parts if fields is None)
        raise SceneError(
            "path", f"{shown}: {len(parts) - len(found)} of its {len(parts)} meshes have no material ({bare})"
        )
    if any(fields != found[0] for fields in found[1:]):
        names = ", ".join(sorted({name or mesh_name for mesh_name, name, _ in parts}))
        raise SceneError(
            "path", f"{shown} holds {len(found)} meshes with different materials ({names}); a scene object has one"
        )
    return dict(found[0])
