"""The browser backends draw what the others draw: a frame plan with every output, images top row
first, the G-buffer, the float output, every bad input named, the capabilities and versions the
judge asks for, and a missing Chromium or Playwright reported with what to install."""

from __future__ import annotations

import numpy as np
import pytest

from wgpu_lighting.apps import cli
from wgpu_lighting.backends.browser import session as browser_session
from wgpu_lighting.backends.browser.renderer import SWIFTSHADER_SUBPIXEL_BITS, WebGPURenderer, page_layout
from wgpu_lighting.backends.contract import Backend
from wgpu_lighting.errors import BackendUnavailable, RenderError
from wgpu_lighting.frame import SAMPLE_COUNTS, Frame, plan_frame
from wgpu_lighting.scene.library import get_scene, scene_names
from wgpu_lighting.shading import layout
from wgpu_lighting.verify import metrics

pytestmark = pytest.mark.browser

SIZE = (128, 96)


def test_both_apis_run_on_swiftshader(webgpu, webgl2):
    assert "swiftshader" in webgpu.description.lower()
    assert "SwiftShader" in webgl2.description and "WebGL 2.0" in webgl2.description
    assert (webgpu.depth_range, webgl2.depth_range) == ("zero_to_one", "negative_one_to_one")


def test_the_page_is_given_the_layout_as_data():
    given = page_layout()
    assert [
        (b["group"], b["binding"], b["struct"], b["name"], b["dynamicOffset"], b["size"]) for b in given["bindings"]
    ] == [(b.group, b.binding, b.struct.name, b.name, b.dynamic_offset, b.struct.size) for b in layout.BINDINGS]
    assert [b["stride"] for b in given["bindings"] if b["dynamicOffset"]] == [layout.OBJECT_STRIDE]
    assert [b["block"] for b in given["bindings"]] == [f"{b.struct.name}Block" for b in layout.BINDINGS]
    assert given["sampleCounts"] == list(SAMPLE_COUNTS)


@pytest.mark.parametrize("api", ["webgpu", "webgl2"])
def test_a_layout_the_page_cannot_read_is_named(api):
    broken = page_layout()
    broken["bindings"][1]["size"] = 100
    with pytest.raises(RenderError, match=r"layout.bindings\[1\].size 100 is not a positive multiple of 16"):
        browser_session.browser_session().call("create", api, broken)


@pytest.mark.parametrize("backend", ["webgpu", "webgl2"])
def test_one_plan_gives_every_output_and_the_page_time(backend, request):
    browser = request.getfixturevalue(backend)
    scene = get_scene("multi_object")
    plan = plan_frame(scene, SIZE, outputs=("colour", "float", "gbuffer"))
    frame = browser.render(plan)
    assert isinstance(frame, Frame) and frame.plan is plan and browser.last_timing is frame.timing
    assert np.array_equal(frame.image, browser.render(scene, SIZE))
    assert np.abs(np.clip(frame.float_image, 0, 1) * 255 - frame.image).max() <= 0.51
    covered = metrics.coverage_from_background(frame.image, scene.background)
    assert (frame.gbuffer.covered != covered).mean() < 0.005
    assert set(range(len(scene.objects))) <= set(np.unique(frame.gbuffer.object_index))
    assert (frame.gbuffer.triangle[frame.gbuffer.covered] >= 0).all()
    assert 0 < frame.timing.page_ms <= frame.timing.wall_ms and frame.timing.gpu_ms is None


def test_the_capabilities_and_the_versions(webgpu, webgl2):
    for browser, language in ((webgpu, "wgsl"), (webgl2, "glsl")):
        assert isinstance(browser, Backend)
        capabilities = browser.capabilities
        assert capabilities.outputs == {"colour", "float", "gbuffer"} and capabilities.judged_gbuffer
        assert capabilities.triangles and capabilities.sample_counts == (1, 4)
        assert capabilities.multisampled_formats == {"rgba8unorm"} and capabilities.float_formats == ("rgba32float",)
        assert capabilities.subpixel_bits == SWIFTSHADER_SUBPIXEL_BITS == 4
        assert capabilities.shader_language == language and capabilities.max_size >= 2048
        info = browser.info()
        assert info.name == browser.name and info.adapter in browser.description
        assert info.driver == f"Chromium {info.versions['chromium']}" and info.versions["playwright"][0].isdigit()


@pytest.mark.parametrize("backend", ["webgpu", "webgl2"])
def test_image_rows_come_top_row_first(backend, request, renderer):
    # light_spot: the floor fills the bottom, the sky the top; a flipped image misses every pixel
    scene = get_scene("light_spot")
    browser = request.getfixturevalue(backend)
    ours = metrics.coverage_from_background(browser.render(scene, SIZE), scene.background)
    native = renderer.render_gbuffer(scene, SIZE).covered
    assert (ours != native).mean() < 0.005
    assert (browser.render_gbuffer(scene, SIZE).covered != native).mean() < 0.005


@pytest.mark.parametrize("backend", ["webgpu", "webgl2"])
def test_float_output_is_unclamped_and_matches_the_rgba8_image(backend, request):
    browser = request.getfixturevalue(backend)
    scene = get_scene("default")
    unorm, floats = browser.render(scene, SIZE), browser.render_float(scene, SIZE)
    assert floats.dtype == np.float32 and np.isfinite(floats).all()
    assert np.abs(np.clip(floats, 0, 1) * 255 - unorm).max() <= 0.51


def test_the_two_apis_agree_exactly_on_one_rasterizer(webgpu, webgl2):
    # Both are SwiftShader underneath: the same pixels, and per-pixel lighting to the last level
    scene = get_scene("lights_all_kinds")
    assert np.abs(webgpu.render(scene, SIZE).astype(int) - webgl2.render(scene, SIZE)).max() <= 1


@pytest.mark.parametrize("backend", ["webgpu", "webgl2"])
def test_bad_input_is_named(backend, request):
    browser = request.getfixturevalue(backend)
    with pytest.raises(RenderError, match="msaa 8 is not supported; use 1 or 4"):
        browser.render(get_scene("default"), SIZE, msaa=8)
    with pytest.raises(RenderError, match="rgba32float cannot be multisampled"):
        browser.render_float(get_scene("default"), SIZE, msaa=4)
    with pytest.raises(RenderError, match="not one of"):
        browser.render_float(get_scene("default"), SIZE, format="rgba16float")
    with pytest.raises(RenderError):
        browser.render(get_scene("default"), (0, 10))
    with pytest.raises(RenderError, match="not a Scene"):
        browser.render("default", SIZE)


@pytest.mark.parametrize("backend", ["webgpu", "webgl2"])
def test_a_frame_past_one_reply_comes_back_in_slices_as_it_would_whole(backend, request, monkeypatch):
    """A plan whose images outgrow REPLY_BYTES is held by the page and taken a slice at a time:
    the same bytes, uneven last slices included, and the page lets go of them after."""
    from wgpu_lighting.backends.browser import renderer as browser_renderer

    browser = request.getfixturevalue(backend)
    plan = plan_frame(get_scene("multi_object"), SIZE, outputs=("colour", "float", "gbuffer"))
    whole = browser.render(plan)
    calls = []
    real_call = browser.session.call
    monkeypatch.setattr(browser.session, "call", lambda name, *args: calls.append(name) or real_call(name, *args))
    # 128x96: 49,152 bytes of colour (5 slices), then four float images of 196,608 (20 each)
    monkeypatch.setattr(browser_renderer, "REPLY_BYTES", 10_000)
    sliced = browser.render(plan)
    assert calls.count("frame") == 1 and calls.count("read") == 5 + 4 * 20 and calls[-1] == "release", calls
    assert np.array_equal(sliced.image, whole.image) and np.array_equal(sliced.float_image, whole.float_image)
    for field in ("position", "normal", "object_index", "triangle", "covered"):
        assert np.array_equal(getattr(sliced.gbuffer, field), getattr(whole.gbuffer, field), equal_nan=True), field
    with pytest.raises(RenderError, match="holds no image 0"):
        browser.session.call("read", browser._id, 0, 0, 10)


COMPILED_VARIANTS = 16
"""The variants each page renderer keeps compiled (webgpu.js and webgl2.js)."""


@pytest.mark.parametrize("backend", ["webgpu", "webgl2"])
def test_a_variant_set_again_draws_as_it_did_from_the_cache_and_after_it_was_forgotten(backend, request):
    """The page keeps the last 16 variants compiled: one drawn again while kept (reused) and
    after 17 others (compiled anew) gives the image it gave first, and so does each of the others."""
    browser = request.getfixturevalue(backend)
    size = (32, 24)
    scenes, keys = [], set()
    for name in scene_names():  # one scene a colour variant, more than the page keeps
        scene = get_scene(name)
        key = plan_frame(scene, size).keys["colour"]
        if key not in keys:
            keys.add(key)
            scenes.append(scene)
    assert len(scenes) > COMPILED_VARIANTS + 1
    chosen = scenes[: COMPILED_VARIANTS + 2]
    first = [browser.render(scene, size) for scene in chosen]
    assert np.array_equal(browser.render(chosen[-2], size), first[-2])  # still kept: reused
    assert np.array_equal(browser.render(chosen[0], size), first[0])  # forgotten: compiled again
    assert np.array_equal(browser.render(chosen[-1], size), first[-1])


def test_a_broken_shader_is_a_render_error_naming_the_compiler():
    broken = WebGPURenderer(overrides={"math": "fn safe_pow(base: f32) -> f32 { return base }"})
    try:
        with pytest.raises(RenderError, match="Tint rejects the WGSL"):
            broken.render(get_scene("default"), SIZE)
    finally:
        broken.close()


def test_a_missing_chromium_says_what_to_install(monkeypatch, tmp_path):
    monkeypatch.setenv(browser_session.CHROMIUM_ENV, str(tmp_path / "no-such-chromium"))
    with pytest.raises(BackendUnavailable, match="not an executable"):
        browser_session.chromium_path()
    monkeypatch.delenv(browser_session.CHROMIUM_ENV)
    monkeypatch.setattr(browser_session.shutil, "which", lambda name: None)
    with pytest.raises(BackendUnavailable, match="apt-get install chromium"):
        browser_session.chromium_path()


def test_render_through_the_cli(tmp_path):
    out = tmp_path / "webgpu.png"
    assert cli.main(["render", "default", "-o", str(out), "--size", "64x48", "--backend", "browser-webgpu"]) == 0
    assert out.stat().st_size > 0


def test_the_shader_command_shows_the_glsl_es(capsys):
    from wgpu_lighting.shaders.glsl_es import glsl_es
    from wgpu_lighting.shaders.glsl_stage import stage_source
    from wgpu_lighting.shaders.variants import ShaderKey

    assert cli.main(["shader", "light_spot", "--glsl-es"]) == 0
    printed = capsys.readouterr().out
    key = ShaderKey.for_scene(get_scene("light_spot"))
    for stage in ("vertex", "fragment"):
        assert glsl_es(stage_source(key, stage)) in printed
    assert "#version 300 es" in printed and "#version 330" not in printed


def test_the_cli_exits_2_with_what_to_install_when_chromium_is_missing(tmp_path):
    import os
    import subprocess
    import sys

    environment = {**os.environ, browser_session.CHROMIUM_ENV: str(tmp_path / "no-such-chromium")}
    command = [sys.executable, "-m", "wgpu_lighting", "render", "default", "-o", str(tmp_path / "x.png")]
    done = subprocess.run(
        command + ["--backend", "browser-webgl2"], env=environment, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 2, done.stderr
    assert "no-such-chromium is not an executable file" in done.stderr and "Traceback" not in done.stderr


@pytest.mark.parametrize("backend", ["webgpu", "webgl2"])
def test_the_g_buffer_names_the_triangle_each_pixel_shows(backend, request):
    """The triangles pass (the mesh drawn unindexed, the vertex index naming the triangle): on a
    faceted mesh each triangle's vertex normals are its face's, so the G-buffer's normal at a
    pixel must be the normal of the triangle named there; an index off by one names a
    neighbour, whose face turns by 22.5 degrees or more. And it is the triangle Mesa shows there,
    away from its edges."""
    from wgpu_lighting.backends import get_renderer
    from wgpu_lighting.scene.meshes import resolve_mesh
    from wgpu_lighting.shading.transforms import object_matrices

    scene = get_scene("faceted_teapot")
    gbuffer = request.getfixturevalue(backend).render_gbuffer(scene, (128, 96))
    covered = gbuffer.covered
    assert (gbuffer.triangle[covered] >= 0).all() and (gbuffer.triangle[~covered] == -1).all()
    obj = scene.objects[0]
    mesh = resolve_mesh(obj, None)
    _, normal_matrix, _ = object_matrices(scene, obj)
    named = mesh.normals[mesh.indices[gbuffer.triangle[covered], 0]] @ normal_matrix.T
    named /= np.linalg.norm(named, axis=-1, keepdims=True)
    cos = (named * gbuffer.normal[covered]).sum(axis=-1)
    assert (cos > np.cos(np.radians(1.0))).mean() > 0.995, np.degrees(np.arccos(np.clip(cos.min(), -1, 1)))
    mesa = get_renderer("moderngl").render_gbuffer(scene, (128, 96))
    assert (gbuffer.triangle == mesa.triangle)[covered & mesa.covered].mean() > 0.97


@pytest.mark.slow
def test_msaa_4_resolves_the_edges_only_and_compare_msaa_passes():
    """4x MSAA in both browser APIs (WebGPU's resolveTarget, WebGL2's multisampled renderbuffer
    and blitFramebuffer): the image changes on edge pixels only, and `compare --msaa 4` with the
    browsers passes, each judged on its own G-buffer away from the edges."""
    from wgpu_lighting.verify import crosscheck as cc

    backends = ("wgpu", "moderngl", "browser-webgpu", "browser-webgl2")
    scene = get_scene("multi_object")
    report = cc.crosscheck(scene, backends=backends, size=(128, 128), msaa=4)
    assert report.passed, report.table()
    single = cc.crosscheck(scene, backends=backends[2:], size=(128, 128))
    for name in backends[2:]:
        differs = np.any(report.runs[name].image != single.runs[name].image, axis=-1)
        assert differs.sum() > 500 and not (differs & ~report.edges).any(), name
        assert report.runs[name].vs_reference is not None and report.edge_pairs[("wgpu", name)].compared > 0
