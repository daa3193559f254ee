"""Newell's teapot: 32 bicubic Bezier patches tessellated, seams welded, analytic normals."""

from __future__ import annotations

import numpy as np

from .builtin import grid_quads, register_builtin
from .mesh import Mesh
from .normals import vertex_normals
from .teapot_data import PATCH_PARTS, PATCHES, POINTS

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


@register_builtin("Utah teapot from Newell's 32 Bezier patches, y-up, spout towards +x; 64 t^2 - 8 t triangles")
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
    tris = (side * side * np.arange(count))[:, None, None] + grid_quads(side, side)[None]
    # grid_quads winds against cross(dP/du, dP/dv); the outward normal is the opposite cross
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
