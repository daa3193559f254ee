"""The built-in meshes (sphere, coloured sphere, icosphere, cube, torus, plane; the teapot registers itself from
:mod:`.newell_teapot`), their registry and the checks of their parameters.

Local space is y-up; counter-clockwise triangles face outwards (the lecture's rule); a built-in
mesh carries analytic unit normals.
"""

from __future__ import annotations

import functools
import inspect
import itertools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from .. import checks
from ..errors import SceneError
from .mesh import Mesh
from .normals import FALLBACK_NORMAL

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
        raise SceneError(field, f"{checks.format_number(float(value))} is not an integer")
    number = int(value)
    if number < minimum:
        raise SceneError(field, f"{number} must be >= {minimum}")
    if number > maximum:
        raise SceneError(field, f"{number} must be <= {maximum} (a cap against accidental huge meshes)")
    return number


def _checked_params(name: str, arguments: dict[str, Any]) -> dict[str, Any]:
    """Each argument of a mesh function, checked by its name's rule."""
    clean: dict[str, int | float] = {}
    for key, value in arguments.items():
        field = f"params.{key}"
        if key in _INTEGER_PARAMS:
            clean[key] = _integer_param(field, value, *_INTEGER_PARAMS[key])
        elif key in _POSITIVE_PARAMS:
            clean[key] = checks.positive(field, value)
        else:  # a programming error: a mesh function with a parameter no rule covers
            raise AssertionError(f"{name}: no rule for parameter {key}")
    return clean


def register_builtin(description: str):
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
def build_builtin(name: str, params: tuple[tuple[str, Any], ...] = ()) -> Mesh:
    """The built-in mesh ``name`` with ``params`` ((key, value) pairs, as a scene's BuiltinMesh
    holds them), built once per distinct call (the arrays are read-only, so sharing is safe).
    Errors name the field: ``name`` or ``params.<key>``."""
    if name not in BUILTIN_MESHES:
        raise SceneError("name", f"{name!r} is not a built-in mesh; known: {', '.join(sorted(BUILTIN_MESHES))}")
    known = _parameter_names(name)
    for key, _ in params:
        if key not in known:
            raise SceneError(f"params.{key}", f"unknown parameter of {name}; known: {', '.join(known)}")
    build, _ = BUILTIN_MESHES[name]
    return build(**dict(params))


def grid_quads(rows: int, columns: int, wrap_columns: bool = False, wrap_rows: bool = False) -> np.ndarray:
    """Two triangles per cell of a rows x columns vertex grid (vertex index r * columns + c).

    Cell corners a = (r, c), b = (r + 1, c), c = (r + 1, c + 1), d = (r, c + 1) become (a, b, c)
    and (a, c, d): counter-clockwise when looking against cross(dP/dr, dP/dc)."""
    cell_rows = np.arange(rows if wrap_rows else rows - 1)
    cell_columns = np.arange(columns if wrap_columns else columns - 1)
    r, c = np.meshgrid(cell_rows, cell_columns, indexing="ij")
    r1, c1 = (r + 1) % rows, (c + 1) % columns
    a, b, cc, d = r * columns + c, r1 * columns + c, r1 * columns + c1, r * columns + c1
    tris = np.stack([np.stack([a, b, cc], -1), np.stack([a, cc, d], -1)], axis=2)
    return tris.reshape(-1, 3)


# --- Built-in meshes --------------------------------------------------------------------------


@register_builtin("latitude-longitude sphere with its poles on +-y; 2 * segments * (rings - 1) triangles")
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
    bands = 1 + grid_quads(rings - 1, segments, wrap_columns=True)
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


@register_builtin(
    "uv_sphere with a colour per vertex, 0.5 + 0.5 n (red towards +x, green +y, blue +z), for color_material"
)
def colour_sphere(radius: float = 1.0, segments: int = 32, rings: int = 16) -> Mesh:
    """:func:`uv_sphere` with vertex colours that turn smoothly with the normal, so a colour
    material shows every hue and its interpolation across a triangle can be judged."""
    sphere = uv_sphere(radius, segments, rings)
    assert sphere.normals is not None, "a built-in sphere has analytic normals"
    return Mesh(sphere.positions, sphere.indices, sphere.normals, "colour_sphere", 0.5 + 0.5 * sphere.normals)


@register_builtin("subdivided icosahedron, evenly sized triangles; 20 * 4^subdivisions triangles")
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


@register_builtin("axis-aligned cube centred on the origin, 24 vertices so every face is flat; 12 triangles")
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


@register_builtin("ring around the y axis (lying in the xz plane); 2 * segments * sides triangles")
def torus(major_radius: float = 1.0, minor_radius: float = 0.4, segments: int = 48, sides: int = 24) -> Mesh:
    """A torus whose tube (radius ``minor_radius``) circles the y axis at ``major_radius``:
    ``segments`` steps around the axis, ``sides`` around the tube. The tube must be thinner than
    the ring (minor < major): a thicker one passes through the axis and the surface crosses itself."""
    if minor_radius >= major_radius:
        minor, major = checks.format_number(minor_radius), checks.format_number(major_radius)
        rule = f"{minor} must be less than major_radius ({major})"
        raise SceneError("params.minor_radius", rule)
    phi = 2.0 * np.pi * np.arange(segments) / segments  # around the y axis
    psi = 2.0 * np.pi * np.arange(sides) / sides  # around the tube
    radial = np.stack([np.sin(phi), np.zeros_like(phi), np.cos(phi)], -1)[:, None, :]
    y_axis = np.array([0.0, 1.0, 0.0])
    n_local = np.cos(psi)[None, :, None] * radial + np.sin(psi)[None, :, None] * y_axis
    p_local = major_radius * radial + minor_radius * n_local
    indices = grid_quads(segments, sides, wrap_columns=True, wrap_rows=True)
    return Mesh(p_local.reshape(-1, 3), indices, n_local.reshape(-1, 3), "torus")


@register_builtin("square in the xy plane facing +z; 2 * divisions^2 triangles")
def plane(size: float = 2.0, divisions: int = 1) -> Mesh:
    """A ``size`` x ``size`` square centred on the origin, split into divisions^2 cells; normal +z."""
    ticks = np.linspace(-0.5 * size, 0.5 * size, divisions + 1)
    y, x = np.meshgrid(ticks, ticks, indexing="ij")  # row = y, column = x
    positions = np.stack([x, y, np.zeros_like(x)], -1).reshape(-1, 3)
    normals = np.broadcast_to(FALLBACK_NORMAL, positions.shape)
    # grid rows run along +y and columns along +x: cross(d/drow, d/dcol) = y x x = -z, so flip
    indices = grid_quads(divisions + 1, divisions + 1)[:, ::-1]
    return Mesh(positions, indices, normals, "plane")
