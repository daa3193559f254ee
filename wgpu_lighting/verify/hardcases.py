"""The numerical hard cases (docs/spec.md section 8, issue #6): inputs on which the naive formula gives
NaN, Inf or a wrong colour, and what every backend must do instead.

Each :class:`HardCase` names a scene of the registry (tag ``hard-case``; :mod:`wgpu_lighting.scene.library`),
says what goes wrong naively, which guard prevents it, the behaviour expected, and the error
bound every backend is held to. :func:`run_case` renders it on a backend and judges it:

- no NaN or Inf in the float output (``render_float``, rgba32float: an rgba8 target would turn
  NaN into 0 and hide it);
- the float output against the float64 reference evaluated on that backend's own G-buffer
  pixels: relative error ``|gpu - ref| / max(1, |ref|)`` per channel <= ``float_bound``;
- the rgba8 output against the clamped reference: at most ``unorm_bound`` levels of 255;
- the case's own expectation (``expect``), e.g. "the toon band is exactly the second one".

Pixels where float32 may legally fall on either side of a discontinuity (a toon threshold, a
spot cone's edge) are left out of the reference comparison and counted (``ambiguous``).

Some inputs cannot be a stored scene: meshes made in memory (degenerate triangles, cancelling
face normals: a scene file cannot hold an in-memory Mesh) and values the registry's rules keep
out (shininess 0 or 10000: registered phong scenes have shininess 16..64). Those cases build
their scene here (``build``) or derive it from a registered one (``derive``), and say so.
NaN and Inf inputs never make a scene at all: those cases check that validation rejects them
with an error naming the field (``validate``).

:func:`run_all` runs every case on the chosen backends; :func:`table` and :func:`markdown` print
the result (``wgpu-lighting hardcases``; docs/hard-cases.md is that command's output).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .. import geometry
from ..backends import DEFAULT_HARD_CASES, get_renderer
from ..errors import BackendUnavailable, LightingError, SceneError
from ..frame.plan import plan_frame
from ..geometry.mesh import Mesh
from ..scene.files import loads_scene
from ..scene.library import BACKGROUND, GOLD, KEY_LIGHT, compose, get_scene, offset_camera, rotate
from ..scene.meshes import resolve_mesh
from ..scene.model import Lighting, NormalSource, PointLight, Scene, SceneObject, SpotLight
from ..shading import reference
from ..shading.transforms import object_matrices, view_from_world, view_lights
from . import gbuffer_reference, metrics

SIZE = (96, 96)
"""Image size of every case: small, as the suite runs in the tests."""
BACKENDS = DEFAULT_HARD_CASES
FLOAT_BOUND = 1e-5
"""The default float relative bound: float32 rounding through the whole equation (tests/shading/test_accuracy.py)."""
UNORM_BOUND = 2.0
"""The default rgba8 bound, in levels of 255: float32 error moving a value across a rounding boundary."""
SPOT_EDGE_AMBIGUITY = 1e-5
"""Pixels whose cos(angle to the spot axis) is this close to cos(cutoff) may fall either side
(toon's band thresholds: metrics.TOON_THRESHOLD_TOLERANCE)."""


# --- what a case is ---------------------------------------------------------------------------


@dataclass
class Context:
    """What a case's expectation sees on one backend."""

    backend: str
    renderer: Any
    scene: Scene
    size: tuple[int, int]
    gbuffer: Any
    image: np.ndarray  # float output, (H, W, 4) float32
    unorm: np.ndarray  # rgba8 output, (H, W, 4) uint8
    reference: np.ndarray  # unclamped float64 reference on gbuffer pixels
    judged: np.ndarray  # pixels compared with the reference


Expectation = Callable[[Context], tuple[dict[str, float], list[str]]]
"""(measured values, failure lines) of a case's own rule on one backend."""


@dataclass(frozen=True)
class HardCase:
    name: str
    scene: str | None
    naive: str
    guard: str
    expected: str
    float_bound: float = FLOAT_BOUND
    unorm_bound: float = UNORM_BOUND
    bound_note: str = ""
    derive: Callable[[Scene], Scene] | None = None
    build: Callable[[], Scene] | None = None
    ambiguous: Callable[[Scene, Any], np.ndarray] | None = None
    expect: Expectation | None = None
    validate: Callable[[], tuple[str, str]] | None = None  # -> (expected path, raised message)

    def make_scene(self) -> Scene:
        if self.build is not None:
            return self.build()
        assert self.scene is not None, f"{self.name}: a case names a scene or builds one"
        scene = get_scene(self.scene)
        return self.derive(scene) if self.derive is not None else scene

    @property
    def bound(self) -> str:
        if self.validate is not None:
            return "SceneError naming the field"
        text = f"float rel <= {self.float_bound:.0e}, rgba8 <= {self.unorm_bound:g}/255"
        return text + (f" ({self.bound_note})" if self.bound_note else "")


@dataclass
class BackendResult:
    backend: str
    passed: bool
    measured: dict[str, float] = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)
    note: str = ""
    seconds: float = 0.0

    def summary(self) -> str:
        if self.note and not self.measured:
            return self.note
        m = self.measured
        parts = []
        if "float_rel" in m:
            parts.append(f"rel {m['float_rel']:.1e}")
        if "unorm_255" in m:
            parts.append(f"{m['unorm_255']:.0f}/255")
        parts += [f"{k} {_fmt(v)}" for k, v in m.items() if k not in ("float_rel", "unorm_255", "nonfinite")]
        return ", ".join(parts)

    def to_dict(self) -> dict[str, Any]:
        return {
            "passed": self.passed,
            "measured": self.measured,
            "failures": self.failures,
            "note": self.note,
            "seconds": round(self.seconds, 3),
        }


def _fmt(value: float) -> str:
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if float(value).is_integer() and abs(value) < 1e6:
        return str(int(value))
    return f"{value:.2e}" if abs(value) < 1e-2 or abs(value) >= 1e4 else f"{value:.3g}"


# --- reference on a G-buffer ------------------------------------------------------------------


def reference_on(scene: Scene, gbuffer: Any) -> np.ndarray:
    """Unclamped float64 reference (per pixel) on a G-buffer; background where nothing is drawn."""
    return gbuffer_reference.shade_gbuffer(scene, gbuffer, clamp=False)


def lit_normals(scene: Scene, gbuffer: Any) -> np.ndarray:
    n = gbuffer.normal.astype(np.float64)
    if scene.lighting.two_sided:
        n = np.where(gbuffer.facing[..., None], n, -n)
    return reference.normalize_or_zero(n)


def spot_edge_pixels(scene: Scene, gbuffer: Any) -> np.ndarray:
    """Pixels within SPOT_EDGE_AMBIGUITY of a spot cone's edge."""
    near = np.zeros(gbuffer.covered.shape, bool)
    p = gbuffer.position.astype(np.float64)
    for light in view_lights(scene):
        if light.kind != "spot":
            continue
        l_view = reference.normalize_or_zero(light.position[:3] - p)
        cos_angle = reference.dot(-l_view, light.spot_direction[:3])
        near |= np.abs(cos_angle - light.cos_cutoff) < SPOT_EDGE_AMBIGUITY
    return near & gbuffer.covered


def toon_threshold_pixels(scene: Scene, gbuffer: Any) -> np.ndarray:
    """Toon pixels near a band threshold (metrics.near_toon_threshold), but for those exactly on one."""
    intensity = gbuffer_reference.toon_intensity_gbuffer(scene, gbuffer)
    near = metrics.near_toon_threshold(intensity, scene.lighting.toon_thresholds)
    # the case's own pixels sit exactly on a threshold on purpose: judge those, not drop them
    exact = np.isin(intensity, np.asarray(scene.lighting.toon_thresholds, dtype=np.float32).astype(np.float64))
    return near & ~exact & gbuffer.covered


# --- the case-specific expectations -----------------------------------------------------------


def _sphere_local_normals(ctx: Context) -> tuple[np.ndarray, ...]:
    """(mask, gpu n_view, exact sphere normal in view space by the inverse transpose, exact local
    normal, upper 3x3 of view_from_local) for object 0, a unit sphere: the local normal at a
    pixel is its local position's direction."""
    view_from_local, _, _ = object_matrices(ctx.scene, ctx.scene.objects[0])
    m3 = view_from_local[:3, :3]
    mask = ctx.gbuffer.covered & (ctx.gbuffer.object_index == 0)
    p_view = ctx.gbuffer.position[mask].astype(np.float64)
    p_local = (p_view - view_from_local[:3, 3]) @ np.linalg.inv(m3).T
    n_local = reference.normalize_or_zero(p_local)
    exact = reference.normalize_or_zero(n_local @ np.linalg.inv(m3))  # (M^-T n)^T = n^T M^-1
    return mask, ctx.gbuffer.normal[mask].astype(np.float64), exact, n_local, m3


def _angle_degrees(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.degrees(
        np.arccos(np.clip(reference.dot(reference.normalize_or_zero(a), reference.normalize_or_zero(b)), -1, 1))
    )


def expect_normals_follow_inverse_transpose(limit_degrees: float):
    def check(ctx: Context):
        mask, n_gpu, exact, n_local, m3 = _sphere_local_normals(ctx)
        # back in local space the tessellation error is what it is on the unit sphere
        n_gpu_local = n_gpu @ m3  # M^T n_view (row form)
        ours = np.percentile(_angle_degrees(n_gpu_local, n_local), 99)
        naive = np.percentile(_angle_degrees(n_local @ m3.T, exact), 99)  # n transformed by M itself
        failures = (
            [] if ours <= limit_degrees else [f"normals off by {ours:.2f} deg (99th percentile) > {limit_degrees}"]
        )
        return {"normal_deg_p99": ours, "naive_M_deg_p99": naive}, failures

    return check


def expect_mirror_faces_outwards(ctx: Context):
    mask = ctx.gbuffer.covered
    front = float(ctx.gbuffer.facing[mask].mean())
    towards_eye = float(
        (
            reference.dot(ctx.gbuffer.normal[mask].astype(np.float64), -ctx.gbuffer.position[mask].astype(np.float64))
            > 0
        ).mean()
    )
    failures = []
    if front < 0.999:
        failures.append(f"only {front:.2%} of the mirrored sphere's pixels are front faces")
    if towards_eye < 0.99:
        failures.append(f"only {towards_eye:.2%} of its normals face the eye")
    return {"front_share": front, "normals_to_eye": towards_eye}, failures


def expect_singular_disc_normal(ctx: Context):
    view_from_local, normal, _ = object_matrices(ctx.scene, ctx.scene.objects[0])
    disc = reference.normalize_or_zero(geometry.cofactor(view_from_local) @ np.array([0.0, 1.0, 0.0]))
    n = ctx.gbuffer.normal[ctx.gbuffer.covered].astype(np.float64)
    off = float(np.abs(np.abs(reference.dot(n, disc)) - 1.0).max()) if len(n) else 1.0
    try:
        with np.errstate(all="ignore"):
            naive = np.linalg.inv(view_from_local[:3, :3]).T
        naive_finite = float(np.isfinite(naive).all())
    except np.linalg.LinAlgError:
        naive_finite = 0.0
    failures = [] if off <= 1e-5 else [f"normals are {off:.2e} off the disc's normal"]
    return {"disc_normal_err": off, "naive_inverse_finite": naive_finite}, failures


def expect_shininess_zero(ctx: Context):
    """x^0 = 1: the highlight is s_m s_l wherever N.L > 0; naive pow(0, 0) = 0 where N.H <= 0."""
    light = view_lights(ctx.scene)[0]
    mask = ctx.gbuffer.covered
    n = lit_normals(ctx.scene, ctx.gbuffer)[mask]
    p = ctx.gbuffer.position[mask].astype(np.float64)
    l_view = light.position[:3]
    v = reference.view_vector(p, ctx.scene.lighting.local_viewer)
    h = reference.half_vector(l_view, v)
    lost = (reference.dot(n, l_view) > 0) & (reference.dot(n, h) <= 0)
    return {"pixels_naive_0^0": int(lost.sum())}, []


def expect_no_leak(ctx: Context):
    """Where N.L <= 0 the pixel holds no highlight; naive (no gate) Phong would add max(R.V, 0)^s."""
    light = view_lights(ctx.scene)[0]
    obj = ctx.scene.objects[0]
    mask = ctx.gbuffer.covered
    n = lit_normals(ctx.scene, ctx.gbuffer)[mask]
    p = ctx.gbuffer.position[mask].astype(np.float64)
    l_view = light.position[:3]
    behind = reference.dot(n, l_view) <= 0
    v = reference.view_vector(p, True)
    leak = reference.safe_pow(
        reference.dot(reference.reflect_vector(n, np.broadcast_to(l_view, n.shape)), v), obj.material.shininess
    ) * max(obj.material.specular)
    ambient_only = np.asarray(obj.material.emission) + np.asarray(obj.material.ambient) * np.asarray(
        ctx.scene.lighting.global_ambient
    )
    got = ctx.image[mask][behind][:, :3]
    worst = float(np.abs(got - ambient_only).max()) if behind.any() else 0.0
    failures = [] if worst <= 1e-6 else [f"pixels behind the light differ from ambient by {worst:.2e}"]
    return {
        "behind_px": int(behind.sum()),
        "naive_leak": float(leak[behind].max()) if behind.any() else 0.0,
        "behind_err": worst,
    }, failures


def expect_half_vector_zero(ctx: Context):
    light = view_lights(ctx.scene)[0]
    exact = bool(np.array_equal(light.position[:3].astype(np.float32), np.array([0, 0, -1], dtype=np.float32)))
    return {"L+V_exactly_0": float(exact)}, ([] if exact else ["the scene no longer has L = -V exactly"])


def expect_grazing(ctx: Context):
    """N.L is exactly 0 for the first light; a `>=` gate would add (N.H)^s s_m s_l."""
    light = view_lights(ctx.scene)[0]
    mask = ctx.gbuffer.covered
    n = lit_normals(ctx.scene, ctx.gbuffer)[mask]
    p = ctx.gbuffer.position[mask].astype(np.float64)
    l_view = light.position[:3]
    exact = float((np.abs(reference.dot(n, l_view)) == 0.0).mean())
    h = reference.half_vector(l_view, reference.view_vector(p, ctx.scene.lighting.local_viewer))
    material = ctx.scene.objects[0].material
    leak = float((reference.safe_pow(reference.dot(n, h), material.shininess) * max(material.specular)).max())
    failures = [] if exact == 1.0 else [f"N.L is exactly 0 on only {exact:.2%} of pixels"]
    return {"N.L_exactly_0": exact, "naive_gate_leak": leak}, failures


def expect_attenuation_capped(ctx: Context):
    light = view_lights(ctx.scene)[0]
    top = float(ctx.image[ctx.gbuffer.covered][:, :3].max())
    cap = 1.0 / reference.ATTENUATION_MIN_DENOMINATOR
    d = np.linalg.norm(ctx.gbuffer.position[ctx.gbuffer.covered].astype(np.float64) - light.position[:3], axis=1)
    uncapped = float((1.0 / (light.attenuation[2] * d * d)).max() * max(light.diffuse))  # naive factor x colour
    failures = [] if top <= 2.0 * cap * max(light.diffuse) + 1.0 else [f"float output reaches {top:.3g}: not capped"]
    return {"float_max": top, "naive_uncapped": uncapped}, failures


def expect_only_emission_and_ambient(ctx: Context):
    obj = ctx.scene.objects[0]
    base = np.asarray(obj.material.emission) + np.asarray(obj.material.ambient) * np.asarray(
        ctx.scene.lighting.global_ambient
    )
    worst = float(np.abs(ctx.image[ctx.gbuffer.covered][:, :3] - base).max())
    failures = [] if worst <= 3e-6 else [f"{worst:.2e} away from emission + global ambient"]
    return {"from_e+a": worst}, failures


def expect_on_surface(ctx: Context):
    """d = 0 at the plane's centre vertex: per vertex, L = N there (full diffuse), finite."""
    scene = ctx.scene
    measured: dict[str, float] = {}
    failures: list[str] = []
    mesh = resolve_mesh(scene.objects[0])
    view_from_local, normal, _ = object_matrices(scene, scene.objects[0])
    p_view = mesh.positions @ view_from_local[:3, :3].T + view_from_local[:3, 3]
    n_view = mesh.normals @ normal.T
    light = view_lights(scene)[0]
    at_light = np.flatnonzero((p_view.astype(np.float32) == light.position[:3].astype(np.float32)).all(axis=1))
    measured["vertices_at_d0"] = len(at_light)
    if not len(at_light):
        failures.append("no vertex sits exactly on the light")
    want, _ = reference.shade_vertices(p_view, n_view, **reference.scene_parts(scene, 0))
    if hasattr(ctx.renderer, "vertex_values"):
        got, _ = ctx.renderer.vertex_values(scene)
        measured["vertex_err"] = float(np.abs(got - want).max())
        measured["vertex_nonfinite"] = int((~np.isfinite(got)).sum())
    elif getattr(ctx.gbuffer, "triangle", None) is not None:
        per_vertex = gbuffer_reference.shade_gbuffer(scene, ctx.gbuffer, triangles=ctx.gbuffer.triangle)
        judged = ctx.gbuffer.covered & np.isfinite(per_vertex).all(axis=-1)  # NaN: no valid triangle
        got = _float_image(ctx.renderer, scene, ctx.size)
        measured["vertex_err"] = float(np.abs(got - per_vertex)[judged].max())
        measured["vertex_nonfinite"] = int((~np.isfinite(got)).sum())
    if measured.get("vertex_err", 0.0) > 1e-5 or measured.get("vertex_nonfinite", 0):
        failures.append(
            f"per-vertex values off by {measured.get('vertex_err')} (nonfinite {measured.get('vertex_nonfinite')})"
        )
    return measured, failures


def expect_toon_band(band: int):
    def check(ctx: Context):
        colour = np.asarray(ctx.scene.lighting.toon_colours[band], dtype=np.float32)
        got = ctx.image[ctx.gbuffer.covered & (ctx.gbuffer.object_index == 0)][:, :3]
        share = float((got == colour).all(axis=1).mean())
        return {"exact_band_share": share}, ([] if share == 1.0 else [f"only {share:.2%} of pixels in band {band}"])

    return check


def expect_kept_above_one(ctx: Context):
    mask = ctx.gbuffer.covered
    top = float(ctx.image[mask][:, :3].max())
    clipped = np.clip(ctx.reference[mask], 0, 1)
    unorm_err = float(np.abs(ctx.unorm[mask] / 255.0 - clipped).max() * 255)
    failures = [] if top > 1.5 else [f"float output tops at {top:.3f}: values above 1 were clamped"]
    return {"float_max": top, "rgba8_vs_clamped": unorm_err}, failures


def world_space_float32(scene: Scene, gbuffer: Any) -> np.ndarray:
    """What a world-space float32 evaluation gives at the G-buffer pixels (one point light,
    Blinn-Phong): positions, light and eye in world coordinates cast to float32 before the
    subtractions. Object 0 only; the naive twin of lighting in eye space."""
    f = np.float32
    world_from_view = np.linalg.inv(view_from_world(scene.camera))
    mask = gbuffer.covered
    p_view = gbuffer.position[mask].astype(np.float64)
    p_world = (p_view @ world_from_view[:3, :3].T + world_from_view[:3, 3]).astype(f)
    n_world = (gbuffer.normal[mask].astype(np.float64) @ world_from_view[:3, :3].T).astype(f)
    light = scene.lights[0]
    if not isinstance(light, PointLight | SpotLight):
        raise ValueError(f"world_space_float32 needs a point or spot light, not a {type(light).__name__}")
    obj = scene.objects[0]
    m = obj.material
    light_world = np.asarray(light.position, dtype=f)
    eye = np.asarray(scene.camera.eye, dtype=f)

    def unit(v):
        return v / np.sqrt((v * v).sum(-1, keepdims=True)).astype(f)

    to_light = light_world - p_world
    d = np.sqrt((to_light * to_light).sum(-1)).astype(f)
    l_w, v_w, n_w = unit(to_light), unit(eye - p_world), unit(n_world)
    h = unit(l_w + v_w)
    n_dot_l = (n_w * l_w).sum(-1)
    k = np.asarray(light.attenuation, dtype=f)
    att = f(1) / (k[0] + k[1] * d + k[2] * d * d)
    spec = np.where(n_dot_l > 0, np.maximum((n_w * h).sum(-1), 0) ** f(m.shininess), 0).astype(f)
    colour = (
        np.asarray(m.emission, f)
        + np.asarray(m.ambient, f) * np.asarray(scene.lighting.global_ambient, f)
        + att[:, None]
        * (
            np.asarray(m.ambient, f) * np.asarray(light.ambient, f)
            + np.maximum(n_dot_l, 0)[:, None] * np.asarray(m.diffuse, f) * np.asarray(light.diffuse, f)
            + spec[:, None] * np.asarray(m.specular, f) * np.asarray(light.specular, f)
        )
    )
    out = np.zeros(gbuffer.covered.shape + (3,), np.float32)
    out[mask] = colour
    return out


def expect_eye_space_wins(ctx: Context):
    mask = ctx.judged
    world = world_space_float32(ctx.scene, ctx.gbuffer)
    want = ctx.reference[..., :3]
    world_err = float((np.abs(world - want) / np.maximum(1.0, np.abs(want)))[mask].max())
    ours = float((np.abs(ctx.image[..., :3] - want) / np.maximum(1.0, np.abs(want)))[mask].max())
    failures = (
        []
        if world_err >= 10 * ours
        else [f"world-space float32 ({world_err:.1e}) is not clearly worse than ours ({ours:.1e})"]
    )
    return {"world_f32_rel": world_err}, failures


# --- scenes the registry cannot hold ----------------------------------------------------------


def degenerate_mesh() -> Mesh:
    """A 6 x 6 grid on z = 0 with degenerate triangles woven in: repeated corners, collinear
    corners, and a triangle of three equal points."""
    plane = geometry.plane(size=2.4, divisions=6)
    tris = plane.indices.astype(np.int64)
    row = 7  # vertices per grid row
    extra = [(0, 0, 1), (8, 8, 8), (0, 1, 2), (row * 3, row * 3 + 1, row * 3 + 2), (16, 17, 16), (24, 32, 40)]
    return Mesh(plane.positions, np.vstack([tris, np.array(extra)]), None, "degenerate_grid")


def _scene_with(mesh: Mesh, normals: NormalSource, **kwargs) -> Scene:
    model = compose(rotate((1.0, 0.0, 0.0), -30.0), rotate((0.0, 1.0, 0.0), 15.0))
    return Scene(
        objects=(SceneObject(mesh, model=model, material=GOLD, normals=normals, name=mesh.name),),
        lights=(KEY_LIGHT,),
        camera=offset_camera((0.3, 0.45, 3.9)),
        background=BACKGROUND,
        **kwargs,
    )


def degenerate_scene() -> Scene:
    return replace(_scene_with(degenerate_mesh(), "uniform"), name="hard_degenerate_triangles")


def degenerate_face_scene() -> Scene:
    return replace(_scene_with(degenerate_mesh(), "face"), name="hard_degenerate_faces")


def cancelling_mesh() -> Mesh:
    """A grid and its reversed copy on the same vertices: at every vertex the face normals cancel."""
    plane = geometry.plane(size=2.4, divisions=6)
    tris = plane.indices.astype(np.int64)
    return Mesh(plane.positions, np.vstack([tris, tris[:, ::-1]]), None, "cancelling_sheet")


def cancelling_scene() -> Scene:
    return replace(
        _scene_with(cancelling_mesh(), "uniform", lighting=Lighting(two_sided=True)), name="hard_cancelling_normals"
    )


def expect_mesh_normals_finite(ctx: Context):
    mesh = resolve_mesh(ctx.scene.objects[0])
    normals = mesh.normals
    assert normals is not None, "resolve_mesh gives every mesh the normals its object asks for"
    finite = bool(np.isfinite(normals).all())
    unit = float(np.abs(np.linalg.norm(normals, axis=1) - 1).max())
    with np.errstate(all="ignore"):
        e1 = mesh.positions[mesh.indices[:, 1]] - mesh.positions[mesh.indices[:, 0]]
        e2 = mesh.positions[mesh.indices[:, 2]] - mesh.positions[mesh.indices[:, 0]]
        c = np.cross(e1, e2)
        naive = c / np.linalg.norm(c, axis=1, keepdims=True)
    failures = [] if finite and unit < 1e-9 else ["mesh normals are not finite unit vectors"]
    return {"naive_nan_faces": int(np.isnan(naive).any(axis=1).sum()), "normal_unit_err": unit}, failures


def expect_cancelled_normals(ctx: Context):
    mesh = resolve_mesh(ctx.scene.objects[0])
    faces = np.zeros((mesh.vertex_count, 3))
    n_face = geometry.face_normals(mesh.positions, mesh.indices)
    np.add.at(faces, mesh.indices.astype(np.int64).ravel(), np.repeat(n_face, 3, axis=0))
    cancelled = int((np.linalg.norm(faces, axis=1) < 1e-9).sum())
    assert mesh.normals is not None, "resolve_mesh gives every mesh the normals its object asks for"
    finite = bool(np.isfinite(mesh.normals).all())
    failures = [] if finite else ["vertex normals hold NaN"]
    return {"cancelled_vertices": cancelled}, failures


# --- NaN and Inf inputs: validation -------------------------------------------------------------


def _expect_error(path: str, action: Callable[[], Any]) -> Callable[[], tuple[str, str]]:
    def run() -> tuple[str, str]:
        try:
            action()
        except SceneError as error:
            return path, str(error)
        return path, ""

    return run


def _toml(body: str) -> Callable[[], Any]:
    return lambda: loads_scene(body)


_TOML_OBJECT = '[[objects]]\nmesh = { builtin = "cube" }\n'


def _mesh_with(positions=None, normals=None) -> Mesh:
    base = geometry.plane()
    p = np.array(base.positions) if positions is None else positions
    n = np.array(base.normals) if normals is None else normals
    return Mesh(p, base.indices, n, "plane")


def _nan_positions() -> Any:
    p = np.array(geometry.plane().positions)
    p[2, 1] = np.nan
    return _mesh_with(positions=p)


def _inf_normals() -> Any:
    n = np.array(geometry.plane().normals)
    n[3, 0] = np.inf
    return _mesh_with(normals=n)


# --- the cases --------------------------------------------------------------------------------


def _shininess(value: float) -> Callable[[Scene], Scene]:
    def derive(scene: Scene) -> Scene:
        objects = tuple(replace(o, material=replace(o.material, shininess=value)) for o in scene.objects)
        return replace(scene, objects=objects, name=f"{scene.name}_{value:g}")

    return derive


CASES: tuple[HardCase, ...] = (
    HardCase(
        "degenerate_triangles",
        None,
        "normalize(cross) of a zero-area triangle is NaN; summed into vertex normals, NaN spreads",
        "geometry: degenerate faces get the zero normal and no weight; normalize_or_zero in the shaders",
        "Finite unit vertex normals; the degenerate triangles draw nothing; the grid lit as without them.",
        build=degenerate_scene,
        expect=expect_mesh_normals_finite,
    ),
    HardCase(
        "degenerate_faces",
        None,
        "flat shading gives a zero-area triangle the NaN (or zero) face normal",
        "geometry.flat_shaded: FALLBACK_NORMAL (0, 0, 1) for degenerate faces",
        "Finite normals everywhere; the image equals the reference.",
        build=degenerate_face_scene,
        expect=expect_mesh_normals_finite,
    ),
    HardCase(
        "sliver_triangles",
        "hard_sliver_triangles",
        "cross products of float32 edges of 1024-to-1 slivers lose digits: wrong flat normals",
        "face normals in float64 from edges divided by their largest component",
        "Flat-shaded slivers as lit as a smooth sphere would be, face by face.",
        expect=expect_mesh_normals_finite,
    ),
    HardCase(
        "cancelling_normals",
        None,
        "a vertex whose face normals sum to zero: normalize(0) is NaN",
        "geometry.vertex_normals: sums below CANCELLED fall back to the largest face's normal",
        "Every vertex gets +z (the first, largest face); the sheet is lit two-sided, finite.",
        build=cancelling_scene,
        expect=expect_cancelled_normals,
    ),
    HardCase(
        "nonuniform_scale",
        "hard_nonuniform_scale",
        "normals moved by M itself lean towards the stretched axis (tens of degrees off)",
        "normal matrix = sign(det) cofactor(M), rescaled to norm sqrt(3) (no inverse, no overflow)",
        "Normals follow the inverse transpose to within the tessellation's own error.",
        expect=expect_normals_follow_inverse_transpose(3.0),
    ),
    HardCase(
        "mirror",
        "hard_mirror",
        "det < 0 flips the winding: front faces read as back (teal) and the cofactor points inwards",
        "Object.mirrored flips is_front; sign(det) fixes the cofactor's direction",
        "The mirrored sphere shows its orange front, normals towards the eye.",
        expect=expect_mirror_faces_outwards,
    ),
    HardCase(
        "singular_matrix",
        "hard_singular_matrix",
        "inverse transpose of a matrix with det 0: division by zero, Inf and NaN normals",
        "cofactor matrix: finite for singular M; here every normal is the disc's",
        "A flat disc lit with the disc's normal, finite.",
        expect=expect_singular_disc_normal,
    ),
    HardCase(
        "shininess_0",
        "hard_shininess",
        "pow(0, 0) is 0 on llvmpipe: the highlight vanishes where N.H <= 0",
        "safe_pow: exponent 0 gives 1 (x^0 = 1 for x >= 0)",
        "The highlight is s_m s_l wherever N.L > 0 (the gate still holds).",
        derive=_shininess(0.0),
        expect=expect_shininess_zero,
    ),
    HardCase(
        "shininess_10000",
        "hard_shininess",
        "x^s multiplies the float32 error of N.H by s",
        "safe_pow; nothing can guard float32 itself, so the bound is s * 6e-8",
        "A pin-point highlight; finite; error within s times float32's epsilon.",
        float_bound=10000 * 6e-8,
        bound_note="s * 6e-8",
        derive=_shininess(10000.0),
    ),
    HardCase(
        "light_behind",
        "hard_light_behind",
        "without the gate, Phong adds max(R.V, 0)^s where the light is behind the surface",
        "specular_gate: f = 1 only if N.L > 0",
        "Pixels facing away from the light hold exactly emission + ambient.",
        expect=expect_no_leak,
    ),
    HardCase(
        "v_equals_minus_l",
        "hard_v_minus_l",
        "H = normalize(L + V) = normalize(0) is NaN",
        "half_vector uses normalize_or_zero: H = 0, so N.H = 0",
        "No highlight (0^s = 0); silhouette pixels with N.L > 0 stay finite.",
        expect=expect_half_vector_zero,
    ),
    HardCase(
        "light_on_surface",
        "hard_light_on_surface",
        "d = 0: L = normalize(0) is NaN, and 1/(k0 + k1 d + k2 d^2) divides by zero when k0 = 0",
        "towards_light: L = N at d = 0; attenuation's floor 1e-6",
        "The vertex under the light gets full diffuse, finite; per-vertex values match the reference.",
        expect=expect_on_surface,
    ),
    HardCase(
        "attenuation_tiny",
        "hard_attenuation_tiny",
        "k = (0, 0, 1e-12): 1 / (1e-12 d^2) is 1e11 here and Inf as d -> 0",
        "attenuation: denominator floored at 1e-6 (factor <= 1e6)",
        "Factor exactly 1e6 (light colour 1e-6 brings it back to ~1); uncapped it would be 1e5 bright.",
        expect=expect_attenuation_capped,
    ),
    HardCase(
        "attenuation_huge",
        "hard_attenuation_huge",
        "none numerically; the check is that the light really vanishes (factor 1e-6)",
        "attenuation scales the light's ambient too (docs/spec.md section 2)",
        "Emission + global ambient only, within 3e-6.",
        expect=expect_only_emission_and_ambient,
    ),
    HardCase(
        "spot_cutoff_0",
        "hard_spot_cutoff_0",
        "cos(0) = 1: only the axis is inside; dot(-L, axis) rounds to either side of 1",
        "the cone test uses >=, so the axis itself stays inside",
        "The floor is dark but for the axis; no NaN.",
        ambiguous=spot_edge_pixels,
    ),
    HardCase(
        "spot_cutoff_90",
        "hard_spot_cutoff_90",
        "math.cos(90 deg) = 6e-17, not 0: points 90 deg off the axis fall outside",
        "transforms.cos_degrees gives exactly 0 at 90",
        "A half-space lit; the edge pixels are ambiguous and counted.",
        ambiguous=spot_edge_pixels,
    ),
    HardCase(
        "spot_cutoff_180",
        "hard_spot_cutoff_180",
        "treated as a cone, cos(180) = -1 would still apply the exponent",
        "cutoff 180 is a point light (effective kind 'point', no spot term)",
        "Lit like a point light: exponent ignored.",
    ),
    HardCase(
        "spot_exponent_0",
        "hard_spot_exponent_0",
        "pow(cos, 0) with cos = 0 at the cone's edge is 0 on llvmpipe",
        "safe_pow: exponent 0 gives 1",
        "Uniform light inside the cone.",
        ambiguous=spot_edge_pixels,
    ),
    HardCase(
        "spot_exponent_128",
        "hard_spot_exponent_128",
        "cos^128 multiplies float32's error of the cosine by 128",
        "safe_pow (base clamped at 0)",
        "A smooth tight falloff within 1e-5.",
    ),
    HardCase(
        "spot_cone_edge",
        "hard_spot_cone_edge",
        "points exactly on the edge: `>` puts them outside, and float32 rounds either way",
        "spot_effect tests cos >= cos(cutoff): the edge is inside (tests/shaders/test_wgsl_guards.py)",
        "Hard-edged pool; pixels within 1e-5 of the edge are ambiguous and counted.",
        ambiguous=spot_edge_pixels,
    ),
    HardCase(
        "grazing",
        "hard_grazing",
        "N.L = 0 exactly: a non-strict gate (N.L >= 0) lights a full (N.H)^s highlight",
        "strict specular_gate (N.L > 0); diffuse max(N.L, 0) is 0",
        "The grazing light adds exactly nothing; the fill light alone shows the plane.",
        expect=expect_grazing,
    ),
    HardCase(
        "far_from_origin",
        "hard_far_from_origin",
        "positions 1e5 out keep 0.008 units in float32: world-space L and V lose their digits",
        "view_from_local multiplied in float64 on the CPU; lighting in eye space, near the camera",
        "Eye space is as exact as at the origin; world-space float32 is not.",
        expect=expect_eye_space_wins,
    ),
    HardCase(
        "scale_tiny",
        "hard_scale_tiny",
        "lengths 1e-4: |v|^2 ~ 1e-8 (1e-38 at 1e-19 scale) nears the denormals llvmpipe flushes",
        "normalize_or_zero divides by the largest component first; normal matrix rescaled",
        "The same picture as at scale 1, within 1e-5.",
    ),
    HardCase(
        "scale_huge",
        "hard_scale_huge",
        "lengths 1e4: the cofactor grows as scale^2 (1e8), squared again in |n|^2",
        "normal_matrix rescaled to norm sqrt(3); normalize_or_zero scales first",
        "The same picture as at scale 1, within 1e-5.",
    ),
    HardCase(
        "toon_threshold",
        "hard_toon_threshold",
        "intensity exactly 1.0 = threshold: `>=` picks the top band",
        "toon_band uses strict > (the lecture's if chain); n = L exact in float32",
        "Every pixel of the plane gets the second band exactly; the ball its bands.",
        expect=expect_toon_band(1),
        ambiguous=toon_threshold_pixels,
    ),
    HardCase(
        "colours_above_1",
        "hard_bright_colours",
        "clamping in the shader loses HDR values; NaN would show as 0 in rgba8",
        "no clamp in per-pixel fragments: rgba8 clamps on write, float keeps the sum",
        "Float output above 1 (kept); rgba8 equals the clamped reference.",
        expect=expect_kept_above_one,
    ),
    HardCase(
        "nan_vertex",
        None,
        "NaN positions rasterize to nothing or everything; NaN in the G-buffer",
        "Mesh validation",
        "SceneError naming mesh.positions[row][col].",
        validate=_expect_error("plane.positions[2][1]", _nan_positions),
    ),
    HardCase(
        "inf_normal",
        None,
        "an Inf normal normalises to NaN",
        "Mesh validation",
        "SceneError naming the normal's row and column.",
        validate=_expect_error("plane.normals[3][0]", _inf_normals),
    ),
    HardCase(
        "nan_colour",
        None,
        "a NaN colour makes the whole object NaN (black in rgba8)",
        "Material validation",
        "SceneError naming objects[0].material.diffuse[1].",
        validate=_expect_error(
            "objects[0].material.diffuse[1]", _toml(_TOML_OBJECT + "[objects.material]\ndiffuse = [0.5, nan, 0.5]\n")
        ),
    ),
    HardCase(
        "inf_matrix",
        None,
        "an Inf in the model matrix makes every vertex NaN",
        "matrix4 validation",
        "SceneError naming objects[0].model[0][3].",
        validate=_expect_error(
            "objects[0].model[0][3]",
            _toml(
                _TOML_OBJECT
                + "model = [[1.0, 0.0, 0.0, inf], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]\n"
            ),
        ),
    ),
    HardCase(
        "nan_light",
        None,
        "a NaN light position makes L NaN everywhere",
        "light validation",
        "SceneError naming lights[0].position[0].",
        validate=_expect_error(
            "lights[0].position[0]", _toml(_TOML_OBJECT + '[[lights]]\nkind = "point"\nposition = [nan, 1.0, 2.0]\n')
        ),
    ),
)
"""Every hard case, in the order the table lists them."""


def case_names() -> tuple[str, ...]:
    return tuple(c.name for c in CASES)


def get_case(name: str) -> HardCase:
    for case in CASES:
        if case.name == name:
            return case
    raise SceneError("", f"unknown hard case {name!r}; known: {', '.join(case_names())}")


# --- running ----------------------------------------------------------------------------------


def _validation_result(validate: Callable[[], tuple[str, str]], backend: str) -> BackendResult:
    path, message = validate()
    if not message:
        return BackendResult(backend, False, failures=[f"accepted: no SceneError for {path}"], note="accepted")
    if path not in message:
        return BackendResult(backend, False, failures=[f"error does not name {path}: {message}"], note=message)
    return BackendResult(backend, True, note=f"rejected: {message}")


def _float_image(renderer: Any, scene: Scene, size: Sequence[int]) -> np.ndarray:
    """The unclamped rgba32float image of one scene (a plan through the backend contract)."""
    image = renderer.render(plan_frame(scene, size, outputs=("float",))).float_image
    assert image is not None, "a float plan's frame has its float image"
    return image


def run_case(case: HardCase, backend: str, renderer: Any, size: Sequence[int] = SIZE) -> BackendResult:
    """Render one case on one backend and judge it (see the module docstring)."""
    start = time.perf_counter()
    if case.validate is not None:
        result = _validation_result(case.validate, backend)
        result.seconds = time.perf_counter() - start
        return result
    width, height = (int(v) for v in size)
    frame_size = (width, height)
    scene = case.make_scene()
    per_pixel = scene.with_lighting(frequency="per_pixel")
    try:
        gbuffer = renderer.render(plan_frame(per_pixel, frame_size, outputs=("gbuffer",))).gbuffer
        both = renderer.render(plan_frame(per_pixel, frame_size, outputs=("float", "colour")))
        image, unorm = both.float_image, both.image
        extra_float = [_float_image(renderer, scene, frame_size)] if scene.lighting.frequency != "per_pixel" else []
    except LightingError as error:
        return BackendResult(backend, False, failures=[f"render failed: {error}"], seconds=time.perf_counter() - start)
    measured: dict[str, float] = {}
    failures: list[str] = []
    nonfinite = int(sum((~np.isfinite(f)).sum() for f in [image] + extra_float))
    nonfinite += int((~np.isfinite(gbuffer.position)).sum() + (~np.isfinite(gbuffer.normal)).sum())
    measured["nonfinite"] = nonfinite
    if nonfinite:
        failures.append(f"{nonfinite} NaN or Inf values in the float output or G-buffer")
    covered = int(gbuffer.covered.sum())
    if covered < 50:
        failures.append(f"only {covered} pixels covered")
    want = reference_on(per_pixel, gbuffer)
    judged = gbuffer.covered.copy()
    if case.ambiguous is not None:
        skip = case.ambiguous(per_pixel, gbuffer)
        judged &= ~skip
        measured["ambiguous_px"] = int(skip.sum())
    with np.errstate(invalid="ignore"):
        relative = np.abs(image.astype(np.float64) - want) / np.maximum(1.0, np.abs(want))
        unorm_err = np.abs(unorm / 255.0 - np.clip(want, 0.0, 1.0)) * 255
    measured["float_rel"] = float(np.nan_to_num(relative[judged], nan=np.inf).max()) if judged.any() else 0.0
    measured["unorm_255"] = float(unorm_err[judged].max()) if judged.any() else 0.0
    if measured["float_rel"] > case.float_bound:
        failures.append(f"float relative error {measured['float_rel']:.2e} > {case.float_bound:.0e}")
    if measured["unorm_255"] > case.unorm_bound + 1e-6:
        failures.append(f"rgba8 error {measured['unorm_255']:.2f}/255 > {case.unorm_bound:g}/255")
    if case.expect is not None:
        ctx = Context(backend, renderer, scene, frame_size, gbuffer, image, unorm, want, judged)
        extra, extra_failures = case.expect(ctx)
        measured.update(extra)
        failures += extra_failures
    return BackendResult(backend, not failures, measured, failures, seconds=time.perf_counter() - start)


@dataclass
class Report:
    size: tuple[int, int]
    backends: tuple[str, ...]
    results: dict[str, dict[str, BackendResult]]
    unavailable: dict[str, str] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return all(r.passed for per in self.results.values() for r in per.values())

    @property
    def failures(self) -> list[str]:
        return [f"{case} on {b}: {f}" for case, per in self.results.items() for b, r in per.items() for f in r.failures]

    def to_dict(self) -> dict[str, Any]:
        return {
            "size": list(self.size),
            "backends": list(self.backends),
            "passed": self.passed,
            "unavailable": self.unavailable,
            "cases": {
                c.name: {
                    "scene": c.scene,
                    "naive": c.naive,
                    "guard": c.guard,
                    "expected": c.expected,
                    "bound": c.bound,
                    "results": {b: r.to_dict() for b, r in self.results[c.name].items()},
                }
                for c in CASES
                if c.name in self.results
            },
        }


def run_all(
    backends: Sequence[str] = BACKENDS,
    size: Sequence[int] = SIZE,
    *,
    renderers: Mapping[str, Any] | None = None,
    cases: Sequence[str] | None = None,
) -> Report:
    """Every case (or the named ones) on every backend; ``renderers`` overrides the shared ones."""
    chosen = [get_case(n) for n in cases] if cases else list(CASES)
    live: dict[str, Any] = {}
    unavailable: dict[str, str] = {}
    for name in backends:
        try:
            renderer = (renderers or {}).get(name) or get_renderer(name)
        except (BackendUnavailable, LightingError) as error:
            unavailable[name] = str(error)
            continue
        capabilities = renderer.capabilities
        lacks = [
            what
            for what, has in (
                ("float output", "float" in capabilities.outputs),
                ("G-buffer", capabilities.judged_gbuffer),
            )
            if not has
        ]
        if lacks:  # the fixed function: colour alone
            unavailable[name] = (
                f"{name} has no {' and no '.join(lacks)}: the hard cases judge the float output on the backend's "
                f"own G-buffer (for such a backend: compare --per-vertex --backends {','.join((*BACKENDS, name))})"
            )
            continue
        live[name] = renderer
    results = {case.name: {name: run_case(case, name, r, size) for name, r in live.items()} for case in chosen}
    for case in chosen:
        for name, why in unavailable.items():
            results[case.name][name] = BackendResult(name, False, failures=[f"unavailable: {why}"], note="unavailable")
    width, height = (int(v) for v in size)
    return Report((width, height), tuple(backends), results, unavailable)


# --- printing ---------------------------------------------------------------------------------


def _rows(report: Report) -> list[list[str]]:
    rows = []
    for case in CASES:
        if case.name not in report.results:
            continue
        per = report.results[case.name]
        cells = [case.name, case.naive, case.guard, case.bound]
        cells += [per[b].summary() if b in per else "-" for b in report.backends]
        cells.append("PASS" if all(r.passed for r in per.values()) else "FAIL")
        rows.append(cells)
    return rows


def table(report: Report) -> str:
    """Plain text: one block per case (the columns are too wide for one line each)."""
    lines = [f"hard cases at {report.size[0]}x{report.size[1]} on {', '.join(report.backends)}"]
    for cells in _rows(report):
        name, naive, guard, bound, *measured, verdict = cells
        lines.append(f"{verdict}  {name}")
        lines.append(f"      naive: {naive}")
        lines.append(f"      ours:  {guard}")
        lines.append(f"      bound: {bound}")
        for backend, text in zip(report.backends, measured, strict=True):
            lines.append(f"      {backend}: {text}")
    for failure in report.failures:
        lines.append(f"FAIL {failure}")
    passed = sum(all(r.passed for r in per.values()) for per in report.results.values())
    lines.append(f"{passed}/{len(report.results)} cases pass: {'PASS' if report.passed else 'FAIL'}")
    return "\n".join(lines)


def markdown(report: Report, command: str = "wgpu-lighting hardcases --markdown docs/hard-cases.md") -> str:
    def cell(text: str) -> str:
        return text.replace("|", "\\|").replace("\n", " ")

    head = (
        ["case", "what goes wrong naively", "what the project does", "bound"]
        + [f"{b} (measured)" for b in report.backends]
        + ["result"]
    )
    out = [
        "# Hard cases",
        "",
        f"Generated by `{command}`; do not edit by hand. docs/spec.md section 8's cases (issue #6), each a",
        "scene of the registry (tag `hard-case`) or built in `wgpu_lighting/verify/hardcases.py`, rendered at",
        f"{report.size[0]}x{report.size[1]} on every backend. Every case checks: no NaN or Inf in the float output",
        "(rgba32float) or the G-buffer; the float output against the float64 reference on the backend's own",
        "G-buffer pixels (relative error `|gpu - ref| / max(1, |ref|)`); rgba8 against the clamped reference",
        "(levels of 255); and the case's own expectation. `ambiguous_px`: pixels where float32 may fall either",
        "side of a discontinuity (spot cone edge, toon threshold), left out and counted. The guards' unit",
        "tests (naive twin fails, ours does not) are in `tests/shaders/test_wgsl_guards.py`.",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for cells in _rows(report):
        out.append("| " + " | ".join(cell(c) for c in cells) + " |")
    out += ["", "## Expected behaviour", ""]
    for case in CASES:
        if case.name in report.results:
            where = f"scene `{case.scene}`" if case.scene else "built in hardcases.py"
            how = " (derived: a value the registry's rules keep out)" if case.derive else ""
            out.append(f"- **{case.name}** ({where}{how}): {case.expected}")
    out += ["", f"Overall: {'PASS' if report.passed else 'FAIL'}.", ""]
    return "\n".join(out)
