"""The triangle mesh every backend draws: positions, triangle indices and per-vertex normals.

A :class:`Mesh` is validated when it is made (no empty mesh, no index out of range, no NaN or
Inf), and its arrays are read-only, so a mesh that exists is a mesh that can be drawn.
Building meshes and computing normals lives in :mod:`wgpu_lighting.geometry`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SceneError


def first_nonfinite(array: np.ndarray) -> tuple[int, int, int] | None:
    """(row, column, how many rows hold NaN or Inf) of the first NaN or Inf of an (N, k) array;
    None when every value is finite. Mesh checks its arrays with it, and the file reader
    (scene.meshes) the arrays as read, before anything merges or drops a vertex."""
    bad = ~np.isfinite(array)
    if not bad.any():
        return None
    row, col = np.argwhere(bad)[0]
    return int(row), int(col), int(bad.any(axis=1).sum())


def first_out_of_range(indices: np.ndarray, vertex_count: int) -> tuple[int, int] | None:
    """(triangle, corner) of the first index outside [0, vertex_count) of (M, 3) indices."""
    bad = (indices < 0) | (indices >= vertex_count)
    if not bad.any():
        return None
    t, c = np.argwhere(bad)[0]
    return int(t), int(c)


def _finite_rows(field: str, array: np.ndarray) -> None:
    found = first_nonfinite(array)
    if found is not None:
        row, col, rows = found
        value = array[row, col]
        kind = "NaN" if np.isnan(value) else str(value)
        raise SceneError(f"{field}[{row}][{col}]", f"{kind} is not allowed ({rows} bad rows)")


@dataclass(frozen=True, eq=False)
class Mesh:
    """An indexed triangle mesh in object (local) space.

    positions: (N, 3) float64; indices: (M, 3) uint32, counter-clockwise triangles face outwards;
    normals: (N, 3) float64 unit vectors, or None when the mesh came without them.
    colours: (N, 3) float64 RGB in [0, 1] per vertex (a file's vertex colours, or its texture
    baked to them), or None: what ``Lighting.color_material`` colours the material with.
    """

    positions: np.ndarray
    indices: np.ndarray
    normals: np.ndarray | None = None
    name: str = "mesh"
    colours: np.ndarray | None = None

    def __post_init__(self) -> None:
        field = self.name
        pos = np.array(self.positions, dtype=np.float64, copy=True)
        if pos.ndim != 2 or pos.shape[1] != 3:
            raise SceneError(f"{field}.positions", f"shape {pos.shape} is not (N, 3)")
        if len(pos) == 0:
            raise SceneError(f"{field}.positions", "the mesh is empty (no vertices)")
        _finite_rows(f"{field}.positions", pos)
        idx = np.asarray(self.indices)
        if idx.size and not np.issubdtype(idx.dtype, np.integer):
            if not np.all(np.mod(idx, 1) == 0):
                raise SceneError(f"{field}.indices", "indices must be integers")
        if not np.issubdtype(idx.dtype, np.integer):
            idx = idx.astype(np.int64)  # whole numbers, checked above
        idx = idx.reshape(-1, 3) if idx.size % 3 == 0 else idx
        if idx.ndim != 2 or idx.shape[1] != 3:
            raise SceneError(f"{field}.indices", f"{np.asarray(self.indices).size} indices do not make whole triangles")
        if len(idx) == 0:
            raise SceneError(f"{field}.indices", "the mesh is empty (no triangles)")
        outside = first_out_of_range(idx, len(pos))
        if outside is not None:
            t, c = outside
            raise SceneError(f"{field}.indices[{t}][{c}]", f"{int(idx[t, c])} is out of range for {len(pos)} vertices")
        nrm = None if self.normals is None else _checked_normals(field, self.normals, pos.shape)
        rgb = None if self.colours is None else _checked_colours(field, self.colours, pos.shape)
        idx = idx.astype(np.uint32)  # a copy: the caller's array stays theirs
        pos.setflags(write=False)
        idx.setflags(write=False)
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "indices", idx)
        object.__setattr__(self, "normals", nrm)
        object.__setattr__(self, "colours", rgb)

    @property
    def vertex_count(self) -> int:
        return len(self.positions)

    @property
    def triangle_count(self) -> int:
        return len(self.indices)

    def with_normals(self, normals: np.ndarray) -> Mesh:
        """This mesh with other normals; only they are checked (positions and indices were, and
        are read-only, so they are shared rather than copied: a million-triangle mesh's copy and
        checks cost tens of milliseconds)."""
        mesh = object.__new__(Mesh)
        shared = {"positions": self.positions, "indices": self.indices, "name": self.name, "colours": self.colours}
        for name, value in shared.items():
            object.__setattr__(mesh, name, value)
        object.__setattr__(mesh, "normals", _checked_normals(self.name, normals, self.positions.shape))
        return mesh


def _checked_normals(field: str, normals: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """A read-only float64 copy of (N, 3) normals matching positions of ``shape``, all finite."""
    nrm = np.array(normals, dtype=np.float64, copy=True)
    if nrm.shape != shape:
        raise SceneError(f"{field}.normals", f"shape {nrm.shape} does not match positions {shape}")
    _finite_rows(f"{field}.normals", nrm)
    nrm.setflags(write=False)
    return nrm


def _checked_colours(field: str, colours: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """A read-only float64 copy of (N, 3) RGB vertex colours matching positions of ``shape``,
    each in [0, 1] (what a colour array of unsigned bytes or clamped floats holds in GL)."""
    rgb = np.array(colours, dtype=np.float64, copy=True)
    if rgb.shape != shape:
        raise SceneError(f"{field}.colours", f"shape {rgb.shape} does not match positions {shape}")
    _finite_rows(f"{field}.colours", rgb)
    outside = np.argwhere((rgb < 0.0) | (rgb > 1.0))
    if len(outside):
        row, col = outside[0]
        raise SceneError(f"{field}.colours[{row}][{col}]", f"{rgb[row, col]:g} is not in [0, 1]")
    rgb.setflags(write=False)
    return rgb
