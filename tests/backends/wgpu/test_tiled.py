"""Tiled light culling: exact with epsilon 0, conservative reach, bounded error otherwise."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from wgpu_lighting.backends.wgpu.light_paths import (
    AUTO_DEFERRED_FROM,
    AUTO_TILED_FROM,
    LightPaths,
    choose_path,
    colour_bound,
    epsilon_for_budget,
    light_bounds,
    light_reach,
    material_bound,
    sorted_view_lights,
)
from wgpu_lighting.scene import library as scenes
from wgpu_lighting.scene.library import many_lights
from wgpu_lighting.scene.model import Material, PointLight, SpotLight
from wgpu_lighting.shading import reference

pytestmark = pytest.mark.gpu

SIZE = (80, 56)  # not a multiple of the 16-pixel tile


@pytest.fixture(scope="module")
def paths(renderer):
    return LightPaths(renderer)


@pytest.mark.parametrize("count", [1, 37, 300])
def test_epsilon_zero_equals_all_lights(paths, count):
    lit = many_lights(count, seed=count)
    every = paths.render(lit, SIZE, path="deferred", float_output=True)
    tiled = paths.render(lit, SIZE, path="tiled", epsilon=0.0, float_output=True)
    # the tile lists keep the lights' order, so the sums are the same operations
    np.testing.assert_allclose(tiled, every, rtol=1e-6, atol=1e-7)
    assert (paths.tile_counts()[paths.tile_counts() > 0] == count).all()


@pytest.mark.parametrize("name", ["lights_all_kinds", "two_sided", "multi_object", "hard_mirror"])
def test_epsilon_zero_on_built_in_scenes(paths, name):
    scene = scenes.get_scene(name).with_lighting(frequency="per_pixel")
    np.testing.assert_array_equal(paths.render(scene, SIZE, path="tiled"), paths.render(scene, SIZE, path="deferred"))


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_culling_error_is_bounded_by_epsilon(paths, projection):
    lit = many_lights(500, seed=7)
    if projection == "orthographic":
        camera = replace(lit.scene.camera, projection="orthographic", ortho_height=6.0)
        lit = replace(lit, scene=replace(lit.scene, camera=camera))
    every = paths.render(lit, SIZE, path="deferred", float_output=True)
    for epsilon in (1 / 255, 8 / 255):
        tiled = paths.render(lit, SIZE, path="tiled", epsilon=epsilon, float_output=True)
        counts = paths.tile_counts()
        culled = np.kron(500 - counts, np.ones((16, 16)))[: SIZE[1], : SIZE[0]]
        error = np.abs(tiled - every)[..., :3].max(-1)
        assert (error <= culled * epsilon + 1e-5).all()
        assert counts.max() < 500  # culling did something


def test_an_error_budget_bounds_the_whole_image(paths):
    lit = many_lights(500, seed=3)
    every = paths.render(lit, SIZE, path="deferred", float_output=True)
    budget = 1 / 255
    tiled = paths.render(lit, SIZE, path="tiled", epsilon=epsilon_for_budget(budget, 500), float_output=True)
    assert np.abs(tiled - every)[..., :3].max() <= budget + 1e-5
    assert paths.tile_counts().max() < 500  # still culls
    # the same epsilon as a per-light threshold breaks the budget on this scene
    loose = paths.render(lit, SIZE, path="tiled", epsilon=budget, float_output=True)
    assert np.abs(loose - every)[..., :3].max() > budget


def test_cli_takes_an_error_budget(tmp_path):
    from wgpu_lighting.apps import cli

    out = tmp_path / "b.png"
    assert (
        cli.main(
            [
                "render",
                "many_lights:100:2",
                "-o",
                str(out),
                "--size",
                "40x30",
                "--path",
                "tiled",
                "--error-budget",
                "0.004",
            ]
        )
        == 0
    )
    assert out.stat().st_size > 0


def _random_lights(rng, count):
    lights = []
    for i in range(count):
        k = rng.uniform(0, 1, 3) * rng.integers(0, 2, 3)
        k[rng.integers(0, 3)] += rng.uniform(0.01, 2.0)
        common = dict(
            position=tuple(rng.uniform(-2, 2, 3)),
            attenuation=tuple(k),
            ambient=tuple(rng.uniform(-0.2, 0.5, 3)),
            diffuse=tuple(rng.uniform(0, 3, 3)),
            specular=tuple(rng.uniform(0, 2, 3)),
        )
        if i % 2:
            lights.append(
                SpotLight(
                    spot_direction=tuple(rng.normal(size=3)),
                    spot_cutoff=float(rng.uniform(0, 90)),
                    spot_exponent=float(rng.uniform(0, 10)),
                    **common,
                )
            )
        else:
            lights.append(PointLight(**common))
    return lights


def test_reach_is_conservative_against_brute_force():
    """No light adding more than epsilon to any channel at any point is outside its sphere."""
    rng = np.random.default_rng(11)
    material = Material(ambient=(0.3, 0.1, 0.2), diffuse=(0.9, 0.5, 0.1), specular=(1.0, 1.0, 1.0), shininess=8.0)
    scene = replace(
        scenes.get_scene("default"),
        objects=tuple(replace(o, material=material) for o in scenes.get_scene("default").objects),
    )
    lights = sorted_view_lights(_random_lights(rng, 60), scene.camera)
    p = rng.uniform(-3, 3, (20000, 3))
    n = reference.normalize_or_zero(rng.normal(size=(20000, 3)))
    v = reference.normalize_or_zero(-p)
    checked = 0
    for epsilon in (1e-3, 1 / 255, 0.05):
        bounds = light_bounds(lights, scene, epsilon).astype(np.float64)
        for light, sphere in zip(lights, bounds, strict=True):
            added = np.abs(reference.light_contribution(p, n, v, light, material, "blinn_phong")).max(-1)
            hot = added > epsilon
            checked += hot.sum()
            if sphere[3] >= 0:
                assert (np.linalg.norm(p[hot] - sphere[:3], axis=-1) <= sphere[3]).all()
    assert checked > 1000


def test_reach_cases():
    assert light_reach((1, 0, 0), 1.0, 0.0) == math.inf  # epsilon 0: exact
    assert light_reach((0.5, 0, 0), 1.0, 0.01) == math.inf  # constant attenuation never falls
    assert light_reach((200, 0, 0), 1.0, 0.01) == 0.0  # never above epsilon
    assert light_reach((1, 2, 0), 1.0, 0.01) == pytest.approx(49.5)
    d = light_reach((1, 0.5, 3), 2.0, 0.01)
    assert 1 + 0.5 * d + 3 * d * d == pytest.approx(200)
    assert light_reach((1, 0, 1), 0.0, 0.01) == 0.0  # a black light


def test_colour_bound_covers_every_material():
    scene = scenes.get_scene("two_sided")
    bound = material_bound(scene)
    (light,) = sorted_view_lights([PointLight(diffuse=(2, 0, 0), specular=(0, 0, 0))], scene.camera)
    assert colour_bound(light, bound) == pytest.approx(2 * bound[1, 0])


def test_auto_picks_forward_then_forward_list_then_deferred_then_tiled():
    # forward_list (the forward pass over the storage list) between the uniform's 8 lights and
    # AUTO_DEFERRED_FROM: the crossover measured in docs/many-lights.md
    scene = many_lights(4).scene
    assert choose_path(scene, 1) == choose_path(scene, 8) == "forward"
    assert choose_path(scene, 9) == choose_path(scene, AUTO_DEFERRED_FROM - 1) == "forward_list"
    assert choose_path(scene, 9, epsilon=0.0) == "forward_list"
    assert choose_path(scene, AUTO_DEFERRED_FROM) == choose_path(scene, AUTO_TILED_FROM - 1) == "deferred"
    assert choose_path(scene, AUTO_TILED_FROM) == choose_path(scene, 4096) == "tiled"
    assert choose_path(scene, 4096, epsilon=0.0) == "deferred"  # tiled lists every light: no gain
    assert choose_path(scene.with_lighting(model="toon"), 20) == "deferred"
    # per_vertex lit models read the list in the vertex stage at any count (no G-buffer path);
    # per_vertex toon keeps the uniform
    assert choose_path(scene.with_lighting(frequency="per_vertex"), 8) == "forward"
    assert choose_path(scene.with_lighting(frequency="per_vertex"), 100) == "forward_list"
    assert choose_path(scene.with_lighting(model="toon", frequency="per_vertex"), 100) == "forward"
    assert choose_path(scene.with_lighting(model="toon"), 100) == "deferred"


def test_cli_render_paths(tmp_path):
    from wgpu_lighting.apps import cli

    out = tmp_path / "a.png"

    def render(scene: str, *options: str) -> int:
        return cli.main(["render", scene, "-o", str(out), "--size", "40x30", *options])

    assert render("many_lights:70:1") == 0  # auto: tiled
    assert out.stat().st_size > 0
    assert render("default", "--path", "deferred") == 0
    # forward beyond 8 lights draws from the storage list; per_vertex too (it used to exit 2, when
    # the list was per_pixel only: now the vertex stage reads it)
    assert render("many_lights:9", "--path", "forward") == 0
    assert render("many_lights:9", "--path", "forward", "--frequency", "per_vertex") == 0
    assert render("many_lights:9", "--path", "forward", "--frequency", "per_vertex", "--model", "toon") == 2
    # toon holds one light's worth
