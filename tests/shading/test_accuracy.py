"""The GPU against the float64 reference, on exactly the pixels the GPU shaded.

The G-buffer pass rasterizes with the per-pixel vertex stage and writes each pixel's view-space
position and normal; reference.shade evaluated there is what the pixel should hold, so
rasterization is out of the comparison. Tolerances:

- rgba8 per pixel: within 1/255 on >= 99.9% of covered pixels, never above 2/255 (toon: pixels
  whose reference intensity is within metrics.TOON_THRESHOLD_TOLERANCE of a band threshold are
  left out);
- rgba32float per pixel: relative error |gpu - ref| <= 1e-5 * max(1, |ref|) per channel, on
  every covered pixel (measured worst on the built-in scenes: about 5.4e-6). Not achievable for
  huge exponents: x^s multiplies float32's rounding of the dot product by s, so shininess 2000
  is held to s * 6e-8 (measured 8.4e-5) - a property of float32, not of the shader;
- per vertex: the values the vertex stage computes (Renderer.vertex_values) match
  reference.shade_vertices (toon: toon_intensity) within 1e-5 absolute (values are in [0, 1]).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from wgpu_lighting.scene import library as scenes
from wgpu_lighting.scene.meshes import resolve_mesh
from wgpu_lighting.scene.model import (
    REFLECTION_MODELS,
    BuiltinMesh,
    Camera,
    DirectionalLight,
    Material,
    PointLight,
    Scene,
    SceneObject,
)
from wgpu_lighting.shading import layout, reference
from wgpu_lighting.verify import gbuffer_reference, metrics

pytestmark = pytest.mark.gpu

SIZE = (128, 96)
FLOAT_RELATIVE = 1e-5
VERTEX_ABSOLUTE = 1e-5


def reference_image(scene, gbuffer, clamp=True):
    return gbuffer_reference.shade_gbuffer(scene, gbuffer, clamp=clamp)


def near_toon_threshold(scene, gbuffer):
    """Toon pixels whose intensity is near a band threshold (float32 may pick either band)."""
    if scene.lighting.model != "toon":
        return np.zeros(gbuffer.covered.shape, bool)
    return metrics.near_toon_threshold(
        gbuffer_reference.toon_intensity_gbuffer(scene, gbuffer), scene.lighting.toon_thresholds
    )


def check_per_pixel(renderer, scene, size=SIZE, float_relative=FLOAT_RELATIVE):
    scene = scene.with_lighting(frequency="per_pixel")
    gbuffer = renderer.render_gbuffer(scene, size)
    assert gbuffer.covered.sum() > 100
    compared = gbuffer.covered & ~near_toon_threshold(scene, gbuffer)
    image = renderer.render(scene, size)
    error = np.abs(image / 255.0 - reference_image(scene, gbuffer))[compared].max(-1) * 255
    share_above_1 = float((error > 1 + 1e-6).mean())
    assert share_above_1 <= 0.001, f"{share_above_1:.4%} of pixels above 1/255"
    assert error.max() <= 2 + 1e-6, f"max error {error.max():.2f}/255"
    floats = renderer.render_float(scene, size)
    want = reference_image(scene, gbuffer, clamp=False)
    relative = (np.abs(floats - want) / np.maximum(1.0, np.abs(want)))[compared]
    assert relative.max() <= float_relative, f"float relative error {relative.max():.2e}"
    return float(error.max()), float(relative.max())


def check_per_vertex(renderer, scene):
    scene = scene.with_lighting(frequency="per_vertex")
    for i, obj in enumerate(scene.objects):
        front, back = renderer.vertex_values(scene, i)
        mesh = resolve_mesh(obj)
        view_from_local, normal_matrix, _ = layout.object_matrices(scene, obj)
        p_view = mesh.positions @ view_from_local[:3, :3].T + view_from_local[:3, 3]
        n_view = mesh.normals @ normal_matrix.T
        parts = reference.scene_parts(scene, i)
        if scene.lighting.model == "toon":
            want = reference.toon_intensity(p_view, n_view, parts["lights"][0])
            assert np.abs(front[:, 0] - want).max() <= VERTEX_ABSOLUTE
            if scene.lighting.two_sided:
                assert (
                    np.abs(back[:, 0] - reference.toon_intensity(p_view, -n_view, parts["lights"][0])).max()
                    <= VERTEX_ABSOLUTE
                )
        else:
            want_front, want_back = reference.shade_vertices(p_view, n_view, **parts)
            assert np.abs(front - want_front).max() <= VERTEX_ABSOLUTE
            assert np.abs(back - want_back).max() <= VERTEX_ABSOLUTE


@pytest.mark.parametrize("name", scenes.scene_names())
def test_every_scene_per_pixel(renderer, name):
    check_per_pixel(renderer, scenes.get_scene(name))


@pytest.mark.parametrize(
    # the vertices pass reads no colour array: a colour material's per-vertex values are judged
    # on the image instead (tests/verify/test_color_material.py, per vertex on every backend)
    "name",
    [name for name in scenes.scene_names() if scenes.get_scene(name).lighting.color_material == "off"],
)
def test_every_scene_per_vertex_values(renderer, name):
    check_per_vertex(renderer, scenes.get_scene(name))


@pytest.mark.parametrize("model", REFLECTION_MODELS)
@pytest.mark.parametrize("name", ["lights_all_kinds", "two_sided"])
def test_every_model_on_hard_scenes(renderer, name, model):
    scene = scenes.get_scene(name).with_lighting(model=model, local_viewer=(name == "two_sided"))
    check_per_pixel(renderer, scene)
    check_per_vertex(renderer, scene)


def test_far_from_the_origin(renderer):
    """An object 1e5 units out, the camera beside it: view_from_local is multiplied in float64."""
    far = 1.0e5
    obj = SceneObject(
        BuiltinMesh.of("uv_sphere", segments=32, rings=16),
        model=((1.0, 0.0, 0.0, far), (0.0, 1.0, 0.0, far), (0.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0)),
        material=Material(specular=(0.6, 0.6, 0.6), shininess=40.0),
    )
    scene = Scene(
        objects=(obj,),
        lights=(PointLight(position=(far + 1.5, far + 1.0, 2.0), attenuation=(1.0, 0.1, 0.0)),),
        camera=Camera(eye=(far + 0.013, far + 0.021, 4.0), target=(far, far, 0.0)),
    )
    check_per_pixel(renderer, scene)


def test_hard_lighting_cases(renderer):
    """Shininess 0 and huge, a light on the surface (d = 0) and behind it, spot cutoff 90."""
    base = scenes.get_scene("lights_all_kinds")
    materials = [
        Material(specular=(1.0, 1.0, 1.0), shininess=0.0),
        Material(specular=(1.0, 1.0, 1.0), shininess=2000.0),
    ]
    for material in materials:
        objects = tuple(replace(o, material=material) for o in base.objects)
        # x^s turns the float32 rounding of dot(N, H) (~6e-8) into s * 6e-8 relative: with
        # s = 2000 the float target can only be 1.2e-4 close (measured 8.4e-5), whatever the code.
        bound = max(FLOAT_RELATIVE, material.shininess * 6e-8)
        check_per_pixel(renderer, replace(base, objects=objects), float_relative=bound)
    on_surface = replace(
        base,
        lights=(
            PointLight(position=(0.0, 0.0, 1.0), attenuation=(0.0, 0.0, 1.0)),
            DirectionalLight(direction=(0.0, 0.0, -1.0)),
        ),
    )
    # 1 / d^2 near the light: d = |light - P| cancels in float32 (relative error ~ 6e-8 |P| / d),
    # measured 9.2e-5 at the pixels next to the light; rgba8 is still within 1/255.
    check_per_pixel(renderer, on_surface, float_relative=2e-4)
