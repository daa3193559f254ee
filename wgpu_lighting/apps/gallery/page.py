"""The gallery's HTML page and report.json, both written from the dictionary
:func:`wgpu_lighting.apps.gallery.figures.run_gallery` builds.

The page opens straight from disk: relative image paths, inline CSS, and code highlighted here
with Pygments, so it reads without JavaScript. It is meant to be projected: panels wrap into rows
that fit the window, type is at least 16 px, and a small inline script enlarges a panel to the
whole window (click an image; 1 to 9 or the arrow keys switch between its WebGPU, OpenGL and
difference views and, where the panel has them, the image and difference of each further row:
the fixed function's, a browser's; Esc closes) and sets the panel size; without it, a click
opens the PNG. Images load eagerly, so a
page opened at an anchor shows them. Every number it shows also sits in a ``data-value``
attribute with the exact value of report.json, and every figure, panel and code block carries
its id, so a test (or a script) can read the page back.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from functools import lru_cache
from html import escape
from pathlib import Path
from typing import Any, NamedTuple

from ...extras import require
from ...verify import metrics

METRIC_LABELS = {
    "max_abs_255": ("max /255", "largest channel difference, in 1/255"),
    "share_above_small": (">1/255", "share of compared pixels differing by more than 1/255"),
    "coverage_mismatch": ("edge px", "pixels covered by one image only (silhouettes)"),
    "psnr": ("PSNR", "peak signal-to-noise ratio, dB"),
    "flip_mean": ("FLIP", "mean FLIP error (0 = identical)"),
}
FIXED_FUNCTION = "fixed-function"
"""The fixed function's backend name: its row is the one a panel may lack (it draws per vertex only)."""
FIXED_FUNCTION_ROW = "OpenGL fixed function (glLight)"
LANGUAGE_LABELS = {"wgsl": "WGSL (WebGPU)", "glsl": "GLSL (OpenGL)", "c": FIXED_FUNCTION_ROW}


class BackendNames(NamedTuple):
    """How the page names a backend: under its image (``view``), on its button in the enlarged
    view (``button``), in a sentence or a comparison's tooltip (``noun``) and in a metrics
    table's head (``letter``: W–G is WebGPU against OpenGL)."""

    view: str
    button: str
    noun: str
    letter: str


BACKEND_NAMES = {
    "wgpu": BackendNames("WebGPU", "WebGPU", "WebGPU", "W"),
    "moderngl": BackendNames("OpenGL", "OpenGL", "OpenGL", "G"),
    FIXED_FUNCTION: BackendNames(FIXED_FUNCTION_ROW, "glLight", "the fixed function", "F"),
    "wgpu-gl": BackendNames("wgpu on its OpenGL adapter", "wgpu-gl", "wgpu on OpenGL", "WGL"),
    "browser-webgpu": BackendNames("Chromium WebGPU (Dawn, Tint)", "Chromium WebGPU", "Chromium's WebGPU", "BW"),
    "browser-webgl2": BackendNames("Chromium WebGL2 (ANGLE)", "Chromium WebGL2", "Chromium's WebGL2", "BG"),
    "reference": BackendNames("float64", "float64", "float64", "ref"),
}
"""Every backend a gallery can draw (wgpu_lighting.backends.BACKENDS), and the reference."""


def backend_names(name: str) -> BackendNames:
    """The page's names for a backend; one it does not know goes by its own name."""
    return BACKEND_NAMES.get(name, BackendNames(name, name, name, name))


def comparison_label(key: str) -> str:
    """A comparison of report.json (``"wgpu vs fixed-function"``) in words: WebGPU vs the fixed function."""
    return " vs ".join(backend_names(name).noun for name in key.split(" vs "))


def short_comparison_label(key: str) -> str:
    """A comparison as a metrics table's head shows it: W–F."""
    return "–".join(backend_names(name).letter for name in key.split(" vs "))


PANEL_SIZE = 320
"""The panel images' default width in CSS pixels; the page's size control changes it."""


@lru_cache(maxsize=1)
def _formatter() -> Any:
    """Pygments' HTML formatter, imported when a page is written (the gallery extra): the command
    line builds its parsers from this package, and a core install has no Pygments."""
    formatters = require("pygments.formatters", "gallery", "the gallery's highlighted shader code")
    return formatters.HtmlFormatter(style="default", nowrap=True)


def token_css() -> str:
    """The CSS of Pygments' token classes under ``.hl``."""
    return "\n".join(_formatter().get_token_style_defs(".hl"))


CSS = """
:root { --ink: #1d1f24; --muted: #4f5563; --line: #d9dce3; --card: #ffffff; --page: #f3f4f7;
        --pass: #1f7a3a; --fail: #b3261e; --code: #f7f7f9; --panel: PANEL_SIZEpx; }
* { box-sizing: border-box; }
body { margin: 0; padding: 20px 24px 48px; font: 18px/1.45 system-ui, -apple-system, "Segoe UI", sans-serif;
       color: var(--ink); background: var(--page); }
h1 { font-size: 30px; margin: 0 0 4px; }
h2 { font-size: 24px; margin: 0 0 6px; display: flex; align-items: center; gap: 10px; flex-wrap: wrap; }
h3 { font-size: 18px; margin: 0 0 6px; }
header p { margin: 4px 0; color: var(--muted); }
.badge { display: inline-block; font-size: 16px; font-weight: 700; letter-spacing: .04em; padding: 1px 9px;
         border-radius: 10px; color: #fff; }
.badge.pass { background: var(--pass); } .badge.fail { background: var(--fail); }
header { margin: 0 0 14px; }
header p.verdict { margin: 2px 0 8px; }
.folds { display: flex; flex-wrap: wrap; gap: 6px 22px; align-items: flex-start; }
.folds details { font-size: 17px; }
.folds details[open] { flex: 1 1 100%; }
.folds summary { cursor: pointer; color: var(--ink); font-weight: 600; }
nav { margin: 8px 0 8px; columns: 18em; column-gap: 28px; }
nav a { color: var(--ink); text-decoration: none; } nav a:hover { text-decoration: underline; }
nav li { margin: 2px 0; break-inside: avoid; }
label.size { display: inline-flex; align-items: center; gap: 8px; font-size: 16px; }
section.figure { background: var(--card); border: 1px solid var(--line); border-radius: 8px; padding: 16px 18px;
                 margin: 0 0 22px; }
p.caption { margin: 0 0 12px; max-width: 60em; font-size: 18px; }
.panels { display: flex; flex-wrap: wrap; gap: 16px; align-items: flex-start; }
article.panel { width: calc(var(--panel) + 18px); max-width: 100%; border: 1px solid var(--line);
                border-radius: 6px; padding: 8px; }
.views { display: grid; grid-template-columns: 1fr 1fr; gap: 6px; }
a.view { display: block; color: var(--muted); text-decoration: none; font-size: 16px; text-align: center;
         cursor: zoom-in; }
a.view img { width: 100%; height: auto; aspect-ratio: 1; display: block; border-radius: 3px; }
a.view.main { grid-column: 1 / -1; }
a.view img.diff { image-rendering: pixelated; outline: 1px solid var(--line); }
.missing { color: var(--muted); font-size: 16px; }
p.refused { grid-column: 1 / -1; margin: 0; color: var(--muted); font-size: 16px; line-height: 1.3; }
table.metrics { border-collapse: collapse; font-size: 16px; line-height: 1.35; margin: 8px 0 0; width: 100%; }
table.metrics th, table.metrics td { padding: 0 3px; text-align: right; font-variant-numeric: tabular-nums;
                                     white-space: nowrap; }
table.metrics + table.metrics { margin-top: 6px; }
table.metrics th { color: var(--muted); font-weight: 500; }
table.metrics tr:first-child th { font-weight: 600; }
.result { font-weight: 700; font-size: 18px; margin-top: 6px; }
.result.pass { color: var(--pass); } .result.fail { color: var(--fail); }
ul.failures { color: var(--fail); font-size: 16px; font-weight: 400; text-align: left; padding-left: 18px;
              margin: 4px 0; }
.code-pair { display: grid; grid-template-columns: repeat(auto-fit, minmax(min(100%, 34em), 1fr)); gap: 12px;
             margin-top: 14px; }
.code-pair figure { margin: 0; min-width: 0; }
.code-pair figcaption { font-size: 16px; color: var(--muted); margin-bottom: 3px; }
.code-pair figcaption b { color: var(--ink); }
pre { margin: 0; background: var(--code); border: 1px solid var(--line); border-radius: 4px; padding: 8px 10px;
      font: 16px/1.4 ui-monospace, "DejaVu Sans Mono", Menlo, monospace; white-space: pre; overflow-x: auto; }
p.note { font-size: 16px; color: var(--muted); background: var(--code); border: 1px dashed var(--line);
         border-radius: 4px; padding: 8px 10px; margin: 0; }
footer { color: var(--muted); font-size: 16px; }
p.legend { font-size: 17px; max-width: 60em; }
#zoom { position: fixed; inset: 0; z-index: 10; background: rgba(12, 13, 16, .94); color: #fff;
        display: flex; flex-direction: column; align-items: center; justify-content: center; gap: 8px; }
#zoom[hidden] { display: none; }
#zoom .bar { display: flex; flex-wrap: wrap; gap: 8px; align-items: center; font-size: 18px; }
#zoom button { font: inherit; padding: 2px 10px; border-radius: 4px; border: 1px solid #888; background: #2a2d34;
               color: #fff; cursor: pointer; }
#zoom button[aria-pressed="true"] { background: #fff; color: #111; }
#zoom button:disabled { opacity: .3; cursor: default; }
#zoom img { width: min(94vw, calc(100vh - 80px)); height: auto; aspect-ratio: 1; }
#zoom img.diff { image-rendering: pixelated; }
""".replace("PANEL_SIZE", str(PANEL_SIZE))
"""The page's own CSS; :func:`token_css` follows it in the page."""

SCRIPT = """
(function () {
  var zoom = document.getElementById("zoom"), big = document.getElementById("zoom-image");
  var title = document.getElementById("zoom-title"), buttons = zoom.querySelectorAll("button[data-view]");
  var ORDER = Array.prototype.map.call(buttons, function (b) { return b.dataset.view; });
  var views = [], at = 0;
  function show(i) {
    at = (i + views.length) % views.length;
    big.src = views[at].getAttribute("href");
    big.alt = views[at].querySelector("img").alt;
    big.className = /diff$/.test(views[at].dataset.view) ? "diff" : "";
    buttons.forEach(function (b) {
      var here = views[at].dataset.view === b.dataset.view;
      b.setAttribute("aria-pressed", here ? "true" : "false");
      b.disabled = !views.some(function (v) { return v.dataset.view === b.dataset.view; });
    });
  }
  document.addEventListener("click", function (event) {
    var link = event.target.closest("a.view");
    if (!link) return;
    event.preventDefault();
    var panel = link.closest("article.panel");
    views = Array.prototype.slice.call(panel.querySelectorAll("a.view"));
    title.textContent = panel.dataset.label;
    zoom.hidden = false;
    show(views.indexOf(link));
  });
  buttons.forEach(function (b) {
    b.addEventListener("click", function (event) {
      event.stopPropagation();
      views.forEach(function (v, i) { if (v.dataset.view === b.dataset.view) show(i); });
    });
  });
  document.getElementById("zoom-close").addEventListener("click", function () { zoom.hidden = true; });
  zoom.addEventListener("click", function (event) { if (event.target === zoom) zoom.hidden = true; });
  document.addEventListener("keydown", function (event) {
    if (zoom.hidden) return;
    if (event.key === "Escape") zoom.hidden = true;
    else if (event.key === "ArrowRight" || event.key === " ") show(at + 1);
    else if (event.key === "ArrowLeft") show(at - 1);
    else if (/^[1-9]$/.test(event.key) && Number(event.key) <= ORDER.length) {
      var wanted = ORDER[Number(event.key) - 1];
      views.forEach(function (v, i) { if (v.dataset.view === wanted) show(i); });
    }
    else return;
    event.preventDefault();
  });
  var size = document.getElementById("panel-size");
  size.addEventListener("input", function () {
    document.documentElement.style.setProperty("--panel", size.value + "px");
  });
})();
"""

MAIN_VIEWS = ("wgpu", "moderngl", "diff")
"""The views every card has: WebGPU's image, OpenGL's and their difference."""
KEYED_VIEWS = 9
"""Keys 1 to 9 pick a view in the enlarged panel; any further view is a button and an arrow key away."""


def views(rows: Sequence[str]) -> tuple[str, ...]:
    """A card's views in order: the two APIs' and their difference, then each row's image and its difference."""
    return (*MAIN_VIEWS, *(kind for row in rows for kind in (row, f"{row}-diff")))


def view_label(kind: str) -> str:
    """What a view is called under its image."""
    if kind == "diff":
        return "difference"
    if kind.endswith("-diff"):
        return "its difference to WebGPU"
    return backend_names(kind).view


def zoom(rows: Sequence[str]) -> str:
    """The enlarged view: a button per view, numbered by its key (a view a panel lacks is disabled there)."""
    buttons = []
    for number, kind in enumerate(views(rows), 1):
        label = "difference" if kind == "diff" else "its difference" if kind.endswith("-diff") else None
        key = f"{number} " if number <= KEYED_VIEWS else ""
        shown = escape(label or backend_names(kind).button)
        buttons.append(f'<button data-view="{escape(kind, quote=True)}">{key}{shown}</button>')
    return (
        '<div id="zoom" hidden role="dialog" aria-label="enlarged panel"><div class="bar"><b id="zoom-title"></b>'
        f'{"".join(buttons)}<button id="zoom-close">close (Esc)</button></div>'
        '<img id="zoom-image" alt=""></div>'
    )


def highlighted(source: str, language: str) -> str:
    """``source`` as HTML spans of Pygments' token classes (styled by ``.hl`` in the CSS); the text
    is kept exactly, newlines and all. A Pygments without the language's lexer gives plain text."""
    formatter = _formatter()
    from pygments import highlight
    from pygments.lexers import get_lexer_by_name
    from pygments.util import ClassNotFound

    try:
        lexer = get_lexer_by_name(language, stripnl=False, ensurenl=False)
    except ClassNotFound:
        return escape(source)
    shown = highlight(source, lexer, formatter)
    # The lexer ends its last token with a newline the source may not have.
    return shown[:-1] if shown.endswith("\n") and not source.endswith("\n") else shown


ORDINALS = ("third", "fourth", "fifth", "sixth")


def legend(diff_levels: float, rows: Sequence[str] = (FIXED_FUNCTION,)) -> str:
    """How to read a figure, with the difference images' colours in the heat map's own words and
    a sentence for each row below the two APIs (``rows``, the report's)."""
    colours = escape(metrics.HEATMAP_LEGEND.format(floor=1, levels=diff_levels))
    text = (
        "How to read a figure: each card is one panel of the series: the WebGPU image on top, the OpenGL image "
        f"and their difference magnified ×{255 / diff_levels:.0f} below it ({colours})."
    )
    compared = ""
    for i, row in enumerate(rows):
        which = f"a {ORDINALS[i]} row" if i < len(ORDINALS) else "a further row"
        names = backend_names(row)
        if row == FIXED_FUNCTION:
            text += (
                f" A panel lit per vertex with Blinn-Phong or Lambert has {which}, {FIXED_FUNCTION_ROW}: the image "
                "OpenGL's own lighting draws from glLight and glMaterial state, and its difference to WebGPU; any "
                "other panel says in one line why the fixed function cannot draw it."
            )
            compared += (
                ", W–F, G–F and F–ref the fixed function with each API and with the reference "
                "(on WebGPU's G-buffer, as it has none)"
            )
        else:
            text += (
                f" Every panel has {which}, {names.view}: the image {names.noun} draws, and its difference to WebGPU."
            )
            letter = names.letter
            compared += f", W–{letter}, G–{letter} and {letter}–ref {names.noun} with each API and with the reference"
    if len(rows) > 1:
        compared += " (a row's table also compares it with the rows above it)"
    keys = min(len(views(rows)), KEYED_VIEWS)
    return (
        f"{text} Click an image to enlarge it; 1 to {keys} or the arrow keys switch views, Esc closes. "
        "Metrics: W–G compares WebGPU with OpenGL, W–ref and G–ref each API with the float64 reference on its own "
        f"pixels{compared}; max = largest channel difference in "
        "1/255; &gt;1/255 = share of compared pixels differing by more than 1/255; edge px = pixels one image "
        "covers and the other does not; PSNR in dB (∞ = identical); FLIP = mean perceptual error. A panel passes "
        "when every comparison is within its tolerance."
    )


def format_metric(name: str, value: Any) -> str:
    """How the page prints a metric (the exact value is in the cell's data-value)."""
    if value is None:
        return "∞" if name == "psnr" else "n/a"
    if name == "max_abs_255":
        return f"{value:.2f}"
    if name == "share_above_small":
        return f"{100 * value:.2f}%"
    if name == "coverage_mismatch":
        return f"{int(value)}"
    if name == "psnr":
        return f"{value:.1f}"
    if name == "flip_mean":
        return f"{value:.4f}"
    return escape(str(value))


def data_value(value: Any) -> str:
    """The exact JSON text of a value, for a data-value attribute."""
    return escape(json.dumps(value), quote=True)


def _status(passed: bool) -> str:
    return "PASS" if passed else "FAIL"


def _badge(passed: bool) -> str:
    return f'<span class="badge {_status(passed).lower()}">{_status(passed)}</span>'


def table_of(comparison: str, rows: Sequence[str]) -> str | None:
    """Which row's metrics table shows a comparison: the row of its later backend (one of two
    rows sits with the lower), or None for the two APIs' own table."""
    placed = [rows.index(name) for name in comparison.split(" vs ") if name in rows]
    return rows[max(placed)] if placed else None


def _metrics_table(panel: dict[str, Any], rows: Sequence[str], row: str | None = None) -> str:
    """Rows are metrics, columns the comparisons: narrow enough to sit under a panel's image. Each
    row below the two APIs gets a table of its own (``row``: its comparisons, :func:`table_of`),
    so that none is wider than the card; none when the panel has none."""
    comparisons = [k for k in panel["metrics"] if table_of(k, rows) == row]
    if not comparisons:
        return ""
    head = "".join(
        f'<th title="{escape(comparison_label(k), quote=True)}" '
        f'data-passed="{data_value(panel["metrics"][k].get("passed"))}">'
        f"{escape(short_comparison_label(k))}{'' if panel['metrics'][k].get('passed') else ' ✗'}</th>"
        for k in comparisons
    )
    css = "metrics" if row is None else f"metrics {escape(row, quote=True)}"
    rows = [f'<table class="{css}"><tr><th></th>{head}</tr>']
    for m, (label, meaning) in METRIC_LABELS.items():
        cells = "".join(
            f'<td data-comparison="{escape(k, quote=True)}" data-metric="{m}" '
            f'data-value="{data_value(panel["metrics"][k].get(m))}">'
            f"{format_metric(m, panel['metrics'][k].get(m))}</td>"
            for k in comparisons
        )
        rows.append(f'<tr><th title="{escape(meaning, quote=True)}">{escape(label)}</th>{cells}</tr>')
    rows.append("</table>")
    return "".join(rows)


def _view(panel: dict[str, Any], kind: str, diff_levels: float) -> str:
    src = panel["images"].get(kind)
    label = view_label(kind) + (f" ×{255 / diff_levels:.0f}" if kind.endswith("diff") else "")
    if not src:
        return f'<span class="missing">{escape(label)}: no image</span>'
    main = " main" if kind == "wgpu" else ""
    css = ' class="diff"' if kind.endswith("diff") else ""
    alt = f"{panel['label']}: {label}"
    return (
        f'<a class="view{main}" href="{escape(src, quote=True)}" data-view="{escape(kind, quote=True)}">'
        f'<img{css} src="{escape(src, quote=True)}" alt="{escape(alt, quote=True)}" '
        f'data-image="{escape(kind, quote=True)}">'
        f"{escape(label)}</a>"
    )


def _panel_card(figure_id: str, panel: dict[str, Any], diff_levels: float, fixed_row: bool, rows: Sequence[str]) -> str:
    """One panel's card: the two APIs, then each row of ``rows``. The fixed function's row is there
    only where it drew the panel; ``fixed_row``: its figure has one, so a refused panel says why.
    Every other row is always there (a missing image says so)."""
    status = _status(panel["passed"])
    failures = "".join(f"<li>{escape(f)}</li>" for f in panel["failures"])
    failures = f'<ul class="failures">{failures}</ul>' if failures else ""
    shown = "".join(_view(panel, kind, diff_levels) for kind in MAIN_VIEWS)
    fixed = panel.get("fixed_function") or {}
    for row in rows:
        if row != FIXED_FUNCTION or fixed.get("drawn"):
            shown += _view(panel, row, diff_levels) + _view(panel, f"{row}-diff", diff_levels)
        elif fixed_row and fixed.get("refused"):
            shown += (
                f'<p class="refused" data-fixed-function="refused" title="{escape(fixed["refused"], quote=True)}">'
                f"No fixed-function image: {escape(fixed['refused'].split(': ', 1)[-1])}</p>"
            )
    tables = _metrics_table(panel, rows) + "".join(_metrics_table(panel, rows, row) for row in rows)
    return (
        f'<article class="panel" id="{escape(figure_id + "-" + panel["id"], quote=True)}" '
        f'data-label="{escape(panel["label"], quote=True)}">'
        f'<h3>{escape(panel["label"])}</h3><div class="views">{shown}</div>'
        f"{tables}"
        f'<div class="result {status.lower()}" data-panel="{escape(panel["id"], quote=True)}" '
        f'data-status="{status}">{status}{failures}</div></article>'
    )


def _code_block(item: dict[str, Any], language: str) -> str:
    block = item[language]
    attrs = f'data-function="{escape(item["function"], quote=True)}" data-language="{language}"'
    if block["source"] is None:
        return (
            f"<figure {attrs}><figcaption><b>{LANGUAGE_LABELS[language]}</b></figcaption>"
            f'<p class="note">{escape(block["note"])}</p></figure>'
        )
    return (
        f"<figure {attrs}><figcaption><b>{LANGUAGE_LABELS[language]}</b> · "
        f"<code>{escape(item['function'])}</code> in {escape(block['file'])}</figcaption>"
        f'<pre class="hl"><code>{highlighted(block["source"], language)}</code></pre></figure>'
    )


def _calls_block(fixed: dict[str, Any]) -> str:
    """The C of a figure's fixed-function state calls (its first drawn panel's), highlighted as C."""
    calls = fixed["calls"]
    return (
        f'<figure data-function="scene_calls" data-language="c" data-panel="{escape(calls["panel"], quote=True)}">'
        f"<figcaption><b>{FIXED_FUNCTION_ROW}</b> · the state calls of “{escape(calls['label'])}”, "
        "from <code>fixed_function.scene_calls</code></figcaption>"
        f'<pre class="hl"><code>{highlighted(calls["source"], "c")}</code></pre></figure>'
    )


def _figure_section(number: int, fig: dict[str, Any], diff_levels: float, rows: Sequence[str]) -> str:
    fixed = fig.get("fixed_function") or {}
    fixed_row = bool(fixed.get("drawn"))
    cards = "".join(_panel_card(fig["id"], p, diff_levels, fixed_row, rows) for p in fig["panels"])
    code = "".join(
        f'<div class="code-pair">{_code_block(item, "wgsl")}{_code_block(item, "glsl")}'
        f"{_calls_block(fixed) if fixed_row and i == 0 else ''}</div>"
        for i, item in enumerate(fig["code"])
    )
    if fixed.get("note"):
        code += f'<p class="note" data-fixed-function="none">{escape(fixed["note"])}</p>'
    return (
        f'<section class="figure" id="{escape(fig["id"], quote=True)}" data-figure="{escape(fig["id"], quote=True)}" '
        f'data-status="{_status(fig["passed"])}">'
        f"<h2>{number}. {escape(fig['title'])} {_badge(fig['passed'])}</h2>"
        f'<p class="caption">{escape(fig["caption"])}</p>'
        f'<div class="panels">{cards}</div>{code}</section>'
    )


def render_html(report: dict[str, Any]) -> str:
    figures = report["figures"]
    failed = [f for f in figures if not f["passed"]]
    verdict = (
        "every figure passes its cross-check"
        if not failed
        else f"{len(failed)} of {len(figures)} figures fail: " + ", ".join(f["id"] for f in failed)
    )
    backends = "; ".join(f"{escape(name)}: {escape(desc)}" for name, desc in report["backends"].items())
    toc = "".join(
        f'<li><a href="#{escape(f["id"], quote=True)}">{i}. {escape(f["title"])}</a> {_badge(f["passed"])}</li>'
        for i, f in enumerate(figures, 1)
    )
    rows = report["rows"]
    sections = "".join(_figure_section(i, f, report["diff_levels"], rows) for i, f in enumerate(figures, 1))
    size = report["size"]
    note = (report.get("fixed_function") or {}).get("note")
    fixed_note = f'<p class="note" data-fixed-function="unavailable">{escape(note)}</p>' if note else ""
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{escape(report['title'])}</title><style>{CSS}{token_css()}</style></head>\n"
        f'<body data-status="{_status(report["passed"])}">'
        # The first screen is the title, one line of verdict and the first figure: a projector at
        # 1024x768 shows a figure at once. The reading guide and the list of figures are one
        # click away, folded (<details>), rather than the 700 px of text above the first image.
        f"<header><h1>{escape(report['title'])} {_badge(report['passed'])}</h1>"
        f'<p class="verdict">{len(figures)} figures, {report["panel_count"]} panels at {size[0]}×{size[1]}; '
        f"{verdict}.</p>"
        '<div class="folds"><details class="guide"><summary>How to read this page</summary>'
        "<p>PV112 lecture 5, <i>Lighting and materials</i>: each figure rendered by WebGPU (wgpu on Vulkan) and by "
        f"OpenGL (moderngl){_drawn_also(rows)}, the images "
        "compared pixel by pixel, and each compared with a float64 evaluation of the same equation on the same "
        "pixels. The magnified difference is black where the APIs agree exactly.</p>"
        f"<p>Rendered in {report['seconds']:.1f} s. Backends: {backends}. Generated by "
        f"{escape(report['generator'])} on {escape(report['created'])}; "
        'the same data is in <a href="report.json">report.json</a>.</p>'
        f'<p class="legend">{legend(report["diff_levels"], rows)}</p>{fixed_note}</details>'
        f'<details class="contents"><summary>The {len(figures)} figures</summary>'
        f'<nav><ol style="list-style:none;padding:0;margin:0">{toc}</ol></nav></details>'
        f'<label class="size">panel size <input type="range" id="panel-size" min="160" max="1200" step="20" '
        f'value="{PANEL_SIZE}"></label></div></header>\n'
        f"{sections}\n<footer><p>Rebuild with <code>wgpu-lighting gallery --out DIR{_backends_option(report)}</code>; "
        "docs/gallery.md says what each figure shows and how the panels are made.</p></footer>"
        f"{zoom(rows)}<script>{SCRIPT}</script></body></html>\n"
    )


def _drawn_also(rows: Sequence[str]) -> str:
    """The header's words for the rows below the two APIs."""
    return "".join(
        ", the per-vertex ones also by OpenGL's fixed-function lighting (glLight)"
        if row == FIXED_FUNCTION
        else f", also by {escape(backend_names(row).view)}"
        for row in rows
    )


def _backends_option(report: dict[str, Any]) -> str:
    """The --backends a gallery was asked for, to rebuild it; none for the default gallery."""
    asked = report.get("backends_asked")
    return escape(" --backends " + ",".join(asked)) if asked else ""


def _json_ready(value: Any) -> Any:
    """JSON has no infinity or NaN: write them as null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    return value


def write(report: dict[str, Any], folder: str | Path) -> dict[str, Path]:
    """report.json and index.html into ``folder``, each written atomically, from ``report``."""
    folder = Path(folder)
    data = _json_ready(report)
    return {
        "json": metrics.write_text(folder / "report.json", json.dumps(data, indent=1, ensure_ascii=False) + "\n"),
        "html": metrics.write_text(folder / "index.html", render_html(data)),
    }
