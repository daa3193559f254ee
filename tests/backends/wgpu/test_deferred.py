"""The deferred path (G-buffer pass, then per-pixel lighting in a compute pass) against the
forward path and the float64 reference.

Every built-in scene is compared in its per_pixel form: per_vertex lighting happens at the
vertices, before a G-buffer exists, so it is forward only (checked: the deferred path refuses
it). Tolerances: rgba8 within 1/255 on every covered pixel; rgba32float within 1e-5 * max(1,
|forward|) (the forward path's own bound against the reference, tests/shading/test_accuracy.py).
"""

from __future__ import annotations

import numpy as np
import pytest

from wgpu_lighting.backends.wgpu.light_paths import LightPaths
from wgpu_lighting.errors import RenderError
from wgpu_lighting.scene import library as scenes
from wgpu_lighting.scene.library import light_scene, many_lights
from wgpu_lighting.shaders import variants
from wgpu_lighting.shaders.variants import ShaderKey
from wgpu_lighting.verify import gbuffer_reference

pytestmark = pytest.mark.gpu

SIZE = (64, 48)


@pytest.fixture(scope="module")
def paths(renderer):
    return LightPaths(renderer)


def test_deferred_variant_joins_the_forward_lighting_files():
    key = ShaderKey.for_scene(scenes.get_scene("lights_all_kinds"), "deferred")
    forward = ShaderKey.for_scene(scenes.get_scene("lights_all_kinds"))
    assert set(forward.modules) - {"pixel_varying", "per_pixel"} <= set(key.modules)
    functions = set(variants.iter_functions(key.source()))
    assert {"shade_surface", "make_surface", "point_light", "spot_light", "light_contribution"} <= functions
    assert key.source().count("fn shade_lit(") == 1  # joined once, not copied


UNCOLOURED = [name for name in scenes.scene_names() if scenes.get_scene(name).lighting.color_material == "off"]
"""Every scene the G-buffer paths draw: their G-buffer holds no vertex colour (see below)."""


@pytest.mark.parametrize("path", ["deferred", "tiled", "forward_list"])
def test_the_light_list_paths_refuse_a_colour_material_by_name(paths, path):
    scene = scenes.get_scene("color_material")
    with pytest.raises((ValueError, RenderError), match="color_material"):
        paths.render(scene, SIZE, path=path)


@pytest.mark.parametrize("name", UNCOLOURED)
def test_deferred_equals_forward(renderer, paths, name):
    scene = scenes.get_scene(name).with_lighting(frequency="per_pixel")
    covered = renderer.render_gbuffer(scene, SIZE).covered
    forward = renderer.render(scene, SIZE).astype(int)
    deferred = paths.render(scene, SIZE, path="deferred").astype(int)
    assert np.abs(forward - deferred)[covered].max(initial=0) <= 1
    assert np.array_equal(forward[~covered], deferred[~covered])  # the background
    forward_f = renderer.render_float(scene, SIZE)
    deferred_f = paths.render(scene, SIZE, path="deferred", float_output=True)
    relative = np.abs(forward_f - deferred_f) / np.maximum(1.0, np.abs(forward_f))
    assert relative[covered].max(initial=0) <= 1e-5


def test_per_vertex_is_forward_only(paths):
    scene = scenes.get_scene("coarse_sphere_per_vertex")
    assert scene.lighting.frequency == "per_vertex"
    with pytest.raises(RenderError, match="per_vertex"):
        paths.render(scene, SIZE, path="deferred")
    assert paths.render(scene, SIZE, path="auto").shape == (SIZE[1], SIZE[0], 4)


def test_many_lights_deferred_matches_the_reference(renderer, paths):
    lit = many_lights(40, seed=3)
    gbuffer = renderer.render_gbuffer(lit.scene, SIZE)
    want = gbuffer_reference.shade_gbuffer(lit.scene, gbuffer, lights=lit.lights, clamp=False)
    got = paths.render(lit, SIZE, path="deferred", float_output=True)
    relative = (np.abs(got - want) / np.maximum(1.0, np.abs(want)))[gbuffer.covered]
    assert relative.max() <= 1e-5
    image = paths.render(lit, SIZE, path="deferred").astype(float) / 255
    error = np.abs(image - np.clip(want, 0, 1))[gbuffer.covered].max() * 255
    assert error <= 1.0 + 1e-6


def test_forward_takes_more_than_max_lights_from_the_list(paths):
    # Was: forward refused a 9th light (the Lights uniform holds MAX_LIGHTS). Above that the
    # forward path now draws with the storage list (forward_list, tests/backends/wgpu/test_forward_list.py),
    # per_vertex too (it was refused before the list had a read-only vertex binding); toon
    # forward still holds MAX_LIGHTS.
    lit = many_lights(9)
    assert paths.render(lit, SIZE, path="forward").shape == (SIZE[1], SIZE[0], 4)
    per_vertex = lit.scene.with_lighting(frequency="per_vertex")
    assert paths.render(per_vertex, SIZE, path="forward", lights=lit.lights).shape == (SIZE[1], SIZE[0], 4)
    with pytest.raises(RenderError, match="forward path holds"):
        paths.render(lit.scene.with_lighting(model="toon"), SIZE, path="forward", lights=lit.lights)


def test_a_steady_frame_uploads_and_creates_nothing(renderer, paths):
    lit = many_lights(20, seed=1)
    paths.render(lit, SIZE, path="deferred")
    before = (renderer.stats.pipelines, renderer.stats.uniform_writes, renderer.stats.targets)
    paths.render(lit, SIZE, path="deferred")
    assert (renderer.stats.pipelines, renderer.stats.uniform_writes, renderer.stats.targets) == before
    assert renderer.last_timing.gpu_ms is None or renderer.last_timing.gpu_ms > 0


def test_toon_deferred_uses_the_scene_light(paths, renderer):
    scene = scenes.get_scene("teapot_toon").with_lighting(frequency="per_pixel")
    assert np.array_equal(paths.render(scene, SIZE, path="deferred"), renderer.render(scene, SIZE))
    with pytest.raises(RenderError, match="toon"):
        paths.render(scene, SIZE, path="tiled")
    assert light_scene(scene).forward_scene() == scene
