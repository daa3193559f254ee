"""The live lecture page (issue 16) in headless Chromium, opened from disk: both canvases against
the Python Renderer, setParam changing the image as the reference says, a drag moving the light,
every preset drawn without console errors, the code following the variant, the page at 1024x768,
the exported TOML through ``wgpu-lighting render``, and the page's uniform packer against
layout.pack_* byte for byte (within float32 rounding).

CI has Chromium and Playwright (ci/setup.sh): a missing one FAILS here, never skips."""

from __future__ import annotations

import base64
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from wgpu_lighting.apps.gallery.figures import figure
from wgpu_lighting.apps.live import bundle
from wgpu_lighting.apps.live.page import write_live_page
from wgpu_lighting.backends.browser.renderer import SWIFTSHADER_SUBPIXEL_BITS, gbuffer_from_bytes
from wgpu_lighting.backends.contract import Capabilities, PlanRenderer
from wgpu_lighting.frame import Frame, Timing
from wgpu_lighting.scene.files import loads_scene
from wgpu_lighting.scene.library import get_scene
from wgpu_lighting.shading import layout
from wgpu_lighting.verify.crosscheck import crosscheck

pytestmark = [pytest.mark.xdist_group("live_page"), pytest.mark.browser]

SIZE = (128, 128)
APIS = ("webgpu", "webgl2")
BASE64 = """(bytes) => { let text = "";
    for (let i = 0; i < bytes.length; i += 8192) text += String.fromCharCode(...bytes.subarray(i, i + 8192));
    return btoa(text); }"""


@pytest.fixture(scope="module")
def page_file(tmp_path_factory) -> Path:
    return write_live_page(tmp_path_factory.mktemp("live") / "page")


@pytest.fixture(scope="module")
def browser(chromium):
    return chromium  # the worker's one Chromium (tests/conftest.py)


class LivePage:
    """One open page, with its console errors collected; ``before`` runs in the page first."""

    def __init__(self, browser, page_file: Path, viewport=(1024, 768), before: str | None = None):
        self.page = browser.new_page(viewport={"width": viewport[0], "height": viewport[1]})
        if before:
            self.page.add_init_script(before)
        self.errors: list[str] = []
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.goto(page_file.as_uri())
        self.page.evaluate("window.wgpuLighting.ready")
        self.page.evaluate(f"() => {{ window.base64Of = {BASE64}; }}")  # the test's own helper: bytes out of the page

    def js(self, expression: str, argument=None):
        return self.page.evaluate(expression, argument)

    def show(self, preset: str, size=SIZE) -> None:
        self.js(
            "async ([p, w, h]) => { await wgpuLighting.showPreset(p); await wgpuLighting.setSize(w, h); }",
            [preset, *size],
        )

    def set(self, path: str, value) -> None:
        self.js("([path, value]) => wgpuLighting.setParam(path, value)", [path, value])

    def pixels(self, api: str) -> np.ndarray:
        encoded = self.js(
            """async (api) => {
                const bytes = await wgpuLighting.readPixels(api);
                return [window.base64Of(bytes), wgpuLighting.size];
            }""",
            api,
        )
        width, height = encoded[1]
        return np.frombuffer(base64.b64decode(encoded[0]), np.uint8).reshape(height, width, 4)

    def code(self, which: str = "wgsl") -> str:
        return self.js(f"document.getElementById('code-{which}').textContent")

    def close(self) -> None:
        self.page.close()


@pytest.fixture
def live(browser, page_file):
    opened = LivePage(browser, page_file)
    yield opened
    opened.close()


def panel_scene(preset: str):
    figure_id, slug = preset.split("/")
    return next(p for p in figure(figure_id).panels if p.slug == slug).build(figure_id)


# --- the page against the Python Renderer -----------------------------------------------------


class PageRenderer(PlanRenderer):
    """One of the page's canvases as a backend the cross-check takes: the plan's scene is handed
    to the page as its state (setState), so the page packs its own bytes; the image is what the
    canvas shows (readPixels), and the G-buffer and triangles are the page's own (readGBuffer,
    readTriangles), so the page is judged as every backend is, on SwiftShader's grid."""

    def __init__(self, live: LivePage, api: str):
        self.live, self.api = live, api
        self.name = f"page-{api}"
        self.description = f"the live page's {api} canvas"
        self.capabilities = Capabilities(
            outputs=frozenset({"colour", "gbuffer"}),
            gbuffer_formats=("rgba32float",),
            triangles=True,
            subpixel_bits=SWIFTSHADER_SUBPIXEL_BITS,
        )

    def _show(self, scene, size) -> None:
        state = bundle.scene_state(scene, bundle.MeshStore())
        self.live.js(
            "async ([s, w, h]) => { await wgpuLighting.setSize(w, h); await wgpuLighting.setState(s); }", [state, *size]
        )

    def draw_plan(self, plan) -> Frame:
        self._show(plan.scene, plan.size)
        image = self.live.pixels(self.api) if plan.wants("colour") else None
        gbuffer = None
        if plan.wants("gbuffer"):
            encoded = self.live.js(
                """async (api) => {
                    const g = await wgpuLighting.readGBuffer(api);
                    const t = await wgpuLighting.readTriangles(api);
                    const bytes = (floats) => window.base64Of(new Uint8Array(floats.buffer));
                    return [bytes(g.positionObject), bytes(g.normalFacing), bytes(t)];
                }""",
                self.api,
            )
            gbuffer = gbuffer_from_bytes(plan.size, *(base64.b64decode(e) for e in encoded))
        return Frame(plan, Timing(0.0), image=image, gbuffer=gbuffer)


def crosscheck_page(live: LivePage, scene, size=SIZE):
    """The cross-check, as ``compare`` runs it, of the Python Renderer (wgpu on lavapipe) and
    OpenGL against both canvases, each also against the float64 reference on its own G-buffer."""
    pages = {"page-webgpu": PageRenderer(live, "webgpu"), "page-webgl2": PageRenderer(live, "webgl2")}
    return crosscheck(scene, ("wgpu", "moderngl", *pages), size, renderers=pages)


def assert_crosschecked(live: LivePage, scene) -> None:
    report = crosscheck_page(live, scene)
    assert report.passed, report.table() + "\n" + "\n".join(report.failures)


MATCHED_PRESETS = (
    "components/all",
    "light_kinds/spot",
    "attenuation/k-2",
    "shininess/shininess-32",
    "per_vertex_vs_per_pixel_coarse/point-per-vertex",
    "two_sided/two-sided",
    "toon/per-pixel",
    "normal_matrix/model-matrix",
)


@pytest.mark.slow
@pytest.mark.parametrize("preset", MATCHED_PRESETS)
def test_both_canvases_match_the_python_renderer(live, preset):
    assert_crosschecked(live, panel_scene(preset))
    assert live.errors == []


def _state_scene(live) -> object:
    return loads_scene(live.js("wgpuLighting.exportToml()"))


def _lit(image: np.ndarray, level: int = 40) -> int:
    return int((image[..., :3].max(axis=2) > level).sum())


def test_a_smaller_spot_cutoff_shrinks_the_lit_area_as_the_reference_does(live):
    live.show("spot_cutoff/cutoff-30")
    before = {api: live.pixels(api) for api in APIS}
    live.set("lights[0].spot_cutoff", 15)
    assert live.js("wgpuLighting.state.lights[0].spot_cutoff") == 15
    for api in APIS:
        assert _lit(live.pixels(api)) < 0.6 * _lit(before[api])
    scene = _state_scene(live)
    assert scene.lights[0].spot_cutoff == 15
    assert_crosschecked(live, scene)


def test_frequency_changes_the_image_and_the_code(live):
    live.show("per_vertex_vs_per_pixel_coarse/point-per-vertex")
    wgsl, glsl = live.code("wgsl"), live.code("glsl-fragment")
    assert "fn vs_per_vertex" in wgsl and "fn fs_per_pixel" not in wgsl
    before = live.pixels("webgpu")
    live.set("lighting.frequency", "per_pixel")
    after_wgsl = live.code("wgsl")
    assert after_wgsl != wgsl and live.code("glsl-fragment") != glsl
    assert "fn fs_per_pixel" in after_wgsl and "fn vs_per_vertex" not in after_wgsl
    assert "per_pixel" in live.js("document.getElementById('variant-label').textContent")
    after = live.pixels("webgpu")
    assert np.abs(after.astype(int) - before.astype(int)).max() > 32  # the highlight the vertices missed
    scene = _state_scene(live)
    assert scene.lighting.frequency == "per_pixel"
    assert_crosschecked(live, scene)


def test_a_higher_shininess_narrows_the_highlight_as_the_reference_does(live):
    live.show("shininess/shininess-8")
    before = live.pixels("webgl2")
    live.set("objects[0].material.shininess", 128)
    highlight = lambda image: int((image[..., :3].min(axis=2) > 200).sum())  # noqa: E731 - near-white pixels
    assert 0 < highlight(live.pixels("webgl2")) < 0.5 * highlight(before)
    scene = _state_scene(live)
    assert scene.objects[0].material.shininess == 128
    assert_crosschecked(live, scene)


def test_set_param_refuses_a_bad_value_by_its_path(live):
    live.show("light_kinds/spot")
    with pytest.raises(Exception, match=r"lights\[0\]\.spot_cutoff: 120 is not in \[0, 90\] and not 180"):
        live.set("lights[0].spot_cutoff", 120)
    with pytest.raises(Exception, match="lighting.frequency"):
        live.set("lighting.frequency", "per_fragment")
    assert live.js("wgpuLighting.state.lights[0].spot_cutoff") == 25


def test_every_control_carries_its_schema_path(live):
    live.show("light_kinds/spot")
    paths = set(live.js("[...document.querySelectorAll('[data-param]')].map(e => e.dataset.param)"))
    for path in (
        "lighting.model",
        "lighting.frequency",
        "lighting.two_sided",
        "lighting.local_viewer",
        "lighting.global_ambient",
        "lights[0].kind",
        "lights[0].position",
        "lights[0].attenuation[2]",
        "lights[0].spot_direction",
        "lights[0].spot_cutoff",
        "lights[0].spot_exponent",
        "lights[0].diffuse",
        "objects[0].material.shininess",
        "objects[0].material.specular",
        "objects[0].mesh",
    ):
        assert path in paths, path


def test_a_light_kind_added_changes_the_variant_and_its_code(live):
    live.show("light_kinds/directional")
    assert "light_spot.wgsl" not in live.code("wgsl")
    live.js("wgpuLighting.addLight('spot')")
    assert live.js("wgpuLighting.variant") == "colour:blinn_phong/per_pixel/directional+spot/one-sided"
    assert "// ---- wgsl/light_spot.wgsl" in live.code("wgsl")
    assert "// ---- glsl/light_spot.glsl" in live.code("glsl-fragment")
    assert live.js("document.querySelectorAll('[data-param=\"lights[1].spot_cutoff\"]').length") == 1
    live.set("lights[1].kind", "directional")
    assert "light_spot.wgsl" not in live.code("wgsl")
    assert live.errors == []


def test_without_webgpu_the_page_says_so_and_shows_webgl2(browser, page_file):
    opened = LivePage(
        browser, page_file, before="Object.defineProperty(Navigator.prototype, 'gpu', { get: () => undefined })"
    )
    try:
        text = opened.js("document.getElementById('unavailable-webgpu').textContent")
        assert "WebGPU is not available" in text and not opened.js(
            "document.getElementById('unavailable-webgpu').hidden"
        )
        assert opened.js("wgpuLighting.adapters.webgpu") is None
        image = opened.pixels("webgl2")
        assert (image[..., :3] != image[0, 0, :3]).any()
        assert opened.errors == []
    finally:
        opened.close()


def test_a_drag_on_the_canvas_moves_the_light(live):
    live.show("light_kinds/point")
    before = live.js("wgpuLighting.state.lights[0].position")
    image = live.pixels("webgl2")
    live.page.select_option("#drag-target", "light-0")
    box = live.page.locator("#canvas-webgl2").bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    live.page.mouse.move(x, y)
    live.page.mouse.down()
    live.page.mouse.move(x + 80, y, steps=4)
    live.page.mouse.up()
    after = live.js("wgpuLighting.state.lights[0].position")
    assert after != before
    distance = lambda p: float(np.linalg.norm(np.subtract(p, get_scene("light_point").camera.target)))  # noqa: E731
    assert distance(after) == pytest.approx(distance(before))  # moved around the target, not away
    assert np.abs(live.pixels("webgl2").astype(int) - image.astype(int)).max() > 16
    assert live.errors == []


@pytest.mark.slow
def test_every_preset_renders_without_console_errors(live):
    presets = live.js("wgpuLighting.presets")
    assert len(presets) == sum(len(f.panels) for f in bundle.FIGURES)
    live.show(presets[0], size=(96, 96))
    for preset in presets:
        assert live.js("wgpuLighting.preset") == preset
        assert live.js("document.getElementById('status').textContent") == ""
        for api in APIS:
            image = live.pixels(api)
            assert (image[..., :3] != image[0, 0, :3]).any(), f"{preset}: {api} drew nothing"
        live.page.keyboard.press("ArrowRight")
    assert live.js("wgpuLighting.preset") == presets[0]  # it wraps around
    assert live.errors == []


def test_at_1024x768_nothing_scrolls_sideways_and_type_is_18px(live):
    live.js("wgpuLighting.showPreset('spot_cutoff/cutoff-20')")
    widths = live.js("[document.documentElement.scrollWidth, document.documentElement.clientWidth]")
    assert widths[0] <= widths[1]
    smallest = live.js(
        """[...document.querySelectorAll('body *')]
            .filter(e => e.offsetParent !== null)
            .filter(e => [...e.childNodes].some(n => n.nodeType === 3 && n.textContent.trim()))
            .map(e => [parseFloat(getComputedStyle(e).fontSize), e.tagName + '#' + e.id])
            .sort((a, b) => a[0] - b[0])[0]"""
    )
    assert smallest[0] >= 18, smallest
    canvas = live.page.locator("#canvas-webgpu").bounding_box()
    assert canvas["width"] >= 280  # the canvases take what the window gives them


class RenderCommand(PlanRenderer):
    """``wgpu-lighting render`` of a TOML file as a backend the cross-check takes: the image is
    the PNG the command writes; the G-buffer is the Python Renderer's (the one the command runs,
    on Mesa's grid)."""

    name = "render"
    description = "wgpu-lighting render (wgpu on lavapipe)"

    def __init__(self, scene_file: Path, renderer):
        self.scene_file, self.renderer = scene_file, renderer
        self.capabilities = Capabilities(
            outputs=frozenset({"colour", "gbuffer"}),
            gbuffer_formats=("rgba32float",),
            triangles=renderer.capabilities.triangles,
            subpixel_bits=renderer.capabilities.subpixel_bits,
        )

    def draw_plan(self, plan) -> Frame:
        image = self._png(plan.size) if plan.wants("colour") else None
        gbuffer = self.renderer.render(plan).gbuffer if plan.wants("gbuffer") else None
        return Frame(plan, Timing(0.0), image=image, gbuffer=gbuffer)

    def _png(self, size) -> np.ndarray:
        from PIL import Image

        out = self.scene_file.with_suffix(".png")
        size_text = f"{size[0]}x{size[1]}"
        command = [
            sys.executable,
            "-m",
            "wgpu_lighting",
            "render",
            str(self.scene_file),
            "-o",
            str(out),
            "--size",
            size_text,
        ]
        done = subprocess.run(command, capture_output=True, text=True, check=False)
        assert done.returncode == 0, done.stderr
        return np.asarray(Image.open(out).convert("RGBA"))


@pytest.mark.slow
def test_the_exported_toml_renders_through_render_to_the_same_image(live, renderer, tmp_path):
    live.show("light_kinds/spot")
    live.set("lights[0].spot_cutoff", 18)
    live.set("lighting.model", "phong")
    live.set("objects[1].material.diffuse", [0.2, 0.7, 0.3])
    toml = live.js("wgpuLighting.exportToml()")
    live.page.click("#export")
    assert live.js("document.getElementById('toml-text').value") == toml
    scene_file = tmp_path / "scene.toml"
    scene_file.write_text(toml, encoding="utf-8")
    scene = loads_scene(toml)
    pages = {"page-webgpu": PageRenderer(live, "webgpu"), "page-webgl2": PageRenderer(live, "webgl2")}
    renderers = {"render": RenderCommand(scene_file, renderer), **pages}
    report = crosscheck(scene, ("render", *pages), SIZE, renderers=renderers)
    assert report.passed, report.table() + "\n" + "\n".join(report.failures)


def test_a_preset_state_exports_back_to_its_scene(live):
    for preset in (
        "components/all",
        "two_sided/two-sided",
        "toon/per-pixel",
        "per_vertex_vs_per_pixel_fine/spot-per-pixel",
    ):
        live.js("(p) => wgpuLighting.showPreset(p)", preset)
        assert loads_scene(live.js("wgpuLighting.exportToml()")) == replace(
            panel_scene(preset), name=preset.replace("/", "-")
        )


def test_the_embedded_mesh_cannot_be_exported_and_says_so(live):
    live.js("wgpuLighting.showPreset('normal_matrix/model-matrix')")
    with pytest.raises(Exception, match=r"objects\[0\]\.mesh: .* was made in Python"):
        live.js("wgpuLighting.exportToml()")


# --- the JavaScript packer against layout.pack_* ---------------------------------------------

PACKED_SCENES = (
    "default",
    "light_spot",
    "lights_all_kinds",
    "two_sided",
    "teapot_toon",
    "flattened_sphere",
    "components",  # lights with an ambient colour
    "hard_mirror",  # a mirroring model-view
    "hard_attenuation_huge",  # emission
    "hard_scale_tiny",  # the toon light not first once sorted
)
"""Between them every field of every struct is packed non-zero somewhere (padding aside), so a
field the page's packer leaves out or misplaces shows: test_the_packed_scenes_set_every_field."""


def _leaf_fields(record: np.ndarray, where: str, out: dict[str, bool]) -> None:
    """Every scalar, vector or matrix field under ``record`` (arrays of structs merged by field),
    True where one of its values is non-zero."""
    for name in record.dtype.names:
        value = record[name]
        if value.dtype.names:
            for index in np.ndindex(value.shape):
                _leaf_fields(value[index], f"{where}.{name}", out)
        else:
            out[f"{where}.{name}"] = out.get(f"{where}.{name}", False) or bool(np.any(value != 0))


def _structs_under(struct: layout.Struct):
    yield struct
    for f in struct.fields:
        element = f.type.element if isinstance(f.type, layout.Array) else f.type
        if isinstance(element, layout.Struct):
            yield from _structs_under(element)


def _packed_records(scene, aspect: float, depth: str):
    """(struct, record) of every record layout.pack_* gives for the scene: the Objects one an object."""
    yield layout.FRAME, layout.read_record(layout.FRAME, layout.pack_frame(scene, aspect, depth))
    yield layout.LIGHTS, layout.read_record(layout.LIGHTS, layout.pack_lights(scene))
    yield layout.TOON, layout.read_record(layout.TOON, layout.pack_toon(scene.lighting))
    objects = layout.pack_objects(scene)
    for i in range(len(scene.objects)):
        yield layout.OBJECT, layout.read_record(layout.OBJECT, objects[i * layout.OBJECT_STRIDE :])


def test_the_packed_scenes_set_every_field():
    """The parity test below compares whole records, padding too; this makes sure its scenes leave
    no field at zero throughout, where a packer that forgot it would still agree, and that the
    records reach every struct layout.py declares (the bindings' and those nested in them)."""
    seen: dict[str, bool] = {}
    reached: set[str] = set()
    for name in PACKED_SCENES:
        for struct, record in _packed_records(get_scene(name), 4 / 3, "zero_to_one"):
            reached |= {s.name for s in _structs_under(struct)}
            _leaf_fields(record, struct.name, seen)
    assert reached == {s.name for s in layout.STRUCTS}
    assert [field for field, set_somewhere in seen.items() if not set_somewhere and "._pad" not in field] == []


def _assert_records_equal(expected: np.ndarray, got: np.ndarray, where: str) -> None:
    for name in expected.dtype.names:
        a, b = expected[name], got[name]
        if a.dtype.names:
            for index in np.ndindex(a.shape):
                _assert_records_equal(a[index], b[index], f"{where}.{name}{list(index)}")
        elif np.issubdtype(a.dtype, np.floating):
            # float64 in both languages, then one rounding to float32: at most an ulp or two apart
            np.testing.assert_allclose(b, a, rtol=4e-7, atol=1e-7, err_msg=f"{where}.{name}")
        else:
            np.testing.assert_array_equal(b, a, err_msg=f"{where}.{name}")


@pytest.mark.parametrize("name", PACKED_SCENES)
@pytest.mark.parametrize("depth", ["zero_to_one", "negative_one_to_one"])
def test_the_page_packs_the_bytes_python_packs(live, name, depth):
    scene = get_scene(name)
    state = bundle.scene_state(scene, bundle.MeshStore())
    aspect = 4 / 3
    packed = live.js(
        """([state, aspect, depth]) => {
            const bytes = wgpuLighting.pack(state, aspect, depth);
            return Object.fromEntries(Object.entries(bytes).map(([k, v]) => [k, Array.from(v)]));
        }""",
        [state, aspect, depth],
    )
    got = {k: bytes(v) for k, v in packed.items()}
    expected = {
        "frame": layout.pack_frame(scene, aspect, depth),
        "lights": layout.pack_lights(scene),
        "toon": layout.pack_toon(scene.lighting),
        "objects": layout.pack_objects(scene),
    }
    structs = {"frame": layout.FRAME, "lights": layout.LIGHTS, "toon": layout.TOON}
    for key, struct in structs.items():
        assert len(got[key]) == len(expected[key]) == struct.size
        _assert_records_equal(
            layout.read_record(struct, expected[key]), layout.read_record(struct, got[key]), f"{name}.{key}"
        )
    assert len(got["objects"]) == len(expected["objects"])
    for i in range(len(scene.objects)):
        start = i * layout.OBJECT_STRIDE
        end = start + layout.OBJECT.size
        _assert_records_equal(
            layout.read_record(layout.OBJECT, expected["objects"][start:end]),
            layout.read_record(layout.OBJECT, got["objects"][start:end]),
            f"{name}.objects[{i}]",
        )
