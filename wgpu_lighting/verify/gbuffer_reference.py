"""The reference on a backend's G-buffer: the pixels it shaded, which takes rasterization out of
every comparison with a backend (moved here from wgpu_lighting.shading.reference, which keeps the
equations; lighting the pixels a backend rasterized is the judge's business).

Per pixel, :func:`shade_gbuffer` evaluates :func:`~wgpu_lighting.shading.reference.shade` at each
pixel's view-space position and normal. Per vertex it needs the triangle under each pixel: it
lights the triangle's three vertices (:func:`~wgpu_lighting.shading.reference.shade_vertices`, or
toon's intensity) and interpolates them with the weights the rasterizer used, solved from the
pixel's position and normal (:func:`interpolation_weights`).
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from typing import Any, NamedTuple

import numpy as np

from ..scene.meshes import resolve_mesh
from ..scene.model import Light, Scene, SceneObject
from ..shading.reference import dot, shade, shade_vertices, toon_colour, toon_intensity
from ..shading.transforms import ViewLight, object_matrices, view_from_world, view_light, view_lights
from . import metrics


def barycentric(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """(..., 3) weights of a, b, c for points p in their triangles' planes (least squares);
    1/3 each for a degenerate triangle."""
    e1, e2, d = b - a, c - a, p - a
    d00, d01, d11 = dot(e1, e1), dot(e1, e2), dot(e2, e2)
    d20, d21 = dot(d, e1), dot(d, e2)
    denominator = d00 * d11 - d01 * d01
    safe = np.where(denominator != 0.0, denominator, 1.0)
    s = np.where(denominator != 0.0, (d11 * d20 - d01 * d21) / safe, 1.0 / 3.0)
    t = np.where(denominator != 0.0, (d00 * d21 - d01 * d20) / safe, 1.0 / 3.0)
    return np.stack([1.0 - s - t, s, t], axis=-1)


SCREEN_SLACK_PX = 0.05
"""How far on screen the point a rasterizer interpolated at a pixel may lie from the G-buffer's
position of it: every rasterizer snaps vertices to a sub-pixel grid before it interpolates
(SwiftShader's 1/16 pixel moves a vertex by up to 0.044 px; Mesa's 1/256 by 0.003)."""


def _screen_xy(p: np.ndarray, camera: Any, height: int) -> np.ndarray:
    """(..., 2) view-space points in pixels on screen (up to an offset), for distances only."""
    if camera.projection == "orthographic":
        return p[..., :2] * (height / camera.ortho_height)
    focal = (height / 2.0) / np.tan(np.radians(camera.fov_y) / 2.0)
    depth = np.where(p[..., 2] < 0.0, -p[..., 2], np.nan)  # behind the eye: no pixel, so never within the slack
    return p[..., :2] * (focal / depth)[..., None]


def interpolation_weights(
    p: np.ndarray,
    n: np.ndarray,
    corner_p: Sequence[np.ndarray],
    corner_n: Sequence[np.ndarray],
    camera: Any,
    height: int,
) -> np.ndarray:
    """(K, 3): the weights a rasterizer interpolated a pixel's vertex values with, recovered
    from what its G-buffer holds there: the position ``p`` (K, 3) and the unit normal ``n``
    (K, 3), both interpolated with those weights from the triangle's ``corner_p`` and
    ``corner_n`` (three (K, 3) arrays each; normals as the vertex stage outputs them).

    The position alone (:func:`barycentric`) fixes them on a triangle of some size. On a thin
    one (the rim of a sphere scaled to a blade: 0.01 units across, a sliver on screen) a float32
    position a little off moves them by per cents: SwiftShader's G-buffer positions lie up to
    1.5e-4 of the distance off their own triangle's plane there (Mesa's 2.5e-5), and their
    position-only weights were up to 0.29 from the ones below. The interpolated normal still
    tells the weights apart there (it turns across the rim). So the weights are also solved from
    position and normal together (least squares, each relative to its size, the normal's length
    free), and those are taken wherever they put the point within :data:`SCREEN_SLACK_PX` on
    screen of the G-buffer's position: the rasterizer's grid allows that much, no more. A normal
    that does not follow from the vertices' (a wrong normal transform) moves the point across the
    screen and is judged on the position's weights, as before."""
    from_position = barycentric(p, *corner_p)
    a, b, c = corner_p
    na, nb, nc = corner_n
    distance = np.maximum(np.linalg.norm(p, axis=-1, keepdims=True), 1e-30)
    normal_size = np.maximum(
        (np.linalg.norm(na, axis=-1) + np.linalg.norm(nb, axis=-1) + np.linalg.norm(nc, axis=-1)) / 3.0, 1e-30
    )[:, None]
    zeros = np.zeros_like(p)
    # unknowns (w_b, w_c, s), w_a = 1 - w_b - w_c: w_b (b - a) + w_c (c - a) = p - a, and
    # na + w_b (nb - na) + w_c (nc - na) = s n (the G-buffer's normal is unit, the sum is not)
    position_rows = np.stack([(b - a) / distance, (c - a) / distance, zeros], axis=-1)
    normal_rows = np.stack([(nb - na) / normal_size, (nc - na) / normal_size, -n / normal_size], axis=-1)
    matrix = np.concatenate([position_rows, normal_rows], axis=1)  # (K, 6, 3)
    target = np.concatenate([(p - a) / distance, -na / normal_size], axis=1)  # (K, 6)
    solution = np.einsum("kij,kj->ki", np.linalg.pinv(matrix), target)
    both = np.stack([1.0 - solution[:, 0] - solution[:, 1], solution[:, 0], solution[:, 1]], axis=-1)
    point = both[:, :1] * a + both[:, 1:2] * b + both[:, 2:] * c
    moved = np.linalg.norm(_screen_xy(point, camera, height) - _screen_xy(p, camera, height), axis=-1)
    usable = (np.linalg.norm(n, axis=-1) > 0.5) & np.isfinite(both).all(axis=-1) & (moved <= SCREEN_SLACK_PX)
    return np.where(usable[:, None], both, from_position)


class MeshInView(NamedTuple):
    """One object's mesh in view space: what every band of its pixels interpolates from."""

    p_view: np.ndarray  # (V, 3) vertex positions
    n_view: np.ndarray  # (V, 3) vertex normals, as the vertex stage computes them
    colours: np.ndarray  # (V, 3) vertex colours (white where the mesh has none: GL's current colour)
    indices: np.ndarray  # (T, 3) each triangle's vertex indices


def mesh_in_view(scene: Scene, obj: SceneObject, base_dir: str | os.PathLike | None) -> MeshInView:
    """``obj``'s mesh moved to view space by the scene's camera and the object's transform."""
    mesh = resolve_mesh(obj, None if base_dir is None else str(base_dir))
    view_from_local, normal_matrix, _ = object_matrices(scene, obj)
    p_view = mesh.positions @ view_from_local[:3, :3].T + view_from_local[:3, 3]
    normals = mesh.normals if mesh.normals is not None else np.zeros_like(mesh.positions)
    colours = mesh.colours if mesh.colours is not None else np.ones_like(mesh.positions)
    return MeshInView(p_view, normals @ normal_matrix.T, colours, mesh.indices)


class _PixelTriangles(NamedTuple):
    """One object's vertices in view space and, for each of its pixels, the triangle under it."""

    p_view: np.ndarray  # (V, 3) vertex positions
    n_view: np.ndarray  # (V, 3) vertex normals, as the vertex stage computes them
    corners: np.ndarray  # (K, 3) vertex indices of each pixel's triangle
    weights: np.ndarray  # (K, 3) the pixel's barycentric weights in it
    valid: np.ndarray  # (K,) False where the triangle index is not one of the mesh's
    colours: np.ndarray  # (V, 3) vertex colours (white where the mesh has none: GL's current colour)

    def interpolate(self, values: np.ndarray) -> np.ndarray:
        """Per-vertex ``values`` (V, ...) at each pixel, as the rasterizer interpolates them."""
        return np.einsum("kc,kc...->k...", self.weights, values[self.corners])


def pixel_triangles(
    scene: Scene,
    obj: SceneObject,
    p_pixels: np.ndarray,
    n_pixels: np.ndarray,
    triangles: np.ndarray,
    base_dir: str | os.PathLike | None,
    height: int,
    min_weight: float | None = None,
    mesh: MeshInView | None = None,
) -> _PixelTriangles:
    """One object's vertices in view space and, for each pixel (its G-buffer's P and N and the
    triangle index under it), the triangle's corners and the rasterizer's weights in it: what the
    per-vertex reference interpolates with (verify/attribution.py changes a term and does the same).
    ``height`` is the whole image's; ``min_weight``: see :func:`shade_gbuffer`; ``mesh``: the
    object's :func:`mesh_in_view`, when the caller already has it (one per band of pixels)."""
    if mesh is None:
        mesh = mesh_in_view(scene, obj, base_dir)
    valid = (triangles >= 0) & (triangles < len(mesh.indices))
    corners = mesh.indices[np.where(valid, triangles, 0)].astype(np.int64)
    weights = np.empty(corners.shape)
    # in chunks: the weights' solve holds some 900 bytes of float64 temporaries a pixel (the
    # stacked 6x3 systems, their pseudo-inverses and the corners' positions and normals)
    for part in _chunks(len(corners)):
        weights[part] = interpolation_weights(
            p_pixels[part],
            n_pixels[part],
            [mesh.p_view[corners[part, k]] for k in range(3)],
            [mesh.n_view[corners[part, k]] for k in range(3)],
            scene.camera,
            height,
        )
    if min_weight is not None:  # a triangle index from another rasterizer: only well inside it
        valid &= weights.min(axis=-1) >= min_weight
    return _PixelTriangles(mesh.p_view, mesh.n_view, corners, weights, valid, mesh.colours)


class _LitVertices(NamedTuple):
    """Per vertex, what the per-vertex variants interpolate: the colours (toon: the intensity)
    of the front side and, two-sided, of the back side (lit with -N and the back material)."""

    front: np.ndarray  # (V, 4) or, toon, (V,)
    back: np.ndarray | None  # None when one-sided: every pixel takes the front's

    def interpolate(self, vertices: _PixelTriangles, lit_side: np.ndarray) -> np.ndarray:
        """The lit side's values at each pixel, interpolated in its triangle."""
        front = vertices.interpolate(self.front)
        if self.back is None:
            return front
        side = lit_side.reshape(lit_side.shape + (1,) * (front.ndim - 1))
        return np.where(side, front, vertices.interpolate(self.back))


def _toon_vertices(mesh: MeshInView, light: ViewLight, two_sided: bool) -> _LitVertices:
    """Per-vertex toon: the intensity at an object's vertices (of -N for the back side)."""
    back = toon_intensity(mesh.p_view, -mesh.n_view, light) if two_sided else None
    return _LitVertices(toon_intensity(mesh.p_view, mesh.n_view, light), back)


def _lit_vertices(mesh: MeshInView, obj: SceneObject, eye, lighting, clamp: bool) -> _LitVertices:
    """An object's vertices lit as the per-vertex variants light them (toon: its intensity)."""
    if lighting.model == "toon":
        return _toon_vertices(mesh, eye[0], lighting.two_sided)
    front, back = shade_vertices(
        mesh.p_view,
        mesh.n_view,
        eye,
        obj.material,
        lighting,
        obj.back_material,
        clamp=clamp,
        colours=mesh.colours if lighting.color_material != "off" else None,
    )
    return _LitVertices(front, back if lighting.two_sided else None)


def _eye_lights(scene: Scene, lights: Sequence[Light] | None) -> tuple[ViewLight, ...]:
    """The lights in view space: ``lights`` (world space) when given, else the scene's."""
    if lights is None:
        return tuple(view_lights(scene))
    view = view_from_world(scene.camera)
    return tuple(view_light(light, view) for light in lights)


def _objects_shown(scene: Scene, gbuffer: Any) -> list[int]:
    """The indices of the scene's objects that cover at least one pixel, in order."""
    shown = np.unique(np.asarray(gbuffer.object_index)[np.asarray(gbuffer.covered, dtype=bool)])
    return [int(index) for index in shown if 0 <= index < len(scene.objects)]


def _object_bands(gbuffer: Any, index: int, height: int) -> Iterator[tuple[slice, np.ndarray, _PixelSurface]]:
    """Object ``index``'s pixels a band of rows at a time (metrics.row_bands): the band's rows,
    the mask of the object's pixels in them and those pixels' surface. Every reference value is
    its own pixel's (and its triangle's vertices'), so bands give the whole image's bit for bit,
    and the float64 P and N and what is solved from them stay a band's size, not the image's."""
    covered = np.asarray(gbuffer.covered, dtype=bool)
    object_index = np.asarray(gbuffer.object_index)
    position, normal, facing = (np.asarray(a) for a in (gbuffer.position, gbuffer.normal, gbuffer.facing))
    for rows in metrics.row_bands(covered.shape[0]):
        pixels = covered[rows] & (object_index[rows] == index)
        if pixels.any():
            # picked, then widened: widening the band first would hold its (rows, W, 3) float64 twice
            p_view = position[rows][pixels].astype(np.float64)
            n_view = normal[rows][pixels].astype(np.float64)
            yield rows, pixels, _PixelSurface(p_view, n_view, facing[rows][pixels], height)


REFERENCE_CHUNK_PIXELS = 1 << 16
"""Pixels the per-pixel reference lights at once: shade's float64 temporaries (dozens of (K, 3)
arrays, several per light) then take a few MB, instead of hundreds of bytes for every pixel of a
large image (compare at 2048x2048 must fit in 2 GB); the per-vertex weights are solved as many
at once (:func:`pixel_triangles`)."""


def _chunks(count: int) -> list[slice]:
    return [
        slice(start, min(start + REFERENCE_CHUNK_PIXELS, count)) for start in range(0, count, REFERENCE_CHUNK_PIXELS)
    ]


def shade_gbuffer(
    scene: Scene,
    gbuffer: Any,
    *,
    lights: Sequence[Light] | None = None,
    clamp: bool = True,
    triangles: np.ndarray | None = None,
    base_dir: str | os.PathLike | None = None,
    min_weight: float | None = None,
    colour_triangles: np.ndarray | None = None,
) -> np.ndarray:
    """The reference on exactly the pixels a backend shaded, (H, W, 4) float64: its G-buffer's
    view-space positions, normals, facing and object index (any object with those fields and
    ``covered``: every backend's G-buffer serves); background where nothing is covered.

    Per pixel (:func:`shade` at each pixel's P and N) unless ``triangles`` is given: (H, W), the
    index of the triangle under each pixel in its object's mesh (the OpenGL G-buffer's
    ``triangle``). Then per vertex, as the per-vertex variants light: the triangle's vertices
    (:func:`shade_vertices`, or toon's :func:`toon_intensity`), interpolated with the pixel's
    barycentric weights solved from its view-space position; a pixel whose triangle index is
    not one of its mesh's has no reference and is NaN. ``lights`` (world space) replace the
    scene's, in any number (the light lists of the many-light paths); ``clamp`` as in
    :func:`shade`; ``base_dir`` is where the scene's mesh files are (per vertex only).
    ``min_weight``: ``triangles`` come from another backend's rasterization, so a pixel with a
    barycentric weight in its triangle below ``min_weight`` may be in a neighbour and is NaN too.

    A colour material (``lighting.color_material``) per pixel lights each pixel with the vertex
    colours interpolated as the rasterizer did: ``colour_triangles`` (H, W) are the triangles
    under the pixels, for their weights, as ``triangles`` per vertex (and a pixel without a valid
    one is NaN); per vertex each vertex is lit with its own colour.

    Lit a band of rows at a time (metrics.row_bands), each object's vertices once."""
    lighting = scene.lighting
    if lighting.color_material != "off" and triangles is None and colour_triangles is None:
        colour_triangles = getattr(gbuffer, "triangle", None)  # the G-buffer's own, when it has them
        if colour_triangles is None:
            raise ValueError("a per-pixel colour material's reference needs each pixel's triangle (colour_triangles)")
    eye = _eye_lights(scene, lights)
    height = np.shape(gbuffer.covered)[0]
    out = np.empty(np.shape(gbuffer.covered) + (4,))
    out[...] = scene.background
    # per vertex: the triangles under the pixels; a per-pixel colour material: theirs, for the colours
    under_pixels = triangles if triangles is not None or lighting.color_material == "off" else colour_triangles
    for index in _objects_shown(scene, gbuffer):
        obj = scene.objects[index]
        mesh = None if under_pixels is None else mesh_in_view(scene, obj, base_dir)
        lit = None if mesh is None or triangles is None else _lit_vertices(mesh, obj, eye, lighting, clamp)
        for rows, pixels, surface in _object_bands(gbuffer, index, height):
            band = out[rows]  # a view: what is written to it is written to out
            if mesh is None:
                band[pixels] = _per_pixel_colour(obj, surface, eye, lighting, clamp)
                continue
            under = _band_triangles(scene, obj, mesh, surface, np.asarray(under_pixels)[rows][pixels], min_weight)
            if lit is not None:
                band[pixels] = _per_vertex_colour(obj, surface, under, lit, lighting, clamp)
            else:
                band[pixels] = _per_pixel_colour(obj, surface, eye, lighting, clamp, under)
    return out


def _band_triangles(
    scene: Scene,
    obj: SceneObject,
    mesh: MeshInView,
    surface: _PixelSurface,
    triangles: np.ndarray,
    min_weight: float | None,
) -> _PixelTriangles:
    """:func:`pixel_triangles` of one object's pixels in a band (``triangles``: theirs)."""
    return pixel_triangles(
        scene, obj, surface.p_view, surface.n_view, triangles, None, surface.height, min_weight, mesh
    )


class _PixelSurface(NamedTuple):
    """One object's covered pixels (of a band) as its G-buffer gave them (view space)."""

    p_view: np.ndarray
    n_view: np.ndarray
    facing: np.ndarray
    height: int  # the whole image's, in which the pixels' triangles are solved on screen


def _per_pixel_colour(
    obj: SceneObject, surface: _PixelSurface, eye, lighting, clamp: bool, coloured: Any = None
) -> np.ndarray:
    """:func:`shade` at each pixel's P and N, in chunks (REFERENCE_CHUNK_PIXELS); ``coloured``: the
    pixels' triangles when a colour material lights each pixel with its interpolated vertex colour
    (a pixel without a valid triangle is NaN)."""
    colour = np.empty((len(surface.p_view), 4))
    colours = None if coloured is None else coloured.interpolate(coloured.colours)
    for part in _chunks(len(surface.p_view)):
        colour[part] = shade(
            surface.p_view[part],
            surface.n_view[part],
            eye,
            obj.material,
            lighting,
            obj.back_material,
            facing=surface.facing[part],
            clamp=clamp,
            colours=None if colours is None else colours[part],
        )
    if coloured is not None:
        colour[~coloured.valid] = np.nan
    return colour


def _per_vertex_colour(
    obj: SceneObject, surface: _PixelSurface, vertices: _PixelTriangles, lit: _LitVertices, lighting, clamp: bool
) -> np.ndarray:
    """The per-vertex variants' colour: each triangle's lit vertices (toon: its intensity)
    interpolated with the pixel's weights; a pixel without a valid triangle is NaN."""
    lit_side = surface.facing | (not lighting.two_sided)  # where the front material and +N apply
    if lighting.model == "toon":
        intensity = lit.interpolate(vertices, lit_side)
        colour = toon_colour(intensity, lighting, np.where(lit_side, obj.material.alpha, obj.back.alpha), clamp=clamp)
    else:
        colour = lit.interpolate(vertices, lit_side)
    colour[~vertices.valid] = np.nan
    return colour


def toon_intensity_gbuffer(
    scene: Scene,
    gbuffer: Any,
    *,
    lights: Sequence[Light] | None = None,
    triangles: np.ndarray | None = None,
    base_dir: str | os.PathLike | None = None,
    min_weight: float | None = None,
) -> np.ndarray:
    """(H, W): the intensity toon picks its band by at each pixel :func:`shade_gbuffer` shades
    (NaN where it is background or has no reference): :func:`toon_intensity` of the first light
    at P and the lit side's N, or per vertex (``triangles``) interpolated from the vertices'.
    The same arguments as :func:`shade_gbuffer`, and lit a band of rows at a time as it is."""
    eye = _eye_lights(scene, lights)
    if not eye:
        raise ValueError("toon shading needs at least one light for its intensity")
    two_sided = scene.lighting.two_sided
    height = np.shape(gbuffer.covered)[0]
    out = np.full(np.shape(gbuffer.covered), np.nan)
    for index in _objects_shown(scene, gbuffer):
        obj = scene.objects[index]
        mesh = None if triangles is None else mesh_in_view(scene, obj, base_dir)
        lit = None if mesh is None else _toon_vertices(mesh, eye[0], two_sided)
        for rows, pixels, surface in _object_bands(gbuffer, index, height):
            band = out[rows]  # a view: what is written to it is written to out
            lit_side = surface.facing | (not two_sided)
            if mesh is None or lit is None:  # per pixel
                n_lit = np.where(lit_side[:, None], surface.n_view, -surface.n_view)
                band[pixels] = toon_intensity(surface.p_view, n_lit, eye[0])
                continue
            under = _band_triangles(scene, obj, mesh, surface, np.asarray(triangles)[rows][pixels], min_weight)
            band[pixels] = np.where(under.valid, lit.interpolate(under, lit_side), np.nan)
    return out
