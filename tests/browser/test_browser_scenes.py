"""Every built-in scene through the browser: `compare --backends wgpu,browser-webgpu,browser-webgl2`
in its own form and its per-vertex and per-pixel forms at 128x96, and in its own form at the
command's default size (256x256). Per-vertex forms add moderngl: its G-buffer is the only one
with triangle indices, which the per-vertex reference needs (WGSL and GLSL ES 3.00 have no
primitive index). Batched: one test per size, so a failure lists every scene at once.

Each browser backend is judged against the float64 reference on its own G-buffer (both have
one: WebGL2 renders rgba32float through EXT_color_buffer_float) and passes on every form but the
one of KNOWN_REFERENCE_FAILURES. The pairs across rasterizers (SwiftShader against llvmpipe) fail
the strict 1/255 tolerance on the 13 forms of KNOWN_PAIR_FAILURES (of 212), each for a cause
measured and written in docs/api-differences.md (hard_nonuniform_scale: WebGPU against WebGL2
too, their depth ranges resolving a depth fight apart). Every known failure is checked to still
fail, so the lists cannot go stale."""

from __future__ import annotations

import pytest

from wgpu_lighting.scene.library import get_scene, scene_names
from wgpu_lighting.verify import crosscheck as cc

BROWSERS = ("browser-webgpu", "browser-webgl2")
FORMS = ("own", "per_vertex", "per_pixel")

_TEAPOT = "teapot: pixels on thin features where the two rasterizers show triangles of different normals"
_TOON = "toon: a band flips where SwiftShader's interpolated normal strays from llvmpipe's"
_FIGHT = "flattened object: a depth fight resolved apart (WebGPU's [0, 1] and WebGL2's [-1, 1] depth apart too)"
KNOWN_PAIR_FAILURES = {
    ((128, 96), "teapot_toon", "per_pixel"): _TOON,
    ((128, 96), "toon_bands_teapot", "per_pixel"): _TOON,
    ((128, 96), "multi_object", "own"): "one pixel whose normals are 8.9 degrees apart: 13/255",
    ((128, 96), "multi_object", "per_pixel"): "one pixel whose normals are 8.9 degrees apart: 13/255",
    ((128, 96), "components", "own"): _TEAPOT,
    ((128, 96), "components", "per_pixel"): _TEAPOT,
    ((256, 256), "components", "own"): _TEAPOT,
    ((128, 96), "faceted_teapot", "own"): "silhouette coverage: 7 one-sided pixels, 0.44% > 0.2%",
    ((128, 96), "faceted_teapot", "per_vertex"): "silhouette coverage: 4 one-sided pixels, 0.25% > 0.2%",
    ((128, 96), "faceted_teapot", "per_pixel"): "silhouette coverage: 7 one-sided pixels, 0.44% > 0.2%",
    ((128, 96), "hard_nonuniform_scale", "own"): _FIGHT,
    ((128, 96), "hard_nonuniform_scale", "per_pixel"): _FIGHT,
    ((256, 256), "hard_nonuniform_scale", "own"): _FIGHT,
}
"""(size, scene, form) -> why its cross-rasterizer pairs fail, measured (docs/api-differences.md)."""
KNOWN_REFERENCE_FAILURES = {
    ((128, 96), "hard_nonuniform_scale", "per_vertex"): "the depth fight again: where the browser shows the other "
    "coplanar half, moderngl's borrowed triangle is in the same plane and passes the inside test (18/255, 5 pixels)",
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


@pytest.mark.parametrize("name", ["default", "light_spot", "lights_all_kinds"])
def test_compare_on_the_command_line_passes(name, capsys):
    from wgpu_lighting.apps import cli

    status = cli.main(["compare", name, "--backends", "wgpu,browser-webgpu,browser-webgl2", "--size", "128x96"])
    out = capsys.readouterr().out
    assert status == 0, out
    assert "browser-webgpu vs reference" in out and "browser-webgl2 vs reference" in out
