"""compare --msaa 4 (issue 17): every backend renders multisampled; the reference judges only the
interior pixels (not within one pixel of an edge of the single-sampled G-buffer), and the edge
pixels are compared backend against backend apart, within Tolerance.msaa_edges."""

from __future__ import annotations

import re

import numpy as np
import pytest

from wgpu_lighting.apps import cli
from wgpu_lighting.backends.gl import GLRenderer
from wgpu_lighting.scene.library import get_scene
from wgpu_lighting.shaders.glsl_stage import module_text
from wgpu_lighting.verify import crosscheck as cc
from wgpu_lighting.verify.metrics import MSAA_EDGE_MAX_255

pytestmark = pytest.mark.gpu

SIZE = (128, 128)


@pytest.mark.parametrize("name", ["multi_object", "faceted_teapot", "toon_bands_teapot", "spot_floor"])
def test_compare_msaa_4_passes(name, capsys):
    assert cli.main(["compare", name, "--msaa", "4", "--size", "128x128", "--backends", "wgpu,moderngl"]) == 0
    out = capsys.readouterr().out
    assert "4x MSAA" in out and "wgpu vs moderngl (MSAA edges)" in out and "overall: PASS" in out


def test_edge_pixels_are_reported_apart_and_differ_there_only():
    report = cc.crosscheck(get_scene("multi_object"), backends=("wgpu", "moderngl"), size=SIZE, msaa=4)
    assert report.passed, report.table()
    edges, interior = report.edge_pairs[("wgpu", "moderngl")], report.pairs[("wgpu", "moderngl")]
    assert edges.compared == int(report.edges.sum()) > 0
    assert 1 < edges.max_abs_255 <= MSAA_EDGE_MAX_255  # the sample patterns differ: measured 65/255 here
    assert interior.compared > 5000 and interior.max_abs_255 <= 1  # 7388 interior pixels agree
    single = cc.crosscheck(get_scene("multi_object"), backends=("wgpu", "moderngl"), size=SIZE)
    assert single.edges is None and not single.edge_pairs  # msaa 1 is as before
    assert report.to_dict()["msaa"] == 4 and single.to_dict()["msaa"] == 1


@pytest.mark.parametrize("name", ["wgpu", "moderngl"])
def test_msaa_images_are_multisampled_and_differ_only_on_the_edges(name):
    # the edges between triangles need a G-buffer's triangle index: moderngl's gl_PrimitiveID, or
    # wgpu's from its unindexed triangles pass (WGSL has no primitive index)
    report = cc.crosscheck(get_scene("multi_object"), backends=("wgpu", "moderngl"), size=SIZE, msaa=4)
    single = cc.crosscheck(get_scene("multi_object"), backends=("wgpu", "moderngl"), size=SIZE)
    differs = np.any(report.runs[name].image != single.runs[name].image, axis=-1)
    assert differs.any() and not (differs & ~report.edges).any()
    wgpu_only = cc.crosscheck(get_scene("multi_object"), backends=("wgpu",), size=SIZE, msaa=4)
    assert wgpu_only.triangle_edges and "no G-buffer here knows triangles" not in wgpu_only.table()
    assert np.array_equal(wgpu_only.edges, report.edges)  # its own triangles: the edges moderngl's give


# Diffuse without its clamp (abs(N.L): faces turned from a light are lit) in the OpenGL port only:
# a lighting bug inside the surfaces, which the MSAA comparison must still see.
ABS_LAMBERT = "float diffuse_lambert(float n_dot_l) {\n    return abs(n_dot_l);\n}"


def unclamped_reflection() -> str:
    text = module_text("reflection")
    pattern = re.compile(r"^float\s+diffuse_lambert\s*\([^;{]*\)\s*\{.*?^\}\n", re.M | re.S)
    swapped, count = pattern.subn(ABS_LAMBERT + "\n", text)
    assert count == 1
    return swapped


@pytest.mark.parametrize("frequency", ["per_pixel", "per_vertex"])
def test_an_interior_lighting_bug_still_fails_at_msaa_4(frequency):
    scene = get_scene("multi_object").with_lighting(frequency=frequency)
    renderer = GLRenderer(overrides={"reflection": unclamped_reflection()})
    try:
        report = cc.crosscheck(
            scene, backends=("wgpu", "moderngl"), size=SIZE, msaa=4, renderers={"moderngl": renderer}
        )
    finally:
        renderer.close()
    assert not report.passed, report.table()
    assert report.pairs[("wgpu", "moderngl")].max_abs_255 > 10, report.table()  # measured: 23/255
    assert report.runs["wgpu"].vs_reference.passed, report.table()
    assert not report.runs["moderngl"].vs_reference.passed, "the reference blames the OpenGL port\n" + report.table()


def test_compare_refuses_other_sample_counts(capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(["compare", "default", "--msaa", "2"])
    assert exit_.value.code == 2
    assert "--msaa" in capsys.readouterr().err
