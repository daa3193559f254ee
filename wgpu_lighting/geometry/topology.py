"""Whether back-face culling is invisible for a mesh: closed, outward surfaces.

``SceneObject.cull = "auto"`` culls the back faces of such a mesh only to skip shading them
(the depth test hides them anyway); an open or inward-wound mesh is drawn with both faces.
The decision welds vertices by position first, so a mesh whose texture seams duplicate
vertices (nearly every mesh with texture coordinates) still counts as closed, and it is
cached per :class:`~wgpu_lighting.geometry.mesh.Mesh` object, whose arrays are read-only.
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .mesh import Mesh

WELD_TOLERANCE = 2.0**-30
"""Vertices weld when their positions round to the same multiple of this times the mesh's
largest coordinate: far below float32's resolution there (2^-24), so a crack between them is
below one float32 rounding of the transformed positions, the rasterizer's own error. It welds
a seam computed as sin(2 pi) = -2.4e-16 against 0, which an exact comparison would not."""


def weld(positions: np.ndarray) -> np.ndarray:
    """Index of each vertex's first copy among the vertices at the same position (to
    :data:`WELD_TOLERANCE`), by one stable sort of the rounded positions."""
    p = np.asarray(positions, dtype=np.float64)
    if len(p) == 0:
        return np.zeros(0, dtype=np.int32)
    scale = float(np.abs(p).max())
    step = WELD_TOLERANCE * scale if scale > 0.0 else 1.0
    # round to integers: the origin is the middle of a cell, so -0.0, 0 and 1e-16 all weld
    keys = np.rint(p / step).astype(np.int32)  # |keys| <= 2^30
    # x and y in one int64 (y's bits unsigned: an order, not numeric, but equal pairs sort together):
    # two sort keys instead of three halve the time; stable, so copies stay in index order
    x_y = (keys[:, 0].astype(np.int64) << 32) | (keys[:, 1].astype(np.int64) & 0xFFFFFFFF)
    order = np.lexsort((keys[:, 2], x_y))
    in_order = keys[order]
    starts = np.ones(len(p), dtype=bool)
    starts[1:] = (in_order[1:] != in_order[:-1]).any(axis=1)
    first = np.empty(len(p), dtype=np.int32)
    first[order] = order[starts][np.cumsum(starts) - 1]
    return first


def _closed_edges(tri: np.ndarray, count: int) -> tuple[np.ndarray, np.ndarray] | None:
    """The edges (u, v) with u < v of triangles whose every directed edge appears once and its
    reverse once (closed, consistently wound surfaces), each edge once; None when some does not.
    The edges running up (u < v) and those running down, as sorted keys, must be the same set."""
    a = tri.reshape(-1)
    b = tri[:, [1, 2, 0]].reshape(-1)
    up = a < b
    if 2 * int(np.count_nonzero(up)) != len(a):
        return None
    u, v = a[up], b[up]
    up_keys = u.astype(np.int64) * count + v
    down_keys = b[~up].astype(np.int64) * count + a[~up]
    up_keys.sort()
    down_keys.sort()
    if not np.array_equal(up_keys, down_keys) or not (up_keys[1:] != up_keys[:-1]).all():
        return None
    return u, v


def _components(count: int, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """A label (the smallest vertex index) per vertex of the graph of edges (u, v): every
    round hooks each tree's root under the smallest root it shares an edge with, then jumps
    every pointer to its root, dropping the edges already inside one tree. Each round hooks at
    least one root, so it ends; a UV sphere takes two rounds."""
    parent = np.arange(count, dtype=np.int64)
    while len(u):
        root_u, root_v = parent[u], parent[v]
        apart = root_u != root_v
        u, v, root_u, root_v = u[apart], v[apart], root_u[apart], root_v[apart]
        if not len(u):
            break
        np.minimum.at(parent, np.maximum(root_u, root_v), np.minimum(root_u, root_v))
        while True:  # pointers only go to smaller indices, so this reaches the roots
            jumped = parent[parent]
            if np.array_equal(jumped, parent):
                break
            parent = jumped
    return parent


def _triple_products(a: Sequence[np.ndarray], b: Sequence[np.ndarray], c: Sequence[np.ndarray]) -> np.ndarray:
    """a . (b x c) per row, each vector given as its (x, y, z) columns: by components, since
    np.cross and row gathers are several times slower on big arrays."""
    (ax, ay, az), (bx, by, bz), (cx, cy, cz) = a, b, c
    return ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)


def piece_volumes(positions: np.ndarray, indices: np.ndarray) -> np.ndarray | None:
    """Six times the signed volume each connected piece of a closed mesh encloses (positive:
    counter-clockwise faces outwards), or None when the mesh is not closed surfaces.

    Closed means: the triangles welded by position (:func:`weld`), after dropping the triangles
    that repeat a welded vertex (the pole rows of a UV sphere; they have no area under any
    matrix, so they never cover a pixel), have every directed edge once and its reverse once.
    numpy alone (sorts and ``minimum.at``): importing scipy.sparse.csgraph cost 0.15 s of the first frame."""
    welded = weld(positions)
    tri = welded[np.asarray(indices).reshape(-1, 3)]
    tri = tri[(tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 2] != tri[:, 0])]
    if len(tri) == 0:
        return None
    edges = _closed_edges(tri, len(welded))
    if edges is None:
        return None
    label = _components(len(welded), *edges)
    centred = np.asarray(positions, dtype=np.float64)
    centred = centred - centred.mean(axis=0)  # volume is translation-free; this keeps digits
    columns = [np.ascontiguousarray(centred[:, axis]) for axis in range(3)]
    corners = [np.ascontiguousarray(tri[:, corner]) for corner in range(3)]
    volume = _triple_products(*([column[corner] for column in columns] for corner in corners))
    piece = label[tri[:, 0]]
    return np.bincount(piece, weights=volume)[np.bincount(piece) > 0]  # in label order, as np.unique


def closed_outward(positions: np.ndarray, indices: np.ndarray) -> bool:
    """Whether back-face culling cannot change what this mesh shows from outside its bounds.

    True when the triangles form closed surfaces (:func:`piece_volumes`) and every connected
    piece encloses positive volume (counter-clockwise faces outwards). Then a ray from an eye
    outside the mesh enters it through a front face before it reaches any back face, so the
    depth test already hides every back face; culling only skips shading them. Inverted
    (inward-wound) pieces and open meshes (planes, whose back faces show) give False."""
    volumes = piece_volumes(positions, indices)
    return volumes is not None and bool((volumes > 0.0).all())


def normals_follow_winding(mesh: Mesh) -> bool:
    """Whether the mesh's vertex normals (when it has them) point to the side its triangles
    wind counter-clockwise on, taken over the whole mesh: the area-weighted face normals
    against the mean of each triangle's vertex normals. A mesh without normals gets them from
    its winding, so it follows."""
    if mesh.normals is None:
        return True
    p0, p1, p2 = (mesh.positions[mesh.indices[:, corner]] for corner in range(3))
    n_sum = mesh.normals[mesh.indices[:, 0]] + mesh.normals[mesh.indices[:, 1]] + mesh.normals[mesh.indices[:, 2]]
    # (p1 - p0) x (p2 - p0) . n_sum as a triple product
    return bool(_triple_products(n_sum.T, (p1 - p0).T, (p2 - p0).T).sum() > 0.0)


@dataclass(frozen=True)
class Solidity:
    """What culling needs to know of a mesh, found once: whether it is :func:`closed_outward`,
    and its local-space bounding box; and how many of its closed pieces are ``inward``: wound
    clockwise seen from outside (negative volume) with normals that follow the winding, so
    they are lit from inside and look dark (scene.meshes warns of them)."""

    solid: bool
    low: np.ndarray
    high: np.ndarray
    inward: int = 0
    pieces: int = 0


_EXAMINED: weakref.WeakKeyDictionary[Mesh, Solidity] = weakref.WeakKeyDictionary()


def solidity(mesh: Mesh) -> Solidity:
    """:func:`closed_outward` and the bounds of a mesh, examined once per Mesh object (its
    arrays are read-only, so the answer cannot change); both renderers ask this."""
    found = _EXAMINED.get(mesh)
    if found is None:
        p = mesh.positions
        volumes = piece_volumes(p, mesh.indices)
        solid = volumes is not None and bool((volumes > 0.0).all())
        inverted = 0 if volumes is None else int((volumes < 0.0).sum())
        inward = inverted if inverted and normals_follow_winding(mesh) else 0  # the normals only when needed
        pieces = 0 if volumes is None else len(volumes)
        found = _EXAMINED[mesh] = Solidity(solid, p.min(axis=0), p.max(axis=0), inward, pieces)
    return found


FLATTENED = 1e-3
"""A model-view whose smallest singular value is below this times its largest flattens the
mesh so far that front and back faces tie in depth: ``auto`` does not cull it."""


def window_cull(cull: str, mesh: Mesh, view_from_local: np.ndarray, mirrored: bool, near: float) -> str:
    """The pipeline's cull mode ("none", "back" or "front", counter-clockwise front faces in
    window space) for an object's ``cull`` (SceneObject.cull) drawn through ``view_from_local``.

    ``back`` and ``front`` name the faces the lighting calls so (counter-clockwise in local
    space is front), so a mirroring model-view swaps them in window space. ``auto`` is
    ``back`` when the mesh is solid (:func:`solidity`), its bounds lie wholly beyond the near
    plane (the eye is outside it and no front face is clipped away to uncover a back face) and
    the model-view does not flatten it (:data:`FLATTENED`); else ``none``. Then every culled
    fragment lies behind a front face of the same object, and the depth test would hide it."""
    if cull == "auto":
        cull = "back" if _culling_is_invisible(mesh, view_from_local, near) else "none"
    if cull == "none":
        return "none"
    return {"back": "front", "front": "back"}[cull] if mirrored else cull


def _culling_is_invisible(mesh: Mesh, view_from_local: np.ndarray, near: float) -> bool:
    m = np.asarray(view_from_local, dtype=np.float64)
    singular = np.linalg.svd(m[:3, :3], compute_uv=False)
    if not singular[-1] > FLATTENED * singular[0]:
        return False
    found = solidity(mesh)
    if not found.solid:
        return False
    corners = np.array(
        [
            [x, y, z, 1.0]
            for x in (found.low[0], found.high[0])
            for y in (found.low[1], found.high[1])
            for z in (found.low[2], found.high[2])
        ]
    )
    z_view = (corners @ m.T)[:, 2]
    return bool(np.all(np.isfinite(z_view)) and z_view.max() < -near * (1.0 + 1e-6))
