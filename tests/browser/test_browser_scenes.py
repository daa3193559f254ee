"""Every built-in scene through the browser: `compare --backends wgpu,browser-webgpu,browser-webgl2`
in its own form and its per-vertex and per-pixel forms at 128x96, and in its own form at the
command's default size (256x256). Per-vertex forms add moderngl: its G-buffer is the only one
with triangle indices, which the per-vertex reference needs (WGSL and GLSL ES 3.00 have no
primitive index). Batched: one test per size, so a failure lists every scene at once.

Each browser backend is judged against the float64 reference on its own G-buffer (both have
one: WebGL2 renders rgba32float through EXT_color_buffer_float), and every pair across
rasterizers (SwiftShader against llvmpipe) with the strict 1/255 tolerance, leaving out only the
pixels beside a projected edge that the two sub-pixel grids gave to different surfaces
(crosscheck.snap_distance, docs/api-differences.md). 211 of the 212 forms pass; the one left
(hard_nonuniform_scale per vertex at 128x96) is in KNOWN_PAIR_FAILURES and KNOWN_REFERENCE_FAILURES
with its measured cause, and every known failure is checked to still fail, so the lists cannot go
stale."""

from __future__ import annotations

import pytest

from wgpu_lighting.scene.library import get_scene, scene_names
from wgpu_lighting.verify import crosscheck as cc

BROWSERS = ("browser-webgpu", "browser-webgl2")
FORMS = ("own", "per_vertex", "per_pixel")

_BORROWED = (
    "per vertex on two sliver triangles (0.046 and 0.136 px wide on screen, 200-270 px long): SwiftShader's "
    "1/16-pixel snapping moves a vertex by up to 0.044 px, as much as the sliver's width, so its interpolation "
    "weights inside the same triangle differ from the float64 ones (13/255 at 7 pixels); neither the triangle "
    "borrowed from moderngl nor any neighbour across an edge explains them, and no browser G-buffer names its "
    "triangle"
)
KNOWN_PAIR_FAILURES = {
    ((128, 96), "hard_nonuniform_scale", "per_vertex"): _BORROWED + " (pairs: 12.85/255, 5 pixels, 0.12% > 0.1%)",
}
"""(size, scene, form) -> why its cross-rasterizer pairs fail, measured (docs/api-differences.md)."""
KNOWN_REFERENCE_FAILURES = {
    ((128, 96), "hard_nonuniform_scale", "per_vertex"): _BORROWED,
}
"""(size, scene, form) -> why a browser backend fails against the reference there."""


def form_of(name: str, form: str):
    scene = get_scene(name)
    return scene if form == "own" else scene.with_lighting(frequency=form)


def judged(size: tuple[int, int], forms: tuple[str, ...]) -> list[str]:
    problems = []
    for name in scene_names():
        for form in forms:
            scene = form_of(name, form)
            per_vertex = scene.lighting.frequency == "per_vertex"
            backends = ("wgpu", "moderngl", *BROWSERS) if per_vertex else ("wgpu", *BROWSERS)
            report = cc.crosscheck(scene, backends=backends, size=size)
            where = f"{name} ({form}) at {size[0]}x{size[1]}"
            key = (size, name, form)
            against_reference = [f for f in report.failures if "vs reference" in f]
            unavailable = [b for b in BROWSERS if not report.runs[b].available or report.runs[b].error]
            if unavailable or (against_reference and key not in KNOWN_REFERENCE_FAILURES):
                problems.append(f"{where}: against the reference:\n{report.table()}")
            if key in KNOWN_REFERENCE_FAILURES and not against_reference:
                problems.append(f"{where} passes the reference now: take it out of KNOWN_REFERENCE_FAILURES")
            pairs = [f for f in report.failures if "vs reference" not in f]
            if key in KNOWN_PAIR_FAILURES and not pairs:
                problems.append(f"{where} passes now: take it out of KNOWN_PAIR_FAILURES")
            if key not in KNOWN_PAIR_FAILURES and pairs:
                problems.append(f"{where}: {pairs}")
    return problems


def test_every_built_in_scene_through_the_browser_at_128x96():
    problems = judged((128, 96), FORMS)
    assert not problems, "\n".join(problems)


def test_every_built_in_scene_through_the_browser_at_the_default_size():
    problems = judged((256, 256), ("own",))
    assert not problems, "\n".join(problems)


def test_without_the_sub_pixel_grids_the_faceted_teapot_fails_on_its_silhouette(monkeypatch):
    """The snap rule is what makes faceted_teapot pass: its 7 one-sided pixels (0.44% > 0.2%) all
    lie within 0.0104 px of a projected edge (0.047 allowed: SwiftShader's 1/16 grid and Mesa's
    1/256), and without the rule they fail the coverage bound as before."""
    scene = form_of("faceted_teapot", "own")
    report = cc.crosscheck(scene, backends=("wgpu", "browser-webgpu"), size=(128, 96))
    assert report.passed and report.snapped[("wgpu", "browser-webgpu")] > 0, report.table()
    monkeypatch.setattr(cc, "SUBPIXEL_BITS", {})
    report = cc.crosscheck(scene, backends=("wgpu", "browser-webgpu"), size=(128, 96))
    assert any("covered by the first image only" in f for f in report.failures), report.table()


@pytest.mark.parametrize("name", ["default", "light_spot", "lights_all_kinds"])
def test_compare_on_the_command_line_passes(name, capsys):
    from wgpu_lighting.apps import cli

    status = cli.main(["compare", name, "--backends", "wgpu,browser-webgpu,browser-webgl2", "--size", "128x96"])
    out = capsys.readouterr().out
    assert status == 0, out
    assert "browser-webgpu vs reference" in out and "browser-webgl2 vs reference" in out
