"""The float64 reference against numbers worked out by hand from docs/spec.md section 2.

Each expected value is written as the formula it comes from (``0.8 * 1.0 * cos(60 deg)``), not
computed by the code under test. Lights are moved into view space with an identity view
matrix, so the positions written here are the eye-space ones.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wgpu_lighting.errors import SceneError
from wgpu_lighting.scene.model import (
    BuiltinMesh,
    Camera,
    DirectionalLight,
    Lighting,
    Material,
    PointLight,
    Scene,
    SceneObject,
    SpotLight,
)
from wgpu_lighting.shading import reference as ref
from wgpu_lighting.shading.transforms import ViewLight, view_light, view_lights
from wgpu_lighting.verify import gbuffer_reference

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")

BLACK = (0.0, 0.0, 0.0)
WHITE = (1.0, 1.0, 1.0)
UP = (0.0, 0.0, 1.0)  # the normal of the z = 0 plane, facing the camera
ORIGIN_AHEAD = (0.0, 0.0, -3.0)  # a point in front of the camera, on its axis

DIFFUSE_ONLY = Material(ambient=BLACK, diffuse=(0.8, 0.8, 0.8), specular=BLACK)
SPECULAR_ONLY = Material(ambient=BLACK, diffuse=BLACK, specular=(0.5, 0.5, 0.5), shininess=8.0)


def eye(light) -> ViewLight:
    """A scene light in view space, with the camera at the world origin looking down -z."""
    return view_light(light, np.eye(4))


def towards(degrees: float) -> tuple[float, float, float]:
    """A unit vector in the xz-plane, ``degrees`` away from +z towards +x."""
    a = math.radians(degrees)
    return (math.sin(a), 0.0, math.cos(a))


def colour_at(p, n, lights, material, *, clamp=False, facing=None, back_material=None, **lighting) -> np.ndarray:
    """RGBA at one point, unclamped unless asked; no global ambient unless given."""
    options = {"global_ambient": BLACK, "local_viewer": False, **lighting}
    return ref.shade(
        np.array([p], dtype=float),
        np.array([n], dtype=float),
        [eye(light) for light in lights],
        material,
        Lighting(**options),
        back_material,
        facing=None if facing is None else np.array([facing]),
        clamp=clamp,
    )[0]


def rgb(value) -> np.ndarray:
    return np.asarray(value, dtype=float)[:3]


# --- the terms, one at a time ---------------------------------------------------------------------


def test_emission_alone():
    material = Material(emission=(0.1, 0.2, 0.3), ambient=BLACK, diffuse=BLACK)
    out = colour_at(ORIGIN_AHEAD, UP, [], material)
    np.testing.assert_allclose(out, [0.1, 0.2, 0.3, 1.0])


def test_emission_is_not_attenuated_or_spotted():
    material = Material(emission=(0.1, 0.2, 0.3), ambient=BLACK, diffuse=BLACK)
    far_spot = SpotLight(position=(100.0, 0.0, 0.0), spot_direction=(1.0, 0.0, 0.0), attenuation=(0.0, 0.0, 5.0))
    np.testing.assert_allclose(rgb(colour_at(ORIGIN_AHEAD, UP, [far_spot], material)), [0.1, 0.2, 0.3])


def test_global_ambient_times_material_ambient():
    material = Material(ambient=(0.2, 0.4, 0.6), diffuse=BLACK)
    out = colour_at(ORIGIN_AHEAD, UP, [], material, global_ambient=(0.5, 0.5, 1.0))
    np.testing.assert_allclose(rgb(out), [0.2 * 0.5, 0.4 * 0.5, 0.6 * 1.0])


def test_light_ambient_times_material_ambient_even_from_behind():
    material = Material(ambient=(0.5, 1.0, 0.2), diffuse=BLACK)
    behind = DirectionalLight(direction=(0.0, 0.0, -1.0), ambient=(0.3, 0.3, 0.3))
    out = colour_at(ORIGIN_AHEAD, UP, [behind], material)
    np.testing.assert_allclose(rgb(out), [0.5 * 0.3, 1.0 * 0.3, 0.2 * 0.3])


def test_diffuse_is_lambert_cosine():
    light = DirectionalLight(direction=towards(60.0), diffuse=(1.0, 0.5, 0.25))
    out = colour_at(ORIGIN_AHEAD, UP, [light], DIFFUSE_ONLY)
    cos60 = math.cos(math.radians(60.0))
    np.testing.assert_allclose(rgb(out), [0.8 * 1.0 * cos60, 0.8 * 0.5 * cos60, 0.8 * 0.25 * cos60])


def test_diffuse_from_behind_is_zero():
    light = DirectionalLight(direction=towards(120.0))
    np.testing.assert_allclose(rgb(colour_at(ORIGIN_AHEAD, UP, [light], DIFFUSE_ONLY)), BLACK)


def test_specular_phong_uses_reflection_vector():
    # L at 30 deg from n; R at -30 deg; V = +z (infinite viewer): R.V = cos 30.
    light = DirectionalLight(direction=towards(30.0), specular=(1.0, 1.0, 0.5))
    out = colour_at(ORIGIN_AHEAD, UP, [light], SPECULAR_ONLY, model="phong")
    spec = math.cos(math.radians(30.0)) ** 8
    np.testing.assert_allclose(rgb(out), [0.5 * 1.0 * spec, 0.5 * 1.0 * spec, 0.5 * 0.5 * spec])


def test_specular_blinn_phong_uses_half_vector():
    # L at 30 deg from n and V = +z: H halfway, 15 deg from n.
    light = DirectionalLight(direction=towards(30.0))
    out = colour_at(ORIGIN_AHEAD, UP, [light], SPECULAR_ONLY, model="blinn_phong")
    np.testing.assert_allclose(rgb(out), [0.5 * math.cos(math.radians(15.0)) ** 8] * 3)


def test_term_functions_directly():
    n = np.array([0.0, 0.0, 1.0])
    l_dir = np.array(towards(30.0))
    v = np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(ref.reflect_vector(n, l_dir), towards(-30.0), atol=1e-15)
    np.testing.assert_allclose(ref.half_vector(l_dir, v), towards(15.0), atol=1e-15)
    np.testing.assert_allclose(ref.specular_phong(n, l_dir, v, 2.0), math.cos(math.radians(30.0)) ** 2)
    np.testing.assert_allclose(ref.specular_blinn_phong(n, l_dir, v, 2.0), math.cos(math.radians(15.0)) ** 2)
    np.testing.assert_array_equal(ref.diffuse_lambert(np.array([-0.5, 0.0, 0.25])), [0.0, 0.0, 0.25])
    np.testing.assert_array_equal(ref.specular_gate(np.array([-0.5, 0.0, 1e-300, 0.25])), [0.0, 0.0, 1.0, 1.0])


def test_phong_and_blinn_phong_differ():
    light = DirectionalLight(direction=towards(30.0))
    phong = colour_at(ORIGIN_AHEAD, UP, [light], SPECULAR_ONLY, model="phong")
    blinn = colour_at(ORIGIN_AHEAD, UP, [light], SPECULAR_ONLY, model="blinn_phong")
    assert blinn[0] > phong[0]


# --- attenuation --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "k, expected",
    [
        ((2.0, 0.0, 0.0), 1.0 / 2.0),  # k0
        ((0.0, 3.0, 0.0), 1.0 / (3.0 * 2.0)),  # k1 d, d = 2
        ((0.0, 0.0, 0.5), 1.0 / (0.5 * 2.0**2)),  # k2 d^2
        ((1.0, 1.0, 1.0), 1.0 / (1.0 + 2.0 + 4.0)),
    ],
)
def test_attenuation_k0_k1_k2(k, expected):
    light = PointLight(position=(0.0, 0.0, -1.0), attenuation=k)  # 2 above the point, along n
    out = colour_at(ORIGIN_AHEAD, UP, [light], DIFFUSE_ONLY)
    np.testing.assert_allclose(rgb(out), [0.8 * 1.0 * expected] * 3)
    np.testing.assert_allclose(ref.attenuation(2.0, k), expected)


def test_attenuation_scales_light_ambient_but_not_global_ambient():
    material = Material(ambient=(0.5, 0.5, 0.5), diffuse=BLACK)
    light = PointLight(position=(0.0, 0.0, -1.0), attenuation=(0.0, 0.0, 1.0), ambient=WHITE)
    out = colour_at(ORIGIN_AHEAD, UP, [light], material, global_ambient=(0.2, 0.2, 0.2))
    np.testing.assert_allclose(rgb(out), [0.5 * 0.2 + 0.5 * 1.0 / 2.0**2] * 3)


def test_point_light_direction_and_distance():
    # Light at (0, 0, -1), point at (2, 0, -3): L = (-2, 0, 2) / sqrt(8), 45 deg from n, d = sqrt(8).
    light = PointLight(position=(0.0, 0.0, -1.0), attenuation=(1.0, 0.0, 0.5))
    out = colour_at((2.0, 0.0, -3.0), UP, [light], DIFFUSE_ONLY)
    expected = 0.8 * math.cos(math.radians(45.0)) / (1.0 + 0.5 * 8.0)
    np.testing.assert_allclose(rgb(out), [expected] * 3)


# --- spot lights ----------------------------------------------------------------------------------

# A spot 5 above the z = -3 plane, pointing straight down at it. A point (x, 0, -3) sees the axis
# at cos = 5 / sqrt(x^2 + 25), and its diffuse cosine dot(n, L) is the same number.


def spot_above(**kw) -> SpotLight:
    return SpotLight(position=(0.0, 0.0, 2.0), spot_direction=(0.0, 0.0, -1.0), **kw)


def test_spot_inside_the_cone():
    out = colour_at((1.0, 0.0, -3.0), UP, [spot_above(spot_cutoff=30.0)], DIFFUSE_ONLY)
    np.testing.assert_allclose(rgb(out), [0.8 * 5.0 / math.sqrt(26.0)] * 3)


def test_spot_outside_the_cone():
    # cos = 5 / sqrt(50) = cos 45 < cos 30
    out = colour_at(
        (5.0, 0.0, -3.0),
        UP,
        [spot_above(spot_cutoff=30.0, ambient=WHITE)],
        Material(ambient=WHITE, diffuse=(0.8, 0.8, 0.8)),
    )
    np.testing.assert_allclose(rgb(out), BLACK)  # the light's ambient is spotted too


def test_spot_exponent():
    out = colour_at((1.0, 0.0, -3.0), UP, [spot_above(spot_cutoff=30.0, spot_exponent=4.0)], DIFFUSE_ONLY)
    cos = 5.0 / math.sqrt(26.0)
    np.testing.assert_allclose(rgb(out), [0.8 * cos * cos**4] * 3)


def exact_spot(cos_cutoff: float, exponent: float = 0.0, position=(0.0, 0.0, 0.0)) -> ViewLight:
    """A spot pointing down -z with an exact cos(cutoff), made in view space directly."""
    return ViewLight(
        "spot",
        np.array([*position, 1.0]),
        np.array([0.0, 0.0, -1.0]),
        cos_cutoff,
        exponent,
        np.array([1.0, 0.0, 0.0]),
        np.zeros(3),
        np.ones(3),
        np.ones(3),
    )


def test_spot_exactly_on_the_cone_edge_is_inside():
    # -L = (3, 0, -4) / 5 exactly: cos = 0.8 = cos(cutoff); the rule is `< cos(cutoff) -> 0`.
    light = exact_spot(0.8, position=(0.0, 0.0, 4.0))
    p = np.array([[3.0, 0.0, 0.0]])
    n = np.array([[-3.0, 0.0, 4.0]])  # facing the light, so diffuse = 1
    out = ref.shade(p, n, [light], DIFFUSE_ONLY, Lighting(global_ambient=BLACK), clamp=False)
    np.testing.assert_allclose(out[0, :3], [0.8 * 1.0 * 1.0] * 3)
    np.testing.assert_array_equal(ref.spot_effect(np.array([-0.6, 0.0, 0.8]), light), 1.0)
    just_outside = ref.shade(p * 1.000001, n, [light], DIFFUSE_ONLY, Lighting(global_ambient=BLACK), clamp=False)
    np.testing.assert_array_equal(just_outside[0, :3], BLACK)


def test_spot_exponent_zero_on_the_edge_of_a_90_degree_cone_is_one():
    # The point is exactly 90 deg off the axis: cos = 0 = cos(90 deg), inside; 0^0 = 1.
    p, n = np.array([[1.0, 0.0, 0.0]]), np.array([[-1.0, 0.0, 0.0]])
    lighting = Lighting(global_ambient=BLACK)
    flat = ref.shade(p, n, [exact_spot(0.0, exponent=0.0)], DIFFUSE_ONLY, lighting, clamp=False)
    np.testing.assert_allclose(flat[0, :3], [0.8] * 3)
    steep = ref.shade(p, n, [exact_spot(0.0, exponent=2.0)], DIFFUSE_ONLY, lighting, clamp=False)
    np.testing.assert_allclose(steep[0, :3], BLACK)  # 0^2


def test_spot_cutoff_180_is_a_point_light_everywhere():
    light = SpotLight(
        position=(0.0, 0.0, -1.0), spot_direction=(0.0, 0.0, 1.0), spot_cutoff=180.0, spot_exponent=50.0
    )  # pointing away from the surface: irrelevant at 180
    out = colour_at(ORIGIN_AHEAD, UP, [light], DIFFUSE_ONLY)
    np.testing.assert_allclose(rgb(out), [0.8] * 3)
    assert eye(light).kind == "point"
    np.testing.assert_array_equal(ref.spot_effect(np.array([[0.0, 0.0, 1.0]]), eye(light)), [1.0])


def test_spot_cutoff_0_lights_only_its_axis():
    light = spot_above(spot_cutoff=0.0)
    on_axis = colour_at(ORIGIN_AHEAD, UP, [light], DIFFUSE_ONLY)
    np.testing.assert_allclose(rgb(on_axis), [0.8 * 1.0] * 3)  # cos 0 deg, k = (1, 0, 0)
    off_axis = colour_at((1e-3, 0.0, -3.0), UP, [light], DIFFUSE_ONLY)
    np.testing.assert_array_equal(rgb(off_axis), BLACK)


def test_spot_cutoff_90_lights_a_half_space():
    light = SpotLight(position=(0.0, 0.0, -3.0), spot_direction=(0.0, 0.0, -1.0), spot_cutoff=90.0)
    below = colour_at((4.0, 0.0, -6.0), (-4.0, 0.0, 3.0), [light], DIFFUSE_ONLY)  # cos = 3/5 > 0
    np.testing.assert_allclose(rgb(below), [0.8] * 3)
    above = colour_at((4.0, 0.0, 0.0), (-4.0, 0.0, -3.0), [light], DIFFUSE_ONLY)  # cos = -3/5 < 0
    np.testing.assert_array_equal(rgb(above), BLACK)


# --- light kinds, viewer, sides ---------------------------------------------------------------------


def test_each_light_kind():
    directional = DirectionalLight(direction=towards(60.0))
    point = PointLight(position=(0.0, 0.0, 1.0), attenuation=(0.0, 0.25, 0.0))  # d = 4
    spot = spot_above(spot_cutoff=45.0, spot_exponent=1.0)
    cos60 = math.cos(math.radians(60.0))
    np.testing.assert_allclose(rgb(colour_at(ORIGIN_AHEAD, UP, [directional], DIFFUSE_ONLY)), [0.8 * cos60] * 3)
    np.testing.assert_allclose(rgb(colour_at(ORIGIN_AHEAD, UP, [point], DIFFUSE_ONLY)), [0.8 / (0.25 * 4.0)] * 3)
    np.testing.assert_allclose(rgb(colour_at(ORIGIN_AHEAD, UP, [spot], DIFFUSE_ONLY)), [0.8 * 1.0 * 1.0**1] * 3)


def test_local_and_infinite_viewer_differ():
    # P = (1, 0, -1), n = +z, L = +z. Infinite: V = +z, H = n. Local: V = (-1, 0, 1)/sqrt 2,
    # 45 deg from n, so H is 22.5 deg from n and R = L is 45 deg from V.
    light = DirectionalLight(direction=UP)
    p = (1.0, 0.0, -1.0)
    infinite = colour_at(p, UP, [light], SPECULAR_ONLY, model="blinn_phong", local_viewer=False)
    local = colour_at(p, UP, [light], SPECULAR_ONLY, model="blinn_phong", local_viewer=True)
    local_phong = colour_at(p, UP, [light], SPECULAR_ONLY, model="phong", local_viewer=True)
    np.testing.assert_allclose(rgb(infinite), [0.5 * 1.0] * 3)
    np.testing.assert_allclose(rgb(local), [0.5 * math.cos(math.radians(22.5)) ** 8] * 3)
    np.testing.assert_allclose(rgb(local_phong), [0.5 * math.cos(math.radians(45.0)) ** 8] * 3)


FRONT = Material(ambient=BLACK, diffuse=(1.0, 0.0, 0.0), alpha=0.9)
BACK = Material(ambient=BLACK, diffuse=(0.0, 1.0, 0.0), alpha=0.4)
FROM_BEHIND = DirectionalLight(direction=(0.0, 0.0, -1.0))


def test_two_sided_back_face_uses_back_material_and_flipped_normal():
    out = colour_at(ORIGIN_AHEAD, UP, [FROM_BEHIND], FRONT, back_material=BACK, facing=False, two_sided=True)
    np.testing.assert_allclose(out, [0.0, 1.0 * 1.0, 0.0, 0.4])
    front = colour_at(ORIGIN_AHEAD, UP, [FROM_BEHIND], FRONT, back_material=BACK, facing=True, two_sided=True)
    np.testing.assert_allclose(front, [0.0, 0.0, 0.0, 0.9])  # n as given faces away from the light


def test_two_sided_without_back_material_uses_the_front_one():
    out = colour_at(ORIGIN_AHEAD, UP, [FROM_BEHIND], FRONT, facing=False, two_sided=True)
    np.testing.assert_allclose(out, [1.0, 0.0, 0.0, 0.9])


def test_one_sided_ignores_facing():
    out = colour_at(ORIGIN_AHEAD, UP, [FROM_BEHIND], FRONT, back_material=BACK, facing=False, two_sided=False)
    np.testing.assert_allclose(out, [0.0, 0.0, 0.0, 0.9])


def test_two_sided_mixed_facing_per_point():
    p = np.array([ORIGIN_AHEAD, ORIGIN_AHEAD])
    n = np.array([UP, UP])
    out = ref.shade(
        p,
        n,
        [eye(FROM_BEHIND)],
        FRONT,
        Lighting(global_ambient=BLACK, two_sided=True),
        BACK,
        facing=np.array([True, False]),
    )
    np.testing.assert_allclose(out, [[0.0, 0.0, 0.0, 0.9], [0.0, 1.0, 0.0, 0.4]])


def test_shade_vertices_returns_front_and_back():
    p, n = np.array([ORIGIN_AHEAD]), np.array([UP])
    lights = [eye(FROM_BEHIND)]
    front, back = ref.shade_vertices(p, n, lights, FRONT, Lighting(global_ambient=BLACK, two_sided=True), BACK)
    np.testing.assert_allclose(front, [[0.0, 0.0, 0.0, 0.9]])
    np.testing.assert_allclose(back, [[0.0, 1.0, 0.0, 0.4]])
    front1, back1 = ref.shade_vertices(p, n, lights, FRONT, Lighting(global_ambient=BLACK), BACK)
    assert back1 is front1
    np.testing.assert_allclose(front1, [[0.0, 0.0, 0.0, 0.9]])


def test_shade_vertices_clamps_before_interpolation():
    bright = DirectionalLight(direction=UP, diffuse=(3.0, 3.0, 3.0))
    front, _ = ref.shade_vertices(np.array([ORIGIN_AHEAD]), np.array([UP]), [eye(bright)], DIFFUSE_ONLY, Lighting())
    np.testing.assert_allclose(front[0, :3], WHITE)


# --- the specular gate and the powers -------------------------------------------------------------


@pytest.mark.parametrize("shininess", [0.0, 1.0, 1000.0])
@pytest.mark.parametrize("model", ["phong", "blinn_phong"])
def test_light_behind_gives_no_highlight(model, shininess):
    light = DirectionalLight(direction=towards(100.0))  # 10 deg below the horizon
    material = Material(ambient=BLACK, diffuse=BLACK, specular=WHITE, shininess=shininess)
    np.testing.assert_array_equal(rgb(colour_at(ORIGIN_AHEAD, UP, [light], material, model=model)), BLACK)


def test_exactly_grazing_light_gives_nothing():
    light = DirectionalLight(direction=(1.0, 0.0, 0.0))  # dot(n, L) = 0 exactly
    material = Material(ambient=BLACK, diffuse=WHITE, specular=WHITE, shininess=0.0)
    np.testing.assert_array_equal(rgb(colour_at(ORIGIN_AHEAD, UP, [light], material)), BLACK)


def test_light_just_above_the_horizon_passes_the_gate():
    light = DirectionalLight(direction=towards(89.9))
    material = Material(ambient=BLACK, diffuse=BLACK, specular=WHITE, shininess=1.0)
    out = colour_at(ORIGIN_AHEAD, UP, [light], material, model="blinn_phong")
    np.testing.assert_allclose(rgb(out), [math.cos(math.radians(89.9 / 2.0)) ** 1] * 3)
    flat = Material(ambient=BLACK, diffuse=BLACK, specular=WHITE, shininess=0.0)
    np.testing.assert_allclose(rgb(colour_at(ORIGIN_AHEAD, UP, [light], flat)), [1.0**0] * 3)


def test_safe_pow_zero_to_the_zero_is_one():
    np.testing.assert_array_equal(ref.safe_pow(np.array([0.0, 0.5, -0.5, 2.0]), 0.0), [1.0, 1.0, 1.0, 1.0])
    np.testing.assert_array_equal(ref.safe_pow(np.array([0.0, 0.5, -0.5]), 2.0), [0.0, 0.25, 0.0])
    np.testing.assert_array_equal(ref.safe_pow(np.array([0.0, 0.0]), np.array([0.0, 3.0])), [1.0, 0.0])


def test_phong_shininess_zero_is_full_highlight_wherever_lit():
    # R.V = cos(120 deg) < 0 here, but max(., 0)^0 = 0^0 = 1.
    light = DirectionalLight(direction=towards(60.0))
    material = Material(ambient=BLACK, diffuse=BLACK, specular=(0.5, 0.5, 0.5), shininess=0.0)
    out = colour_at(ORIGIN_AHEAD, UP, [light], material, model="phong")
    np.testing.assert_allclose(rgb(out), [0.5 * 1.0] * 3)


def test_huge_shininess_is_finite_and_silent():
    light = DirectionalLight(direction=towards(2.0))  # H 1 deg from n
    material = Material(ambient=BLACK, diffuse=BLACK, specular=WHITE, shininess=10000.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = colour_at(ORIGIN_AHEAD, UP, [light], material)
        far = colour_at(ORIGIN_AHEAD, UP, [DirectionalLight(direction=towards(60.0))], material)
    np.testing.assert_allclose(rgb(out), [math.cos(math.radians(1.0)) ** 10000] * 3)
    np.testing.assert_array_equal(rgb(far), BLACK)  # underflows to 0, quietly


def test_v_equals_minus_l_is_finite():
    # Infinite viewer V = +z, light from -z, normal -z (seen from behind, one-sided): f = 1 but
    # L + V = 0, so H = 0 and the highlight is 0^shininess.
    light = DirectionalLight(direction=(0.0, 0.0, -1.0))
    down = (0.0, 0.0, -1.0)
    for shininess, expected in [(5.0, 0.0), (0.0, 1.0)]:
        material = Material(ambient=BLACK, diffuse=(0.8, 0.8, 0.8), specular=(0.5, 0.5, 0.5), shininess=shininess)
        out = colour_at(ORIGIN_AHEAD, down, [light], material, model="blinn_phong")
        np.testing.assert_allclose(rgb(out), [0.8 * 1.0 + 0.5 * expected] * 3)
    np.testing.assert_array_equal(ref.half_vector(np.array([0.0, 0.0, -1.0]), np.array([0.0, 0.0, 1.0])), BLACK)


@pytest.mark.parametrize(
    "light",
    [
        PointLight(position=ORIGIN_AHEAD, attenuation=(1.0, 0.0, 0.0)),
        SpotLight(position=ORIGIN_AHEAD, spot_direction=(0.0, 0.0, -1.0), spot_cutoff=90.0),
    ],
)
def test_light_at_the_surface_point_lights_it_head_on(light):
    # d = 0: L = n, attenuation 1 / k0; the spot sees -n = (0, 0, -1), on its axis.
    material = Material(ambient=BLACK, diffuse=(0.8, 0.8, 0.8), specular=(0.5, 0.5, 0.5), shininess=16.0)
    out = colour_at(ORIGIN_AHEAD, UP, [light], material, model="phong")
    # R = n = V (infinite viewer), so the highlight is 1.
    np.testing.assert_allclose(rgb(out), [0.8 * 1.0 + 0.5 * 1.0] * 3)


def test_light_at_the_surface_point_without_constant_attenuation_is_finite():
    light = PointLight(position=ORIGIN_AHEAD, attenuation=(0.0, 0.0, 1.0))
    out = colour_at(ORIGIN_AHEAD, UP, [light], DIFFUSE_ONLY)
    np.testing.assert_allclose(rgb(out), [0.8 / ref.ATTENUATION_MIN_DENOMINATOR] * 3)
    np.testing.assert_allclose(rgb(colour_at(ORIGIN_AHEAD, UP, [light], DIFFUSE_ONLY, clamp=True)), WHITE)


def test_zero_normal_gets_only_emission_and_ambient():
    material = Material(emission=(0.1, 0.0, 0.0), ambient=(0.5, 0.5, 0.5), diffuse=WHITE, specular=WHITE, shininess=0.0)
    light = PointLight(position=(0.0, 0.0, 0.0), ambient=(0.2, 0.2, 0.2))  # d = 3, k = (1, 0, 0)
    out = colour_at(ORIGIN_AHEAD, (0.0, 0.0, 0.0), [light], material, global_ambient=(0.2, 0.2, 0.2))
    np.testing.assert_allclose(rgb(out), [0.1 + 0.5 * 0.2 + 0.5 * 0.2, 0.5 * 0.2 + 0.5 * 0.2, 0.5 * 0.2 + 0.5 * 0.2])


def test_normals_are_renormalised():
    light = DirectionalLight(direction=towards(60.0))
    long_normal = colour_at(ORIGIN_AHEAD, (0.0, 0.0, 7.0), [light], DIFFUSE_ONLY)
    np.testing.assert_allclose(rgb(long_normal), [0.8 * math.cos(math.radians(60.0))] * 3)


# --- toon ---------------------------------------------------------------------------------------------

DEFAULT_BANDS = Lighting()


@pytest.mark.parametrize(
    "intensity, expected",
    [
        (1.0, (1.0, 0.5, 0.5)),
        (0.96, (1.0, 0.5, 0.5)),
        (0.95, (0.6, 0.3, 0.3)),  # strict: exactly on a threshold gives the band below
        (0.7, (0.6, 0.3, 0.3)),
        (0.5, (0.4, 0.2, 0.2)),
        (0.3, (0.4, 0.2, 0.2)),
        (0.25, (0.2, 0.1, 0.1)),
        (-1.0, (0.2, 0.1, 0.1)),
    ],
)
def test_toon_bands(intensity, expected):
    band = ref.toon_band(np.array([intensity]), DEFAULT_BANDS.toon_thresholds, DEFAULT_BANDS.toon_colours)
    np.testing.assert_array_equal(band, [expected])


def test_toon_shade_uses_first_light_direction_only():
    material = Material(emission=WHITE, ambient=WHITE, diffuse=WHITE, specular=WHITE, alpha=0.5)
    lights = [DirectionalLight(direction=towards(50.0)), DirectionalLight(direction=UP)]
    out = colour_at(ORIGIN_AHEAD, UP, lights, material, model="toon", global_ambient=WHITE)
    np.testing.assert_allclose(out, [0.6, 0.3, 0.3, 0.5])  # cos 50 = 0.64: the (0.5, 0.95] band


def test_toon_exactly_on_a_threshold_through_shade():
    # n = (3, 0, 4) / 5 exactly, L = +z: intensity 0.8 exactly, not > 0.8.
    lighting = dict(model="toon", toon_thresholds=(0.8,), toon_colours=((1.0, 1.0, 1.0), (0.25, 0.25, 0.25)))
    on = colour_at(ORIGIN_AHEAD, (3.0, 0.0, 4.0), [DirectionalLight(direction=UP)], FRONT, **lighting)
    np.testing.assert_array_equal(rgb(on), [0.25] * 3)
    above = colour_at(ORIGIN_AHEAD, (2.9, 0.0, 4.0), [DirectionalLight(direction=UP)], FRONT, **lighting)
    np.testing.assert_array_equal(rgb(above), WHITE)


def test_toon_positional_light_and_per_vertex_intensity():
    light = eye(PointLight(position=(0.0, 0.0, -1.0), attenuation=(0.0, 0.0, 100.0)))  # no attenuation in toon
    p = np.array([ORIGIN_AHEAD, (2.0, 0.0, -3.0)])
    n = np.array([UP, UP])
    intensity = ref.toon_intensity(p, n, light)
    np.testing.assert_allclose(intensity, [1.0, math.cos(math.radians(45.0))])
    middle = ref.toon_colour(intensity.mean(), DEFAULT_BANDS, alpha=0.5)  # interpolated per fragment
    np.testing.assert_allclose(middle, [0.6, 0.3, 0.3, 0.5])
    with pytest.raises(ValueError, match="toon_intensity"):
        ref.shade_vertices(p, n, [light], FRONT, Lighting(model="toon"))


def test_toon_colours_above_one_clamp():
    lighting = Lighting(model="toon", toon_thresholds=(0.5,), toon_colours=((2.0, 0.5, -1.0), BLACK))
    np.testing.assert_allclose(ref.toon_colour(np.array([1.0]), lighting, clamp=False), [[2.0, 0.5, -1.0, 1.0]])
    np.testing.assert_allclose(ref.toon_colour(np.array([1.0]), lighting), [[1.0, 0.5, 0.0, 1.0]])


# --- colours, alpha, sums ---------------------------------------------------------------------------


def test_colours_above_one_clamped_and_unclamped():
    bright = DirectionalLight(direction=UP, diffuse=(3.0, 1.0, 0.5))
    raw = colour_at(ORIGIN_AHEAD, UP, [bright], DIFFUSE_ONLY)
    np.testing.assert_allclose(rgb(raw), [0.8 * 3.0, 0.8 * 1.0, 0.8 * 0.5])
    clamped = colour_at(ORIGIN_AHEAD, UP, [bright], DIFFUSE_ONLY, clamp=True)
    np.testing.assert_allclose(rgb(clamped), [1.0, 0.8, 0.4])


def test_negative_light_colours_subtract():
    lights = [
        DirectionalLight(direction=UP, diffuse=(1.0, 1.0, 1.0)),
        DirectionalLight(direction=UP, diffuse=(-0.5, -2.0, 0.0)),
    ]
    raw = colour_at(ORIGIN_AHEAD, UP, lights, DIFFUSE_ONLY)
    np.testing.assert_allclose(rgb(raw), [0.8 * 0.5, 0.8 * -1.0, 0.8 * 1.0])
    clamped = colour_at(ORIGIN_AHEAD, UP, lights, DIFFUSE_ONLY, clamp=True)
    np.testing.assert_allclose(rgb(clamped), [0.4, 0.0, 0.8])


def test_alpha_is_the_material_alpha():
    material = Material(alpha=0.25, diffuse=(5.0, 5.0, 5.0))
    out = colour_at(ORIGIN_AHEAD, UP, [DirectionalLight()], material, clamp=True)
    assert out[3] == 0.25


def random_surface(rng: np.random.Generator, count: int):
    p = rng.uniform(-5.0, 5.0, size=(count, 3)) - [0.0, 0.0, 8.0]
    n = rng.normal(size=(count, 3))
    return p, n


def test_lambert_is_blinn_phong_without_specular():
    p, n = random_surface(np.random.default_rng(1), 200)
    lights = [
        eye(DirectionalLight(direction=(1.0, 2.0, 3.0))),
        eye(PointLight(position=(1.0, 1.0, 0.0))),
        eye(spot_above(spot_cutoff=60.0, spot_exponent=3.0)),
    ]
    material = Material(emission=(0.1, 0.0, 0.0), specular=(0.7, 0.7, 0.7), shininess=20.0)
    lambert = ref.shade(p, n, lights, material, Lighting(model="lambert"), clamp=False)
    blinn = ref.shade(p, n, lights, material, Lighting(model="blinn_phong"), clamp=False)
    no_spec = ref.shade(
        p,
        n,
        lights,
        Material(emission=(0.1, 0.0, 0.0), specular=BLACK, shininess=20.0),
        Lighting(model="blinn_phong"),
        clamp=False,
    )
    np.testing.assert_allclose(lambert, no_spec, atol=1e-15)
    assert (blinn[:, :3] - lambert[:, :3] >= -1e-15).all() and (blinn - lambert).max() > 0.1


def test_several_lights_sum():
    p, n = random_surface(np.random.default_rng(2), 100)
    lights = [
        eye(DirectionalLight(direction=(1.0, 2.0, 3.0), ambient=(0.1, 0.1, 0.1))),
        eye(PointLight(position=(1.0, 1.0, 0.0), attenuation=(1.0, 0.1, 0.01))),
        eye(spot_above(spot_cutoff=60.0, spot_exponent=3.0)),
    ]
    material = Material(emission=(0.1, 0.0, 0.0), specular=(0.7, 0.7, 0.7), shininess=20.0)
    lighting = Lighting(global_ambient=(0.3, 0.3, 0.3))
    base = ref.shade(p, n, [], material, lighting, clamp=False)
    np.testing.assert_allclose(base[:, :3], np.broadcast_to([0.1 + 0.2 * 0.3, 0.2 * 0.3, 0.2 * 0.3], (100, 3)))
    each = [ref.shade(p, n, [light], material, lighting, clamp=False) - base for light in lights]
    total = ref.shade(p, n, lights, material, lighting, clamp=False)
    np.testing.assert_allclose(total[:, :3], base[:, :3] + sum(e[:, :3] for e in each), atol=1e-14)


# --- interface ---------------------------------------------------------------------------------------


def test_shapes_follow_the_input():
    lights = [eye(DirectionalLight())]
    assert ref.shade(np.zeros((4, 5, 3)) - [0, 0, 1], np.ones((4, 5, 3)), lights, Material(), Lighting()).shape == (
        4,
        5,
        4,
    )
    assert ref.shade([0.0, 0.0, -1.0], [0.0, 0.0, 1.0], lights, Material(), Lighting()).shape == (4,)


def test_many_points_in_chunks_match_one_by_one():
    p, n = random_surface(np.random.default_rng(3), ref.CHUNK_POINTS + 10)
    lights = [eye(PointLight(position=(1.0, 1.0, 0.0))), eye(spot_above(spot_cutoff=60.0))]
    lighting = Lighting(two_sided=True)
    facing = np.arange(len(p)) % 3 == 0
    whole = ref.shade(p, n, lights, Material(specular=WHITE, shininess=9.0), lighting, BACK, facing=facing)
    tail = ref.shade(
        p[-20:], n[-20:], lights, Material(specular=WHITE, shininess=9.0), lighting, BACK, facing=facing[-20:]
    )
    np.testing.assert_array_equal(whole[-20:], tail)


def test_non_finite_input_is_a_clear_error():
    with pytest.raises(SceneError, match=r"n_view: holds nan at index \(1, 2\)"):
        ref.shade(np.zeros((2, 3)), np.array([[0.0, 0.0, 1.0], [0.0, 0.0, np.nan]]), [], Material(), Lighting())
    with pytest.raises(SceneError, match="p_view"):
        ref.shade(np.array([[np.inf, 0.0, 0.0]]), np.ones((1, 3)), [], Material(), Lighting())


class _GBuffer:
    """A 1 x 2 G-buffer: both pixels at the world origin on the plane, the second a back face."""

    position = np.array([[[0.0, 0.0, -4.0], [0.0, 0.0, -4.0]]])
    normal = np.array([[UP, UP]])
    facing = np.array([[True, False]])
    covered = np.array([[True, True]])
    object_index = np.array([[0, 0]])


def test_shade_gbuffer_moves_lights_into_view_space():
    camera = Camera(eye=(0.0, 0.0, 4.0), target=(0.0, 0.0, 0.0))  # view = world shifted by -4 in z
    back = Material(diffuse=(0.0, 0.5, 0.0))
    scene = Scene(
        objects=(SceneObject(BuiltinMesh("plane"), back_material=back),),
        lights=(PointLight(position=(0.0, 0.0, 1.0), attenuation=(0.0, 1.0, 0.0)),),
        camera=camera,
        lighting=Lighting(global_ambient=BLACK, two_sided=True),
    )
    out = gbuffer_reference.shade_gbuffer(scene, _GBuffer(), clamp=False)[0]
    np.testing.assert_allclose(out[0], [0.8 * 1.0 / (1.0 * 1.0)] * 3 + [1.0])  # d = 1, L = n
    np.testing.assert_allclose(out[1], [0.0, 0.0, 0.0, 1.0])  # back side: flipped normal faces away
    parts = ref.scene_parts(scene, 0)
    assert parts["back_material"] is back and len(parts["lights"]) == len(view_lights(scene))
    # other lights, in any number: two of the scene's light at once is twice the light
    twice = gbuffer_reference.shade_gbuffer(scene, _GBuffer(), lights=scene.lights * 2, clamp=False)[0]
    np.testing.assert_allclose(twice[0, :3], 2 * out[0, :3])
    toon = scene.with_lighting(model="toon")
    np.testing.assert_allclose(gbuffer_reference.toon_intensity_gbuffer(toon, _GBuffer())[0], [1.0, -1.0])


def test_barycentric_weights():
    a, b, c = np.array([0.0, 0, 0]), np.array([1.0, 0, 0]), np.array([0.0, 2, 0])
    p = np.array([[0.25, 0.5, 0.0], [0.0, 0.0, 0.0]])
    w = gbuffer_reference.barycentric(p, a, b, c)
    assert np.allclose(w, [[0.5, 0.25, 0.25], [1.0, 0.0, 0.0]])


def _sliver(grazing_degrees: float, across: float = 1.0):
    """A triangle 1 unit wide and ``across`` units the other way, 5 units in front of the eye,
    tilted until the view ray meets it ``grazing_degrees`` above its plane; vertex normals that
    turn across it, as at the rim of a blade (hard_nonuniform_scale: a sphere scaled to 0.01)."""
    tilt = math.radians(90.0 - grazing_degrees)
    side = np.array([0.0, math.cos(tilt), math.sin(tilt)]) * across
    centre = np.array([0.0, 0.0, -5.0])
    corners = [
        centre + np.array([-0.5, 0, 0]) - 0.3 * side,
        centre + np.array([0.5, 0, 0]) - 0.3 * side,
        centre + 0.6 * side,
    ]
    normals = [np.array([0.0, -1.0, 0.3]), np.array([0.2, -1.0, 0.3]), np.array([0.0, 1.0, 0.3])]
    return corners, normals


def _interpolated(weights, corners, normals):
    p = sum(w * c for w, c in zip(weights, corners, strict=True))
    n = sum(w * c for w, c in zip(weights, normals, strict=True))
    return p, n / np.linalg.norm(n)


def test_interpolation_weights_are_the_barycentric_ones_on_a_triangle_facing_the_eye():
    corners, normals = _sliver(90.0)
    true = np.array([0.2, 0.5, 0.3])
    p, n = _interpolated(true, corners, normals)
    k = lambda v: np.asarray(v)[None]  # noqa: E731
    w = gbuffer_reference.interpolation_weights(
        k(p), k(n), [k(c) for c in corners], [k(c) for c in normals], Camera(), 96
    )
    np.testing.assert_allclose(w[0], true, atol=1e-12)
    np.testing.assert_allclose(w, gbuffer_reference.barycentric(k(p), *[k(c) for c in corners]), atol=1e-12)


def test_on_a_sliver_the_normal_recovers_the_weights_a_position_off_along_the_ray_loses():
    # 0.01 units across, seen 20 degrees above its plane: about 0.04 px tall at 96 px and 45 degrees
    corners, normals = _sliver(20.0, across=0.01)
    true = np.array([0.2, 0.5, 0.3])
    p, n = _interpolated(true, corners, normals)
    # 1e-4 of the distance along the ray: within what SwiftShader's G-buffer showed on
    # hard_nonuniform_scale (its positions up to 1.5e-4 of the distance off their triangle's plane)
    off = p * (1.0 + 1e-4)
    k = lambda v: np.asarray(v)[None]  # noqa: E731
    from_position = gbuffer_reference.barycentric(k(off), *[k(c) for c in corners])[0]
    assert np.abs(from_position - true).max() > 0.02, "the position alone is ill-conditioned here"
    w = gbuffer_reference.interpolation_weights(
        k(off), k(n), [k(c) for c in corners], [k(c) for c in normals], Camera(), 96
    )
    np.testing.assert_allclose(w[0], true, atol=2e-3)


def test_a_normal_the_vertices_cannot_give_leaves_the_position_weights():
    # a wrong normal transform: the G-buffer's normal turned 30 degrees; the weights that would
    # explain it move the point across the screen, so the position's weights judge the pixel
    corners, normals = _sliver(90.0)
    true = np.array([0.2, 0.5, 0.3])
    p, n = _interpolated(true, corners, normals)
    turn = math.radians(30.0)
    wrong = np.array(
        [n[0] * math.cos(turn) - n[2] * math.sin(turn), n[1], n[0] * math.sin(turn) + n[2] * math.cos(turn)]
    )
    k = lambda v: np.asarray(v)[None]  # noqa: E731
    w = gbuffer_reference.interpolation_weights(
        k(p), k(wrong), [k(c) for c in corners], [k(c) for c in normals], Camera(), 96
    )
    np.testing.assert_allclose(w[0], true, atol=1e-12)


# --- properties ----------------------------------------------------------------------------------------

coordinate = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
vector = st.tuples(coordinate, coordinate, coordinate)
nonzero_vector = vector.filter(lambda v: max(map(abs, v)) > 1e-100)  # what the scene accepts as a direction
colour = st.tuples(*[st.floats(-10.0, 10.0)] * 3)
attenuations = st.tuples(*[st.floats(0.0, 1e3)] * 3).filter(any)

materials = st.builds(
    Material,
    emission=colour,
    ambient=colour,
    diffuse=colour,
    specular=colour,
    shininess=st.one_of(st.sampled_from([0.0, 1.0, 128.0, 10000.0]), st.floats(0.0, 1e4)),
    alpha=st.floats(0.0, 1.0),
)


@st.composite
def scene_lights(draw, points):
    """Lights of every kind, some exactly at a surface point (d = 0)."""
    kind = draw(st.sampled_from(["directional", "point", "spot"]))
    colours = dict(ambient=draw(colour), diffuse=draw(colour), specular=draw(colour))
    if kind == "directional":
        return DirectionalLight(direction=draw(nonzero_vector), **colours)
    position = draw(st.one_of(vector, st.sampled_from(points)))
    if kind == "point":
        return PointLight(position=position, attenuation=draw(attenuations), **colours)
    cutoff = draw(st.one_of(st.sampled_from([0.0, 90.0, 180.0]), st.floats(0.0, 90.0)))
    return SpotLight(
        position=position,
        spot_direction=draw(nonzero_vector),
        spot_cutoff=cutoff,
        spot_exponent=draw(st.floats(0.0, 128.0)),
        attenuation=draw(attenuations),
        **colours,
    )


@st.composite
def random_cases(draw):
    count = draw(st.integers(1, 6))
    points = draw(st.lists(vector, min_size=count, max_size=count))
    normals = draw(st.lists(st.one_of(st.just((0.0, 0.0, 0.0)), vector), min_size=count, max_size=count))
    lights = draw(st.lists(scene_lights(points), min_size=1, max_size=3))
    lighting = Lighting(
        model=draw(st.sampled_from(["lambert", "phong", "blinn_phong", "toon"])),
        local_viewer=draw(st.booleans()),
        two_sided=draw(st.booleans()),
        global_ambient=draw(colour),
    )
    facing = draw(st.lists(st.booleans(), min_size=count, max_size=count))
    return (
        np.array(points),
        np.array(normals),
        [eye(light) for light in lights],
        draw(materials),
        lighting,
        draw(materials),
        np.array(facing),
    )


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_cases())
def test_output_is_finite_and_clamped(case):
    p, n, lights, material, lighting, back, facing = case
    raw = ref.shade(p, n, lights, material, lighting, back, facing=facing, clamp=False)
    assert np.isfinite(raw).all()
    clamped = ref.shade(p, n, lights, material, lighting, back, facing=facing, clamp=True)
    assert ((clamped >= 0.0) & (clamped <= 1.0)).all()
    np.testing.assert_array_equal(clamped[:, 3], raw[:, 3])
    if lighting.model != "toon":
        front, back_rgba = ref.shade_vertices(p, n, lights, material, lighting, back)
        assert np.isfinite(front).all() and np.isfinite(back_rgba).all()


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def rotated(light: ViewLight, rotation: np.ndarray) -> ViewLight:
    position = np.append(rotation @ light.position[:3], light.position[3])
    return ViewLight(
        light.kind,
        position,
        rotation @ light.spot_direction,
        light.cos_cutoff,
        light.spot_exponent,
        light.attenuation,
        light.ambient,
        light.diffuse,
        light.specular,
    )


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    model=st.sampled_from(["lambert", "phong", "blinn_phong", "toon"]),
    two_sided=st.booleans(),
)
def test_rotating_everything_about_the_eye_changes_nothing(seed, model, two_sided):
    # Only with a local viewer: the infinite viewer's V = +z is fixed to the camera.
    rng = np.random.default_rng(seed)
    p, n = random_surface(rng, 50)
    lights = [
        eye(DirectionalLight(direction=tuple(rng.normal(size=3)), specular=(0.5, 0.5, 0.5))),
        eye(PointLight(position=tuple(rng.normal(size=3) * 3), attenuation=(0.5, 0.2, 0.05))),
        eye(
            SpotLight(
                position=tuple(rng.normal(size=3) * 3),
                spot_direction=tuple(rng.normal(size=3)),
                spot_cutoff=float(rng.uniform(10, 90)),
                spot_exponent=float(rng.uniform(0, 10)),
            )
        ),
    ]
    material = Material(emission=(0.05, 0.0, 0.0), specular=(0.6, 0.6, 0.6), shininess=float(rng.uniform(0, 64)))
    lighting = Lighting(model=model, local_viewer=True, two_sided=two_sided)
    facing = rng.random(50) > 0.5
    rotation = random_rotation(rng)
    before = ref.shade(p, n, lights, material, lighting, BACK, facing=facing, clamp=False)
    after = ref.shade(
        p @ rotation.T,
        n @ rotation.T,
        [rotated(light, rotation) for light in lights],
        material,
        lighting,
        BACK,
        facing=facing,
        clamp=False,
    )
    np.testing.assert_allclose(after, before, rtol=1e-9, atol=1e-9)
