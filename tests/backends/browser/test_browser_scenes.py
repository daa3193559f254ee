"""Every built-in scene through the browser: `compare --backends wgpu,browser-webgpu,browser-webgl2`
in its per-vertex and per-pixel forms (its own form is one of the two), at 128x96 and at the
command's default size (256x256). Per-vertex forms add moderngl, whose G-buffer's triangle index
(gl_PrimitiveID) the wgpu per-vertex reference borrows (WGSL has no primitive index); the browsers
draw their own (ShaderKey.triangles(): the mesh unindexed, the vertex index naming the triangle).
One test per scene and form, its two sizes together (the page then draws each variant a second
time from its compiled pipelines): a failure names every failing size, and pytest-xdist's workers
share the sweep.

Each browser backend is judged against the float64 reference on its own G-buffer (both have
one: WebGL2 renders rgba32float through EXT_color_buffer_float), per vertex on its own triangles
with the weights its position and normal give (gbuffer_reference.interpolation_weights), and every pair
across rasterizers (SwiftShader against llvmpipe) with the strict 1/255 tolerance, leaving out
only the pixels beside a projected edge that the two sub-pixel grids gave to different surfaces
(crosscheck.snap_distance, docs/api-differences.md). The verdicts are what the sweep reads, so the
mean FLIP error (a sixth of a judge's time, bounded by no tolerance here) is not measured. All
216 forms pass."""

from __future__ import annotations

import pytest

from wgpu_lighting.scene.library import get_scene, scene_names
from wgpu_lighting.verify import crosscheck as cc

pytestmark = pytest.mark.browser

BROWSERS = ("browser-webgpu", "browser-webgl2")
FORMS = ("per_vertex", "per_pixel")
SIZES = ((128, 96), (256, 256))


def form_of(name: str, form: str):
    return get_scene(name).with_lighting(frequency=form)


def test_each_scenes_own_form_is_one_the_sweep_judges():
    """The sweep judges two forms a scene: its own must be one of them, or it would go unjudged."""
    for name in scene_names():
        assert get_scene(name) in (form_of(name, form) for form in FORMS), name


def judged(name: str, form: str, sizes: tuple[tuple[int, int], ...] = SIZES) -> list[str]:
    problems = []
    scene = form_of(name, form)
    per_vertex = scene.lighting.frequency == "per_vertex"
    backends = ("wgpu", "moderngl", *BROWSERS) if per_vertex else ("wgpu", *BROWSERS)
    for size in sizes:
        report = cc.crosscheck(scene, backends=backends, size=size, flip=False)
        unavailable = [b for b in BROWSERS if not report.runs[b].available or report.runs[b].error]
        if unavailable or not report.passed:
            problems.append(f"{name} ({form}) at {size[0]}x{size[1]}: {report.failures}\n{report.table()}")
        for browser in BROWSERS:  # judged on its own pixels, not on another backend's G-buffer
            if report.runs[browser].gbuffer_source != browser or report.runs[browser].vs_reference is None:
                problems.append(f"{name} ({form}): {browser} was not judged on its own G-buffer")
    return problems


@pytest.mark.slow
@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("name", scene_names())
def test_every_built_in_scene_through_the_browser(name, form):
    problems = judged(name, form)
    assert not problems, "\n".join(problems)


def test_without_the_sub_pixel_grids_the_faceted_teapot_fails_on_its_silhouette():
    """The snap rule is what makes faceted_teapot pass: its 7 one-sided pixels (0.44% > 0.2%) all
    lie within 0.0104 px of a projected edge (0.047 allowed: SwiftShader's 1/16 grid and Mesa's
    1/256), and without the rule they fail the coverage bound as before."""
    scene = get_scene("faceted_teapot")
    report = cc.crosscheck(scene, backends=("wgpu", "browser-webgpu"), size=(128, 96))
    assert report.passed and report.snapped[("wgpu", "browser-webgpu")] > 0, report.table()
    from doubles import WrappedBackend

    from wgpu_lighting.backends import get_renderer

    on_mesa_grid = WrappedBackend(get_renderer("browser-webgpu"), subpixel_bits=8)  # as if it snapped as Mesa does
    report = cc.crosscheck(
        scene, backends=("wgpu", "browser-webgpu"), size=(128, 96), renderers={"browser-webgpu": on_mesa_grid}
    )
    assert any("covered by the first image only" in f for f in report.failures), report.table()


@pytest.mark.parametrize("name", ["default", "light_spot", "lights_all_kinds", "color_material"])
def test_compare_on_the_command_line_passes(name, capsys):
    from wgpu_lighting.apps import cli

    status = cli.main(["compare", name, "--backends", "wgpu,browser-webgpu,browser-webgl2", "--size", "128x96"])
    out = capsys.readouterr().out
    assert status == 0, out
    assert "browser-webgpu vs reference" in out and "browser-webgl2 vs reference" in out
