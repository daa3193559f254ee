"""The cross-check: wgpu and moderngl agree with each other and with the float64 reference over
every reflection model x frequency x light kind x sidedness, on built-in scenes."""

from __future__ import annotations

import json
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from wgpu_lighting import backends
from wgpu_lighting.errors import BackendUnavailable
from wgpu_lighting.scene.library import get_scene
from wgpu_lighting.scene.model import FREQUENCIES, REFLECTION_MODELS, PointLight, SpotLight
from wgpu_lighting.verify import crosscheck as cc
from wgpu_lighting.verify import rules
from wgpu_lighting.verify.metrics import Tolerance, as_uint8

pytestmark = pytest.mark.gpu

SIZE = (128, 128)
LIGHT_KINDS = ("directional", "point", "spot")


def _light(kind: str):
    """One light of ``kind``, taken from the built-in light-kind scene of that kind."""
    (light,) = get_scene(f"light_{kind}").lights
    return light


def matrix_scene(model: str, frequency: str, kind: str, two_sided: bool):
    """One-sided: the light-kind scene (sphere on a floor). Two-sided: the two_sided scene (two
    planes, one turned away) under one light of that kind placed in front of them."""
    if not two_sided:
        scene = get_scene(f"light_{kind}")
    else:
        base = get_scene("two_sided")
        light = _light(kind)
        if isinstance(light, SpotLight):
            light = replace(light, position=(0.0, 0.6, 2.6), spot_direction=(0.0, -0.2, -1.0), spot_cutoff=40.0)
        elif isinstance(light, PointLight):
            light = replace(light, position=(0.2, 0.7, 2.0))
        else:
            light = replace(light, direction=(0.2, 0.3, 1.0))
        scene = replace(base, lights=(light,))
    scene = scene.with_lighting(model=model, frequency=frequency, two_sided=two_sided)
    return replace(scene, name=f"{model}-{frequency}-{kind}-{'two' if two_sided else 'one'}-sided")


MATRIX = [(m, f, k, t) for m in REFLECTION_MODELS for f in FREQUENCIES for k in LIGHT_KINDS for t in (False, True)]


@pytest.mark.parametrize(
    "model,frequency,kind,two_sided", MATRIX, ids=[f"{m}-{f}-{k}-{'two' if t else 'one'}" for m, f, k, t in MATRIX]
)
def test_wgpu_and_moderngl_agree_with_each_other_and_the_reference(model, frequency, kind, two_sided, tmp_path):
    scene = matrix_scene(model, frequency, kind, two_sided)
    assert scene.light_kinds == {kind}
    report = cc.crosscheck(scene, backends=("wgpu", "moderngl"), size=SIZE)
    if not report.passed:
        cc.write_report(report, tmp_path)
    assert report.passed, report.table() + f"\npictures in {tmp_path}"
    assert set(report.pairs) == {("wgpu", "moderngl")}
    for name in ("wgpu", "moderngl"):
        run = report.runs[name]
        assert run.gbuffer_source == name and run.vs_reference is not None
        assert run.vs_reference.compared > 0.2 * run.covered.sum()  # ambiguity exclusions stay rare
    pair = report.pairs[("wgpu", "moderngl")]
    assert pair.compared > 1000 and pair.only_a + pair.only_b == 0


@pytest.mark.parametrize("name", ["default", "teapot_toon", "coarse_sphere_per_vertex", "multi_object"])
def test_wgpu_on_opengl_joins_where_it_works(name):
    report = cc.crosscheck(get_scene(name), size=(96, 96))
    run = report.runs["wgpu-gl"]
    if not run.available:
        pytest.skip(f"no wgpu OpenGL adapter here: {run.error}")
    assert report.passed, report.table()
    assert set(report.pairs) == {("wgpu", "moderngl"), ("wgpu", "wgpu-gl"), ("moderngl", "wgpu-gl")}
    # wgpu's OpenGL adapter on llvmpipe cannot render to rgba32float: it is judged on another G-buffer
    if run.gbuffer_source != "wgpu-gl":
        assert run.gbuffer_source == "wgpu" and "G-buffer" in run.gbuffer_note
        assert "wgpu-gl" in report.table() and "on wgpu G-buffer" in report.table()


def test_report_to_dict_and_files(tmp_path):
    report = cc.crosscheck(get_scene("two_sided"), backends=("wgpu", "moderngl"), size=(64, 48))
    data = json.loads(json.dumps(report.to_dict()))
    assert data["passed"] is True and data["size"] == [64, 48]
    assert data["pairs"]["wgpu vs moderngl"]["max_abs_255"] <= 2
    assert data["backends"]["moderngl"]["vs_reference"]["passed"] is True
    written = cc.write_report(report, tmp_path, json_path=tmp_path / "r.json")
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == sorted(
        [
            "two_sided-wgpu.png",
            "two_sided-moderngl.png",
            "two_sided-reference-on-wgpu.png",
            "two_sided-reference-on-moderngl.png",
            "two_sided-diff-wgpu-vs-reference-ramp1to8.png",
            "two_sided-diff-moderngl-vs-reference-ramp1to8.png",
            "two_sided-diff-wgpu-vs-moderngl-ramp1to8.png",
            "two_sided-report.html",
            "r.json",
        ]
    )
    assert json.loads(written["json"].read_text())["scene"] == "two_sided"


def test_without_flip_the_verdicts_and_figures_are_the_same_and_flip_is_not_measured():
    scene = get_scene("lights_all_kinds")
    full = cc.crosscheck(scene, backends=("wgpu", "moderngl"), size=(64, 48))
    lean = cc.crosscheck(scene, backends=("wgpu", "moderngl"), size=(64, 48), flip=False)
    assert full.passed == lean.passed and full.failures == lean.failures
    assert len(full.comparisons) == len(lean.comparisons) == 3  # the pair and each against the reference
    for with_flip, without in zip(full.comparisons, lean.comparisons, strict=True):
        assert with_flip.flip_mean is not None and without.flip_mean is None
        assert replace(with_flip, flip_mean=None) == without


def test_an_unavailable_backend_is_reported_and_the_rest_still_compared(monkeypatch):
    real = backends.make_renderer

    def no_gl(name):
        if name == "moderngl":
            raise BackendUnavailable(
                "cannot create a headless OpenGL context; apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri"
            )
        return real(name)

    monkeypatch.setattr(backends, "_RENDERERS", {})
    monkeypatch.setattr(backends, "make_renderer", no_gl)
    report = cc.crosscheck(get_scene("default"), backends=("wgpu", "moderngl"), size=(48, 48))
    assert not report.runs["moderngl"].available
    assert "apt-get install libegl1" in report.table()
    assert report.passed, "wgpu against the reference still ran and passed"
    assert report.runs["wgpu"].vs_reference is not None


def test_per_vertex_reference_needs_a_g_buffer_with_triangle_indices(monkeypatch):
    from doubles import WithoutTriangles

    # wgpu alone is judged per vertex on its own triangles (the unindexed triangles pass)
    scene = get_scene("coarse_sphere_per_vertex")
    report = cc.crosscheck(scene, backends=("wgpu",), size=(48, 48))
    assert report.passed and report.runs["wgpu"].vs_reference is not None, report.table()

    planted = {"wgpu": WithoutTriangles(backends.get_renderer("wgpu"))}
    report = cc.crosscheck(scene, backends=("wgpu",), size=(48, 48), renderers=planted)
    assert report.runs["wgpu"].vs_reference is None
    assert "triangle indices" in report.runs["wgpu"].gbuffer_note
    assert not report.passed and "nothing was compared" in report.failures[0]


def test_toon_ambiguity_is_counted_not_hidden():
    scene = get_scene("teapot_toon")
    report = cc.crosscheck(scene, backends=("wgpu", "moderngl"), size=SIZE)
    run = report.runs["moderngl"]
    assert run.ambiguous < 0.01 * run.covered.sum()
    assert report.to_dict()["backends"]["moderngl"]["ambiguous_pixels"] == run.ambiguous


def test_toon_pixels_on_a_threshold_are_left_out_of_every_comparison():
    # At 512x512 one pixel of this scene has an intensity within 1e-7 of the 0.5 threshold, and
    # the two compilers' float32 roundings put it in different bands (51/255 apart).
    from wgpu_lighting.verify.metrics import compare

    report = cc.crosscheck(get_scene("sphere_toon_per_vertex"), backends=("wgpu", "moderngl"), size=(512, 512))
    assert report.passed and report.excluded > 0, report.table()
    wgpu_run, gl_run = report.runs["wgpu"], report.runs["moderngl"]
    raw = compare(wgpu_run.image, gl_run.image, mask_a=wgpu_run.covered, mask_b=gl_run.covered)
    assert raw.above_max <= 3, raw.summary()  # measured: 1 pixel
    if raw.above_max:
        row, column = raw.worst_pixel
        assert not wgpu_run.reference_mask[row, column] and not gl_run.reference_mask[row, column]


def test_the_cli_compare_command(tmp_path, capsys):
    from wgpu_lighting.apps.cli import main

    out = tmp_path / "out"
    status = main(
        [
            "compare",
            "default",
            "--backends",
            "wgpu,moderngl",
            "--size",
            "64x48",
            "--out",
            str(out),
            "--json",
            str(tmp_path / "report.json"),
        ]
    )
    printed = capsys.readouterr().out
    assert status == 0, printed
    assert "wgpu vs moderngl" in printed and "overall: PASS" in printed
    assert (out / "default-wgpu.png").exists()
    assert json.loads((tmp_path / "report.json").read_text())["passed"] is True


def test_the_cli_compare_command_fails_on_a_difference(tmp_path, capsys, monkeypatch):
    from wgpu_lighting.apps import cli

    real = cc.crosscheck

    def failing(*args, **kwargs):
        report = real(*args, **kwargs)
        report.tolerance = Tolerance.exact()
        report.pairs = {k: replace(v, tolerance=Tolerance.exact(), max_abs=1.0) for k, v in report.pairs.items()}
        return report

    monkeypatch.setattr(cc, "crosscheck", failing)
    assert cli.main(["compare", "default", "--backends", "wgpu,moderngl", "--size", "32x32"]) == 1
    assert "FAIL" in capsys.readouterr().out
    assert cli.main(["compare", "default", "--backends", "vulkan"]) == 2
    with pytest.raises(SystemExit) as usage:
        cli.main(["compare", "default", "--size", "abc"])
    assert usage.value.code == 2


def _moved_pair(rng: np.random.Generator, shape: tuple[int, int]) -> cc.Comparand:
    """Two G-buffers that put each point a hair apart (some too far, some normals too far turned,
    some not at all) and two references that moved with them, for the moved-inputs rule."""
    position = np.stack([rng.normal(0, 1, shape), rng.normal(0, 1, shape), np.full(shape, -5.0)], -1)
    normal = rng.normal(0, 1, shape + (3,))
    moved = position * (1.0 + rng.choice([0.0, 1e-4, 5e-3, 5e-2], shape))[..., None]
    turned = normal + rng.choice([0.0, 0.05, 0.5], shape)[..., None] * rng.normal(0, 1, shape + (3,))
    reference_a = rng.random(shape + (4,))
    reference_b = np.clip(reference_a + rng.normal(0, 0.02, reference_a.shape), 0.0, 1.0)
    gbuffers = {
        name: SimpleNamespace(position=p.astype(np.float32), normal=n.astype(np.float32))
        for name, p, n in (("a", position, normal), ("b", moved, turned))
    }
    runs = [
        cc.BackendRun(name, True, image=as_uint8(reference), gbuffer_source=name, reference=reference)
        for name, reference in (("a", reference_a), ("b", reference_b))
    ]
    covered = rng.random(shape) < 0.9
    facts = {name: cc.RunFacts(covered, np.zeros(shape, dtype=bool), None, None) for name in ("a", "b")}
    pair = cc.Comparand(
        "pair",
        tuple(runs),
        tuple(runs),
        (runs[0].image, runs[1].image),
        facts,
        None,
        None,
        Tolerance(),
        moved=lambda: cc._moved_inputs(runs[0], runs[1], gbuffers, facts),
    )
    pair.left = rng.random(shape) < 0.7
    return pair


@pytest.mark.parametrize("band_rows", [1, 4, 9])
def test_moved_inputs_in_bands_of_rows_excuse_what_the_whole_image_does(monkeypatch, band_rows):
    """The moved-inputs rule takes the two G-buffers' bounds a band of rows at a time
    (MOVED_BAND_ROWS, for compare's memory): every band size excuses the whole image's pixels and
    measures the same largest angle and distance needed."""
    pair = _moved_pair(np.random.default_rng(5), (29, 13))
    monkeypatch.setattr(cc, "MOVED_BAND_ROWS", 10_000)
    whole = rules.moved_inputs(pair)
    assert whole.mask.any() and not whole.mask.all() and set(whole.needed) == {"degrees", "relative"}
    monkeypatch.setattr(cc, "MOVED_BAND_ROWS", band_rows)
    banded = rules.moved_inputs(pair)
    assert np.array_equal(banded.mask, whole.mask) and banded.needed == whole.needed


def test_a_run_judged_on_another_g_buffer_shares_its_reference():
    """The reference depends on the G-buffer alone: wgpu-gl, judged on wgpu's, is lit once with it."""
    report = cc.crosscheck(get_scene("default"), backends=("wgpu", "wgpu-gl"), size=(64, 48), attribute=False)
    wgpu, gl = report.runs["wgpu"], report.runs["wgpu-gl"]
    assert gl.gbuffer_source == "wgpu" and gl.reference is wgpu.reference and gl.vs_reference is not None
