"""Face and vertex normals (docs/spec.md section 8), float64 numpy, vectorised.

A face normal is normalize(cross(v2 - v1, v3 - v1)); a degenerate triangle (one whose height
over its longest edge is below ``DEGENERATE_FLATNESS``, i.e. collinear up to rounding) has the
zero normal and contributes to no vertex normal. No function returns NaN: where a normal is
undefined (a vertex whose face normals cancel, or no triangle uses) the documented fallback is
the normal of its largest adjacent face, else ``FALLBACK_NORMAL`` (0, 0, 1).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from .. import checks
from ..errors import SceneError
from .mesh import Mesh

FALLBACK_NORMAL = np.array([0.0, 0.0, 1.0])
"""The normal of a vertex no non-degenerate triangle uses (and of a degenerate face in
:func:`flat_shaded`): +z, towards an unrotated camera, so it is at least visible."""

DEGENERATE_FLATNESS = 1e-12
"""A triangle whose doubled area is at most this times its longest edge squared (its height is
below 1e-12 of its longest edge) is degenerate: collinear up to float64 rounding, so its
cross product is noise and its normal is the zero vector."""

CANCELLED = 1e-9
"""A vertex normal sum shorter than this share of the weights that made it has cancelled."""

WEIGHTINGS = ("uniform", "area", "angle")


# --- Face normals and areas -------------------------------------------------------------------


def _triangle_corners(positions: Any, indices: Any) -> tuple[np.ndarray, np.ndarray]:
    """The (M, 3, 3) corner positions of every triangle, and the (M, 3) int64 indices."""
    p_local = np.asarray(positions, dtype=np.float64)
    tris = np.asarray(indices, dtype=np.int64).reshape(-1, 3)
    if p_local.ndim != 2 or p_local.shape[1] != 3:
        raise SceneError("positions", f"shape {p_local.shape} is not (N, 3)")
    return p_local[tris], tris


class _Faces(NamedTuple):
    """What the normal functions need to know about every triangle, computed once."""

    n_unit: np.ndarray  # (M, 3) unit normals, zero where degenerate
    cross_scaled: np.ndarray  # (M,) |cross(e1, e2)| of the scaled edges: doubled area / scale^2
    scale: np.ndarray  # (M,) largest edge component, the unit the edges were divided by
    degenerate: np.ndarray  # (M,) bool
    edges: tuple[np.ndarray, np.ndarray, np.ndarray]  # scaled v2 - v1, v3 - v1, v3 - v2

    @property
    def area(self) -> np.ndarray:
        with np.errstate(over="ignore"):  # beyond 1e308 the true area is inf, and that is the answer
            return 0.5 * self.cross_scaled * self.scale * self.scale

    @property
    def relative_area(self) -> np.ndarray:
        """Areas divided by a common factor: true areas overflow for huge coordinates, and
        weights only need ratios."""
        biggest = self.scale.max() if len(self.scale) else 0.0
        return self.cross_scaled * (self.scale / (biggest if biggest > 0.0 else 1.0)) ** 2


def _faces(corners: np.ndarray) -> _Faces:
    """Unit normals, areas and the degeneracy test for (M, 3, 3) triangle corners.

    The edges are divided by their largest component first, which keeps the cross product away
    from overflow (coordinates of 1e200) and underflow (1e-200): the degeneracy test and the
    normal then depend on the triangle's shape, not on its units."""
    e1 = corners[:, 1] - corners[:, 0]
    e2 = corners[:, 2] - corners[:, 0]
    e3 = corners[:, 2] - corners[:, 1]
    scale = np.maximum(np.abs(e1).max(axis=1), np.abs(e2).max(axis=1))
    safe = np.where(scale > 0.0, scale, 1.0)[:, None]
    e1, e2, e3 = e1 / safe, e2 / safe, e3 / safe
    cross = np.cross(e1, e2)
    cross_len = np.linalg.norm(cross, axis=1)
    longest_sq = np.maximum(np.maximum((e1 * e1).sum(1), (e2 * e2).sum(1)), (e3 * e3).sum(1))
    degenerate = (scale == 0.0) | (cross_len <= DEGENERATE_FLATNESS * longest_sq)
    n_unit = np.where(degenerate[:, None], 0.0, cross / np.where(degenerate, 1.0, cross_len)[:, None])
    return _Faces(n_unit, cross_len, scale, degenerate, (e1, e2, e3))


def face_normals(positions: Any, indices: Any) -> np.ndarray:
    """(M, 3) unit normals normalize(cross(v2 - v1, v3 - v1)); a degenerate triangle gets (0, 0, 0)."""
    return _faces(_triangle_corners(positions, indices)[0]).n_unit


def face_areas(positions: Any, indices: Any) -> np.ndarray:
    """(M,) triangle areas, 0.5 |cross(v2 - v1, v3 - v1)| (computed without intermediate overflow)."""
    return _faces(_triangle_corners(positions, indices)[0]).area


# --- Vertex normals ---------------------------------------------------------------------------


def _corner_angles(faces: _Faces) -> np.ndarray:
    """(M, 3) interior angle at each corner, atan2(|a x b|, a . b) (accurate near 0 and pi)."""
    e1, e2, e3 = faces.edges
    dots = np.stack([(e1 * e2).sum(1), (-e1 * e3).sum(1), (e2 * e3).sum(1)], axis=1)
    return np.arctan2(faces.cross_scaled[:, None], dots)  # |a x b| is the same at every corner


def _corner_weights(weighting: str, faces: _Faces) -> np.ndarray:
    """(M, 3) weight of each triangle's normal at each of its corners; 0 for degenerate ones."""
    if weighting == "uniform":
        weights = np.ones((len(faces.scale), 3))
    elif weighting == "area":
        weights = np.repeat(faces.relative_area[:, None], 3, axis=1)
    else:
        weights = _corner_angles(faces)
    return np.where(faces.degenerate[:, None], 0.0, weights)


def _sum_per_vertex(vertex_count: int, tris: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Sum (M, 3, K) per-corner values into (N, K) per-vertex sums (bincount is far faster than add.at)."""
    corner_vertex = tris.ravel()
    flat = values.reshape(len(corner_vertex), -1)
    columns = [np.bincount(corner_vertex, flat[:, k], minlength=vertex_count) for k in range(flat.shape[1])]
    return np.stack(columns, axis=1)


def _largest_face_normals(vertices: np.ndarray, tris: np.ndarray, faces: _Faces) -> np.ndarray:
    """For each vertex in ``vertices``: the normal of its largest non-degenerate adjacent face
    (the lowest face index on a tie), else FALLBACK_NORMAL."""
    result = np.tile(FALLBACK_NORMAL, (len(vertices), 1))
    corner_vertex = tris.ravel()
    corner_face = np.repeat(np.arange(len(tris)), 3)
    wanted = np.isin(corner_vertex, vertices) & ~np.repeat(faces.degenerate, 3)
    v, f = corner_vertex[wanted], corner_face[wanted]
    if len(v) == 0:
        return result
    # sort by vertex, then area, then descending face index: the last row per vertex wins
    order = np.lexsort((-f, faces.relative_area[f], v))
    v, f = v[order], f[order]
    last = np.r_[v[1:] != v[:-1], True]
    slot = np.searchsorted(vertices, v[last])
    result[slot] = faces.n_unit[f[last]]
    return result


def vertex_normals(positions: Any, indices: Any, weighting: str = "uniform") -> np.ndarray:
    """(N, 3) unit vertex normals: the normalised sum of the unit normals of the faces around
    each vertex, each weighted by 1 (``uniform``, the lecture's), its area (``area``) or its
    interior angle at the vertex (``angle``, what trimesh's ``vertex_normals`` uses).

    Degenerate triangles contribute nothing. A vertex whose sum cancels (shorter than
    CANCELLED times its total weight) or that no triangle uses gets the normal of its largest
    adjacent face, else FALLBACK_NORMAL. The result never holds NaN."""
    checks.choice("weighting", weighting, WEIGHTINGS)
    p_local = np.asarray(positions, dtype=np.float64)
    corners, tris = _triangle_corners(p_local, indices)
    faces = _faces(corners)
    weights = _corner_weights(weighting, faces)
    sums = _sum_per_vertex(len(p_local), tris, faces.n_unit[:, None, :] * weights[:, :, None])
    total = _sum_per_vertex(len(p_local), tris, weights[:, :, None])[:, 0]
    length = np.linalg.norm(sums, axis=1)
    undefined = (total <= 0.0) | (length <= CANCELLED * total)
    normals = sums / np.where(undefined, 1.0, length)[:, None]
    if undefined.any():
        lost = np.flatnonzero(undefined)
        normals[lost] = _largest_face_normals(lost, tris, faces)
    return normals


def flat_shaded(mesh: Mesh) -> Mesh:
    """The same triangles unwelded: each has its own three vertices carrying its face normal
    (``normals="face"``). A degenerate triangle's vertices get FALLBACK_NORMAL, since a zero
    normal would turn into NaN in a shader's normalize()."""
    n_face = face_normals(mesh.positions, mesh.indices)
    n_face[~n_face.any(axis=1)] = FALLBACK_NORMAL
    positions = mesh.positions[mesh.indices].reshape(-1, 3)
    indices = np.arange(len(positions), dtype=np.uint32).reshape(-1, 3)
    colours = None if mesh.colours is None else mesh.colours[mesh.indices].reshape(-1, 3)
    return Mesh(positions, indices, np.repeat(n_face, 3, axis=0), mesh.name, colours)
