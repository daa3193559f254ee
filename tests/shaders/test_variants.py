"""The variant space: each scene's shader holds only what it uses, every variant builds, and
changing values (not kinds or counts) never recompiles."""

from __future__ import annotations

import re
from dataclasses import FrozenInstanceError, replace

import numpy as np
import pytest

from wgpu_lighting.scene import library as scenes
from wgpu_lighting.scene.model import MAX_LIGHTS, DirectionalLight, PointLight, SpotLight
from wgpu_lighting.shaders import LANGUAGES, shader_stems, shader_text, variants
from wgpu_lighting.shaders.variants import COMBINATIONS, ShaderKey, all_keys, iter_functions
from wgpu_lighting.shading import layout

pytestmark = pytest.mark.gpu

VARIANT_COUNT = 181
"""The rows of variants.COMBINATIONS, counted:

- colour, lights from the uniform: 4 models x 2 frequencies x 8 light-kind sets x 2 sidednesses,
  toon collapsing the kinds: 100; plus the all-features variant for each frequency: 2;
- vertices (the per-vertex stage read back by a compute pass): 50, and its all-features one: 1;
- the G-buffer: 1, and the triangle index drawn unindexed for the browsers (tests/backends/browser): 1;
- deferred over the G-buffer: 4 models x 2 sidednesses: 8 (the lit ones read the storage list,
  whose kinds are data, so they do not multiply by the kind sets; toon reads its one light from
  the uniform);
- tiled: the 3 lit models x 2 sidednesses: 6 (toon has no light list to tile);
- forward_list (the colour pass reading the storage list): 3 lit models x 2 frequencies x 2
  sidednesses: 12.

Change it only together with a test of the new variants (tests/backends/wgpu/test_deferred.py,
tests/backends/wgpu/test_tiled.py, tests/backends/wgpu/test_forward_list.py test the list rows)."""

APPROXIMATION_VARIANTS = 224
"""The benchmark's shader approximations (variants.APPROXIMATIONS), lit colour variants only:
schlick_specular and f16 for phong and blinn_phong (2 x 32 each), inverse_sqrt for the 3 lit
models (96). Tested in tests/shaders/test_approximations.py."""

COLOR_MATERIAL_VARIANTS = 480
"""glColorMaterial's five modes (ambient, diffuse, specular, emission, ambient_and_diffuse), each
a variant of the lit colour variants with lights from the uniform: 5 x 3 models x 2 frequencies
x 8 light-kind sets x 2 sidednesses. Judged by tests/verify/test_color_material.py."""


def test_variant_space_is_pinned():
    keys = all_keys()
    assert len(keys) == len(set(keys)) == VARIANT_COUNT + APPROXIMATION_VARIANTS + COLOR_MATERIAL_VARIANTS
    assert sum(k.approximation != "exact" for k in keys) == APPROXIMATION_VARIANTS
    assert sum(k.coloured for k in keys) == COLOR_MATERIAL_VARIANTS


@pytest.mark.slow
def test_every_variant_builds(renderer):
    from wgpu_lighting.backends.wgpu.light_paths import LightPaths

    # the light paths build their compute and list variants, the renderer the rest
    assert LightPaths(renderer).compile_all() == VARIANT_COUNT + APPROXIMATION_VARIANTS + COLOR_MATERIAL_VARIANTS


def test_every_key_is_a_row_of_the_table():
    keys = all_keys()
    for key in keys:
        row = key.combination
        assert (key.pass_name, key.lights) == (row.pass_name, row.lights) and key.model in row.models
        assert key.frequency in row.frequencies and key.approximation in row.approximations
    assert {key.combination for key in keys} == set(COMBINATIONS), "every row has variants"
    assert {key.label.split(":")[0] for key in keys} == {row.name for row in COMBINATIONS}
    # the rows the constructor refuses: each pass takes only its own light sources and models
    for refused in (
        dict(model="toon", lights="list"),
        dict(model="phong", pass_name="deferred", lights="uniform"),
        dict(model="toon", pass_name="tiled"),
        dict(model="phong", pass_name="vertices"),
        dict(model="all", pass_name="deferred"),
        dict(model="phong", lights="none"),
    ):
        model = refused.pop("model")
        with pytest.raises(ValueError):
            ShaderKey(model, "per_pixel", (), False, **refused)


def test_the_light_source_and_the_pass_are_separate_axes():
    scene = scenes.get_scene("lights_all_kinds")
    uniform, listed = ShaderKey.for_scene(scene), ShaderKey.for_scene(scene, lights="list")
    assert (uniform.pass_name, uniform.lights) == ("colour", "uniform") and listed.pass_name == "colour"
    assert listed.entry_points == uniform.entry_points and listed.label.startswith("forward_list:")
    deferred = ShaderKey.for_scene(scene, "deferred")
    assert deferred.lights == "list" and set(deferred.modules) - set(listed.modules) == {"deferred", "tile_list"}
    toon = ShaderKey.for_scene(scenes.get_scene("teapot_toon").with_lighting(frequency="per_pixel"), "deferred")
    assert toon.lights == "uniform" and "light_list" not in toon.modules  # toon's one light: the uniform's
    assert ShaderKey.gbuffer().lights == "none"


def test_light_kinds_are_named_constants_in_every_shader():
    wgsl_types, glsl_types = shader_text("wgsl", "types"), shader_text("glsl", "types")
    for code, kind in enumerate(layout.LIGHT_KINDS):
        assert f"const LIGHT_{kind.upper()}: u32 = {code}u;" in wgsl_types
        assert f"#define LIGHT_{kind.upper()} {code}u" in glsl_types
        assert f"case LIGHT_{kind.upper()}" in shader_text("wgsl", "light_list")  # every kind by name
    for language in LANGUAGES:
        for stem in shader_stems(language):
            text = shader_text(language, stem)
            assert not re.search(r"\.(kind|model)\s*[!=]=\s*\d|\bcase\s+\d", text), f"{language}/{stem}: a bare code"
            assert "position.w" not in re.sub(r"//[^\n]*", "", text), f"{language}/{stem}: the kind is Light.kind"
        assert "light.kind != LIGHT_DIRECTIONAL" in shader_text(language, "toon")
    # toon reads its light's kind from the Lights uniform: the record at toon_light carries it
    toon = scenes.get_scene("teapot_toon")
    for first in (DirectionalLight(), PointLight(), SpotLight(), SpotLight(spot_cutoff=180.0)):
        scene = replace(toon, lights=(first, SpotLight(), DirectionalLight()))
        record = layout.read_record(layout.LIGHTS, layout.pack_lights(scene))
        expected = "point" if getattr(first, "spot_cutoff", None) == 180.0 else first.kind
        assert record["items"][record["toon_light"]]["kind"] == layout.SHADER_CODES[f"LIGHT_{expected.upper()}"]


def test_keys_are_frozen_and_hashable():
    key = ShaderKey.for_scene(scenes.get_scene("default"))
    assert hash(key) == hash(ShaderKey.for_scene(scenes.get_scene("default")))
    with pytest.raises(FrozenInstanceError):
        key.model = "phong"  # type: ignore[misc]
    with pytest.raises(ValueError):
        ShaderKey("gouraud", "per_pixel", (), False)


def test_every_scene_maps_to_a_pinned_key():
    keys = set(all_keys())
    for name in scenes.scene_names():
        scene = scenes.get_scene(name)
        for pass_name in ("colour", "gbuffer"):
            assert ShaderKey.for_scene(scene, pass_name) in keys


def test_every_wgsl_file_is_in_the_order_and_back():
    on_disk = set(shader_stems("wgsl"))
    listed = set(variants.FILE_ORDER) - {"<dispatch>"}
    assert listed <= on_disk
    # other programs' WGSL may live beside the renderer's (normals.wgsl: gpu_normals.py)
    assert not {name for name in on_disk - listed if name.startswith(("light_", "per_", "model_"))}
    used = set().union(*(set(k.modules) for k in all_keys()))
    assert used == set(variants.FILE_ORDER)


def _functions(key: ShaderKey) -> set[str]:
    return set(iter_functions(key.source()))


def test_lambert_has_no_specular_code():
    key = ShaderKey("lambert", "per_pixel", ("directional",), False)
    assert not [f for f in _functions(key) if "specular" in f]
    assert "specular" not in set(key.modules)


def test_directional_only_has_no_attenuation_or_spot():
    fns = _functions(ShaderKey("blinn_phong", "per_pixel", ("directional",), False))
    assert "attenuation" not in fns and "spot_effect" not in fns and "point_light" not in fns
    assert "directional_light" in fns and "specular_blinn_phong" in fns and "specular_phong" not in fns


def test_one_sided_has_no_two_sided_code():
    for frequency in ("per_pixel", "per_vertex"):
        source = ShaderKey("phong", frequency, ("point",), False).source()
        assert "two_sided_enabled" not in source and "object.back" not in source
        assert "@builtin(front_facing)" not in source
        assert "object.back" in ShaderKey("phong", frequency, ("point",), True).source()


def test_toon_does_not_loop_over_lights():
    fns = _functions(ShaderKey("toon", "per_vertex", ("spot",), False))
    assert "toon_band" in fns and "sum_lights" not in fns and "diffuse_lambert" not in fns


def test_all_features_holds_everything():
    fns = _functions(ShaderKey.all_features())
    for name in (
        "attenuation",
        "spot_effect",
        "specular_phong",
        "specular_blinn_phong",
        "toon_band",
        "fs_per_pixel_two_sided",
        "directional_light",
        "point_light",
        "spot_light",
    ):
        assert name in fns


def test_generated_part_is_small():
    # the only WGSL not on disk: a few one-line functions (documented in wgsl/README.md)
    for key in all_keys():
        assert len(variants.dispatch_wgsl(key).splitlines()) <= 22  # 21, and a colour material's terms


def test_light_values_do_not_recompile_and_a_light_layout_is_one_pipeline_per_cull_mode(renderer):
    # The light loops' bounds are override constants of the pipeline (variants.LIGHT_LAYOUT): a
    # new number of lights of a kind builds one pipeline per cull mode the scene draws with, from
    # the same shader module; a layout seen before, or new light values, build nothing.
    from wgpu_lighting.backends.wgpu.renderer import Renderer

    renderer = Renderer(gpu=renderer.gpu)  # its own caches, the session's device
    base = scenes.get_scene("light_point")
    renderer.render(base, (64, 64))
    before = (renderer.stats.pipelines, renderer.stats.shader_modules)
    modes = before[0]  # the culled sphere and the unculled floor
    assert modes == 2 and len(base.lights) == 1
    moved = replace(base, lights=(PointLight(position=(0.3, 1.0, 2.0), diffuse=(0.1, 0.5, 0.2)),))
    assert renderer.render(moved, (64, 64)).any()
    assert (renderer.stats.pipelines, renderer.stats.shader_modules) == before
    for count in range(1, MAX_LIGHTS + 1):
        lights = tuple(PointLight(position=(0.3 * i, 1.0, 2.0), diffuse=(0.1 * i, 0.5, 0.2)) for i in range(count))
        image = renderer.render(replace(base, lights=lights), (64, 64))
        assert image.any()
        assert renderer.stats.pipelines == before[0] + (count - 1) * modes
    assert renderer.stats.shader_modules == before[1]
    built = renderer.stats.pipelines
    renderer.render(base, (64, 64))  # back to one light: cached
    assert renderer.stats.pipelines == built
    # a new light kind is a new variant: one shader module, and its pipelines for the cull modes
    renderer.render(replace(base, lights=(PointLight(), SpotLight())), (64, 64))
    assert renderer.stats.shader_modules == before[1] + 1
    assert renderer.stats.pipelines == built + modes


def test_the_light_layout_sets_the_loop_bounds(renderer):
    # Same kinds, other counts: the image follows the lights (a stale bound would drop or repeat one).
    base = scenes.get_scene("lights_all_kinds")
    key = ShaderKey.for_scene(base)
    assert key.takes_light_layout and not ShaderKey.all_features().takes_light_layout
    assert key.pipeline_constants(layout.light_ends(base)) == dict(
        zip(variants.LIGHT_LAYOUT, layout.light_ends(base), strict=True)
    )
    doubled = replace(base, lights=base.lights + base.lights)
    special = renderer.render(doubled, (96, 96)).astype(int)
    general = renderer.render(doubled, (96, 96), all_features=True).astype(int)
    assert np.abs(special - general).max() <= 1
    assert not np.array_equal(special, renderer.render(base, (96, 96)).astype(int))


@pytest.mark.parametrize("name", ["lights_all_kinds", "two_sided", "sphere_toon_per_vertex", "sphere_phong_per_vertex"])
def test_all_features_variant_draws_the_same(renderer, name):
    scene = scenes.get_scene(name)
    special = renderer.render(scene, (96, 96)).astype(int)
    general = renderer.render(scene, (96, 96), all_features=True).astype(int)
    assert np.abs(special - general).max() <= 1
