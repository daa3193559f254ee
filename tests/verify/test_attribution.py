"""Attribution down to the term (verify/attribution.py): an image drawn with one term changed is
named by that term, on a G-buffer of a sphere's points lit per pixel."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from wgpu_lighting.scene.library import get_scene
from wgpu_lighting.shading.reference import SurfaceMaterial
from wgpu_lighting.shading.transforms import view_light, view_lights
from wgpu_lighting.verify import attribution


def sphere_gbuffer(size: int = 24):
    """A G-buffer of a unit sphere 4 units in front of the eye, every pixel of it facing the eye."""
    ys, xs = np.mgrid[0:size, 0:size]
    u, v = (xs + 0.5) / size * 2 - 1, 1 - (ys + 0.5) / size * 2
    covered = u * u + v * v < 0.95
    z = np.sqrt(np.clip(1 - u * u - v * v, 0, 1))
    normal = np.stack([u, v, z], axis=-1)
    return SimpleNamespace(
        covered=covered,
        position=normal + np.array([0.0, 0.0, -4.0]),
        normal=normal,
        facing=np.ones_like(covered),
        object_index=np.zeros(covered.shape, dtype=np.int32),
    )


def drawn_with(scene, gbuffer, change):
    """The image a backend with ``change`` in its shader would draw (uint8), background black."""
    lights = view_lights(scene)
    world = tuple(view_light(light, np.eye(4)) for light in scene.lights)
    m = SurfaceMaterial.of(scene.objects[0].material)
    colour = attribution.changed_colour(
        gbuffer.position[gbuffer.covered], gbuffer.normal[gbuffer.covered], lights, world, m, scene.lighting, change
    )
    image = np.zeros(gbuffer.covered.shape + (4,), dtype=np.uint8)
    image[gbuffer.covered, :3] = np.round(colour * 255)
    image[..., 3] = 255
    return image


@pytest.mark.parametrize(
    "change",
    [
        attribution.Change("specular", "dropped"),
        attribution.Change("diffuse", "doubled"),
        attribution.Change("specular", "with the other model's vector"),
        attribution.Change("light direction", "negated"),
    ],
    ids=lambda c: c.label,
)
def test_an_image_with_one_term_changed_is_named_by_that_term(change):
    scene = get_scene("default").with_lighting(model="phong")
    gbuffer = sphere_gbuffer()
    found = attribution.attribute(scene, gbuffer, drawn_with(scene, gbuffer, change), gbuffer.covered)
    assert found.change == change, found.summary()
    assert found.residual <= 0.5 and found.unchanged > 2 * found.residual  # within the unorm8 rounding
    assert found.to_dict()["term"] == change.term


def test_an_honest_image_is_named_by_no_term():
    scene = get_scene("default")
    gbuffer = sphere_gbuffer()
    found = attribution.attribute(scene, gbuffer, drawn_with(scene, gbuffer, attribution.UNCHANGED), gbuffer.covered)
    assert found.change is None and "no single term" in found.summary()


def test_toon_sums_no_terms_and_is_not_attributed():
    scene = get_scene("sphere_toon_per_pixel")
    gbuffer = sphere_gbuffer()
    found = attribution.attribute(scene, gbuffer, np.zeros(gbuffer.covered.shape + (4,), np.uint8), gbuffer.covered)
    assert found.change is None and "toon" in found.note
