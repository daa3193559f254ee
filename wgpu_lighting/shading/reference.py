"""The reference: docs/spec.md section 2 as float64 numpy, the executable form of the specification.

Every backend is judged against this module, so it says each equation once, in the lecture's
terms, and the WGSL uses the same function names (``attenuation``, ``spot_effect``,
``half_vector``, ...). Everything is vectorised over arrays of eye-space points: a position or
direction is an array of shape (..., 3), a scalar per point an array of shape (...).

Symbols (all in view space, the camera at the origin looking down -z):

====  =====================================================================================
P     the surface point, ``p_view``
N     the unit normal, ``n_view`` re-normalised first (as the per-pixel fragment stage does)
L     unit vector from P towards the light (for a directional light: towards where it shines
      from)
V     unit vector from P towards the eye: normalize(-P) with a local viewer, else (0, 0, 1)
H     the half vector normalize(L + V) (Blinn-Phong)
R     L reflected about N: 2 dot(N, L) N - L (Phong)
d     distance from P to a positional light
f     the specular gate: 1 if dot(N, L) > 0 else 0
====  =====================================================================================

    colour = e_m + a_m a_s + sum_i att_i spot_i (a_m a_l + max(N.L, 0) d_m d_l + f_i spec_i s_m s_l)

Degenerate cases (docs/spec.md section 8). Each is defined so that the result is finite and a GPU can
do the same with one ``select``:

- **Zero vectors normalise to zero** (:func:`normalize_or_zero`), never to NaN. A zero normal
  therefore gets no diffuse and no specular light (dot(N, L) = 0, so f = 0); emission and the
  ambient terms remain. A point at the eye with a local viewer gets V = 0.
- **V = -L** (the eye exactly opposite the light): L + V = 0, so H = 0 and dot(N, H) = 0; the
  highlight is 0^shininess, which is 0, or 1 for shininess 0 (x^0 = 1 for every x >= 0). The
  light is then behind a surface that faces the viewer, so f usually gates it off anyway.
- **d = 0** (a point or spot light exactly at P): L is undefined and is taken to be N, the
  light touching the surface on the side being lit (full diffuse; the spot cone is tested
  along -N). Attenuation is 1 / k0, see the next item.
- **Attenuation** is 1 / max(k0 + k1 d + k2 d^2, ATTENUATION_MIN_DENOMINATOR), so k0 = 0 at
  d = 0 (or d so small that the sum underflows) gives a large finite factor, not infinity.
  A scene's k0, k1, k2 are each >= 0 and not all 0, so this floor only matters when k0 is
  below it.
- **Grazing light** (dot(N, L) = 0 exactly) gives no diffuse and, because the gate is strict,
  no highlight either; dot(N, L) slightly above 0 passes the gate.
- **Powers**: x^0 = 1 for every x >= 0, including 0 (:func:`safe_pow`); GPU pow(0, 0) is 0 on
  llvmpipe (docs/spec.md section 7), so the shaders must do the same test.
- **Spot cone edge**: cos = cos(cutoff) counts as inside (the rule is ``< cos(cutoff) -> 0``).
  ``ViewLight.cos_cutoff`` is :func:`~wgpu_lighting.shading.transforms.cos_degrees` of the cutoff, exactly
  0 at 90 deg (math.cos gives 6e-17), so a point exactly 90 deg off the axis of a 90-degree
  spot is inside.
- **NaN or Inf** in ``p_view`` or ``n_view`` raises :class:`SceneError` naming the index.

Evaluation frequency (docs/spec.md section 3): :func:`shade` is the per-pixel evaluation (also the
value at any single point); :func:`shade_vertices` evaluates at vertices and clamps as OpenGL did
before interpolation; the caller interpolates. Toon per vertex interpolates
:func:`toon_intensity` and picks bands per fragment with :func:`toon_colour`.
Either one on the pixels a backend shaded (its G-buffer) is the judge's:
:func:`wgpu_lighting.verify.gbuffer_reference.shade_gbuffer`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from ..errors import SceneError
from ..scene.model import COLOR_MATERIAL_TERMS, Lighting, Material, Scene
from .transforms import ViewLight, view_lights

ATTENUATION_MIN_DENOMINATOR = 1e-6
"""Floor of k0 + k1 d + k2 d^2: attenuation never exceeds 1e6, so d = 0 with k0 = 0 is finite."""

INFINITE_VIEWER = np.array([0.0, 0.0, 1.0])
"""V for an eye at infinity along +z of view space (OpenGL's default, local viewer off)."""


# --- vector helpers -----------------------------------------------------------------------------


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """dot(a, b) over the last axis, broadcasting the rest."""
    a, b = np.asarray(a), np.asarray(b)
    if b.ndim == 1:  # one vector for every point (a directional L, the infinite V): a matvec
        return a @ b
    if a.ndim == 1:
        return b @ a
    a, b = np.broadcast_arrays(a, b)
    return np.einsum("...i,...i->...", a, b)


def length(v: np.ndarray) -> np.ndarray:
    return np.sqrt(dot(v, v))


def normalize_or_zero(v: np.ndarray) -> np.ndarray:
    """v / |v|, or the zero vector where |v| = 0 (GPU normalize would give NaN there)."""
    n = length(v)
    inverse = np.divide(1.0, n, out=np.zeros_like(n), where=n > 0.0)
    return v * inverse[..., None]


def safe_pow(base: Any, exponent: Any) -> np.ndarray:
    """max(base, 0) ^ exponent with x^0 = 1 for every x >= 0, including 0 (docs/spec.md section 2)."""
    base = np.maximum(np.asarray(base, dtype=np.float64), 0.0)
    exponent = np.asarray(exponent, dtype=np.float64)
    if exponent.ndim == 0 and exponent == 0.0:
        return np.ones_like(base)
    with np.errstate(divide="ignore", over="ignore", under="ignore", invalid="ignore"):
        powered = np.power(base, exponent)
    return np.where(exponent == 0.0, 1.0, powered) if exponent.ndim else powered


# --- the terms ----------------------------------------------------------------------------------


def attenuation(distance: Any, k: Any) -> np.ndarray:
    """1 / (k0 + k1 d + k2 d^2), the lecture's distance attenuation; the denominator is floored
    at ATTENUATION_MIN_DENOMINATOR so that it stays finite when k0 = 0 and d = 0."""
    d = np.asarray(distance, dtype=np.float64)
    k0, k1, k2 = (float(c) for c in k)
    with np.errstate(over="ignore"):
        denominator = k0 + k1 * d + k2 * d * d
    return 1.0 / np.maximum(denominator, ATTENUATION_MIN_DENOMINATOR)


def spot_effect(l_view: np.ndarray, light: ViewLight) -> np.ndarray:
    """The spot factor: 0 outside the cone (dot(-L, axis) < cos(cutoff)), else
    max(dot(-L, axis), 0)^spot_exponent; 1 for anything but a spot (cutoff 180 is a point light)."""
    if light.kind != "spot":
        return np.ones(np.shape(l_view)[:-1])
    axis = normalize_or_zero(np.asarray(light.spot_direction[:3], dtype=np.float64))
    cos_angle = dot(-l_view, axis)
    inside = cos_angle >= light.cos_cutoff
    return np.where(inside, safe_pow(cos_angle, light.spot_exponent), 0.0)


def diffuse_lambert(n_dot_l: Any) -> np.ndarray:
    """max(dot(N, L), 0): Lambert's cosine law."""
    return np.maximum(np.asarray(n_dot_l, dtype=np.float64), 0.0)


def specular_gate(n_dot_l: Any) -> np.ndarray:
    """f = 1 if dot(N, L) > 0 else 0: no highlight from a light behind (or grazing) the surface."""
    return np.where(np.asarray(n_dot_l) > 0.0, 1.0, 0.0)


def half_vector(l: np.ndarray, v: np.ndarray) -> np.ndarray:
    """H = normalize(L + V); the zero vector when V = -L."""
    return normalize_or_zero(l + v)


def reflect_vector(n: np.ndarray, l: np.ndarray) -> np.ndarray:
    """R = 2 dot(N, L) N - L: L mirrored about N (the lecture writes it for the incoming -L)."""
    return 2.0 * dot(n, l)[..., None] * n - l


def specular_phong(n: np.ndarray, l: np.ndarray, v: np.ndarray, shininess: Any) -> np.ndarray:
    """f max(dot(R, V), 0)^shininess: Phong's highlight, gated by f."""
    r = reflect_vector(n, l)
    return specular_gate(dot(n, l)) * safe_pow(dot(r, v), shininess)


def specular_blinn_phong(n: np.ndarray, l: np.ndarray, v: np.ndarray, shininess: Any) -> np.ndarray:
    """f max(dot(N, H), 0)^shininess: Blinn's half-vector highlight (OpenGL's), gated by f."""
    h = half_vector(l, v)
    return specular_gate(dot(n, l)) * safe_pow(dot(n, h), shininess)


SPECULAR: Mapping[str, Callable[..., np.ndarray] | None] = {
    "lambert": None,
    "phong": specular_phong,
    "blinn_phong": specular_blinn_phong,
}
"""The specular term of each lit reflection model (Lambert has none)."""


def toon_band(intensity: Any, thresholds: Sequence[float], colours: Sequence[Sequence[float]]) -> np.ndarray:
    """The colour of the first threshold the intensity strictly exceeds, else the last colour
    (docs/spec.md section 4; the lecture's if / else-if chain). Returns shape (..., 3)."""
    intensity = np.asarray(intensity, dtype=np.float64)
    band_colours = np.asarray(colours, dtype=np.float64)
    band = np.broadcast_to(band_colours[-1], intensity.shape + (3,))
    # Walk the chain from its last test to its first, so the first test that passes wins; the
    # last colour is the chain's final else, with no threshold of its own.
    for threshold, colour in reversed(list(zip(thresholds, band_colours[:-1], strict=True))):
        band = np.where((intensity > threshold)[..., None], colour, band)
    return band


# --- lights: one function per kind, one contract ------------------------------------------------


def _towards_light(p_view: np.ndarray, n_view: np.ndarray, light: ViewLight) -> tuple[np.ndarray, np.ndarray]:
    """(L, d) for a positional light; L = N where d = 0 (the light sits on the point)."""
    to_light = np.asarray(light.position[:3], dtype=np.float64) - p_view
    d = length(to_light)
    l_view = normalize_or_zero(to_light)
    at_light = ~(d > 0.0)
    if at_light.any():
        l_view = np.where(at_light[..., None], n_view, l_view)
    return l_view, d


def directional_light(
    p_view: np.ndarray, n_view: np.ndarray, light: ViewLight
) -> tuple[np.ndarray, np.ndarray | np.float64]:
    """(L, att * spot) for a light at infinity: L = normalize(position.xyz), the same for every
    point (shape (3,)), no attenuation."""
    return normalize_or_zero(np.asarray(light.position[:3], dtype=np.float64)), np.float64(1.0)


def point_light(p_view: np.ndarray, n_view: np.ndarray, light: ViewLight) -> tuple[np.ndarray, np.ndarray]:
    """(L, att * spot) for a positional light shining in every direction."""
    l_view, d = _towards_light(p_view, n_view, light)
    return l_view, attenuation(d, light.attenuation)


def spot_light(p_view: np.ndarray, n_view: np.ndarray, light: ViewLight) -> tuple[np.ndarray, np.ndarray]:
    """(L, att * spot) for a positional light limited to a cone."""
    l_view, d = _towards_light(p_view, n_view, light)
    return l_view, attenuation(d, light.attenuation) * spot_effect(l_view, light)


LIGHT_KINDS: Mapping[str, Callable[..., tuple[np.ndarray, np.ndarray | np.float64]]] = {
    "directional": directional_light,
    "point": point_light,
    "spot": spot_light,
}
"""Per light kind: (p_view, n_view, light) -> (L, att * spot), each broadcasting against the
points: L (..., 3) or (3,), att * spot (...) or a scalar."""


def incident_light(
    p_view: np.ndarray, n_view: np.ndarray, light: ViewLight
) -> tuple[np.ndarray, np.ndarray | np.float64]:
    """(L, att * spot) of ``light`` at each point, by the light's effective kind."""
    return LIGHT_KINDS[light.kind](p_view, n_view, light)


# --- materials per point ------------------------------------------------------------------------


class SurfaceMaterial(NamedTuple):
    """A material as arrays that broadcast against the points: colours (..., 3) or (3,),
    shininess and alpha (...) or scalars. Two-sided lighting picks front or back per point."""

    emission: np.ndarray
    ambient: np.ndarray
    diffuse: np.ndarray
    specular: np.ndarray
    shininess: np.ndarray
    alpha: np.ndarray

    @classmethod
    def of(cls, material: Material) -> SurfaceMaterial:
        return cls(*(np.asarray(getattr(material, name), dtype=np.float64) for name in cls._fields))

    @classmethod
    def two_sided(cls, front: Material, back: Material, facing: np.ndarray) -> SurfaceMaterial:
        if back == front:
            return cls.of(front)
        f, b = cls.of(front), cls.of(back)
        colour_mask, scalar_mask = facing[..., None], facing
        return cls(*(np.where(colour_mask if np.ndim(x) else scalar_mask, x, y) for x, y in zip(f, b, strict=True)))


def coloured(m: SurfaceMaterial, mode: str, colours: np.ndarray | None) -> SurfaceMaterial:
    """glColorMaterial: ``m`` with the terms ``mode`` names (Lighting.color_material) replaced
    by the per-point ``colours`` (..., 3); ``m`` itself when the mode is ``off``. Applied to
    whichever side's material a point is lit with (GL_FRONT_AND_BACK)."""
    terms = COLOR_MATERIAL_TERMS[mode]
    if not terms:
        return m
    if colours is None:
        raise ValueError(f"color_material {mode!r} needs the vertex colours")
    return m._replace(**{term: colours for term in terms})


def _surface(material: Material | SurfaceMaterial) -> SurfaceMaterial:
    return material if isinstance(material, SurfaceMaterial) else SurfaceMaterial.of(material)


# --- one light, all points ----------------------------------------------------------------------


def light_contribution(
    p_view: np.ndarray,
    n_view: np.ndarray,
    v_view: np.ndarray,
    light: ViewLight,
    material: Material | SurfaceMaterial,
    model: str = "blinn_phong",
) -> np.ndarray:
    """att * spot * (a_m a_l + diff d_m d_l + spec s_m s_l) of one light, shape (..., 3).

    ``n_view`` must already be unit or zero (see :func:`normalize_or_zero`); ``model`` is
    ``lambert``, ``phong`` or ``blinn_phong``."""
    if model not in SPECULAR:
        raise ValueError(f"model {model!r} is not one of {tuple(SPECULAR)}; toon has its own path")
    m = _surface(material)
    l_view, scale = incident_light(p_view, n_view, light)
    n_dot_l = dot(n_view, l_view)
    weights = [scale, scale * diffuse_lambert(n_dot_l)]
    colours = [m.ambient * light.ambient, m.diffuse * light.diffuse]
    specular = SPECULAR[model]
    if specular is not None:
        weights.append(scale * specular(n_view, l_view, v_view, m.shininess))
        colours.append(m.specular * light.specular)
    shape = np.broadcast_shapes(*(np.shape(w) for w in weights))
    if all(np.ndim(c) == 1 for c in colours):  # one material for all points: (..., terms) @ (terms, 3)
        return np.stack([np.broadcast_to(w, shape) for w in weights], axis=-1) @ np.stack(colours)
    return sum(np.asarray(w)[..., None] * c for w, c in zip(weights, colours, strict=True))


def toon_intensity(p_view: np.ndarray, n_view: np.ndarray, light: ViewLight) -> np.ndarray:
    """dot(L, N) for the toon bands (the lecture's ``intensity``), shape (...). N is normalised
    here; L is that light's direction (N where a positional light sits on the point). No
    attenuation and no spot: the lecture's toon shader uses only the direction."""
    n_view = normalize_or_zero(_points("n_view", n_view))
    l_view, _ = incident_light(_points("p_view", p_view), n_view, light)
    return dot(l_view, n_view)


def toon_colour(intensity: Any, lighting: Lighting, alpha: Any = 1.0, *, clamp: bool = True) -> np.ndarray:
    """The toon fragment colour (..., 4): the band of the (interpolated) intensity, and alpha."""
    rgb = toon_band(intensity, lighting.toon_thresholds, lighting.toon_colours)
    return _rgba(rgb, alpha, clamp)


# --- the whole equation -------------------------------------------------------------------------


def _points(name: str, values: Any) -> np.ndarray:
    array = np.asarray(values, dtype=np.float64)
    if array.ndim == 0 or array.shape[-1] != 3:
        raise ValueError(f"{name} has shape {array.shape}; expected (..., 3)")
    if not np.isfinite(array).all():
        bad = np.argwhere(~np.isfinite(array))[0]
        raise SceneError(
            name, f"holds {array[tuple(bad)]} at index {tuple(int(i) for i in bad)}; values must be finite"
        )
    return array


def _rgba(rgb: np.ndarray, alpha: Any, clamp: bool) -> np.ndarray:
    if clamp:
        rgb = np.clip(rgb, 0.0, 1.0)
    alpha = np.broadcast_to(np.asarray(alpha, dtype=np.float64), rgb.shape[:-1])
    return np.concatenate([rgb, alpha[..., None]], axis=-1)


def view_vector(p_view: np.ndarray, local_viewer: bool) -> np.ndarray:
    """V: normalize(-P) with a local viewer (0 at the eye itself), else (0, 0, 1)."""
    if local_viewer:
        return normalize_or_zero(-p_view)
    return INFINITE_VIEWER


def _lit_colour(
    p_view: np.ndarray, n_view: np.ndarray, lights: Sequence[ViewLight], m: SurfaceMaterial, lighting: Lighting
) -> np.ndarray:
    """e_m + a_m a_s + sum of the lights, unclamped; n_view unit or zero."""
    if lighting.model == "toon":
        if not lights:
            raise ValueError("toon shading needs at least one light for its intensity")
        l_view, _ = incident_light(p_view, n_view, lights[0])
        return toon_band(dot(l_view, n_view), lighting.toon_thresholds, lighting.toon_colours)
    v_view = view_vector(p_view, lighting.local_viewer)
    shape = np.broadcast_shapes(p_view.shape, n_view.shape)
    colour = np.broadcast_to(m.emission + m.ambient * np.asarray(lighting.global_ambient), shape)
    for light in lights:
        colour = colour + light_contribution(p_view, n_view, v_view, light, m, lighting.model)
    return colour


def shade(
    p_view: Any,
    n_view: Any,
    lights: Sequence[ViewLight],
    material: Material,
    lighting: Lighting,
    back_material: Material | None = None,
    *,
    facing: Any = None,
    clamp: bool = True,
    colours: Any = None,
) -> np.ndarray:
    """The colour at eye-space points, shape (..., 4) RGBA float64: docs/spec.md section 2 with the
    normal re-normalised first (per-pixel shading; also the value at any single point).

    ``lights`` come from :func:`wgpu_lighting.shading.transforms.view_lights`. With
    ``lighting.two_sided``, points where ``facing`` (shape (...), bool) is False use
    ``back_material`` (or ``material`` when None) and the negated normal; ``facing=None``
    means every point faces the viewer. One-sided lighting ignores ``facing``. ``clamp``
    clamps RGB to [0, 1] as an rgba8 target stores it; ``clamp=False`` returns the raw sum.
    ``colours`` (..., 3): each point's colour, which replaces the material terms
    ``lighting.color_material`` names (:func:`coloured`); needed unless it is ``off``.
    ``lighting.frequency`` is not consulted: see :func:`shade_vertices` for per-vertex."""
    p_view = _points("p_view", p_view)
    n_view = _points("n_view", n_view)
    shape = np.broadcast_shapes(p_view.shape, n_view.shape)
    mode = lighting.color_material
    if mode != "off" and colours is None:
        raise ValueError(f"color_material {mode!r} needs the colours of the points")
    flat_colours = (
        np.broadcast_to(_points("colours", colours), shape).reshape(-1, 3) if mode != "off" else np.zeros((1, 3))
    )
    two_sided = lighting.two_sided and facing is not None
    back = material if back_material is None else back_material
    flat_facing = np.broadcast_to(np.asarray(facing if two_sided else True, dtype=bool), shape[:-1]).reshape(-1)

    def evaluate(p: np.ndarray, n: np.ndarray, front_facing: np.ndarray, rgb: np.ndarray) -> np.ndarray:
        n = normalize_or_zero(n)
        if two_sided:
            n = np.where(front_facing[:, None], n, -n)
            m = SurfaceMaterial.two_sided(material, back, front_facing)
        else:
            m = SurfaceMaterial.of(material)
        m = coloured(m, mode, rgb)
        return _rgba(_lit_colour(p, n, lights, m, lighting), m.alpha, clamp)

    flat = (np.broadcast_to(p_view, shape).reshape(-1, 3), np.broadcast_to(n_view, shape).reshape(-1, 3), flat_facing)
    if mode == "off":
        return _in_chunks(lambda p, n, f: evaluate(p, n, f, flat_colours), *flat).reshape(shape[:-1] + (4,))
    return _in_chunks(evaluate, *flat, flat_colours).reshape(shape[:-1] + (4,))


CHUNK_POINTS = 32768
"""Points evaluated together: small enough that the temporaries stay in cache (twice as fast
as whole 1M-point arrays), large enough that the Python overhead is negligible."""


def _in_chunks(evaluate: Callable[..., np.ndarray], *arrays: np.ndarray) -> np.ndarray:
    count = arrays[0].shape[0]
    if count <= CHUNK_POINTS:
        return evaluate(*arrays)
    return np.concatenate([evaluate(*(a[i : i + CHUNK_POINTS] for a in arrays)) for i in range(0, count, CHUNK_POINTS)])


def shade_vertices(
    p_view: Any,
    n_view: Any,
    lights: Sequence[ViewLight],
    material: Material,
    lighting: Lighting,
    back_material: Material | None = None,
    *,
    clamp: bool = True,
    colours: Any = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Per-vertex (Gouraud) colours, (front_rgba, back_rgba), each (..., 4), clamped to [0, 1]
    (unless ``clamp=False``) before the caller interpolates them, as fixed-function OpenGL did.

    The back colour uses the back material and the negated normal when ``lighting.two_sided``;
    one-sided lighting returns the front array twice, so a caller can always pick per fragment
    by facing. Toon per vertex interpolates :func:`toon_intensity` instead, so it is refused.
    ``colours`` (..., 3): the vertex colours, for ``lighting.color_material`` (both sides)."""
    if lighting.model == "toon":
        raise ValueError(
            "per-vertex toon interpolates the intensity: use toon_intensity() per vertex and toon_colour() per fragment"
        )
    front = shade(p_view, n_view, lights, material, lighting, clamp=clamp, colours=colours)
    if not lighting.two_sided:
        return front, front
    back = material if back_material is None else back_material
    return front, shade(p_view, -_points("n_view", n_view), lights, back, lighting, clamp=clamp, colours=colours)


def scene_parts(scene: Scene, obj_index: int) -> dict[str, Any]:
    """The keyword arguments of :func:`shade` / :func:`shade_vertices` for one object of a scene:
    lights in view space, the object's materials and the scene's lighting."""
    obj = scene.objects[obj_index]
    return {
        "lights": view_lights(scene),
        "material": obj.material,
        "back_material": obj.back_material,
        "lighting": scene.lighting,
    }
