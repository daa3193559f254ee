"""``gallery --backends``: the browser's rows when asked for, the default gallery as it was.

One small gallery with Chromium's WebGPU and the fixed function runs once per module, through
the CLI as a user runs it; the browser row is checked on disk (a real image, close to WebGPU's,
its difference really taken to WebGPU's), on the page (named, in its place on every card, its
metrics in its own table) and in report.json. Bad names, a missing API and a browser that cannot
start are exit status 2 with nothing written. Chromium is Debian's (ci/setup.sh installs it): a
machine without it fails here rather than skipping."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from wgpu_lighting import backends
from wgpu_lighting.apps import cli
from wgpu_lighting.apps.gallery import figures as gallery
from wgpu_lighting.apps.gallery import page as gallery_page
from wgpu_lighting.verify import metrics

pytestmark = [pytest.mark.xdist_group("gallery_backends"), pytest.mark.browser]

SIZE = 64
FIGURES = ("per_vertex_vs_per_pixel_coarse", "two_sided")
"""Per vertex and per pixel (the fixed function draws two of the first figure's four panels and
refuses the others), and back faces with a material of their own."""
ASKED = "wgpu,moderngl,fixed-function,browser-webgpu"
"""The fixed function named before the browser: its row, the one a panel may lack, still goes last."""
ROWS = ["browser-webgpu", "fixed-function"]


class Cards(HTMLParser):
    """What these tests need from index.html: the header's text, each card's views (an image's
    kind, or "refused"), its metric cells by table, and the enlarged view's buttons."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.header = ""
        self.cards: dict[str, dict] = {}
        self.buttons: list[tuple[str, str]] = []
        self._in_header = False
        self._card: dict | None = None
        self._table: str | None = None
        self._button: list | None = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "header":
            self._in_header = True
        elif tag == "article" and a.get("class") == "panel":
            self._card = self.cards[a["id"]] = {"views": [], "tables": {}}
        elif tag == "button" and "data-view" in a:
            self._button = [a["data-view"], ""]
            self.buttons.append(self._button)  # type: ignore[arg-type]
        card = self._card
        if card is None:
            return
        if tag == "img" and "data-image" in a:
            card["views"].append(a["data-image"])
        elif a.get("data-fixed-function") == "refused":
            card["views"].append("refused")
        elif tag == "table":
            self._table = a["class"]
            card["tables"][self._table] = {}
        elif tag == "td" and "data-metric" in a:
            card["tables"][self._table][(a["data-comparison"], a["data-metric"])] = json.loads(a["data-value"])

    def handle_endtag(self, tag):
        if tag == "header":
            self._in_header = False
        elif tag == "article":
            self._card = None
        elif tag == "button":
            self._button = None

    def handle_data(self, data):
        if self._in_header:
            self.header += data
        if self._button is not None:
            self._button[1] += data


def _read(out: Path) -> tuple[dict, Cards, str]:
    report = json.loads((out / "report.json").read_text(encoding="utf-8"))
    html = (out / "index.html").read_text(encoding="utf-8")
    cards = Cards()
    cards.feed(html)
    return report, cards, html


def _png(path: Path) -> np.ndarray:
    with Image.open(path) as image:
        return np.asarray(image.convert("RGBA"))


def _one_sided() -> np.ndarray:
    """The heat map's colour for a pixel only one image covers (cyan), as diff_heatmap writes it."""
    black = np.zeros((1, 1, 4), np.uint8)
    return metrics.diff_heatmap(black, black, mask_a=np.ones((1, 1), bool), mask_b=np.zeros((1, 1), bool))[0, 0]


@pytest.fixture(scope="module")
def browser_gallery(tmp_path_factory):
    out = tmp_path_factory.mktemp("gallery")
    argv = ["gallery", "--out", str(out), "--size", str(SIZE), "--backends", ASKED, "--no-progress"]
    status = cli.main(argv + [arg for f in FIGURES for arg in ("--figure", f)])
    return (status, out, *_read(out))


def _panels(report):
    for fig in report["figures"]:
        for panel in fig["panels"]:
            yield fig, panel


def test_the_browser_gallery_passes_with_the_rows_asked_for(browser_gallery):
    status, _, report, _, _ = browser_gallery
    assert status == 0 and report["passed"], [p["failures"] for _, p in _panels(report) if p["failures"]]
    assert [f["id"] for f in report["figures"]] == list(FIGURES)
    assert report["rows"] == ROWS
    assert report["backends_asked"] == ["wgpu", "moderngl", *ROWS]
    assert list(report["backends"]) == ["wgpu", "moderngl", *ROWS]
    assert "Chromium" in report["backends"]["browser-webgpu"]
    assert report["fixed_function"] == {"available": True, "note": None}


def test_every_panel_has_a_browser_image_close_to_webgpus(browser_gallery):
    _, out, report, _, _ = browser_gallery
    one_sided = _one_sided()
    differing = 0
    for fig, panel in _panels(report):
        where = f"{fig['id']}/{panel['id']}"
        images = panel["images"]
        assert images["browser-webgpu"] == f"images/{fig['id']}/{panel['id']}-browser-webgpu.png", where
        assert images["browser-webgpu-diff"] == f"images/{fig['id']}/{panel['id']}-browser-webgpu-diff.png", where
        webgpu, browser = _png(out / images["wgpu"]), _png(out / images["browser-webgpu"])
        assert browser.shape == (SIZE, SIZE, 4), where
        # not blank: lit pixels of more than a few shades, where the background is one colour
        rgb = browser[..., :3].reshape(-1, 3)
        assert len(np.unique(rgb, axis=0)) > 50 and rgb.max() > 100 and rgb.std() > 10, where
        # close to WebGPU's: the pair passed, and on the PNGs almost every pixel is within 1/255
        pair = panel["metrics"]["wgpu vs browser-webgpu"]
        assert pair["passed"] and pair["max_abs_255"] <= 2.0, (where, pair)
        apart = np.abs(webgpu.astype(int) - browser.astype(int)).max(axis=2)
        assert (apart > 1).mean() < 0.02, (where, (apart > 1).mean())
        # the PNG is the browser's own image, not a copy: where the pair differs, so do the files
        if pair["max_abs_255"] > 0:
            differing += 1
            assert not np.array_equal(webgpu, browser), where
        # its difference is taken to WebGPU's image: the heat map of the two PNGs, but for the
        # cyan of the pixels only one of them covers
        written = _png(out / images["browser-webgpu-diff"])
        expected = metrics.diff_heatmap(webgpu, browser, levels=gallery.DIFF_LEVELS)
        mismatched = np.any(written != expected, axis=2)
        assert np.all(written[mismatched] == one_sided), where
        assert panel["crosscheck"]["backends"]["browser-webgpu"]["vs_reference"]["passed"], where
        assert panel["metrics"]["browser-webgpu vs reference"]["passed"], where
    assert differing, "no panel where Chromium's image differs from wgpu's: the file check above proved nothing"


def test_a_rows_difference_is_to_webgpus_image_not_to_opengls(tmp_path, monkeypatch, brightened):
    """lavapipe and llvmpipe usually draw these panels bit for bit alike, so the check above cannot
    tell which API's image a row's difference was taken to; with OpenGL's 8/255 brighter it can."""
    real = gallery.get_renderer
    monkeypatch.setattr(
        gallery, "get_renderer", lambda name: brightened(real(name)) if name == "moderngl" else real(name)
    )
    argv = ["gallery", "--out", str(tmp_path), "--size", "48", "--figure", "two_sided", "--no-progress"]
    assert cli.main(argv + ["--backends", "wgpu,moderngl,browser-webgpu"]) == 1  # WebGPU against OpenGL fails
    report, _, _ = _read(tmp_path)
    for _, panel in _panels(report):
        images = {kind: _png(tmp_path / src) for kind, src in panel["images"].items()}
        written = images["browser-webgpu-diff"]
        to_webgpu = metrics.diff_heatmap(images["wgpu"], images["browser-webgpu"], levels=gallery.DIFF_LEVELS)
        to_opengl = metrics.diff_heatmap(images["moderngl"], images["browser-webgpu"], levels=gallery.DIFF_LEVELS)
        # the pixels both images cover (the others are cyan, whichever image the difference is to)
        both = ~np.all(written == _one_sided(), axis=2)
        assert both.mean() > 0.5 and np.array_equal(written[both], to_webgpu[both]), panel["id"]
        assert not np.array_equal(written[both], to_opengl[both]), panel["id"]
        assert (
            panel["metrics"]["wgpu vs browser-webgpu"]["passed"] and not panel["metrics"]["wgpu vs moderngl"]["passed"]
        )


def test_the_fixed_function_row_still_goes_where_it_can_draw(browser_gallery):
    _, out, report, _, _ = browser_gallery
    drawn = {(f["id"], p["id"]) for f, p in _panels(report) if p["fixed_function"]["drawn"]}
    assert drawn == {
        ("per_vertex_vs_per_pixel_coarse", "point-per-vertex"),
        ("per_vertex_vs_per_pixel_coarse", "spot-per-vertex"),
    }
    for fig, panel in _panels(report):
        fixed = "fixed-function" in panel["images"]
        assert fixed == ((fig["id"], panel["id"]) in drawn)
        assert ("browser-webgpu vs fixed-function" in panel["metrics"]) == fixed
    assert not list(out.glob("images/two_sided/*fixed-function*"))


def test_the_page_names_the_browser_and_gives_it_a_row_on_every_card(browser_gallery):
    _, _, report, cards, html = browser_gallery
    description = report["backends"]["browser-webgpu"]
    assert f"browser-webgpu: {description}" in cards.header
    assert "Chromium WebGPU (Dawn, Tint)" in cards.header  # the legend says what the row is
    assert f"--backends wgpu,moderngl,{','.join(ROWS)}" in html  # how to rebuild it
    assert len(cards.cards) == report["panel_count"] == 6
    for fig, panel in _panels(report):
        card = cards.cards[f"{fig['id']}-{panel['id']}"]
        # the rows every panel has stay in one place; the fixed function's comes last, or why it is missing
        if panel["fixed_function"]["drawn"]:
            tail = ["fixed-function", "fixed-function-diff"]
        else:
            tail = ["refused"] if fig["fixed_function"]["drawn"] else []
        assert card["views"] == ["wgpu", "moderngl", "diff", "browser-webgpu", "browser-webgpu-diff", *tail]
        # each comparison is shown once, in the table of its lower row, with report.json's exact values
        shown = {}
        for css, cells in card["tables"].items():
            for (comparison, metric), value in cells.items():
                row = gallery_page.table_of(comparison, ROWS)
                assert css == ("metrics" if row is None else f"metrics {row}"), (css, comparison)
                shown[(comparison, metric)] = value
        assert shown == {
            (comparison, metric): value
            for comparison, values in panel["metrics"].items()
            for metric, value in values.items()
            if metric != "passed"
        }
        browser_table = {c for c, _ in card["tables"]["metrics browser-webgpu"]}
        assert browser_table == {"wgpu vs browser-webgpu", "moderngl vs browser-webgpu", "browser-webgpu vs reference"}
    assert [view for view, _ in cards.buttons] == list(gallery_page.views(ROWS))
    assert [label for _, label in cards.buttons][3:5] == ["4 Chromium WebGPU", "5 its difference"]


def test_the_default_gallery_has_no_browser(tmp_path):
    status = cli.main(["gallery", "--out", str(tmp_path), "--size", "48", "--figure", "two_sided", "--no-progress"])
    report, cards, html = _read(tmp_path)
    assert status == 0 and report["passed"]
    assert report["rows"] == ["fixed-function"] and report["backends_asked"] is None
    assert not any(name.startswith("browser-") for name in report["backends"])
    assert not list(tmp_path.glob("images/*/*browser*"))
    assert "browser-" not in html and "Chromium" not in html and "--backends" not in html
    for card in cards.cards.values():
        assert card["views"] == ["wgpu", "moderngl", "diff"] and list(card["tables"]) == ["metrics"]


@pytest.mark.parametrize(
    ("backends_option", "said"),
    [
        ("wgpu,moderngl,browser-webgpo", "--backends: browser-webgpo is not one of wgpu, moderngl"),
        ("wgpu,browser-webgpu", "--backends: the gallery draws every figure with wgpu and moderngl"),
        ("moderngl,browser-webgl2", "add wgpu"),
        (",", "--backends: nothing is not one of"),
    ],
)
def test_a_bad_backends_list_exits_2_naming_what_is_wrong(tmp_path, capsys, backends_option, said):
    out = tmp_path / "gallery"
    argv = ["gallery", "--out", str(out), "--size", "48", "--figure", "two_sided", "--backends", backends_option]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("wgpu-lighting: error: ") and said in err and "Traceback" not in err, err
    assert list(tmp_path.iterdir()) == []


def test_the_readme_images_take_no_backends(tmp_path, capsys):
    argv = ["gallery", "--readme-images", str(tmp_path / "images"), "--backends", "wgpu,moderngl,browser-webgpu"]
    assert cli.main(argv) == 2
    assert "--backends: the README images show wgpu and moderngl only" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_every_backend_has_its_names_on_the_page():
    assert set(backends.BACKENDS) <= set(gallery_page.BACKEND_NAMES)
    letters = [gallery_page.BACKEND_NAMES[name].letter for name in backends.BACKENDS]
    assert len(set(letters)) == len(letters)
    assert gallery_page.short_comparison_label("browser-webgl2 vs reference") == "BG–ref"
    assert gallery_page.comparison_label("wgpu vs fixed-function") == "WebGPU vs the fixed function"
    rows = ("browser-webgpu", "browser-webgl2", "fixed-function")
    assert gallery_page.table_of("wgpu vs moderngl", rows) is None
    assert gallery_page.table_of("moderngl vs reference", rows) is None
    assert gallery_page.table_of("wgpu vs browser-webgl2", rows) == "browser-webgl2"
    assert gallery_page.table_of("browser-webgpu vs browser-webgl2", rows) == "browser-webgl2"
    assert gallery_page.table_of("fixed-function vs browser-webgpu", rows) == "fixed-function"
    assert gallery.gallery_backends(["fixed-function", "browser-webgl2", "wgpu", "moderngl", "wgpu"]) == (
        "wgpu",
        "moderngl",
        "browser-webgl2",
        "fixed-function",
    )


# The browser cannot start: a process of its own, so that this process's shared Chromium (and the
# renderer cache) is not what it finds.
NO_PLAYWRIGHT = "import sys; sys.modules['playwright.sync_api'] = None; "  # import fails, as when not installed


@pytest.mark.parametrize(
    ("prelude", "path", "install"),
    [
        ("", "empty", "apt-get install chromium"),
        (NO_PLAYWRIGHT, "inherited", "pip install 'wgpu-lighting[browser]'"),
    ],
    ids=["no-chromium", "no-playwright"],
)
def test_a_browser_that_cannot_start_exits_2_saying_what_to_install_and_writes_nothing(
    tmp_path, prelude, path, install
):
    out = tmp_path / "gallery"
    assert cli.main(["gallery", "--out", str(out), "--size", "48", "--figure", "two_sided", "--no-progress"]) == 0
    before = {p.relative_to(out).as_posix(): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}
    env = {k: v for k, v in os.environ.items() if k != "WGPU_LIGHTING_CHROMIUM"}
    if path == "empty":
        (tmp_path / "bin").mkdir()
        env["PATH"] = str(tmp_path / "bin")  # no chromium, chromium-browser or google-chrome on it
    argv = ["gallery", "--out", str(out), "--size", "48", "--figure", "two_sided", "--no-progress"]
    argv += ["--backends", "wgpu,moderngl,browser-webgpu"]
    code = f"{prelude}from wgpu_lighting.apps.cli import main; sys.exit(main({argv!r}))"
    done = subprocess.run(
        [sys.executable, "-c", "import sys; " + code], env=env, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 2, (done.stdout, done.stderr)
    assert done.stderr.startswith("wgpu-lighting: error: --backends: browser-webgpu cannot start here: "), done.stderr
    assert install in done.stderr and "Traceback" not in done.stderr, done.stderr
    after = {p.relative_to(out).as_posix(): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}
    assert after == before and sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["gallery", *(["bin"] if path == "empty" else [])]
    )
