"""The forward_list path: the forward render pass (vs_per_pixel, fs_per_pixel[_two_sided]; or
vs_per_vertex[_two_sided], fs_per_vertex[_two_sided] for per_vertex scenes) with its lights from
the deferred and tiled paths' storage list (wgsl/light_list.wgsl via wgsl/forward_list.wgsl), so
one pass draws any number of lights.

Against the uniform forward path on every built-in lit scene (at most MAX_LIGHTS lights, per_pixel
form): rgba8 within 1/255 on covered pixels, background identical, rgba32float within 1e-5 *
max(1, |forward|). The same on the built-in lit per_vertex scenes (Gouraud: the vertex stage
reads the list) and two made per_vertex. Against deferred with 300 lights: rgba8 within 1/255
on covered pixels. Toon per_vertex stays uniform-only (toon takes one light).
"""

from __future__ import annotations

import numpy as np
import pytest

from wgpu_lighting.backends.wgpu.light_paths import LightPaths
from wgpu_lighting.errors import RenderError
from wgpu_lighting.scene import library as scenes
from wgpu_lighting.scene.library import many_lights
from wgpu_lighting.scene.model import MAX_LIGHTS
from wgpu_lighting.shaders.variants import ShaderKey

pytestmark = pytest.mark.gpu

SIZE = (64, 48)
# the light lists hold no colour array: a colour material's scene is the forward path's
# (test_the_light_list_paths_refuse_a_colour_material_by_name, tests/backends/wgpu/test_deferred.py)
LIT_SCENES = [
    name
    for name in scenes.scene_names()
    if scenes.get_scene(name).lighting.model != "toon" and scenes.get_scene(name).lighting.color_material == "off"
]
PER_VERTEX_SCENES = [name for name in LIT_SCENES if scenes.get_scene(name).lighting.frequency == "per_vertex"]


@pytest.fixture(scope="module")
def paths(renderer):
    return LightPaths(renderer)


def test_forward_list_variant_reuses_the_forward_entry_points():
    scene = scenes.get_scene("two_sided").with_lighting(frequency="per_pixel")
    key = ShaderKey.for_scene(scene, lights="list")
    assert key.entry_points == ShaderKey.for_scene(scene).entry_points
    assert {"pixel_varying", "per_pixel_two_sided", "light_span", "light_list", "forward_list"} <= set(key.modules)
    assert "deferred" not in key.modules
    assert key.source().count("fn sum_listed_lights(") == 1
    assert "tile_list" not in key.modules  # its read_write tile lists: never in a render pass
    with pytest.raises(ValueError, match="forward_list"):
        ShaderKey("toon", "per_pixel", (), False, lights="list")


@pytest.mark.parametrize("name", LIT_SCENES)
def test_forward_list_equals_uniform_forward(renderer, paths, name):
    scene = scenes.get_scene(name).with_lighting(frequency="per_pixel")
    assert len(scene.lights) <= MAX_LIGHTS
    covered = renderer.render_gbuffer(scene, SIZE).covered
    forward = paths.render(scene, SIZE, path="forward").astype(int)
    listed = paths.render(scene, SIZE, path="forward_list").astype(int)
    assert np.abs(forward - listed)[covered].max(initial=0) <= 1
    assert np.array_equal(forward[~covered], listed[~covered])  # the background
    forward_f = paths.render(scene, SIZE, path="forward", float_output=True)
    listed_f = paths.render(scene, SIZE, path="forward_list", float_output=True)
    relative = np.abs(forward_f - listed_f) / np.maximum(1.0, np.abs(forward_f))
    assert relative[covered].max(initial=0) <= 1e-5


def test_per_vertex_forward_list_variant_reuses_the_gouraud_entry_points():
    scene = scenes.get_scene("two_sided").with_lighting(frequency="per_vertex")
    key = ShaderKey.for_scene(scene, lights="list")
    assert (
        key.entry_points
        == ShaderKey.for_scene(scene).entry_points
        == ("vs_per_vertex_two_sided", "fs_per_vertex_two_sided")
    )
    assert {"per_vertex_two_sided", "light_span", "light_list", "forward_list"} <= set(key.modules)
    assert not {"tile_list", "pixel_varying", "deferred"} & set(key.modules)
    source = key.source()
    assert "var<storage, read_write>" not in source  # a vertex stage may bind read-only storage only
    assert source.count("fn vertex_value(") == source.count("fn sum_listed_lights(") == 1


@pytest.mark.parametrize(
    "scene",
    [scenes.get_scene(n) for n in PER_VERTEX_SCENES]
    + [
        scenes.get_scene("two_sided").with_lighting(frequency="per_vertex"),
        many_lights(8, seed=2).scene.with_lighting(frequency="per_vertex"),
    ],
    ids=PER_VERTEX_SCENES + ["two_sided_per_vertex", "many_lights_8_per_vertex"],
)
def test_per_vertex_forward_list_equals_uniform_forward(renderer, paths, scene):
    assert scene.lighting.frequency == "per_vertex" and len(scene.lights) <= MAX_LIGHTS
    forward = paths.render(scene, SIZE, path="forward").astype(int)
    listed = paths.render(scene, SIZE, path="forward_list").astype(int)
    assert np.abs(forward - listed).max() <= 1  # the background is the clear colour in both
    forward_f = paths.render(scene, SIZE, path="forward", float_output=True)
    listed_f = paths.render(scene, SIZE, path="forward_list", float_output=True)
    relative = np.abs(forward_f - listed_f) / np.maximum(1.0, np.abs(forward_f))
    assert relative.max() <= 1e-5


@pytest.mark.parametrize("seed", [0, 3])
def test_per_vertex_forward_draws_many_lights_gouraud(renderer, paths, seed):
    lit = many_lights(100, seed)
    per_vertex = lit.scene.with_lighting(frequency="per_vertex")
    covered = renderer.render_gbuffer(lit.scene, SIZE).covered
    gouraud = paths.render(per_vertex, SIZE, path="forward", lights=lit.lights)  # > MAX_LIGHTS: the list
    assert np.array_equal(gouraud, paths.render(per_vertex, SIZE, path="auto", lights=lit.lights))
    per_pixel = paths.render(lit, SIZE, path="forward")
    assert gouraud[covered].any()
    assert np.abs(gouraud.astype(int) - per_pixel)[covered].max() > 8  # lit at the vertices, not per pixel
    hdr = paths.render(per_vertex, SIZE, path="forward_list", lights=lit.lights, float_output=True)
    assert np.isfinite(hdr).all() and hdr.min() >= 0.0 and hdr[..., :3][covered].max() <= 1.0  # clamped at the vertex


@pytest.mark.parametrize("seed", [0, 4])
def test_forward_with_many_lights_equals_deferred(renderer, paths, seed):
    lit = many_lights(300, seed)
    covered = renderer.render_gbuffer(lit.scene, SIZE).covered
    deferred = paths.render(lit, SIZE, path="deferred").astype(int)
    forward = paths.render(lit, SIZE, path="forward").astype(int)  # > MAX_LIGHTS: the list
    assert np.abs(forward - deferred)[covered].max() <= 1
    assert np.array_equal(forward[~covered], deferred[~covered])
    assert np.array_equal(forward, paths.render(lit, SIZE, path="forward_list"))


def test_toon_forward_holds_max_lights(paths):
    # toon (per_pixel or per_vertex) takes its intensity from one light: no forward_list variant
    lit = many_lights(9)
    for frequency in ("per_pixel", "per_vertex"):
        with pytest.raises(RenderError, match="forward path holds"):
            paths.render(
                lit.scene.with_lighting(model="toon", frequency=frequency), SIZE, path="forward", lights=lit.lights
            )
    with pytest.raises(RenderError, match="forward_list"):
        paths.render(lit.scene.with_lighting(model="toon"), SIZE, path="forward_list", lights=lit.lights)


def test_a_steady_forward_list_frame_uploads_and_creates_nothing(renderer, paths):
    lit = many_lights(20, seed=1)
    paths.render(lit, SIZE, path="forward")
    before = (renderer.stats.pipelines, renderer.stats.uniform_writes, renderer.stats.targets)
    paths.render(lit, SIZE, path="forward")
    assert (renderer.stats.pipelines, renderer.stats.uniform_writes, renderer.stats.targets) == before
    assert renderer.last_timing.gpu_ms is None or renderer.last_timing.gpu_ms > 0
