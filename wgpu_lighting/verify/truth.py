"""Truth that does not depend on tessellation: the exact surface under each pixel, lit by the reference.

The benchmark judges every rendering against an image that no mesh made. For a sphere or a
torus the surface is known in closed form, so each pixel's ray is cast in float64 and its
exact view-space position and normal are lit by :func:`wgpu_lighting.shading.reference.shade`. What is
left in the error of a rendering is then what its choices cost: the tessellation, the
evaluation frequency, float32, the 8-bit target.

Rays go through the same camera matrices as the renderer: the pixel centre (column + 0.5,
row + 0.5), top row first, is taken to normalised device coordinates (x right, y up), and the
inverse of :func:`~wgpu_lighting.shading.transforms.clip_from_view` with WebGPU's ``zero_to_one`` depth
maps it to view space on the near plane (NDC z = 0) and the far plane (z = 1). The ray starts
on the near plane and runs towards the far one: for a perspective camera that is the ray from
the eye, and what lies before the near plane is clipped, as the rasterizer clips it.

Intersections are solved in the object's local space (the model-view matrix moves the ray;
the ray parameter t is the same in both spaces for an affine matrix) and the normal is moved
back by the inverse transpose, as the renderers move vertex normals (docs/spec.md section 5).

- sphere (``uv_sphere``, ``icosphere``): |o + t d|^2 = r^2 in closed form, with the
  cancellation-free root q = -(b + sign(b) sqrt(b^2 - c)) (Numerical Recipes 5.6);
- torus (``torus``, the tube of radius r around the y axis at distance R): sphere tracing
  (Hart 1996) on the torus's exact distance field |(|p_xz| - R, p_y)| - r from the bounding
  sphere inwards, which never steps past the first root, then Newton on the quartic
  (|p|^2 + R^2 - r^2)^2 - 4 R^2 (x^2 + z^2) = 0 to polish t to float64 rounding.

The teapot has no closed form: its truth is the per-pixel reference on a very fine
tessellation (:func:`fine_mesh_truth`): the renderer's G-buffer of that mesh (view-space
position and interpolated normal per pixel) shaded by the reference in float64.

Edges: a pixel is shaded once at its centre, as the rasterizer shades it, except on an edge -
where the rays of :data:`MSAA4_SAMPLES` (the standard 4x pattern of Vulkan and D3D) do not all
meet the centre's surface: a silhouette against the background, or the torus's inner rim in
front of its far side. There the truth is the mean of the four samples' colours, the
anti-aliased ideal that a 4x MSAA resolve approximates and a single-sampled image misses.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .. import geometry
from ..scene.meshes import resolve_mesh
from ..scene.model import BuiltinMesh, Scene, SceneObject
from ..shading import reference
from ..shading.transforms import clip_from_view, model_matrix, view_from_world, view_lights
from . import gbuffer_reference

__all__ = (
    "ANALYTIC_MESHES",
    "CENTRE_SAMPLE",
    "MSAA4_SAMPLES",
    "Hits",
    "Shape",
    "Truth",
    "analytic_truth",
    "cast",
    "fine_mesh_truth",
    "is_analytic",
    "pixel_rays",
    "shape_of",
    "sphere_hits",
    "torus_hits",
    "torus_implicit",
    "torus_quartic",
)

CENTRE_SAMPLE: tuple[tuple[float, float], ...] = ((0.5, 0.5),)
"""One ray through the pixel centre: what a single-sampled rasterizer tests and shades."""

MSAA4_SAMPLES: tuple[tuple[float, float], ...] = ((0.375, 0.125), (0.875, 0.375), (0.125, 0.625), (0.625, 0.875))
"""The standard 4x sample positions in a pixel (Vulkan standardSampleLocations, D3D11), y down."""

ANALYTIC_MESHES = ("uv_sphere", "icosphere", "torus")
"""Built-in meshes whose limit surface this module casts exactly."""

TRACE_EPSILON = 1e-6
"""Sphere tracing stops this close to the surface (local units); Newton takes it from there."""

TRACE_STEPS = 24
"""Sphere-tracing steps before the rays still marching are solved as quartics instead."""

SURFACE_TOLERANCE = 1e-9
"""A polished hit lies within this distance of the torus (local units), or it is a miss."""

NEWTON_STEPS = 4


# --- rays -----------------------------------------------------------------------------------------


def pixel_rays(
    camera, size: Sequence[int], samples: Sequence[tuple[float, float]] = CENTRE_SAMPLE
) -> tuple[np.ndarray, np.ndarray]:
    """(origin, direction) in view space, each (S, H, W, 3) float64: one ray per sample position
    (x, y in [0, 1) within the pixel, y down) per pixel, top row first. Origins lie on the near
    plane, directions are unit and run towards the far plane."""
    width, height = (int(v) for v in size)
    view_from_clip = np.linalg.inv(clip_from_view(camera, width / height, "zero_to_one"))
    offsets = np.asarray(samples, dtype=np.float64).reshape(-1, 2)
    cols = np.arange(width, dtype=np.float64)[None, None, :] + offsets[:, 0, None, None]
    rows = np.arange(height, dtype=np.float64)[None, :, None] + offsets[:, 1, None, None]
    ndc_x = np.broadcast_to(2.0 * cols / width - 1.0, (len(offsets), height, width))
    ndc_y = np.broadcast_to(1.0 - 2.0 * rows / height, (len(offsets), height, width))

    def unproject(ndc_z: float) -> np.ndarray:
        clip = np.stack([ndc_x, ndc_y, np.full_like(ndc_x, ndc_z), np.ones_like(ndc_x)], axis=-1)
        p = clip @ view_from_clip.T
        return p[..., :3] / p[..., 3:4]

    near, far = unproject(0.0), unproject(1.0)
    direction = far - near
    return near, direction / np.linalg.norm(direction, axis=-1, keepdims=True)


# --- shapes ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Shape:
    """The exact surface a built-in mesh tessellates: ``kind`` ``sphere`` (``radius``) or
    ``torus`` (``major_radius``, ``minor_radius``), in the object's local space."""

    kind: str
    radius: float = 1.0
    major_radius: float = 1.0
    minor_radius: float = 0.4


def _defaults(function) -> dict[str, Any]:
    return {
        name: p.default
        for name, p in inspect.signature(function).parameters.items()
        if p.default is not inspect.Parameter.empty
    }


def is_analytic(obj: SceneObject) -> bool:
    return isinstance(obj.mesh, BuiltinMesh) and obj.mesh.name in ANALYTIC_MESHES


def shape_of(obj: SceneObject) -> Shape:
    """The analytic surface of a scene object drawn with a built-in sphere or torus mesh."""
    mesh = obj.mesh
    if not isinstance(mesh, BuiltinMesh) or not is_analytic(obj):
        name = mesh.name if isinstance(mesh, BuiltinMesh) else type(mesh).__name__
        raise ValueError(f"{name} has no analytic surface; analytic meshes are {ANALYTIC_MESHES}")
    if mesh.name == "torus":
        params = _defaults(geometry.torus) | dict(mesh.params)
        return Shape("torus", major_radius=float(params["major_radius"]), minor_radius=float(params["minor_radius"]))
    function = geometry.uv_sphere if mesh.name == "uv_sphere" else geometry.icosphere
    params = _defaults(function) | dict(mesh.params)
    return Shape("sphere", radius=float(params["radius"]))


# --- intersections in local space (unit directions) -------------------------------------------------


def sphere_hits(origin: np.ndarray, direction: np.ndarray, radius: float) -> np.ndarray:
    """The smallest t >= 0 with |o + t d| = radius for unit d, inf where the ray misses."""
    b = np.einsum("...i,...i->...", origin, direction)
    c = np.einsum("...i,...i->...", origin, origin) - radius * radius
    disc = b * b - c
    hit = disc >= 0.0
    root = np.sqrt(np.where(hit, disc, 0.0))
    q = -(b + np.where(b >= 0.0, root, -root))
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = q, np.where(q != 0.0, c / q, 0.0)
    near, far = np.minimum(t1, t2), np.maximum(t1, t2)
    t = np.where(near >= 0.0, near, far)  # an origin inside the sphere sees its far side
    return np.where(hit & (t >= 0.0), t, np.inf)


def torus_implicit(p: np.ndarray, major_radius: float, minor_radius: float) -> np.ndarray:
    """(|p|^2 + R^2 - r^2)^2 - 4 R^2 (x^2 + z^2): zero on the torus around the y axis."""
    big, small = major_radius, minor_radius
    s = np.einsum("...i,...i->...", p, p) + big * big - small * small
    return s * s - 4.0 * big * big * (p[..., 0] ** 2 + p[..., 2] ** 2)


def _torus_implicit_and_slope(o, d, t, big, small):
    p = o + t[:, None] * d
    s = np.einsum("ij,ij->i", p, p) + big * big - small * small
    xz = p[:, 0] ** 2 + p[:, 2] ** 2
    f = s * s - 4.0 * big * big * xz
    df = 4.0 * s * np.einsum("ij,ij->i", p, d) - 8.0 * big * big * (p[:, 0] * d[:, 0] + p[:, 2] * d[:, 2])
    return f, df


def _torus_distance(p: np.ndarray, big: float, small: float) -> np.ndarray:
    radial = np.hypot(p[:, 0], p[:, 2]) - big
    return np.hypot(radial, p[:, 1]) - small


def torus_quartic(origin: np.ndarray, direction: np.ndarray, major_radius: float, minor_radius: float) -> np.ndarray:
    """Coefficients (N, 5), highest power first, of f(t) = torus_implicit(o + t d) for unit d:
    with s(t) = t^2 + 2 b t + k (b = o.d, k = |o|^2 + R^2 - r^2) and the xz part
    q(t) = A t^2 + 2 B t + C, f = s^2 - 4 R^2 q."""
    big, small = float(major_radius), float(minor_radius)
    o, d = origin, direction
    b = np.einsum("ij,ij->i", o, d)
    k = np.einsum("ij,ij->i", o, o) + big * big - small * small
    a_xz = d[:, 0] ** 2 + d[:, 2] ** 2
    b_xz = o[:, 0] * d[:, 0] + o[:, 2] * d[:, 2]
    c_xz = o[:, 0] ** 2 + o[:, 2] ** 2
    four_r2 = 4.0 * big * big
    return np.stack(
        [
            np.ones_like(b),
            4.0 * b,
            4.0 * b * b + 2.0 * k - four_r2 * a_xz,
            4.0 * b * k - 2.0 * four_r2 * b_xz,
            k * k - four_r2 * c_xz,
        ],
        axis=-1,
    )


def _first_real_roots(coefficients: np.ndarray) -> np.ndarray:
    """The smallest real root >= 0 of each monic quartic (N, 5), inf where there is none:
    the eigenvalues of the companion matrices, all rows in one LAPACK call."""
    n = len(coefficients)
    companion = np.zeros((n, 4, 4))
    companion[:, 0, :] = -coefficients[:, 1:]
    companion[:, 1, 0] = companion[:, 2, 1] = companion[:, 3, 2] = 1.0
    roots = np.linalg.eigvals(companion)
    scale = 1.0 + np.abs(roots)
    real = (np.abs(roots.imag) <= 1e-6 * scale) & (roots.real >= -1e-9)
    return np.where(real, roots.real, np.inf).min(axis=1).clip(min=0.0)


def _polish(o: np.ndarray, d: np.ndarray, t: np.ndarray, big: float, small: float) -> np.ndarray:
    """Newton on the quartic; a step is kept only where it shrinks |f| by a small move."""
    for _ in range(NEWTON_STEPS):
        f, df = _torus_implicit_and_slope(o, d, t, big, small)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            step = np.where(df != 0.0, f / df, 0.0)
        candidate = t - step
        f_new, _ = _torus_implicit_and_slope(o, d, candidate, big, small)
        better = (np.abs(step) < 1e-3) & (np.abs(f_new) < np.abs(f)) & (candidate >= 0.0)
        t = np.where(better, candidate, t)
    return t


def torus_hits(origin: np.ndarray, direction: np.ndarray, major_radius: float, minor_radius: float) -> np.ndarray:
    """The first t >= 0 where o + t d (d unit) meets the torus, inf where it misses.

    Sphere tracing from where the ray enters the bounding sphere of radius R + r: each step is
    the exact distance to the torus, so the march never passes the first root. Most rays
    converge in a few steps; the slow rest (oblique rays near a silhouette, rays through the
    hole) after TRACE_STEPS steps are solved as quartics from where they stand, by companion
    matrix eigenvalues, which cannot miss a root before them either. Newton polishes every t,
    and a hit must lie within SURFACE_TOLERANCE of the torus."""
    big, small = float(major_radius), float(minor_radius)
    shape = origin.shape[:-1]
    o = origin.reshape(-1, 3)
    d = direction.reshape(-1, 3)
    result = np.full(len(o), np.inf)
    b = np.einsum("ij,ij->i", o, d)
    c = np.einsum("ij,ij->i", o, o) - (big + small) ** 2
    disc = b * b - c
    live = np.nonzero(disc >= 0.0)[0]
    root = np.sqrt(disc[live])
    t = np.maximum(-b[live] - root, 0.0)
    t_exit = -b[live] + root
    keep = t_exit >= 0.0
    live, t, t_exit = live[keep], t[keep], t_exit[keep]
    ol, dl = o[live], d[live]
    found_index, found_t = [], []
    for _ in range(TRACE_STEPS):
        if live.size == 0:
            break
        distance = _torus_distance(ol + t[:, None] * dl, big, small)
        done = distance < TRACE_EPSILON
        found_index.append(live[done])
        found_t.append(t[done])
        t = t + np.maximum(distance, 0.0)
        keep = ~done & (t <= t_exit)
        live, t, t_exit, ol, dl = live[keep], t[keep], t_exit[keep], ol[keep], dl[keep]
    if live.size:
        start = ol + t[:, None] * dl  # no root lies before here: solve from here
        found_index.append(live)
        found_t.append(t + _first_real_roots(torus_quartic(start, dl, big, small)))
    if found_index:
        index = np.concatenate(found_index)
        t = np.concatenate(found_t)
        finite = np.isfinite(t)
        index, t = index[finite], t[finite]
        oi, di = o[index], d[index]
        t = _polish(oi, di, t, big, small)
        on_surface = np.abs(_torus_distance(oi + t[:, None] * di, big, small)) < SURFACE_TOLERANCE
        result[index[on_surface]] = t[on_surface]
    return result.reshape(shape)


def _local_normal(shape: Shape, p_local: np.ndarray) -> np.ndarray:
    if shape.kind == "sphere":
        return p_local / np.linalg.norm(p_local, axis=-1, keepdims=True)
    # The torus normal points from the tube's centre circle to the point (equal in direction to
    # the gradient of the quartic, which tests/verify/test_truth.py checks).
    radial = p_local * np.array([1.0, 0.0, 1.0])
    centre = shape.major_radius * radial / np.linalg.norm(radial, axis=-1, keepdims=True)
    n = p_local - centre
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


# --- casting a scene ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Hits:
    """The exact surface under each sample: arrays of shape (S, H, W, ...) with S samples per
    pixel. ``position`` and ``normal`` (unit, outward) are view space; ``t`` is the distance
    from the near plane along the unit ray (inf where nothing is hit); ``object_index`` is the
    scene object hit, -1 for none."""

    position: np.ndarray
    normal: np.ndarray
    t: np.ndarray
    object_index: np.ndarray

    @property
    def covered(self) -> np.ndarray:
        return self.object_index >= 0


def cast(scene: Scene, size: Sequence[int], samples: Sequence[tuple[float, float]] = CENTRE_SAMPLE) -> Hits:
    """Cast every sample's ray into the scene's analytic objects; the nearest hit wins."""
    origin, direction = pixel_rays(scene.camera, size, samples)
    shape = origin.shape[:-1]
    best_t = np.full(shape, np.inf)
    best_object = np.full(shape, -1, dtype=np.int64)
    position = np.zeros(shape + (3,))
    normal = np.zeros(shape + (3,))
    view = view_from_world(scene.camera)
    for index, obj in enumerate(scene.objects):
        surface = shape_of(obj)
        view_from_local = view @ model_matrix(obj)
        local_from_view = np.linalg.inv(view_from_local)
        o_local = origin @ local_from_view[:3, :3].T + local_from_view[:3, 3]
        d_local = direction @ local_from_view[:3, :3].T
        scale = np.linalg.norm(d_local, axis=-1)  # a view-space unit step is this long locally
        u_local = d_local / scale[..., None]
        if surface.kind == "sphere":
            t_local = sphere_hits(o_local, u_local, surface.radius)
        else:
            t_local = torus_hits(o_local, u_local, surface.major_radius, surface.minor_radius)
        t = t_local / scale
        nearer = t < best_t
        if not nearer.any():
            continue
        p_local = o_local[nearer] + t_local[nearer][:, None] * u_local[nearer]
        n_local = _local_normal(surface, p_local)
        n_view = n_local @ geometry.inverse_transpose(view_from_local).T
        position[nearer] = origin[nearer] + t[nearer][:, None] * direction[nearer]
        normal[nearer] = n_view / np.linalg.norm(n_view, axis=-1, keepdims=True)
        best_t = np.where(nearer, t, best_t)
        best_object = np.where(nearer, index, best_object)
    return Hits(position, normal, best_t, best_object)


@dataclass(frozen=True)
class Truth:
    """The image a rendering is judged against: ``image`` (H, W, 4) float64 in [0, 1] on the
    scene's background; ``covered`` (H, W) where any sample saw an object; ``full`` where every
    sample saw the centre's surface (pixels off every edge); ``method`` says how it was made."""

    image: np.ndarray
    covered: np.ndarray
    full: np.ndarray
    method: str
    samples: int


def _shade_hits(scene: Scene, position: np.ndarray, normal: np.ndarray, object_index: np.ndarray) -> np.ndarray:
    """Lit RGBA per point (clamped, as an rgba8 target stores it); background where nothing is hit."""
    colour = np.broadcast_to(np.asarray(scene.background, dtype=np.float64), position.shape[:-1] + (4,)).copy()
    lights = view_lights(scene)
    for index, obj in enumerate(scene.objects):
        where = object_index == index
        if where.any():
            colour[where] = reference.shade(
                position[where], normal[where], lights, obj.material, scene.lighting, obj.back_material
            )
    return colour


DEPTH_BREAK = 0.05
"""Samples of one pixel whose distances along their rays differ from the centre's by more than
this share of it see different surfaces (one tube of the torus in front of another)."""


def analytic_truth(
    scene: Scene, size: Sequence[int], coverage_samples: Sequence[tuple[float, float]] | None = MSAA4_SAMPLES
) -> Truth:
    """The exact picture of a scene of spheres and tori, lit per point by the reference.

    Each pixel is shaded once, at its centre, as a rasterizer shades it. With
    ``coverage_samples``, a pixel on an edge - one whose samples do not all hit, or hit another
    object or a surface at another depth (:data:`DEPTH_BREAK`) - is instead the mean over the
    samples of their lit colour or the background: the ideal anti-aliased pixel that an MSAA
    resolve approximates and a single-sampled image misses. ``coverage_samples=None`` gives the
    plain centre-sampled picture."""
    samples = CENTRE_SAMPLE + tuple(coverage_samples or ())
    height, width = int(size[1]), int(size[0])
    box_sum = np.zeros((height, width, 4))
    smooth = np.ones((height, width), dtype=bool)
    covered_any = np.zeros((height, width), dtype=bool)
    for i, sample in enumerate(samples):  # one sample at a time: a 2048^2 cast is 100 MB per array
        hits = cast(scene, size, (sample,))
        colour = _shade_hits(scene, hits.position[0], hits.normal[0], hits.object_index[0])
        covered_any |= hits.covered[0]
        if i == 0:
            centre, centre_hit, centre_t, centre_object = colour, hits.covered[0], hits.t[0], hits.object_index[0]
            smooth &= centre_hit
            continue
        box_sum += colour
        with np.errstate(invalid="ignore"):
            same_surface = np.abs(hits.t[0] - centre_t) <= DEPTH_BREAK * centre_t
        smooth &= hits.covered[0] & (hits.object_index[0] == centre_object) & same_surface
    if len(samples) > 1:
        image = np.where(smooth[..., None], centre, box_sum / (len(samples) - 1))
        method = (
            f"analytic ray casting in float64, shaded at the pixel centre; edge pixels the mean of "
            f"{len(samples) - 1} samples"
        )
    else:
        image = centre
        method = "analytic ray casting in float64 at the pixel centre"
    return Truth(image, covered_any, smooth, method, len(samples))


def fine_mesh_truth(scene: Scene, size: Sequence[int], renderer, fine_object: SceneObject | None = None) -> Truth:
    """The per-pixel reference on a fine tessellation: the renderer's G-buffer of ``scene`` (with
    ``scene.objects[0]`` replaced by ``fine_object`` when given) lit by the reference."""
    if fine_object is not None:
        scene = replace(scene, objects=(fine_object,) + tuple(scene.objects[1:]))
    gbuffer = renderer.render_gbuffer(scene, tuple(size))
    colour = gbuffer_reference.shade_gbuffer(scene, gbuffer)
    triangles = sum(resolve_mesh(obj).triangle_count for obj in scene.objects)
    return Truth(colour, gbuffer.covered, gbuffer.covered, f"per-pixel reference on a {triangles}-triangle mesh", 1)


def pixel_footprint(camera, size: Sequence[int], depth: float) -> float:
    """The height of one pixel at view depth ``depth`` (perspective), for tolerances in tests."""
    return 2.0 * depth * math.tan(math.radians(camera.fov_y) / 2.0) / int(size[1])
