"""The reference on a backend's G-buffer (verify/gbuffer_reference.py), lit a band of rows at a time."""

from __future__ import annotations

import numpy as np
import pytest

from wgpu_lighting.scene.library import get_scene
from wgpu_lighting.verify import gbuffer_reference, metrics
from wgpu_lighting.verify.rules import BORROWED_MIN_WEIGHT

SIZE = (37, 29)  # rows that no band size below divides


@pytest.fixture(scope="module")
def wgpu_renderer():
    from wgpu_lighting.backends import make_renderer

    return make_renderer("wgpu")


# per vertex in every way the reference lights it (several objects, toon, two-sided, a colour
# material), and per pixel with a colour material (its weights come from the triangles too)
SCENES = [
    ("default", "per_vertex"),
    ("multi_object", "per_vertex"),
    ("teapot_toon", "per_vertex"),
    ("two_sided", "per_vertex"),
    ("color_material", "per_vertex"),
    ("color_material", "per_pixel"),
    ("default", "per_pixel"),
]


@pytest.mark.parametrize(("name", "frequency"), SCENES, ids=["/".join(s) for s in SCENES])
def test_bands_of_rows_give_the_whole_images_reference_bit_for_bit(monkeypatch, wgpu_renderer, name, frequency):
    """shade_gbuffer and toon_intensity_gbuffer light a band of rows at a time (metrics.row_bands,
    for compare's memory at large sizes): bands of 1, 3 and 7 rows give exactly what one band of
    the whole image gives, NaN for NaN, with the G-buffer's own triangles and with a
    BORROWED_MIN_WEIGHT (the second reference on another rasterizer's triangles)."""
    scene = get_scene(name).with_lighting(frequency=frequency)
    gbuffer = wgpu_renderer.render_gbuffer(scene, SIZE)
    assert gbuffer.triangle is not None and gbuffer.covered.sum() > 50
    per_vertex = frequency == "per_vertex"
    triangles = gbuffer.triangle if per_vertex else None

    def everything():
        found = [
            gbuffer_reference.shade_gbuffer(scene, gbuffer, triangles=triangles, clamp=clamp) for clamp in (True, False)
        ]
        if per_vertex:
            found.append(
                gbuffer_reference.shade_gbuffer(scene, gbuffer, triangles=triangles, min_weight=BORROWED_MIN_WEIGHT)
            )
        if scene.lighting.model == "toon":
            found.append(gbuffer_reference.toon_intensity_gbuffer(scene, gbuffer, triangles=triangles))
        return found

    monkeypatch.setattr(metrics, "IMAGE_BAND_ROWS", 10_000)
    whole = everything()
    assert np.isfinite(whole[0][gbuffer.covered]).all(axis=-1).any()  # something lit
    for band_rows in (1, 3, 7):
        monkeypatch.setattr(metrics, "IMAGE_BAND_ROWS", band_rows)
        for found, expected in zip(everything(), whole, strict=True):
            assert np.array_equal(found, expected, equal_nan=True), band_rows


def test_the_weights_solved_in_chunks_are_the_whole_bands(monkeypatch, wgpu_renderer):
    """pixel_triangles solves the per-vertex weights REFERENCE_CHUNK_PIXELS at a time: any chunk
    size gives the same weights, to the last bit."""
    scene = get_scene("default").with_lighting(frequency="per_vertex")
    gbuffer = wgpu_renderer.render_gbuffer(scene, SIZE)
    pixels = gbuffer.covered & (gbuffer.object_index == 0)
    args = (
        scene,
        scene.objects[0],
        gbuffer.position[pixels].astype(np.float64),
        gbuffer.normal[pixels].astype(np.float64),
        gbuffer.triangle[pixels],
        None,
        SIZE[1],
    )
    whole = gbuffer_reference.pixel_triangles(*args)
    monkeypatch.setattr(gbuffer_reference, "REFERENCE_CHUNK_PIXELS", 7)
    chunked = gbuffer_reference.pixel_triangles(*args)
    assert np.array_equal(chunked.weights, whole.weights) and np.array_equal(chunked.valid, whole.valid)
