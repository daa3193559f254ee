"""The lecture gallery: coverage of the issue's figure list, the files it writes, the page read
back against report.json, and every figure passing its cross-check.

The whole gallery runs once per module, at a small size, through the CLI as a user runs it."""

from __future__ import annotations

import json
import math
import re
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from wgpu_lighting.apps import cli
from wgpu_lighting.apps.gallery import figures as gallery
from wgpu_lighting.scene.library import SCENES

pytestmark = pytest.mark.xdist_group("gallery")

ISSUE_FIGURES = (
    "components",
    "lambert_law",
    "normal_matrix",
    "face_vs_vertex_normals",
    "light_kinds",
    "attenuation",
    "spot_cutoff",
    "spot_exponent",
    "shininess",
    "phong_vs_blinn",
    "per_vertex_vs_per_pixel_coarse",
    "per_vertex_vs_per_pixel_fine",
    "two_sided",
    "toon",
)
"""Issue #5's list: every figure of the lecture."""

SIZE = 96


class Page(HTMLParser):
    """What a test needs from index.html: per figure its status, images, panel results, metric
    cells and code blocks, each in page order."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.figures: dict[str, dict] = {}
        self.status: str | None = None
        self._figure: dict | None = None
        self._code: dict | None = None
        self._in_pre = False
        self._metrics_table = -1

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "body":
            self.status = a.get("data-status")
        if tag == "section" and "data-figure" in a:
            self._figure = {
                "status": a["data-status"],
                "images": {"wgpu": [], "moderngl": [], "diff": [], "fixed-function": [], "fixed-function-diff": []},
                "refused": [],
                "results": [],
                "metrics": [],
                "code": {},
            }
            self.figures[a["data-figure"]] = self._figure
            self._metrics_table = -1
        f = self._figure
        if f is None:
            return
        if tag == "img" and "data-image" in a:
            f["images"][a["data-image"]].append(a["src"])
        elif a.get("data-fixed-function") == "refused":
            f["refused"].append(a["title"])
        elif tag == "table" and a.get("class") == "metrics":  # the fixed function's table adds to its panel's
            self._metrics_table += 1
            f["metrics"].append({})
        elif tag == "td" and "data-metric" in a:
            f["metrics"][self._metrics_table][(a["data-comparison"], a["data-metric"])] = json.loads(a["data-value"])
        elif "data-status" in a and "data-panel" in a:
            f["results"].append((a["data-panel"], a["data-status"]))
        elif tag == "figure" and "data-function" in a:
            self._code = {"text": ""}
            f["code"][(a["data-function"], a["data-language"])] = self._code
        elif tag == "pre" and self._code is not None:
            self._in_pre = True

    def handle_endtag(self, tag):
        if tag == "pre":
            self._in_pre = False
        elif tag == "figure":
            self._code = None
        elif tag == "section":
            self._figure = None

    def handle_data(self, data):
        if self._in_pre and self._code is not None:
            self._code["text"] += data


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("gallery")
    status = cli.main(["gallery", "--out", str(out), "--size", str(SIZE), "--no-progress"])
    report = json.loads((out / "report.json").read_text(encoding="utf-8"))
    page = Page()
    page.feed((out / "index.html").read_text(encoding="utf-8"))
    return status, out, report, page


def test_the_figure_list_covers_the_issue():
    assert gallery.FIGURE_IDS == ISSUE_FIGURES
    for fig in gallery.FIGURES:
        assert fig.caption and fig.functions and fig.panels, fig.id
        assert len({p.slug for p in fig.panels}) == len(fig.panels), f"{fig.id}: panel ids repeat"
        for panel in fig.panels:
            assert panel.scene in SCENES, f"{fig.id}/{panel.slug}: {panel.scene} is not a registered scene"
    series = {f.id: len(f.panels) for f in gallery.FIGURES}
    assert series["components"] == 4
    for name in ("lambert_law", "attenuation", "spot_cutoff", "spot_exponent", "shininess"):
        assert series[name] >= 4, f"{name} should be a series"


def test_the_panels_change_what_they_say():
    def built(figure_id, slug):
        fig = gallery.figure(figure_id)
        return next(p for p in fig.panels if p.slug == slug).build(fig.id)

    ambient_diffuse = built("components", "ambient-diffuse").objects[0].material
    assert (
        ambient_diffuse.specular == (0.0, 0.0, 0.0)
        and max(ambient_diffuse.ambient) > 0
        and max(ambient_diffuse.diffuse) > 0
    )
    assert max(built("components", "diffuse-specular").objects[0].material.ambient) == 0.0
    assert built("face_vs_vertex_normals", "sphere-face").objects[0].normals == "face"
    assert built("face_vs_vertex_normals", "sphere-vertex").objects[0].normals == "uniform"
    assert [s.lights[0].kind for s in (built("light_kinds", k) for k in ("directional", "point", "spot"))] == [
        "directional",
        "point",
        "spot",
    ]
    assert built("phong_vs_blinn", "phong-16").lighting.model == "phong"
    assert built("phong_vs_blinn", "blinn-64").objects[0].material.shininess == 64.0
    toon = built("toon", "per-vertex")
    assert (toon.lighting.model, toon.lighting.frequency) == ("toon", "per_vertex")
    one, two = built("two_sided", "one-sided"), built("two_sided", "two-sided")
    assert (
        not one.lighting.two_sided
        and two.lighting.two_sided
        and two.objects[0].back_material != two.objects[0].material
    )
    for figure_id in ("per_vertex_vs_per_pixel_coarse", "per_vertex_vs_per_pixel_fine"):
        frequencies = [p.build(figure_id).lighting.frequency for p in gallery.figure(figure_id).panels]
        assert frequencies == ["per_vertex", "per_pixel"] * 2


def test_wrong_normals_make_the_pipeline_apply_the_model_view_matrix():
    """n_given = M^T M n: the normal matrix of V M turns it into V M n (up to length)."""
    from wgpu_lighting.geometry import normal_matrix
    from wgpu_lighting.scene.meshes import resolve_mesh
    from wgpu_lighting.shading.layout import object_matrices

    fig = gallery.figure("normal_matrix")
    wrong, right = (p.build(fig.id) for p in fig.panels)
    obj_wrong, obj_right = wrong.objects[0], right.objects[0]
    n_true = resolve_mesh(obj_right).normals
    n_given = resolve_mesh(obj_wrong).normals
    view_from_local, normal, _ = object_matrices(wrong, obj_wrong)
    got = n_given @ normal.T
    want = n_true @ view_from_local[:3, :3].T
    unit = lambda v: v / np.linalg.norm(v, axis=1, keepdims=True)  # noqa: E731
    assert np.allclose(unit(got), unit(want), atol=1e-9)
    right_view = n_true @ np.asarray(normal_matrix(view_from_local))[:3, :3].T
    assert np.abs(unit(right_view) - unit(want)).max() > 0.3  # the scale is non-uniform enough to show


def test_function_source_is_the_whole_function_with_its_comment():
    path, wgsl = gallery.function_source("attenuation", "wgsl")
    assert path == "wgsl/attenuation.wgsl"
    lines = wgsl.splitlines()
    assert lines[0].startswith("//") and any(line.startswith("fn attenuation(") for line in lines) and lines[-1] == "}"
    path, glsl = gallery.function_source("attenuation", "glsl")
    assert path.endswith("glsl/attenuation.glsl") and "float attenuation(" in glsl and glsl.endswith("}")
    # a GLSL forward declaration is not the definition
    _, shade = gallery.function_source("shade_lit", "glsl")
    assert "vec4 shade_lit(" in shade and "vec3 sum_lights(Surface s, Material m);" not in shade
    assert gallery.function_source("no_such_function", "wgsl") is None


@pytest.mark.gpu
def test_every_figure_passes_and_the_command_says_so(run):
    status, _, report, page = run
    failing = {
        f["id"]: [(p["id"], p["failures"]) for p in f["panels"] if not p["passed"]]
        for f in report["figures"]
        if not f["passed"]
    }
    assert not failing
    assert report["passed"] and page.status == "PASS" and status == 0


def test_every_figure_is_on_the_page_and_in_the_json(run):
    _, _, report, page = run
    assert [f["id"] for f in report["figures"]] == list(ISSUE_FIGURES)
    assert list(page.figures) == list(ISSUE_FIGURES)
    assert report["panel_count"] == sum(len(f.panels) for f in gallery.FIGURES)


@pytest.mark.gpu
def test_each_panel_has_both_images_and_the_difference_on_disk_and_on_the_page(run):
    _, out, report, page = run
    for fig in report["figures"]:
        shown = page.figures[fig["id"]]["images"]
        for kind in ("wgpu", "moderngl", "diff"):
            assert shown[kind] == [p["images"][kind] for p in fig["panels"]], (fig["id"], kind)
            for src in shown[kind]:
                assert not Path(src).is_absolute() and not src.startswith(("/", "file:"))
                png = out / src
                assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
        from PIL import Image

        with Image.open(out / fig["panels"][0]["images"]["wgpu"]) as image:
            assert image.size == (SIZE, SIZE)


def test_each_figure_shows_its_wgsl_and_glsl(run):
    _, _, report, page = run
    for fig in report["figures"]:
        code = page.figures[fig["id"]]["code"]
        assert fig["code"], fig["id"]
        both = 0
        for item in fig["code"]:
            for language in ("wgsl", "glsl"):
                block = item[language]
                shown = code[(item["function"], language)]
                if block["source"] is None:
                    assert block["note"] and shown["text"] == ""
                else:
                    assert shown["text"] == block["source"], (fig["id"], item["function"], language)
            both += item["wgsl"]["source"] is not None and item["glsl"]["source"] is not None
        assert both >= 1, f"{fig['id']}: no function shown in both languages"
    assert "&lt;" in (run[1] / "index.html").read_text(encoding="utf-8")  # vec3<f32> came through escaped


@pytest.mark.gpu
def test_the_page_agrees_with_report_json(run):
    _, _, report, page = run
    for fig in report["figures"]:
        shown = page.figures[fig["id"]]
        assert shown["status"] == ("PASS" if fig["passed"] else "FAIL")
        assert shown["results"] == [(p["id"], "PASS" if p["passed"] else "FAIL") for p in fig["panels"]]
        assert len(shown["metrics"]) == len(fig["panels"])
        for cells, panel in zip(shown["metrics"], fig["panels"], strict=True):
            want = {
                (comparison, metric): value
                for comparison, values in panel["metrics"].items()
                for metric, value in values.items()
                if metric != "passed"
            }
            assert cells == want, (fig["id"], panel["id"])
            assert {"wgpu vs moderngl", "wgpu vs reference", "moderngl vs reference"} <= set(panel["metrics"])
            pair = panel["crosscheck"]["pairs"]["wgpu vs moderngl"]
            assert panel["metrics"]["wgpu vs moderngl"]["max_abs_255"] == pair["max_abs_255"]


def test_the_metrics_are_numbers_json_can_hold(run):
    _, out, report, _ = run

    def refuse(constant):
        raise AssertionError(f"report.json holds {constant}, which is not JSON")

    json.loads((out / "report.json").read_text(encoding="utf-8"), parse_constant=refuse)
    for fig in report["figures"]:
        for panel in fig["panels"]:
            for values in panel["metrics"].values():
                assert values["psnr"] is None or math.isfinite(values["psnr"])
                assert 0.0 <= values["max_abs_255"] <= 255.0


@pytest.mark.gpu
def test_a_failing_figure_fails_the_command(tmp_path, monkeypatch, brightened):
    real = gallery._renderers()
    brighter = {"wgpu": real["wgpu"], "moderngl": brightened(real["moderngl"])}
    monkeypatch.setattr(gallery, "_renderers", lambda why_not=None: brighter)
    status = cli.main(["gallery", "--out", str(tmp_path), "--size", "48", "--figure", "two_sided", "--no-progress"])
    report = json.loads((tmp_path / "report.json").read_text(encoding="utf-8"))
    page = Page()
    page.feed((tmp_path / "index.html").read_text(encoding="utf-8"))
    assert status == 1 and not report["passed"] and page.status == "FAIL"
    assert page.figures["two_sided"]["status"] == "FAIL"
    assert all(p["failures"] for p in report["figures"][0]["panels"])


@pytest.mark.gpu
def test_readme_images(tmp_path):
    written, failures = gallery.write_readme_images(tmp_path, size=64)
    assert not failures
    assert sorted(p.name for p in written) == sorted(
        [f"{stem}.png" for stem in gallery.README_IMAGES] + [f"{gallery.README_CROSSCHECK[0]}.png"]
    )
    for path in written:
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# --- The folder is always one run's output (issue 12, item 10) ----------------------------------


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.mark.gpu
def test_a_new_gallery_replaces_the_old_one_whole(tmp_path):
    out = tmp_path / "gallery"
    (out / "images" / "retired_figure").mkdir(parents=True)
    (out / "images" / "retired_figure" / "a-wgpu.png").write_bytes(b"old")
    (out / "index.html").write_text("old")
    assert cli.main(["gallery", "--out", str(out), "--size", "48", "--figure", "two_sided", "--no-progress"]) == 0
    assert not (out / "images" / "retired_figure").exists() and "two_sided" in (out / "index.html").read_text()
    assert [p.name for p in tmp_path.iterdir()] == ["gallery"]


@pytest.mark.gpu
def test_an_interrupted_gallery_leaves_the_old_one_as_it_was(tmp_path, monkeypatch):
    out = tmp_path / "gallery"
    assert cli.main(["gallery", "--out", str(out), "--size", "48", "--figure", "two_sided", "--no-progress"]) == 0
    before = _snapshot(out)
    real_render_panel = gallery.render_panel
    calls = []

    def interrupted(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:  # the first panel's PNGs are written, then the user presses Ctrl-C
            raise KeyboardInterrupt
        return real_render_panel(*args, **kwargs)

    monkeypatch.setattr(gallery, "render_panel", interrupted)
    assert cli.main(["gallery", "--out", str(out), "--size", "64", "--figure", "two_sided", "--no-progress"]) == 130
    assert len(calls) == 2 and _snapshot(out) == before
    assert [p.name for p in tmp_path.iterdir()] == ["gallery"]


def test_a_folder_holding_other_files_is_refused_not_emptied(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("mine")
    assert cli.main(["gallery", "--out", str(tmp_path), "--size", "48", "--figure", "two_sided"]) == 2
    assert "holds 'notes.txt', which a gallery does not write" in capsys.readouterr().err
    assert [p.name for p in tmp_path.iterdir()] == ["notes.txt"]


def test_the_page_is_made_to_be_projected(run):
    """Issue 17: images load eagerly (a page opened at an anchor shows them), type of at least 16 px,
    panels in rows that wrap, code highlighted at build time without breaking a token, and an
    enlarged view with the three views of a panel."""
    from wgpu_lighting.apps.gallery import page as gallery_page

    html = (run[1] / "index.html").read_text(encoding="utf-8")
    assert "loading=" not in html
    sizes = [int(px) for px in re.findall(r"font(?:-size)?:\s*(?:\d+ )?(\d+)px", gallery_page.CSS)]
    assert sizes and min(sizes) >= 16, sorted(sizes)
    assert re.search(r"\.panels \{[^}]*flex-wrap: wrap", gallery_page.CSS)
    assert "pre-wrap" not in gallery_page.CSS and "overflow-wrap: anywhere" not in gallery_page.CSS
    assert re.search(r'<pre class="hl"><code><span class="k">fn</span>', html)  # WGSL highlighted
    assert '<span class="kt">vec3</span>' in html or '<span class="kt">float</span>' in html  # GLSL types
    assert html.count('<article class="panel"') == run[2]["panel_count"]
    assert 'id="zoom"' in html and all(f'data-view="{v}"' in html for v in ("wgpu", "moderngl", "diff"))


def test_highlighting_keeps_the_text_exactly():
    from html import unescape

    from wgpu_lighting.apps.gallery.page import highlighted

    source = "\nfn f(a: vec3<f32>) -> f32 {\n    return dot(a, a);  // x & y\n}\n\n"
    for text in (source, source.strip()):
        for language in ("wgsl", "glsl", "no-such-language"):
            shown = highlighted(text, language)
            assert unescape(re.sub(r"<[^>]+>", "", shown)) == text, language


# --- The third generation: OpenGL's fixed function (issue 14) -------------------------------------


def _built(figure_id, panel_id):
    fig = gallery.figure(figure_id)
    return next(p for p in fig.panels if p.slug == panel_id).build(fig.id)


@pytest.mark.gpu
def test_per_vertex_panels_have_a_fixed_function_image_and_pass(run):
    from wgpu_lighting.backends.fixed_function import refusal

    _, out, report, page = run
    assert report["fixed_function"] == {"available": True, "note": None}
    drawn = 0
    for fig in report["figures"]:
        shown = page.figures[fig["id"]]
        for panel in fig["panels"]:
            scene = _built(fig["id"], panel["id"])
            fixed = panel["fixed_function"]
            refused = refusal(scene)
            if refused is not None:
                assert not fixed["drawn"] and fixed["refused"] == str(refused).split(" (", 1)[0], panel["id"]
                assert (
                    "fixed-function" not in panel["images"] and "fixed-function" not in panel["crosscheck"]["backends"]
                )
                continue
            drawn += 1
            assert scene.lighting.frequency == "per_vertex" and fixed["drawn"] and panel["passed"], panel["id"]
            run_ff = panel["crosscheck"]["backends"]["fixed-function"]
            assert run_ff["gbuffer_source"] == "wgpu" and run_ff["vs_reference"]["passed"]
            for key in ("wgpu vs fixed-function", "moderngl vs fixed-function", "fixed-function vs reference"):
                assert panel["metrics"][key]["passed"], (panel["id"], key)
            for kind in ("fixed-function", "fixed-function-diff"):
                assert (out / panel["images"][kind]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        for kind in ("fixed-function", "fixed-function-diff"):
            assert shown["images"][kind] == [p["images"][kind] for p in fig["panels"] if kind in p["images"]]
        if fig["fixed_function"]["drawn"]:  # a refused panel of a figure with the third row says why
            assert shown["refused"] == [
                p["fixed_function"]["refused"] for p in fig["panels"] if not p["fixed_function"]["drawn"]
            ]
        else:
            assert not shown["refused"]
    # the per-vertex Blinn-Phong panels of both per-vertex figures; toon's is refused
    assert drawn == 4
    assert "toon: the fixed function has no bands" in report["figures"][-1]["fixed_function"]["note"]
    html = (out / "index.html").read_text(encoding="utf-8")
    assert 'data-view="fixed-function"' in html and "OpenGL fixed function (glLight)" in html


@pytest.mark.gpu
def test_the_c_calls_block_shows_the_scenes_state(run):
    """The third code block is scene_calls of the figure's first drawn panel, highlighted as C."""
    _, out, report, page = run
    with_calls = [f for f in report["figures"] if f["fixed_function"]["calls"]]
    assert [f["id"] for f in with_calls] == ["per_vertex_vs_per_pixel_coarse", "per_vertex_vs_per_pixel_fine"]
    for fig in with_calls:
        calls = fig["fixed_function"]["calls"]
        shown = page.figures[fig["id"]]["code"][("scene_calls", "c")]["text"]
        assert (
            shown
            == calls["source"]
            == next(p for p in fig["panels"] if p["id"] == calls["panel"])["fixed_function"]["calls"]
        )
        scene = _built(fig["id"], calls["panel"])
        lines = shown.splitlines()
        positions = [line for line in lines if line.startswith("glLightfv(") and "GL_POSITION" in line]
        assert (
            len(positions)
            == len(scene.lights)
            == sum(line.startswith("glEnable(GL_LIGHT") and line != "glEnable(GL_LIGHTING);" for line in lines)
        )
        for i, light in enumerate(scene.lights):
            w = 0 if light.kind == "directional" else 1
            xyz = light.direction if w == 0 else light.position
            assert positions[i] == f"glLightfv(GL_LIGHT{i}, GL_POSITION, {{{', '.join(f'{v:g}' for v in (*xyz, w))}}});"
        material = scene.objects[0].material
        diffuse = ", ".join(f"{v:g}" for v in (*material.diffuse, material.alpha))
        assert f"glMaterialfv(GL_FRONT, GL_DIFFUSE, {{{diffuse}}});" in lines
        assert f"glMaterialf(GL_FRONT, GL_SHININESS, {material.shininess:g});" in lines
    html = (out / "index.html").read_text(encoding="utf-8")
    assert '<span class="n">glLightfv</span>' in html  # Pygments' C lexer, at build time


@pytest.mark.gpu
def test_without_the_fixed_function_the_gallery_still_builds_with_a_note(tmp_path, monkeypatch):
    from wgpu_lighting.errors import BackendUnavailable

    real = gallery.get_renderer

    def no_fixed_function(name):
        if name == gallery.FIXED_FUNCTION:
            raise BackendUnavailable("PyOpenGL is not installed (a test); pip install PyOpenGL")
        return real(name)

    monkeypatch.setattr(gallery, "get_renderer", no_fixed_function)
    figure_id = "per_vertex_vs_per_pixel_coarse"
    status = cli.main(["gallery", "--out", str(tmp_path), "--size", "48", "--figure", figure_id, "--no-progress"])
    report = json.loads((tmp_path / "report.json").read_text(encoding="utf-8"))
    html = (tmp_path / "index.html").read_text(encoding="utf-8")
    page = Page()
    page.feed(html)
    assert status == 0 and report["passed"] and page.status == "PASS"
    assert not report["fixed_function"]["available"] and "PyOpenGL is not installed" in report["fixed_function"]["note"]
    assert 'data-fixed-function="unavailable"' in html and "PyOpenGL is not installed" in html
    shown = page.figures[figure_id]
    assert not shown["images"]["fixed-function"] and not shown["refused"]
    assert ("scene_calls", "c") not in shown["code"] and "fixed-function" not in report["backends"]
    assert not list(tmp_path.glob("images/*/*fixed-function*"))
