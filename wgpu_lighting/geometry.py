"""Built-in meshes, face and vertex normals, and normal matrices (SPEC.md sections 5 and 8).

Everything here is float64 numpy on the CPU and vectorised: a million-triangle sphere builds in
a fraction of a second. Conventions, shared by every mesh:

- local space is y-up; counter-clockwise triangles face outwards (the lecture's rule);
- a built-in mesh carries analytic unit normals (``normals="given"``);
- a face normal is normalize(cross(v2 - v1, v3 - v1)); a degenerate triangle (one whose height
  over its longest edge is below ``DEGENERATE_FLATNESS``, i.e. collinear up to rounding) has the
  zero normal and contributes to no vertex normal;
- no function returns NaN: where a normal is undefined (a vertex whose face normals cancel, or
  no triangle uses) the documented fallback is the normal of its largest adjacent face, else
  ``FALLBACK_NORMAL`` (0, 0, 1).

Normal matrices (section 5): the inverse transpose of the upper-left 3x3 is what the lecture
derives; the cofactor matrix det(M) M^-T gives the same direction without a division and stays
finite when M is singular; :func:`normal_matrix` is the cofactor with the sign fixed and a
float32-friendly scale, which is what the renderers upload.
"""

from __future__ import annotations

import functools
import inspect
import itertools
import math
from pathlib import Path
from typing import Any, Callable, NamedTuple

import numpy as np

from . import checks
from .errors import SceneError
from .mesh import Mesh
from .scene import NORMAL_SOURCES, BuiltinMesh, MeshFile, SceneObject
from .teapot_data import PATCH_PARTS, PATCHES, POINTS

__all__ = [
    "BUILTIN_MESHES",
    "DEGENERATE_FLATNESS",
    "FALLBACK_NORMAL",
    "WEIGHTINGS",
    "build_builtin",
    "cofactor",
    "cube",
    "face_areas",
    "face_normals",
    "flat_shaded",
    "icosphere",
    "inverse_transpose",
    "is_mirrored",
    "normal_matrix",
    "plane",
    "resolve_mesh",
    "teapot",
    "torus",
    "uv_sphere",
    "vertex_normals",
]

FALLBACK_NORMAL = np.array([0.0, 0.0, 1.0])
"""The normal of a vertex no non-degenerate triangle uses (and of a degenerate face in
:func:`flat_shaded`): +z, towards an unrotated camera, so it is at least visible."""

DEGENERATE_FLATNESS = 1e-12
"""A triangle whose doubled area is at most this times its longest edge squared (its height is
below 1e-12 of its longest edge) is degenerate: collinear up to float64 rounding, so its
cross product is noise and its normal is the zero vector."""

CANCELLED = 1e-9
"""A vertex normal sum shorter than this share of the weights that made it has cancelled."""

SINGULAR_DET = 1e-12
"""inverse_transpose refuses a 3x3 whose determinant, with the matrix scaled so its largest
entry is 1, is at most this: its inverse would be mostly rounding error."""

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
    return Mesh(positions, indices, np.repeat(n_face, 3, axis=0), mesh.name)


# --- Normal matrices --------------------------------------------------------------------------


def _upper_3x3(m: Any) -> np.ndarray:
    """The upper-left 3x3 of a 3x3 or 4x4 matrix (rows, column vectors: p' = M p), as float64."""
    a = np.asarray(m, dtype=np.float64)
    if a.shape not in ((3, 3), (4, 4)):
        raise SceneError("model", f"shape {a.shape} is not 3x3 or 4x4")
    if not np.isfinite(a).all():
        raise SceneError("model", "holds NaN or Inf")
    return a[:3, :3]


def _unit_scaled(m3: np.ndarray) -> np.ndarray:
    """m3 divided by its largest absolute entry (zero stays zero): same directions, and the
    products below can neither overflow nor underflow at any scene scale."""
    biggest = np.abs(m3).max()
    return m3 / biggest if biggest > 0.0 else m3


def _cofactor_of(m3: np.ndarray) -> np.ndarray:
    """Columns b x c, c x a, a x b for columns a, b, c: equals det(M) M^-T, with no division."""
    a, b, c = m3[:, 0], m3[:, 1], m3[:, 2]
    return np.column_stack([np.cross(b, c), np.cross(c, a), np.cross(a, b)])


def _determinant(m3: np.ndarray) -> float:
    """det(M) = a . (b x c), the same products the cofactor uses, so their signs agree."""
    return float(np.dot(m3[:, 0], np.cross(m3[:, 1], m3[:, 2])))


def inverse_transpose(m: Any) -> np.ndarray:
    """inv(M3)^T of the upper-left 3x3: the lecture's normal matrix (n^T M^-1 M v = 0).

    Raises SceneError("model", ...) when M3 is singular (relative determinant <= SINGULAR_DET)."""
    m3 = _upper_3x3(m)
    relative_det = _determinant(_unit_scaled(m3))
    if abs(relative_det) <= SINGULAR_DET:
        raise SceneError(
            "model",
            f"the upper-left 3x3 is singular (determinant {relative_det:.3g} relative to its scale); "
            "it has no inverse transpose, use cofactor() or normal_matrix()",
        )
    return np.linalg.inv(m3).T


def cofactor(m: Any) -> np.ndarray:
    """The cofactor matrix of the upper-left 3x3, det(M) M^-T, from cross products of its
    columns: no division, finite even when M is singular (SPEC.md section 5)."""
    return _cofactor_of(_upper_3x3(m))


def normal_matrix(m: Any) -> np.ndarray:
    """The matrix renderers transform normals with: cofactor(M) * sign(det M), scaled so its
    Frobenius norm is sqrt(3).

    Why each part: the cofactor needs no inverse, so a singular M (a scale of 0 on one axis)
    still gives finite normals. The sign makes a mirrored M (det < 0) point normals the same way
    as the inverse transpose does; det == 0 counts as positive. The cofactor's entries grow as
    the square of the model scale (1e-8 at scale 1e-4, 1e8 at 1e4, and worse once multiplied
    with the view), which float32 turns into underflow or overflow; only the direction matters,
    since shaders renormalise, so the result is rescaled. The norm sqrt(3) (every entry within
    [-sqrt(3), sqrt(3)], the largest at least 1/sqrt(3)) is chosen so that a rotation times
    any uniform scale gives back exactly that rotation. A matrix of rank 1 or 0 gives zeros."""
    m3 = _unit_scaled(_upper_3x3(m))
    cof = _unit_scaled(_cofactor_of(m3))  # first to the largest entry: a norm of 1e-200 entries underflows
    if _determinant(m3) < 0.0:
        cof = -cof
    norm = np.linalg.norm(cof)
    return cof * (math.sqrt(3.0) / norm) if norm > 0.0 else cof


def is_mirrored(m: Any) -> bool:
    """det of the upper-left 3x3 < 0: the matrix turns counter-clockwise triangles clockwise,
    so a renderer flips its front-face winding for the object."""
    return _determinant(_unit_scaled(_upper_3x3(m))) < 0.0


# --- Built-in meshes: registry and parameter checks -------------------------------------------

_INTEGER_PARAMS = {
    # name: (minimum, maximum); the maxima (5M to 33M triangles) keep a typo from allocating gigabytes
    "segments": (3, 4096),
    "rings": (2, 4096),
    "sides": (3, 4096),
    "divisions": (1, 4096),
    "subdivisions": (0, 9),
    "tessellation": (1, 512),
}
_POSITIVE_PARAMS = {"radius", "size", "major_radius", "minor_radius"}

BUILTIN_MESHES: dict[str, tuple[Callable[..., Mesh], str]] = {}
"""name -> (function, description) of every built-in mesh, in the order they are defined."""


def _integer_param(field: str, value: Any, minimum: int, maximum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise SceneError(field, f"{value!r} is not an integer")
    if isinstance(value, (float, np.floating)) and not float(value).is_integer():
        raise SceneError(field, f"{checks._fmt(float(value))} is not an integer")
    number = int(value)
    if number < minimum:
        raise SceneError(field, f"{number} must be >= {minimum}")
    if number > maximum:
        raise SceneError(field, f"{number} must be <= {maximum} (a cap against accidental huge meshes)")
    return number


def _checked_params(name: str, arguments: dict[str, Any]) -> dict[str, Any]:
    """Each argument of a mesh function, checked by its name's rule."""
    clean = {}
    for key, value in arguments.items():
        field = f"params.{key}"
        if key in _INTEGER_PARAMS:
            clean[key] = _integer_param(field, value, *_INTEGER_PARAMS[key])
        elif key in _POSITIVE_PARAMS:
            clean[key] = checks.positive(field, value)
        else:  # a programming error: a mesh function with a parameter no rule covers
            raise AssertionError(f"{name}: no rule for parameter {key}")
    return clean


def _builtin(description: str):
    """Register a mesh function in BUILTIN_MESHES and check its arguments on every call."""

    def register(build: Callable[..., Mesh]) -> Callable[..., Mesh]:
        signature = inspect.signature(build)

        @functools.wraps(build)
        def checked(*args: Any, **kwargs: Any) -> Mesh:
            bound = signature.bind(*args, **kwargs)
            bound.apply_defaults()
            return build(**_checked_params(build.__name__, bound.arguments))

        BUILTIN_MESHES[build.__name__] = (checked, description)
        return checked

    return register


def _parameter_names(name: str) -> tuple[str, ...]:
    return tuple(sorted(inspect.signature(BUILTIN_MESHES[name][0]).parameters))


@functools.lru_cache(maxsize=16)
def build_builtin(spec: BuiltinMesh) -> Mesh:
    """The mesh a BuiltinMesh names, built once per distinct spec (the arrays are read-only, so
    sharing is safe). Errors name the field within the spec: ``name`` or ``params.<key>``."""
    if spec.name not in BUILTIN_MESHES:
        raise SceneError("name", f"{spec.name!r} is not a built-in mesh; known: {', '.join(sorted(BUILTIN_MESHES))}")
    known = _parameter_names(spec.name)
    for key, _ in spec.params:
        if key not in known:
            raise SceneError(f"params.{key}", f"unknown parameter of {spec.name}; known: {', '.join(known)}")
    build, _ = BUILTIN_MESHES[spec.name]
    return build(**dict(spec.params))


def _grid_quads(rows: int, columns: int, wrap_columns: bool = False, wrap_rows: bool = False) -> np.ndarray:
    """Two triangles per cell of a rows x columns vertex grid (vertex index r * columns + c).

    Cell corners a = (r, c), b = (r + 1, c), c = (r + 1, c + 1), d = (r, c + 1) become (a, b, c)
    and (a, c, d): counter-clockwise when looking against cross(dP/dr, dP/dc)."""
    r = np.arange(rows if wrap_rows else rows - 1)
    c = np.arange(columns if wrap_columns else columns - 1)
    r, c = np.meshgrid(r, c, indexing="ij")
    r1, c1 = (r + 1) % rows, (c + 1) % columns
    a, b, cc, d = r * columns + c, r1 * columns + c, r1 * columns + c1, r * columns + c1
    tris = np.stack([np.stack([a, b, cc], -1), np.stack([a, cc, d], -1)], axis=2)
    return tris.reshape(-1, 3)


# --- Built-in meshes --------------------------------------------------------------------------


@_builtin("latitude-longitude sphere with its poles on +-y; 2 * segments * (rings - 1) triangles")
def uv_sphere(radius: float = 1.0, segments: int = 32, rings: int = 16) -> Mesh:
    """A sphere of ``rings`` bands between the poles and ``segments`` around the y axis.

    Each pole is one vertex with the fan of cap triangles around it, so no triangle is
    degenerate and no normal is NaN; the seam is shared too (no UVs are needed), so the mesh is
    closed. Vertex normals are the exact directions p_local / radius."""
    theta = np.pi * np.arange(1, rings) / rings  # polar angle of each inner ring, from +y
    phi = 2.0 * np.pi * np.arange(segments) / segments
    sin_t, cos_t = np.sin(theta)[:, None], np.cos(theta)[:, None]
    y = np.broadcast_to(cos_t, (rings - 1, segments))
    rings_local = np.stack([sin_t * np.sin(phi), y, sin_t * np.cos(phi)], axis=-1).reshape(-1, 3)
    n_local = np.vstack([[0.0, 1.0, 0.0], rings_local, [0.0, -1.0, 0.0]])
    south = len(n_local) - 1
    j = np.arange(segments)
    j1 = (j + 1) % segments
    first, last = 1, 1 + (rings - 2) * segments
    north_cap = np.stack([np.zeros_like(j), first + j, first + j1], -1)
    bands = 1 + _grid_quads(rings - 1, segments, wrap_columns=True)
    south_cap = np.stack([np.full_like(j, south), last + j1, last + j], -1)
    indices = np.vstack([north_cap, bands, south_cap])
    return Mesh(radius * n_local, indices, n_local, "uv_sphere")


def _icosahedron() -> tuple[np.ndarray, np.ndarray]:
    """The 12 unit vertices and 20 outward faces of a regular icosahedron.

    The vertices are the cyclic permutations of (0, +-1, +-golden); the faces are the 20
    triples of mutually adjacent vertices (edge length 2), each turned to face outwards."""
    g = (1.0 + math.sqrt(5.0)) / 2.0
    seeds = [(0.0, s1, s2 * g) for s1 in (-1.0, 1.0) for s2 in (-1.0, 1.0)]
    points = np.array([p[k:] + p[:k] for k in range(3) for p in seeds])
    adjacent = np.isclose(np.linalg.norm(points[:, None] - points[None], axis=-1), 2.0)
    triples = itertools.combinations(range(12), 3)
    faces = np.array([(i, j, k) for i, j, k in triples if adjacent[i, j] and adjacent[j, k] and adjacent[i, k]])
    corners = points[faces]
    n_face = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    inward = np.einsum("ij,ij->i", n_face, corners.sum(axis=1)) < 0
    faces[inward] = faces[inward][:, ::-1]
    return points / np.linalg.norm(points, axis=1, keepdims=True), faces


def _subdivide_on_sphere(n_local: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split each triangle into four at its edge midpoints, pushed out onto the unit sphere.

    Each edge is keyed by its sorted vertex pair so the triangles on both sides share one
    midpoint vertex; the four children keep their parent's winding."""
    count = len(n_local)
    ends = np.stack([faces, np.roll(faces, -1, axis=1)], axis=-1)  # edges (v0 v1), (v1 v2), (v2 v0)
    key = ends.min(-1).astype(np.int64) * count + ends.max(-1)
    unique_keys, inverse = np.unique(key.ravel(), return_inverse=True)
    midpoints = n_local[unique_keys // count] + n_local[unique_keys % count]
    midpoints /= np.linalg.norm(midpoints, axis=1, keepdims=True)
    a, b, c = faces.T
    ab, bc, ca = (count + inverse.reshape(-1, 3)).T
    children = [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]  # three corners, one middle
    faces = np.stack([np.stack(child, axis=-1) for child in children], axis=1)
    return np.vstack([n_local, midpoints]), faces.reshape(-1, 3)


@_builtin("subdivided icosahedron, evenly sized triangles; 20 * 4^subdivisions triangles")
def icosphere(radius: float = 1.0, subdivisions: int = 2) -> Mesh:
    """An icosahedron whose triangles are split in four ``subdivisions`` times, every new vertex
    projected onto the sphere. Vertex normals are the exact directions p_local / radius."""
    n_local, faces = _icosahedron()
    for _ in range(subdivisions):
        n_local, faces = _subdivide_on_sphere(n_local, faces)
    return Mesh(radius * n_local, faces, n_local, "icosphere")


# Each cube face as (normal, u, v) with cross(u, v) = normal, so corners listed -u-v, +u-v, +u+v,
# -u+v run counter-clockwise seen from outside.
_CUBE_FACES = (
    ((1, 0, 0), (0, 1, 0), (0, 0, 1)),
    ((-1, 0, 0), (0, 0, 1), (0, 1, 0)),
    ((0, 1, 0), (0, 0, 1), (1, 0, 0)),
    ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
    ((0, 0, 1), (1, 0, 0), (0, 1, 0)),
    ((0, 0, -1), (0, 1, 0), (1, 0, 0)),
)


@_builtin("axis-aligned cube centred on the origin, 24 vertices so every face is flat; 12 triangles")
def cube(size: float = 2.0) -> Mesh:
    """A cube of edge ``size``; each face has its own four vertices carrying the face normal."""
    frames = np.array(_CUBE_FACES, dtype=np.float64)  # (6, 3 vectors, 3)
    n_face, u, v = frames[:, 0:1], frames[:, 1:2], frames[:, 2:3]
    su = np.array([-1.0, 1.0, 1.0, -1.0])[None, :, None]
    sv = np.array([-1.0, -1.0, 1.0, 1.0])[None, :, None]
    positions = 0.5 * size * (n_face + su * u + sv * v)
    normals = np.broadcast_to(n_face, positions.shape)
    quads = 4 * np.arange(6)[:, None, None] + np.array([[0, 1, 2], [0, 2, 3]])
    return Mesh(positions.reshape(-1, 3), quads.reshape(-1, 3), normals.reshape(-1, 3), "cube")


@_builtin("ring around the y axis (lying in the xz plane); 2 * segments * sides triangles")
def torus(major_radius: float = 1.0, minor_radius: float = 0.4, segments: int = 48, sides: int = 24) -> Mesh:
    """A torus whose tube (radius ``minor_radius``) circles the y axis at ``major_radius``:
    ``segments`` steps around the axis, ``sides`` around the tube. The tube must be thinner than
    the ring (minor < major): a thicker one passes through the axis and the surface crosses itself."""
    if minor_radius >= major_radius:
        rule = f"{checks._fmt(minor_radius)} must be less than major_radius ({checks._fmt(major_radius)})"
        raise SceneError("params.minor_radius", rule)
    phi = 2.0 * np.pi * np.arange(segments) / segments  # around the y axis
    psi = 2.0 * np.pi * np.arange(sides) / sides  # around the tube
    radial = np.stack([np.sin(phi), np.zeros_like(phi), np.cos(phi)], -1)[:, None, :]
    y_axis = np.array([0.0, 1.0, 0.0])
    n_local = np.cos(psi)[None, :, None] * radial + np.sin(psi)[None, :, None] * y_axis
    p_local = major_radius * radial + minor_radius * n_local
    indices = _grid_quads(segments, sides, wrap_columns=True, wrap_rows=True)
    return Mesh(p_local.reshape(-1, 3), indices, n_local.reshape(-1, 3), "torus")


@_builtin("square in the xy plane facing +z; 2 * divisions^2 triangles")
def plane(size: float = 2.0, divisions: int = 1) -> Mesh:
    """A ``size`` x ``size`` square centred on the origin, split into divisions^2 cells; normal +z."""
    ticks = np.linspace(-0.5 * size, 0.5 * size, divisions + 1)
    y, x = np.meshgrid(ticks, ticks, indexing="ij")  # row = y, column = x
    positions = np.stack([x, y, np.zeros_like(x)], -1).reshape(-1, 3)
    normals = np.broadcast_to(FALLBACK_NORMAL, positions.shape)
    # grid rows run along +y and columns along +x: cross(d/drow, d/dcol) = y x x = -z, so flip
    indices = _grid_quads(divisions + 1, divisions + 1)[:, ::-1]
    return Mesh(positions, indices, normals, "plane")


# --- The Utah teapot --------------------------------------------------------------------------

# Parts that meet along shared patch edges are welded into one surface; the handle and the
# spout only touch the body at single points (or pass into it), and are kept apart so that a
# body vertex is not bent towards the handle's normal.
_TEAPOT_SURFACES = {"rim": 0, "body": 0, "bottom": 0, "lid": 1, "handle": 2, "spout": 3}

# z-up data -> y-up: (x, y, z) -> (x, z, -y), a rotation of -90 degrees about x (det +1).
_Y_UP_FROM_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def _bernstein(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Cubic Bernstein weights and their derivatives at t = k / n, k = 0..n, each (n + 1, 4).

    Written in t and s = (n - k) / n with products that commute exactly, so row n - k is row k
    reversed bit for bit: a patch edge evaluated from either neighbour gives the same point."""
    k = np.arange(n + 1)
    t, s = k / n, (n - k) / n
    st = s * t
    weights = np.stack([s * s * s, 3.0 * st * s, 3.0 * st * t, t * t * t], axis=1)
    slopes = np.stack([-3.0 * s * s, 3.0 * s * s - 6.0 * st, 6.0 * st - 3.0 * t * t, 3.0 * t * t], axis=1)
    return weights, slopes


def _blend(weights: np.ndarray, points: np.ndarray) -> np.ndarray:
    """sum_k weights[:, k] * points[..., k, :] for (T, 4) weights and (..., 4, 3) points -> (..., T, 3).

    Summed as (0 + 3) + (1 + 2), which is symmetric under reversal, for the same bits from
    either direction (see _bernstein)."""
    terms = weights[:, :, None] * points[..., None, :, :]  # (..., T, 4, 3)
    return (terms[..., 0, :] + terms[..., 3, :]) + (terms[..., 1, :] + terms[..., 2, :])


def _surface(control: np.ndarray, weights_u: np.ndarray, weights_v: np.ndarray) -> np.ndarray:
    """Evaluate (P, 4, 4, 3) bicubic patches on a (T, T) grid: v first, then u -> (P, T, T, 3)."""
    along_v = _blend(weights_v, control)  # (P, 4 rows, T, 3)
    return np.swapaxes(_blend(weights_u, np.swapaxes(along_v, 1, 2)), 1, 2)


def _snap_collapsed_edges(p_patch: np.ndarray, control: np.ndarray) -> None:
    """A patch edge whose four control points coincide (the lid knob top, the bottom centre) is
    one point; set it exactly, so that welding by equality merges it into one vertex."""
    views = (  # (control points of the edge, the grid points on it), for u = 0, u = 1, v = 0, v = 1
        (control[:, 0], p_patch[:, 0]),
        (control[:, -1], p_patch[:, -1]),
        (control[:, :, 0], p_patch[:, :, 0]),
        (control[:, :, -1], p_patch[:, :, -1]),
    )
    for edge_control, edge_grid in views:
        collapsed = (edge_control == edge_control[:, :1]).all(axis=(1, 2))
        edge_grid[collapsed] = edge_control[collapsed, :1]


def _patch_normals(p_u: np.ndarray, p_v: np.ndarray, p_uv: np.ndarray) -> np.ndarray:
    """Outward unit normals cross(dP/dv, dP/du) on the patch grid (that order faces outwards
    for Newell's data), with the limit where a derivative vanishes.

    On an edge collapsed to a point one derivative is zero, e.g. dP/dv = 0 at u = 0. Near it
    dP/dv ~ (u - u0) d2P/dudv, so the normal tends to sign(u - u0) cross(d2P/dudv, dP/du):
    the exact limit, straight up at the knob top and down at the bottom centre. What is still zero after that
    stays zero here and is filled from the mesh's faces after welding."""
    n_patch = np.cross(p_v, p_u)
    len_u, len_v = np.linalg.norm(p_u, axis=-1), np.linalg.norm(p_v, axis=-1)
    degenerate = np.linalg.norm(n_patch, axis=-1) <= 1e-12 * np.maximum(len_u, len_v) ** 2
    if degenerate.any():
        t = np.linspace(0.0, 1.0, p_u.shape[1])
        towards_inside_u = np.where(t < 0.5, 1.0, -1.0)[None, :, None, None]  # sign(u - u0)
        towards_inside_v = np.where(t < 0.5, 1.0, -1.0)[None, None, :, None]
        limit_v_vanished = towards_inside_u * np.cross(p_uv, p_u)
        limit_u_vanished = towards_inside_v * np.cross(p_v, p_uv)
        limit = np.where((len_v <= len_u)[..., None], limit_v_vanished, limit_u_vanished)
        n_patch = np.where(degenerate[..., None], limit, n_patch)
    length = np.linalg.norm(n_patch, axis=-1, keepdims=True)
    return np.where(length > 0.0, n_patch / np.where(length > 0.0, length, 1.0), 0.0)


def _teapot_patches(tessellation: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every patch evaluated on a (t + 1) x (t + 1) grid in the data's z-up frame:
    points and unit normals (32, t + 1, t + 1, 3), and the (32, 4, 4, 3) control points."""
    control = np.array(POINTS)[np.array(PATCHES) - 1].reshape(-1, 4, 4, 3)
    weights, slopes = _bernstein(tessellation)
    p_patch = _surface(control, weights, weights)
    _snap_collapsed_edges(p_patch, control)
    p_u = _surface(control, slopes, weights)  # dP/du
    p_v = _surface(control, weights, slopes)  # dP/dv
    p_uv = _surface(control, slopes, slopes)  # d2P/dudv
    return p_patch, _patch_normals(p_u, p_v, p_uv), control


def _weld(keys: np.ndarray, n_corner: np.ndarray, tris: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Merge rows of ``keys`` that are exactly equal: returns the index of one original row per
    merged vertex, the normalised sum of the merged normals, and the triangles re-indexed with
    those that collapsed (a repeated vertex) dropped."""
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.ravel()
    sums = np.stack([np.bincount(inverse, n_corner[:, k], minlength=len(first)) for k in range(3)], axis=1)
    length = np.linalg.norm(sums, axis=1, keepdims=True)
    normals = np.where(length > 0.0, sums / np.where(length > 0.0, length, 1.0), 0.0)
    welded = inverse[tris]
    keep = (welded[:, 0] != welded[:, 1]) & (welded[:, 1] != welded[:, 2]) & (welded[:, 0] != welded[:, 2])
    return first, normals, welded[keep]


@_builtin("Utah teapot from Newell's 32 Bezier patches, y-up, spout towards +x; 64 t^2 - 8 t triangles")
def teapot(tessellation: int = 8) -> Mesh:
    """The Utah teapot: each of Newell's 32 bicubic patches split into tessellation^2 quads.

    - Normals are the analytic ones, cross(dP/dv, dP/du) normalised, with the exact limit at the
      collapsed patch corners (knob top, bottom centre: straight up and down); anything still
      undefined takes the area-weighted normal of the welded mesh.
    - Welded: patches of one part (body with rim and bottom; lid; handle; spout) share their
      seam vertices, which are computed to the same bits from both sides, and the normals met
      there are averaged (the seams are tangent-continuous, so they agree). The triangles that
      collapse at the knob and bottom centre are dropped: 64 t^2 - 8 t triangles in all. The
      rim, the lid's edge and the spout and handle ends stay open, as in the data.
    - Placement: the centre of the control points' bounding box, (0.2625, 0, 1.575) in the
      data, moves to the origin, and its longest side (6.525, handle to spout tip) is scaled to
      2, so the teapot fits in [-1, 1]^3 like the unit sphere. The z-up data is turned y-up by
      (x, y, z) -> (x, z, -y): the lid is at +y, the spout points towards +x."""
    p_patch, n_patch, control = _teapot_patches(tessellation)
    side = tessellation + 1
    count = len(p_patch)
    tris = (side * side * np.arange(count))[:, None, None] + _grid_quads(side, side)[None]
    # _grid_quads winds against cross(dP/du, dP/dv); the outward normal is the opposite cross
    tris = tris.reshape(-1, 3)[:, ::-1]
    surface = np.repeat([_TEAPOT_SURFACES[part] for part in PATCH_PARTS], side * side).astype(np.float64)
    p_flat = p_patch.reshape(-1, 3) + 0.0  # + 0.0 turns -0.0 into 0.0 so equal points weld
    first, n_data, indices = _weld(np.column_stack([surface, p_flat]), n_patch.reshape(-1, 3), tris)
    points = control.reshape(-1, 3)
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    scale = 2.0 / (points.max(axis=0) - points.min(axis=0)).max()
    p_local = (scale * (p_flat[first] - centre)) @ _Y_UP_FROM_Z_UP.T
    n_local = n_data @ _Y_UP_FROM_Z_UP.T
    missing = ~n_local.any(axis=1)
    if missing.any():
        n_local[missing] = vertex_normals(p_local, indices, "area")[missing]
    return Mesh(p_local, indices, n_local, "teapot")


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
    indices = np.vstack([i + offset for (_, i, _), offset in zip(parts, offsets)])
    has_normals = all(n is not None for _, _, n in parts)
    normals = np.vstack([n for _, _, n in parts]) if has_normals else None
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


def _with_normals(mesh: Mesh, source: str, gpu=None) -> Mesh:
    """Apply a SceneObject.normals choice (see scene.SceneObject) to a mesh; with a ``gpu``,
    averaged vertex normals are computed there (gpu_normals) instead of in numpy."""
    if source == "given" and (mesh.normals is not None or gpu is None):
        return _given_normals(mesh)
    if source == "face":
        return flat_shaded(mesh)
    weighting = "uniform" if source == "given" else source  # a mesh without normals: the lecture's
    if gpu is not None:
        from .gpu_normals import with_gpu_normals  # imported here: geometry stays free of the GPU

        return with_gpu_normals(mesh, weighting, gpu=gpu)
    return mesh.with_normals(vertex_normals(mesh.positions, mesh.indices, weighting))


@functools.lru_cache(maxsize=16)
def _builtin_with_normals(spec: BuiltinMesh, source: str, gpu=None) -> Mesh:
    return _with_normals(build_builtin(spec), source, gpu)


def resolve_mesh(obj: SceneObject, base_dir: str | Path | None = None, *, normals_gpu=None) -> Mesh:
    """The mesh a SceneObject draws, with the normals its ``normals`` field asks for.

    A BuiltinMesh is built (and cached with its normals), a MeshFile is read (a relative path
    against ``base_dir``, else the working directory), a Mesh is taken as is. Errors are
    SceneErrors under ``mesh`` (``mesh.params.segmnts``, ``mesh.path``). ``normals_gpu`` (a
    device.Gpu) computes averaged vertex normals on that GPU, for a mesh that came without
    normals or an object that asks for ``uniform``, ``area`` or ``angle``."""
    checks.choice("normals", obj.normals, NORMAL_SOURCES)
    source = obj.mesh
    try:
        if isinstance(source, BuiltinMesh):
            return _builtin_with_normals(source, obj.normals, normals_gpu)
        mesh = _load_mesh_file(source, base_dir) if isinstance(source, MeshFile) else source
    except SceneError as error:
        raise error.under("mesh") from None
    return _with_normals(mesh, obj.normals, normals_gpu)
