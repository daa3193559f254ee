"""The gallery's HTML page and report.json, both written from the dictionary
:func:`wgpu_lighting.apps.gallery.figures.run_gallery` builds.

The page opens straight from disk: relative image paths, inline CSS, and code highlighted here
with Pygments, so it reads without JavaScript. It is meant to be projected: panels wrap into rows
that fit the window, type is at least 16 px, and a small inline script enlarges a panel to the
whole window (click an image; 1 to 5 or the arrow keys switch between its WebGPU, OpenGL and
difference views and, where the panel has them, its fixed-function image and difference; Esc
closes) and sets the panel size; without it, a click opens the PNG. Images load eagerly, so a
page opened at an anchor shows them. Every number it shows also sits in a ``data-value``
attribute with the exact value of report.json, and every figure, panel and code block carries
its id, so a test (or a script) can read the page back.
"""

from __future__ import annotations

import json
import math
from html import escape
from pathlib import Path
from typing import Any

from pygments import highlight
from pygments.formatters import HtmlFormatter
from pygments.lexers import get_lexer_by_name
from pygments.util import ClassNotFound

from ...verify import metrics

METRIC_LABELS = {
    "max_abs_255": ("max /255", "largest channel difference, in 1/255"),
    "share_above_small": (">1/255", "share of compared pixels differing by more than 1/255"),
    "coverage_mismatch": ("edge px", "pixels covered by one image only (silhouettes)"),
    "psnr": ("PSNR", "peak signal-to-noise ratio, dB"),
    "flip_mean": ("FLIP", "mean FLIP error (0 = identical)"),
}
COMPARISON_LABELS = {
    "wgpu vs moderngl": "WebGPU vs OpenGL",
    "wgpu vs reference": "WebGPU vs float64",
    "moderngl vs reference": "OpenGL vs float64",
    "wgpu vs fixed-function": "WebGPU vs the fixed function",
    "moderngl vs fixed-function": "OpenGL vs the fixed function",
    "fixed-function vs reference": "the fixed function vs float64",
}
SHORT_COMPARISON_LABELS = {
    "wgpu vs moderngl": "W–G",
    "wgpu vs reference": "W–ref",
    "moderngl vs reference": "G–ref",
    "wgpu vs fixed-function": "W–F",
    "moderngl vs fixed-function": "G–F",
    "fixed-function vs reference": "F–ref",
}
FIXED_FUNCTION_ROW = "OpenGL fixed function (glLight)"
LANGUAGE_LABELS = {"wgsl": "WGSL (WebGPU)", "glsl": "GLSL (OpenGL)", "c": FIXED_FUNCTION_ROW}

PANEL_SIZE = 320
"""The panel images' default width in CSS pixels; the page's size control changes it."""

_HIGHLIGHT = HtmlFormatter(style="default", nowrap=True)

CSS = (
    """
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
nav { margin: 14px 0 22px; columns: 18em; column-gap: 28px; }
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
table.metrics.fixed-function { margin-top: 6px; }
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
    + "\n".join(_HIGHLIGHT.get_token_style_defs(".hl"))
)

SCRIPT = """
(function () {
  var ORDER = ["wgpu", "moderngl", "diff", "fixed-function", "fixed-function-diff"];
  var zoom = document.getElementById("zoom"), big = document.getElementById("zoom-image");
  var title = document.getElementById("zoom-title"), buttons = zoom.querySelectorAll("button[data-view]");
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
    else if ("12345".indexOf(event.key) >= 0 && event.key.length === 1) {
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

ZOOM = (
    '<div id="zoom" hidden role="dialog" aria-label="enlarged panel"><div class="bar"><b id="zoom-title"></b>'
    '<button data-view="wgpu">1 WebGPU</button><button data-view="moderngl">2 OpenGL</button>'
    '<button data-view="diff">3 difference</button><button data-view="fixed-function">4 glLight</button>'
    '<button data-view="fixed-function-diff">5 its difference</button>'
    '<button id="zoom-close">close (Esc)</button></div>'
    '<img id="zoom-image" alt=""></div>'
)


def highlighted(source: str, language: str) -> str:
    """``source`` as HTML spans of Pygments' token classes (styled by ``.hl`` in the CSS); the text
    is kept exactly, newlines and all. A Pygments without the language's lexer gives plain text."""
    try:
        lexer = get_lexer_by_name(language, stripnl=False, ensurenl=False)
    except ClassNotFound:
        return escape(source)
    shown = highlight(source, lexer, _HIGHLIGHT)
    # The lexer ends its last token with a newline the source may not have.
    return shown[:-1] if shown.endswith("\n") and not source.endswith("\n") else shown


def legend(diff_levels: float) -> str:
    """How to read a figure, with the difference images' colours in the heat map's own words."""
    colours = escape(metrics.HEATMAP_LEGEND.format(floor=1, levels=diff_levels))
    return (
        "How to read a figure: each card is one panel of the series: the WebGPU image on top, the OpenGL image "
        f"and their difference magnified ×{255 / diff_levels:.0f} below it ({colours}). A panel lit per vertex "
        f"with Blinn-Phong or Lambert has a third row, {FIXED_FUNCTION_ROW}: the image OpenGL's own lighting "
        "draws from glLight and glMaterial state, and its difference to WebGPU; any other panel says in one line "
        "why the fixed function cannot draw it. Click an image to enlarge it; 1 to 5 or the arrow keys switch "
        "views, Esc closes. Metrics: W–G compares WebGPU with OpenGL, W–ref and G–ref each API with the float64 "
        "reference on its own pixels, W–F, G–F and F–ref the fixed function with each API and with the reference "
        "(on WebGPU's G-buffer, as it has none); max = largest channel difference in "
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


def _metrics_table(panel: dict[str, Any], fixed_function: bool = False) -> str:
    """Rows are metrics, columns the comparisons: narrow enough to sit under a panel's image. The
    fixed function's comparisons get a table of their own below (``fixed_function``), so that
    neither is wider than the card; none when the panel has none."""
    comparisons = [k for k in panel["metrics"] if ("fixed-function" in k) == fixed_function]
    if not comparisons:
        return ""
    head = "".join(
        f'<th title="{escape(COMPARISON_LABELS.get(k, k), quote=True)}" '
        f'data-passed="{data_value(panel["metrics"][k].get("passed"))}">'
        f"{escape(SHORT_COMPARISON_LABELS.get(k, k))}{'' if panel['metrics'][k].get('passed') else ' ✗'}</th>"
        for k in comparisons
    )
    css = "metrics fixed-function" if fixed_function else "metrics"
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


VIEW_LABELS = {
    "wgpu": "WebGPU",
    "moderngl": "OpenGL",
    "diff": "difference",
    "fixed-function": FIXED_FUNCTION_ROW,
    "fixed-function-diff": "its difference to WebGPU",
}
FIXED_FUNCTION_VIEWS = ("fixed-function", "fixed-function-diff")


def _view(panel: dict[str, Any], kind: str, diff_levels: float) -> str:
    src = panel["images"].get(kind)
    label = VIEW_LABELS[kind] + (f" ×{255 / diff_levels:.0f}" if kind.endswith("diff") else "")
    if not src:
        return f'<span class="missing">{escape(label)}: no image</span>'
    main = " main" if kind == "wgpu" else ""
    css = ' class="diff"' if kind.endswith("diff") else ""
    alt = f"{panel['label']}: {label}"
    return (
        f'<a class="view{main}" href="{escape(src, quote=True)}" data-view="{kind}">'
        f'<img{css} src="{escape(src, quote=True)}" alt="{escape(alt, quote=True)}" data-image="{kind}">'
        f"{escape(label)}</a>"
    )


def _panel_card(figure_id: str, panel: dict[str, Any], diff_levels: float, fixed_row: bool) -> str:
    """One panel's card; ``fixed_row``: its figure has a fixed-function row, so a refused panel says why."""
    status = _status(panel["passed"])
    failures = "".join(f"<li>{escape(f)}</li>" for f in panel["failures"])
    failures = f'<ul class="failures">{failures}</ul>' if failures else ""
    views = "".join(_view(panel, kind, diff_levels) for kind in VIEW_LABELS if kind not in FIXED_FUNCTION_VIEWS)
    fixed = panel.get("fixed_function") or {}
    if fixed.get("drawn"):
        views += "".join(_view(panel, kind, diff_levels) for kind in FIXED_FUNCTION_VIEWS)
    elif fixed_row and fixed.get("refused"):
        views += (
            f'<p class="refused" data-fixed-function="refused" title="{escape(fixed["refused"], quote=True)}">'
            f"No fixed-function image: {escape(fixed['refused'].split(': ', 1)[-1])}</p>"
        )
    return (
        f'<article class="panel" id="{escape(figure_id + "-" + panel["id"], quote=True)}" '
        f'data-label="{escape(panel["label"], quote=True)}">'
        f'<h3>{escape(panel["label"])}</h3><div class="views">{views}</div>'
        f"{_metrics_table(panel)}{_metrics_table(panel, fixed_function=True)}"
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


def _figure_section(number: int, fig: dict[str, Any], diff_levels: float) -> str:
    fixed = fig.get("fixed_function") or {}
    fixed_row = bool(fixed.get("drawn"))
    cards = "".join(_panel_card(fig["id"], p, diff_levels, fixed_row) for p in fig["panels"])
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
    sections = "".join(_figure_section(i, f, report["diff_levels"]) for i, f in enumerate(figures, 1))
    size = report["size"]
    note = (report.get("fixed_function") or {}).get("note")
    fixed_note = f'<p class="note" data-fixed-function="unavailable">{escape(note)}</p>' if note else ""
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{escape(report['title'])}</title><style>{CSS}</style></head>\n"
        f'<body data-status="{_status(report["passed"])}">'
        f"<header><h1>{escape(report['title'])} {_badge(report['passed'])}</h1>"
        "<p>PV112 lecture 5, <i>Lighting and materials</i>: each figure rendered by WebGPU (wgpu on Vulkan) and by "
        "OpenGL (moderngl), the per-vertex ones also by OpenGL's fixed-function lighting (glLight), the images "
        "compared pixel by pixel, and each compared with a float64 evaluation of the same equation on the same "
        "pixels. The magnified difference is black where the APIs agree exactly.</p>"
        f"<p>{len(figures)} figures, {report['panel_count']} panels at {size[0]}×{size[1]}, rendered in "
        f"{report['seconds']:.1f} s; {verdict}.</p>"
        f"<p>Backends: {backends}. Generated by {escape(report['generator'])} on {escape(report['created'])}; "
        'the same data is in <a href="report.json">report.json</a>.</p>'
        f'<p class="legend">{legend(report["diff_levels"])}</p>{fixed_note}'
        f'<label class="size">panel size <input type="range" id="panel-size" min="160" max="1200" step="20" '
        f'value="{PANEL_SIZE}"></label></header>'
        f'<nav><ol style="list-style:none;padding:0;margin:0">{toc}</ol></nav>\n'
        f"{sections}\n<footer><p>Rebuild with <code>wgpu-lighting gallery --out DIR</code>; "
        "docs/gallery.md says what each figure shows and how the panels are made.</p></footer>"
        f"{ZOOM}<script>{SCRIPT}</script></body></html>\n"
    )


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
