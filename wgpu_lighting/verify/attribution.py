"""Which lighting term a failure against the reference comes from.

For the pixels where a backend fails against the reference, the reference is lit again with one
term of docs/spec.md section 2 changed the way a shader bug changes it (dropped, doubled, the
other model's vector, the wrong space, a test turned round), for every light together and, with
several lights, for each light alone. The change whose colours come closest to what the backend
drew is named, with its residual beside the unchanged reference's: a residual far below the
reference's says that term, changed that way, is what the backend computed.

Toon picks a band rather than summing terms, so it is not attributed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from types import MappingProxyType
from typing import Any, NamedTuple

import numpy as np

from ..scene.meshes import resolve_mesh
from ..scene.model import Scene
from ..shading import reference as ref
from ..shading.transforms import ViewLight, object_matrices, view_light, view_lights
from . import gbuffer_reference

EXPLAINED_SHARE = 0.5
"""A change is named only when its residual is at most this share of the unchanged reference's."""


class Change(NamedTuple):
    """One way a shader bug changes one term: ``light`` None for every light."""

    term: str
    how: str
    light: int | None = None

    @property
    def label(self) -> str:
        where = "" if self.light is None else f" of light {self.light}"
        return f"{self.term}{where} {self.how}"


UNCHANGED = Change("none", "unchanged")

CHANGES: tuple[tuple[str, str], ...] = (
    ("emission", "dropped"),
    ("emission", "doubled"),
    ("ambient", "dropped"),
    ("ambient", "doubled"),
    ("diffuse", "dropped"),
    ("diffuse", "doubled"),
    ("diffuse", "not clamped at 0"),
    ("specular", "dropped"),
    ("specular", "doubled"),
    ("specular", "with the other model's vector"),
    ("specular", "without its gate"),
    ("specular", "with pow(0, 0) = 0"),
    ("attenuation", "dropped"),
    ("attenuation", "doubled"),
    ("spot", "dropped"),
    ("spot", "cone inside out"),
    ("spot", "with pow(0, 0) = 0"),
    ("light direction", "in the wrong space"),
    ("light direction", "negated"),
    ("normal", "negated"),
    ("normal", "in the wrong space"),
    ("viewer", "the other one"),
)
"""(term, how) of every change tried; the light-level ones also light by light."""

PER_LIGHT = frozenset({"ambient", "diffuse", "specular", "attenuation", "spot", "light direction"})


@dataclass(frozen=True)
class Attribution:
    """The change that explains a backend's failing pixels best."""

    pixels: int  # failing pixels attributed
    change: Change | None  # None: no change explains them (or nothing to attribute)
    residual: float  # RMS over the pixels of the named change's colours against the backend's
    unchanged: float  # ... and of the reference's own
    runner_up: str = ""
    note: str = ""
    unit: str = "/255"  # of the residuals ("degrees" where a G-buffer's normals are attributed)

    @property
    def term(self) -> str | None:
        return None if self.change is None else self.change.term

    def summary(self) -> str:
        if self.change is None:
            return f"{self.pixels} failing pixels: {self.note or 'no single term explains them'}"
        against = f"{self.unchanged:.2f}{self.unit} unchanged"
        next_best = f" (next: {self.runner_up})" if self.runner_up else ""
        return (
            f"{self.pixels} failing pixels are best explained by {self.change.label}: residual "
            f"{self.residual:.2f}{self.unit} against {against}{next_best}{self.note and '; ' + self.note}"
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "pixels": self.pixels,
            "term": self.term,
            "how": None if self.change is None else self.change.how,
            "light": None if self.change is None else self.change.light,
            "residual": round(self.residual, 3),
            "unchanged": round(self.unchanged, 3),
            "unit": self.unit,
            "runner_up": self.runner_up,
            "note": self.note,
        }


# --- the equation, with one term changed --------------------------------------------------------


def _towards(p: np.ndarray, n: np.ndarray, light: ViewLight) -> tuple[np.ndarray, np.ndarray | float]:
    if light.kind == "directional":
        return ref.normalize_or_zero(np.asarray(light.position[:3], dtype=np.float64)), 1.0
    to_light = np.asarray(light.position[:3], dtype=np.float64) - p
    d = ref.length(to_light)
    return np.where((d > 0.0)[..., None], ref.normalize_or_zero(to_light), n), d


def _spot(l_view: np.ndarray, light: ViewLight, how: str | None) -> np.ndarray:
    if light.kind != "spot":
        return np.ones(l_view.shape[:-1])
    axis = ref.normalize_or_zero(np.asarray(light.spot_direction[:3], dtype=np.float64))
    cos_angle = ref.dot(-l_view, axis)
    inside = cos_angle >= light.cos_cutoff
    powered = ref.safe_pow(cos_angle, light.spot_exponent)
    if how == "with pow(0, 0) = 0" and light.spot_exponent == 0.0:
        powered = np.where(cos_angle > 0.0, 1.0, 0.0)
    if how == "cone inside out":
        inside = ~inside
    return np.where(inside, powered, 0.0)


def _specular(n, l_view, v_view, shininess, model: str, how: str | None) -> np.ndarray:
    if how == "with the other model's vector":
        model = "phong" if model == "blinn_phong" else "blinn_phong"
    aim = ref.reflect_vector(n, l_view) if model == "phong" else ref.half_vector(l_view, v_view)
    base = ref.dot(aim, v_view if model == "phong" else n)
    powered = ref.safe_pow(base, shininess)
    if how == "with pow(0, 0) = 0":
        powered = np.where(np.asarray(shininess) == 0.0, np.where(base > 0.0, 1.0, 0.0), powered)
    gate = 1.0 if how == "without its gate" else ref.specular_gate(ref.dot(n, l_view))
    return gate * powered


SCALE = MappingProxyType({"dropped": 0.0, "doubled": 2.0})


def _one_light(p, n, v, light: ViewLight, m: ref.SurfaceMaterial, model: str, change: Change | None) -> np.ndarray:
    """att * spot * (ambient + diffuse + specular) of one light, with ``change`` (or None)."""
    term, how = (None, None) if change is None else (change.term, change.how)
    if term == "light direction" and how == "negated":
        position = np.asarray(light.position, dtype=np.float64)
        light = replace(light, position=np.concatenate([-position[:3], position[3:]]))
    l_view, d = _towards(p, n, light)
    att = ref.attenuation(d, light.attenuation) if light.kind != "directional" else np.float64(1.0)
    att = att * SCALE.get(how or "", 1.0) if term == "attenuation" else att
    spot = _spot(l_view, light, how if term == "spot" else None)
    spot = spot * SCALE.get(how or "", 1.0) if term == "spot" and how in SCALE else spot
    n_dot_l = ref.dot(n, l_view)
    diffuse = n_dot_l if term == "diffuse" and how == "not clamped at 0" else ref.diffuse_lambert(n_dot_l)
    parts = {
        "ambient": np.ones_like(diffuse)[..., None] * (m.ambient * light.ambient),
        "diffuse": diffuse[..., None] * (m.diffuse * light.diffuse),
        "specular": np.zeros_like(diffuse)[..., None] * 0.0,
    }
    if model != "lambert":
        specular = _specular(n, l_view, v, m.shininess, model, how if term == "specular" else None)
        parts["specular"] = np.asarray(specular)[..., None] * (m.specular * light.specular)
    if term in parts and how is not None and how in SCALE:
        parts[term] = parts[term] * SCALE[how]
    return np.asarray(att * spot)[..., None] * sum(parts.values())


def changed_colour(p, n, lights: Sequence[ViewLight], world_lights, m, lighting, change: Change) -> np.ndarray:
    """The clamped RGB at points ``p`` with unit normals ``n`` (shape (K, 3)), ``change`` made."""
    if change.term == "normal" and change.how == "negated":
        n = -n
    local = lighting.local_viewer != (change.term == "viewer")
    v = ref.view_vector(p, local)
    ambient_scale = SCALE.get(change.how, 1.0) if change.term == "ambient" else 1.0
    emission_scale = SCALE.get(change.how, 1.0) if change.term == "emission" else 1.0
    colour = m.emission * emission_scale + m.ambient * np.asarray(lighting.global_ambient) * ambient_scale
    colour = np.broadcast_to(colour, p.shape).copy()
    for index, light in enumerate(lights):
        mine = change.light is None or change.light == index
        if mine and change.term == "light direction" and change.how == "in the wrong space":
            light = world_lights[index]
        colour = colour + _one_light(p, n, v, light, m, lighting.model, change if mine else None)
    return np.clip(colour, 0.0, 1.0)


def candidate_changes(light_count: int, per_vertex: bool) -> list[Change]:
    out = [UNCHANGED]
    for term, how in CHANGES:
        if term == "normal" and how == "in the wrong space" and not per_vertex:
            continue  # per pixel the G-buffer carries the backend's own normal: nothing to change
        out.append(Change(term, how))
        if term in PER_LIGHT and light_count > 1:
            out += [Change(term, how, index) for index in range(light_count)]
    return out


# --- on a backend's failing pixels --------------------------------------------------------------


def _pixel_points(scene: Scene, gbuffer: Any, pixels: np.ndarray, index: int, change: Change, lights, world, base_dir):
    """The changed colour of one object's pixels per pixel: at the G-buffer's P and unit N (the
    lit side's), with the lit side's material."""
    obj = scene.objects[index]
    p = np.asarray(gbuffer.position, dtype=np.float64)[pixels]
    n = ref.normalize_or_zero(np.asarray(gbuffer.normal, dtype=np.float64)[pixels])
    facing = np.asarray(gbuffer.facing, dtype=bool)[pixels]
    if not scene.lighting.two_sided:
        return changed_colour(p, n, lights, world, ref.SurfaceMaterial.of(obj.material), scene.lighting, change)
    n = np.where(facing[:, None], n, -n)
    m = ref.SurfaceMaterial.two_sided(obj.material, obj.back, facing)
    return changed_colour(p, n, lights, world, m, scene.lighting, change)


def _vertex_points(scene, gbuffer, pixels, index, change, lights, world, base_dir, triangles, solved):
    """The changed colour of one object's pixels per vertex: at its triangles' vertices (a wrong
    space normal: the model-view matrix's), clamped, interpolated with the rasterizer's weights
    (solved once per object for every change: ``solved`` keeps them for one attribution)."""
    obj = scene.objects[index]
    if index not in solved:
        p_pixels = np.asarray(gbuffer.position, dtype=np.float64)[pixels]
        n_pixels = np.asarray(gbuffer.normal, dtype=np.float64)[pixels]
        solved[index] = gbuffer_reference.pixel_triangles(
            scene, obj, p_pixels, n_pixels, np.asarray(triangles)[pixels], base_dir, pixels.shape[0]
        )
    vertices = solved[index]
    n_vertices = vertices.n_view
    if change.term == "normal" and change.how == "in the wrong space":
        mesh = resolve_mesh(obj, None if base_dir is None else str(base_dir))
        view_from_local = object_matrices(scene, obj)[0]
        n_vertices = (mesh.normals if mesh.normals is not None else np.zeros_like(mesh.positions)) @ view_from_local[
            :3, :3
        ].T
    n_vertices = ref.normalize_or_zero(n_vertices)
    front = changed_colour(
        vertices.p_view, n_vertices, lights, world, ref.SurfaceMaterial.of(obj.material), scene.lighting, change
    )
    colour = vertices.interpolate(front)
    if scene.lighting.two_sided:
        back = changed_colour(
            vertices.p_view, -n_vertices, lights, world, ref.SurfaceMaterial.of(obj.back), scene.lighting, change
        )
        facing = np.asarray(gbuffer.facing, dtype=bool)[pixels]
        colour = np.where(facing[:, None], colour, vertices.interpolate(back))
    return np.where(vertices.valid[:, None], colour, np.nan)


def _changed_image(scene, gbuffer, failing, change, lights, world, base_dir, triangles, solved) -> np.ndarray:
    """(K, 3): the changed colours of the ``failing`` pixels, object by object, in mask order."""
    object_index = np.asarray(gbuffer.object_index)[failing]
    out = np.full((int(failing.sum()), 3), np.nan)
    for index in np.unique(object_index):
        pixels = failing & (np.asarray(gbuffer.object_index) == index)
        args = (scene, gbuffer, pixels, int(index), change, lights, world, base_dir)
        colour = _pixel_points(*args) if triangles is None else _vertex_points(*args, triangles, solved)
        out[object_index == index] = colour
    return out


def _rms_255(a: np.ndarray, b: np.ndarray) -> float:
    finite = np.isfinite(a).all(axis=-1) & np.isfinite(b).all(axis=-1)
    if not finite.any():
        return float("inf")
    return float(np.sqrt(np.mean((a[finite] - b[finite]) ** 2)) * 255)


def attribute(
    scene: Scene,
    gbuffer: Any,
    image: np.ndarray,
    failing: np.ndarray,
    *,
    triangles: np.ndarray | None = None,
    base_dir: Any = None,
) -> Attribution:
    """The change of one term (:data:`CHANGES`) that brings the reference closest to ``image``
    (H, W, 4 uint8) on the ``failing`` pixels of the G-buffer it was judged on; per vertex
    ``triangles`` is each pixel's triangle index (as for the reference)."""
    failing = np.asarray(failing, dtype=bool) & np.asarray(gbuffer.covered, dtype=bool)
    count = int(failing.sum())
    if count == 0 or scene.lighting.model == "toon":
        note = "toon picks a band, it sums no terms" if count else "no failing pixel"
        return Attribution(count, None, 0.0, 0.0, note=note)
    if getattr(scene.lighting, "color_material", "off") != "off":  # the terms here use the material's colours
        return Attribution(count, None, 0.0, 0.0, note="a colour material's vertex colours are not attributed")
    lights = view_lights(scene)
    world = tuple(view_light(light, np.eye(4)) for light in scene.lights)
    drawn = np.asarray(image, dtype=np.float64)[failing][:, :3] / 255.0
    residuals = []
    per_vertex = scene.lighting.frequency == "per_vertex" and triangles is not None
    solved: dict[int, Any] = {}  # each object's pixel triangles, for every change
    for change in candidate_changes(len(lights), per_vertex):
        colour = _changed_image(scene, gbuffer, failing, change, lights, world, base_dir, triangles, solved)
        residuals.append((_rms_255(colour, drawn), change))
    unchanged = residuals[0][0]
    ranked = sorted(residuals[1:], key=lambda item: item[0])
    best, runner_up = ranked[0], ranked[1] if len(ranked) > 1 else (float("inf"), UNCHANGED)
    if not best[0] <= EXPLAINED_SHARE * unchanged:
        return Attribution(count, None, best[0], unchanged, best[1].label, "no single term explains them")
    return Attribution(count, best[1], best[0], unchanged, runner_up[1].label)


NORMAL_OFF_DEGREES = 1.0
"""A G-buffer's normals further than this (RMS) from the mesh's, interpolated, are not the
mesh's: float32 normals of one surface agree within 1e-4 degrees (visibility.NORMAL_SPLIT_DEGREES)."""


def _angles(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    cos = ref.dot(ref.normalize_or_zero(a), ref.normalize_or_zero(b))
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def attribute_normals(
    scene: Scene, gbuffer: Any, pixels: np.ndarray, triangles: np.ndarray, *, base_dir: Any = None
) -> Attribution | None:
    """Per pixel the reference lights the G-buffer's own normal, so a wrong vertex stage that
    feeds image and G-buffer alike passes against it; a pair still fails. On such a pair's
    failing ``pixels``, this compares the G-buffer's normals with the mesh's (the CPU's normal
    matrix, interpolated in the pixel's triangle) and with the model-view matrix's (the wrong
    space): None when they are the mesh's."""
    pixels = np.asarray(pixels, dtype=bool) & np.asarray(gbuffer.covered, dtype=bool)
    if not pixels.any():
        return None
    right, wrong = [], []
    for index in np.unique(np.asarray(gbuffer.object_index)[pixels]):
        mine = pixels & (np.asarray(gbuffer.object_index) == index)
        obj = scene.objects[int(index)]
        normal = np.asarray(gbuffer.normal, dtype=np.float64)[mine]
        vertices = gbuffer_reference.pixel_triangles(
            scene,
            obj,
            np.asarray(gbuffer.position, np.float64)[mine],
            normal,
            np.asarray(triangles)[mine],
            base_dir,
            mine.shape[0],
        )
        mesh = resolve_mesh(obj, None if base_dir is None else str(base_dir))
        model_view = (mesh.normals if mesh.normals is not None else np.zeros_like(mesh.positions)) @ (
            object_matrices(scene, obj)[0][:3, :3].T
        )
        valid = vertices.valid
        right.append(_angles(normal, vertices.interpolate(ref.normalize_or_zero(vertices.n_view)))[valid])
        wrong.append(_angles(normal, vertices.interpolate(ref.normalize_or_zero(model_view)))[valid])
    off, space = (float(np.sqrt(np.mean(np.concatenate(x) ** 2))) for x in (right, wrong))
    count = int(pixels.sum())
    if not off > NORMAL_OFF_DEGREES:
        return None
    note = "the G-buffer's normals, which the reference lights per pixel"
    if space <= EXPLAINED_SHARE * off:
        return Attribution(count, Change("normal", "in the wrong space"), space, off, note=note, unit=" degrees")
    return Attribution(count, Change("normal", "not the mesh's"), off, off, note=note, unit=" degrees")
