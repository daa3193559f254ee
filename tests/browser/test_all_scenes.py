"""Every built-in scene through the browser: `compare --backends wgpu,browser-webgpu,browser-webgl2`
in its own form and its per-vertex and per-pixel forms at 128x96, and in its own form at the
command's default size (256x256). Per-vertex forms add moderngl: its G-buffer is the only one
with triangle indices, which the per-vertex reference needs (WGSL and GLSL ES 3.00 have no
primitive index). Batched: one test per size, so a failure lists every scene at once.

Each browser backend is judged against the float64 reference on its own G-buffer (both have
one: WebGL2 renders rgba32float through EXT_color_buffer_float) and must pass everywhere. The
pairs across rasterizers (SwiftShader against llvmpipe) fail the strict 1/255 tolerance on the
scenes of KNOWN_PAIR_FAILURES, each for a cause measured and written in docs/api-differences.md;
there only pairs may fail (hard_nonuniform_scale: WebGPU against WebGL2 too, their depth ranges
resolving a depth fight apart), and the test fails when one of them starts passing."""

from __future__ import annotations

import pytest

from wgpu_lighting.scene.library import get_scene, scene_names
from wgpu_lighting.verify import crosscheck as cc

BROWSERS = ("browser-webgpu", "browser-webgl2")
FORMS = ("own", "per_vertex", "per_pixel")

_TEAPOT_EDGES = "teapot: pixels on thin features where SwiftShader and llvmpipe show triangles of different normals"
_TOON = "toon band flips where SwiftShader's interpolated normal strays over 8 degrees from llvmpipe's"
KNOWN_PAIR_FAILURES = {
    ((128, 96), "teapot_toon"): ("own", "per_vertex", "per_pixel"),
    ((128, 96), "toon_bands_teapot"): ("per_pixel",),
    ((128, 96), "components"): ("own", "per_pixel"),
    ((128, 96), "multi_object"): ("own", "per_pixel"),
    ((128, 96), "faceted_teapot"): ("own", "per_vertex", "per_pixel"),
    ((128, 96), "hard_nonuniform_scale"): ("own", "per_vertex", "per_pixel"),
}
"""(size, scene) -> forms whose cross-rasterizer pairs fail; causes: teapot edges (components,
faceted_teapot's silhouette coverage 0.44% > 0.2%), toon flips (teapot_toon, toon_bands_teapot),
a normal 8.9 degrees apart at one pixel (multi_object), a depth fight in a flattened object
(hard_nonuniform_scale). Filled from the measured runs; see the module docstring."""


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
            for browser in BROWSERS:
                run = report.runs[browser]
                if not run.available or run.error or run.vs_reference is None or not run.vs_reference.passed:
                    problems.append(f"{where}: {browser} against the reference:\n{report.table()}")
            known = form in KNOWN_PAIR_FAILURES.get((size, name), ())
            pairs = [f for f in report.failures if "vs reference" not in f]
            if known and not pairs:
                problems.append(f"{where} passes now: take it out of KNOWN_PAIR_FAILURES")
            if not known and pairs:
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
