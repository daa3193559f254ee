"""Visibility apart from lighting (issue 12, item 15a): where two backends show different
surfaces (a depth tie, an edge) the pixels are a visibility difference of their own, reported in
the table and the JSON, and never hide a lighting difference elsewhere."""

from __future__ import annotations

import json
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from wgpu_lighting.backends.gl import GLRenderer
from wgpu_lighting.scene.library import get_scene
from wgpu_lighting.scene.model import Scene
from wgpu_lighting.shaders.glsl_stage import module_text
from wgpu_lighting.verify import crosscheck as cc
from wgpu_lighting.verify.visibility import compare_surfaces, near_segments

pytestmark = pytest.mark.gpu


def _flattened_sphere_unculled() -> Scene:
    """The hard_singular_matrix scene as it is without its glCullFace(GL_BACK): the sphere's
    two halves coincide on the disc, so every backend breaks depth ties its own way."""
    scene = get_scene("hard_singular_matrix")
    return replace(scene, objects=tuple(replace(obj, cull="none") for obj in scene.objects))


SHAPE = (8, 8)
UP = np.array([0.0, 0.0, 1.0])


def gbuffer(normal=UP, depth=-4.0, facing=True, object_index=0, covered=True):
    """An 8x8 G-buffer of one flat surface facing the eye; arguments may be (8, 8[, 3]) arrays."""
    rows, columns = np.mgrid[0 : SHAPE[0], 0 : SHAPE[1]]
    position = np.stack([0.01 * columns, -0.01 * rows, np.broadcast_to(depth, SHAPE)], axis=-1)
    return SimpleNamespace(
        covered=np.broadcast_to(covered, SHAPE).copy(),
        object_index=np.broadcast_to(object_index, SHAPE).copy(),
        facing=np.broadcast_to(facing, SHAPE).copy(),
        normal=np.broadcast_to(normal, SHAPE + (3,)).astype(np.float32),
        position=position.astype(np.float32),
    )


def columns_from(first: int, inside, outside):
    """(8, 8) or (8, 8, 3): ``inside`` in columns >= first, ``outside`` left of them."""
    inside, outside = np.asarray(inside), np.asarray(outside)
    mask = np.arange(SHAPE[1]) >= first
    mask = mask.reshape((1, SHAPE[1]) + (1,) * inside.ndim)
    return np.broadcast_to(np.where(mask, inside, outside), SHAPE + inside.shape).copy()


def test_the_same_surfaces_differ_nowhere():
    result = compare_surfaces(gbuffer(), gbuffer())
    assert result.pixels == 0 and result.compared == 64 and result.passed


def test_coincident_faces_seen_from_either_side_are_depth_ties():
    # a disc: its front and back halves in one plane; each backend breaks the tie its own way
    facing = np.zeros(SHAPE, bool)
    facing[::2] = True
    result = compare_surfaces(gbuffer(facing=True), gbuffer(facing=facing, normal=-UP))
    assert (result.ties, result.edges, result.occlusions) == (32, 0, 0) and result.passed
    assert result.mask.sum() == 32 and not result.mask[0].any() and result.mask[1].all()


def test_a_faceted_edge_that_falls_to_either_side_is_an_edge():
    tilted = np.array([0.0, np.sin(0.4), np.cos(0.4)])
    a = gbuffer(normal=columns_from(4, tilted, UP))
    b = gbuffer(normal=columns_from(5, tilted, UP))  # the edge one pixel over
    result = compare_surfaces(a, b)
    assert (result.ties, result.edges, result.occlusions) == (0, 8, 0)
    assert result.mask[:, 4].all() and result.mask.sum() == 8


def test_a_silhouette_over_another_object_is_an_edge():
    a = gbuffer(object_index=columns_from(4, 1, 0), depth=columns_from(4, -2.0, -4.0))
    b = gbuffer(object_index=columns_from(5, 1, 0), depth=columns_from(5, -2.0, -4.0))
    result = compare_surfaces(a, b)
    assert (result.ties, result.edges, result.occlusions) == (0, 8, 0) and result.passed


def test_a_wrong_normal_everywhere_stays_a_lighting_difference():
    # a wrong normal transform: same positions, normals 5 degrees off on every pixel
    turned = np.array([0.0, np.sin(np.radians(5.0)), np.cos(np.radians(5.0))])
    result = compare_surfaces(gbuffer(), gbuffer(normal=turned))
    assert result.pixels == 0 and not result.mask.any()


def test_a_back_face_in_front_of_nothing_is_an_occlusion_failure():
    # one backend shows the far side of a solid (a depth test the wrong way round)
    result = compare_surfaces(gbuffer(), gbuffer(facing=False, normal=-UP, depth=-6.0))
    assert result.occlusions == 64 and not result.passed
    assert "depth test" in result.failures[0]


# --- on the GPU: the flattened sphere --------------------------------------------------------

SIZE = (128, 96)


def test_the_flattened_sphere_passes_and_reports_its_depth_ties(tmp_path):
    report = cc.crosscheck(_flattened_sphere_unculled(), size=SIZE)
    assert report.passed, report.table()
    table = report.table()
    pair = report.visibility[("wgpu", "moderngl")]
    assert pair.ties > 0.1 * pair.compared, table  # measured: about 30% of the disc
    assert "depth ties" in table and "left out of the lighting comparison" in table
    data = json.loads(json.dumps(report.to_dict()))
    assert data["visibility"]["wgpu vs moderngl"]["depth_ties"] == pair.ties
    assert data["visibility"]["wgpu vs moderngl"]["occlusions"] == 0
    # the lighting comparison runs on the rest of the disc
    assert report.pairs[("wgpu", "moderngl")].compared == pair.compared - pair.pixels
    if report.runs["wgpu-gl"].available and report.runs["wgpu-gl"].gbuffer_source == "wgpu":
        assert data["backends"]["wgpu-gl"]["visibility_vs_gbuffer_source"]["depth_ties"] > 0
        assert ("wgpu", "wgpu-gl") in report.visibility
    written = cc.write_report(report, tmp_path)
    assert "visibility" in json.loads(written["json"].read_text())


DIMMER_DIFFUSE = "float diffuse_lambert(float n_dot_l) {\n    return 0.9 * max(n_dot_l, 0.0);\n}"


def test_a_lighting_bug_beside_the_depth_ties_still_fails():
    text = module_text("reflection")
    original = "float diffuse_lambert(float n_dot_l) {\n    return max(n_dot_l, 0.0);\n}"
    assert original in text
    renderer = GLRenderer(overrides={"reflection": text.replace(original, DIMMER_DIFFUSE)})
    try:
        report = cc.crosscheck(
            _flattened_sphere_unculled(),
            backends=("wgpu", "moderngl"),
            size=SIZE,
            renderers={"moderngl": renderer},
        )
    finally:
        renderer.close()
    assert not report.passed, report.table()
    pair = report.pairs[("wgpu", "moderngl")]
    assert not pair.passed and pair.share_above_small > 0.2, report.table()
    assert report.visibility[("wgpu", "moderngl")].ties > 0, "the ties are still told apart"
    assert report.runs["wgpu"].vs_reference.passed
    assert not report.runs["moderngl"].vs_reference.passed, "the reference blames the OpenGL port"


@pytest.mark.parametrize("backends", [("wgpu", "moderngl"), ("wgpu", "wgpu-gl")])
def test_without_the_visibility_split_the_flattened_sphere_fails(monkeypatch, backends):
    # The control: the depth ties are real differences between the images, not a lenient metric.
    import wgpu_lighting.verify.crosscheck as module

    def nothing_differs(a, b, **kwargs):
        return compare_surfaces(a, a, **kwargs)

    monkeypatch.setattr(module, "compare_surfaces", nothing_differs)
    report = cc.crosscheck(_flattened_sphere_unculled(), backends=backends, size=SIZE)
    if not report.runs[backends[1]].available:
        pytest.skip(f"{backends[1]} is not available here: {report.runs[backends[1]].error}")
    assert not report.pairs[backends].passed
    assert report.pairs[backends].max_abs_255 > 100  # measured: 160/255, front against back


def test_near_segments_finds_the_pixel_centres_a_brute_force_search_finds():
    rng = np.random.default_rng(15)
    segments = rng.uniform(-4.0, 36.0, (200, 2, 2))
    rows, columns = np.mgrid[0:24, 0:32]
    centres = np.stack([columns + 0.5, rows + 0.5], axis=-1).reshape(-1, 1, 2)
    start, along = segments[:, 0], segments[:, 1] - segments[:, 0]
    t = np.clip(((centres - start) * along).sum(-1) / (along * along).sum(-1), 0.0, 1.0)
    nearest = np.linalg.norm(start + t[..., None] * along - centres, axis=-1).min(axis=1).reshape(24, 32)
    for distance in (0.047, 0.3):
        assert np.array_equal(near_segments(segments, (24, 32), distance), nearest <= distance)


def test_only_rasterizers_on_different_sub_pixel_grids_get_a_snap_distance():
    assert cc.snap_distance(8, 8) == 0.0 and cc.snap_distance(4, 4) == 0.0
    assert cc.snap_distance(8, 4) == pytest.approx(np.sqrt(2) / 2 * (1 / 16 + 1 / 256))


def test_the_mesa_backends_declare_one_grid():
    # The judge reads the grid from each backend's capabilities: Mesa's rasterizers share one.
    from wgpu_lighting.backends import get_renderer

    grids = {
        get_renderer(name).capabilities.subpixel_bits for name in ("wgpu", "moderngl", "wgpu-gl", "fixed-function")
    }
    assert grids == {8}


def _own_run(name: str) -> cc.BackendRun:
    return cc.BackendRun(name, available=True, gbuffer_source=name)


@pytest.mark.parametrize("offset, left_out", [(0.02, True), (0.2, False)])
def test_a_one_sided_pixel_is_left_out_only_beside_an_edge_within_the_snap_distance(offset, left_out):
    covered = np.ones(SHAPE, dtype=bool)
    covered[2, 3] = False  # the browser leaves out a pixel that wgpu covers
    gbuffers = {"wgpu": gbuffer(), "browser-webgpu": gbuffer(covered=covered)}
    edge = np.array([[[3.5 + offset, 0.0], [3.5 + offset, 8.0]]])  # vertical, beside the pixel's centre (3.5, 2.5)
    runs = [_own_run("wgpu"), _own_run("browser-webgpu")]
    scene = get_scene("default")
    snapped = cc._snapped_apart(cc.snap_distance(8, 4), *runs, gbuffers, scene, SHAPE[::-1], None, {"edges": edge})
    assert snapped is not None and bool(snapped[2, 3]) is left_out and snapped.sum() == int(left_out)
    mesa = cc._snapped_apart(
        cc.snap_distance(8, 8),
        runs[0],
        _own_run("moderngl"),
        {**gbuffers, "moderngl": gbuffers["browser-webgpu"]},
        scene,
        SHAPE[::-1],
        None,
        {"edges": edge},
    )
    assert mesa is None  # one grid: nothing beside an edge is explained away


def test_a_wrong_normal_beside_an_edge_is_left_out_but_not_one_away_from_it():
    normal = np.broadcast_to(UP, SHAPE + (3,)).copy()
    normal[2, 3] = normal[6, 6] = (0.0, 0.6, 0.8)  # 37 degrees apart: another surface, or a bug
    gbuffers = {"wgpu": gbuffer(), "browser-webgpu": gbuffer(normal=normal)}
    edge = np.array([[[3.52, 0.0], [3.52, 8.0]]])
    runs = [_own_run("wgpu"), _own_run("browser-webgpu")]
    scene = get_scene("default")
    snapped = cc._snapped_apart(cc.snap_distance(8, 4), *runs, gbuffers, scene, SHAPE[::-1], None, {"edges": edge})
    assert snapped is not None and snapped[2, 3] and not snapped[6, 6]


def _regions(shape, object_index, depth, facing):
    """A G-buffer of flat surfaces facing the eye, one object per region, at the given depths."""
    rows, columns = np.mgrid[0 : shape[0], 0 : shape[1]]
    position = np.stack([0.01 * columns, -0.01 * rows, depth], axis=-1)
    return SimpleNamespace(
        covered=np.ones(shape, dtype=bool),
        object_index=object_index,
        facing=facing,
        normal=np.broadcast_to(UP, shape + (3,)).astype(np.float32),
        position=position.astype(np.float32),
    )


@pytest.mark.parametrize("band_rows", [1, 3, 16])
def test_bands_of_rows_find_what_the_whole_image_finds(monkeypatch, band_rows):
    """compare_surfaces works in bands of rows (SURFACE_BAND_ROWS, for compare's memory), each
    with its neighbour rows: on two G-buffers with ties, edges along rows and columns (so across
    every band boundary) and an occlusion, every band size gives the whole image's answer, pixel
    for pixel."""
    from wgpu_lighting.verify import visibility

    shape = (40, 40)
    rows, columns = np.mgrid[0 : shape[0], 0 : shape[1]]
    depth = np.full(shape, -4.0)
    objects_a = ((columns >= 20) | (rows >= 17)).astype(np.int32)
    objects_b = ((columns >= 21) | (rows >= 18)).astype(np.int32)  # both edges one pixel over
    objects_b[30:34, 3:8] = 2  # an object a shows nowhere, far in front: an occlusion
    depth_b = np.where(objects_b == 2, -1.0, depth)
    facing_b = np.ones(shape, dtype=bool)
    facing_b[2:6, 25:30] = False  # the same points seen from their other side: depth ties
    a = _regions(shape, objects_a, depth, np.ones(shape, dtype=bool))
    b = _regions(shape, objects_b, depth_b, facing_b)
    monkeypatch.setattr(visibility, "SURFACE_BAND_ROWS", 10_000)
    whole = compare_surfaces(a, b)
    assert whole.ties and whole.edges and whole.occlusions, whole  # something of each kind to find
    monkeypatch.setattr(visibility, "SURFACE_BAND_ROWS", band_rows)
    banded = compare_surfaces(a, b)
    assert (banded.compared, banded.ties, banded.edges, banded.occlusions) == (
        whole.compared,
        whole.ties,
        whole.edges,
        whole.occlusions,
    )
    assert np.array_equal(banded.mask, whole.mask)
