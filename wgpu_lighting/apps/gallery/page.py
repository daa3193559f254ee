"""The gallery's HTML page and report.json, both written from the dictionary
:func:`wgpu_lighting.apps.gallery.figures.run_gallery` builds.

The page opens straight from disk: relative image paths, inline CSS, no JavaScript. Every number
it shows also sits in a ``data-value`` attribute with the exact value of report.json, and every
figure, panel and code block carries its id, so a test (or a script) can read the page back.
"""

from __future__ import annotations

import json
import math
from html import escape
from pathlib import Path
from typing import Any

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
}
SHORT_COMPARISON_LABELS = {
    "wgpu vs moderngl": "W–G",
    "wgpu vs reference": "W–ref",
    "moderngl vs reference": "G–ref",
}
LANGUAGE_LABELS = {"wgsl": "WGSL (WebGPU)", "glsl": "GLSL (OpenGL)"}

CSS = """
:root { --ink: #1d1f24; --muted: #5c6270; --line: #d9dce3; --card: #ffffff; --page: #f3f4f7;
        --pass: #1f7a3a; --fail: #b3261e; --code: #f7f7f9; }
* { box-sizing: border-box; }
body { margin: 0; padding: 24px 32px 48px; font: 15px/1.45 system-ui, -apple-system, "Segoe UI", sans-serif;
       color: var(--ink); background: var(--page); }
h1 { font-size: 26px; margin: 0 0 4px; }
h2 { font-size: 20px; margin: 0 0 6px; display: flex; align-items: center; gap: 10px; }
header p { margin: 4px 0; color: var(--muted); }
.badge { display: inline-block; font-size: 12px; font-weight: 700; letter-spacing: .04em; padding: 2px 8px;
         border-radius: 10px; color: #fff; }
.badge.pass { background: var(--pass); } .badge.fail { background: var(--fail); }
nav { margin: 14px 0 22px; columns: 3; column-gap: 28px; }
nav a { color: var(--ink); text-decoration: none; } nav a:hover { text-decoration: underline; }
nav li { margin: 2px 0; break-inside: avoid; }
section.figure { background: var(--card); border: 1px solid var(--line); border-radius: 8px; padding: 18px 20px;
                 margin: 0 0 22px; }
p.caption { margin: 0 0 12px; max-width: 980px; }
.series { overflow-x: auto; }
table.panels { border-collapse: collapse; }
table.panels th, table.panels td { padding: 3px 6px; vertical-align: top; text-align: center; }
table.panels thead th { font-weight: 600; font-size: 13px; max-width: 210px; }
table.panels tbody th { text-align: right; font-weight: 600; font-size: 12px; color: var(--muted);
                        white-space: nowrap; vertical-align: middle; }
table.panels img { width: 200px; height: 200px; display: block; image-rendering: auto; border-radius: 3px; }
table.panels img.diff { image-rendering: pixelated; outline: 1px solid var(--line); }
table.metrics { border-collapse: collapse; font-size: 11px; line-height: 1.3; margin: 0 auto; width: 200px; }
table.metrics th, table.metrics td { padding: 0 2px; text-align: right; font-variant-numeric: tabular-nums;
                                     white-space: nowrap; }
table.metrics th { color: var(--muted); font-weight: 500; }
table.metrics tr:first-child th { text-align: right; font-weight: 600; }
td.result { font-weight: 700; font-size: 13px; }
td.result.pass { color: var(--pass); } td.result.fail { color: var(--fail); }
ul.failures { color: var(--fail); font-size: 12px; text-align: left; max-width: 200px; padding-left: 16px;
              margin: 4px 0; }
.code-pair { display: grid; grid-template-columns: 1fr 1fr; gap: 12px; margin-top: 12px; }
.code-pair figure { margin: 0; min-width: 0; }
.code-pair figcaption { font-size: 12px; color: var(--muted); margin-bottom: 3px; }
.code-pair figcaption b { color: var(--ink); }
pre { margin: 0; background: var(--code); border: 1px solid var(--line); border-radius: 4px; padding: 8px 10px;
      font: 12px/1.4 ui-monospace, "DejaVu Sans Mono", Menlo, monospace; white-space: pre-wrap;
      overflow-wrap: anywhere; }
p.note { font-size: 12px; color: var(--muted); background: var(--code); border: 1px dashed var(--line);
         border-radius: 4px; padding: 8px 10px; margin: 0; }
footer { color: var(--muted); font-size: 12px; }
p.legend { font-size: 13px; max-width: 1100px; }
"""


LEGEND = (
    "How to read a figure: each column is one panel of the series; the rows are the WebGPU image, the OpenGL image "
    "and their difference magnified (black: equal, red: 1/255, yellow: about 4/255, white: 8/255 or more, "
    "cyan: a silhouette pixel only one API covers). Metrics: W–G compares WebGPU with OpenGL, W–ref and G–ref "
    "each API with the float64 reference on its own pixels; max = largest channel difference in 1/255; "
    "&gt;1/255 = share of compared pixels differing by more than 1/255; edge px = pixels one image covers and the "
    "other does not; PSNR in dB (∞ = identical); FLIP = mean perceptual error. A panel passes when every "
    "comparison is within its tolerance."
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


def _metrics_table(panel: dict[str, Any]) -> str:
    """Rows are metrics, columns the comparisons: narrow enough to sit under a 200-pixel image."""
    comparisons = list(panel["metrics"])
    head = "".join(
        f'<th title="{escape(COMPARISON_LABELS.get(k, k), quote=True)}" '
        f'data-passed="{data_value(panel["metrics"][k].get("passed"))}">'
        f"{escape(SHORT_COMPARISON_LABELS.get(k, k))}{'' if panel['metrics'][k].get('passed') else ' ✗'}</th>"
        for k in comparisons
    )
    rows = [f'<table class="metrics"><tr><th></th>{head}</tr>']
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


def _image_cell(panel: dict[str, Any], kind: str, alt: str) -> str:
    src = panel["images"].get(kind)
    if not src:
        return '<td class="missing">no image</td>'
    css = ' class="diff"' if kind == "diff" else ""
    return (
        f'<td><img{css} src="{escape(src, quote=True)}" alt="{escape(alt, quote=True)}" '
        f'data-image="{kind}" loading="lazy"></td>'
    )


def _figure_section(number: int, fig: dict[str, Any], diff_levels: float) -> str:
    panels = fig["panels"]
    head = "".join(f'<th scope="col">{escape(p["label"])}</th>' for p in panels)
    rows = []
    for kind, label in (
        ("wgpu", "WebGPU"),
        ("moderngl", "OpenGL"),
        ("diff", f"|WebGPU − OpenGL|<br>×{255 / diff_levels:.0f}"),
    ):
        cells = "".join(_image_cell(p, kind, f"{p['label']}: {label}") for p in panels)
        rows.append(f'<tr><th scope="row">{label}</th>{cells}</tr>')
    rows.append('<tr><th scope="row">metrics</th>' + "".join(f"<td>{_metrics_table(p)}</td>" for p in panels) + "</tr>")
    results = []
    for p in panels:
        failures = "".join(f"<li>{escape(f)}</li>" for f in p["failures"])
        failures = f'<ul class="failures">{failures}</ul>' if failures else ""
        results.append(
            f'<td class="result {_status(p["passed"]).lower()}" data-panel="{escape(p["id"], quote=True)}" '
            f'data-status="{_status(p["passed"])}">{_status(p["passed"])}{failures}</td>'
        )
    rows.append('<tr><th scope="row">cross-check</th>' + "".join(results) + "</tr>")
    code = []
    for item in fig["code"]:
        parts = []
        for language in ("wgsl", "glsl"):
            block = item[language]
            attrs = f'data-function="{escape(item["function"], quote=True)}" data-language="{language}"'
            if block["source"] is None:
                parts.append(
                    f"<figure {attrs}><figcaption><b>{LANGUAGE_LABELS[language]}</b></figcaption>"
                    f'<p class="note">{escape(block["note"])}</p></figure>'
                )
            else:
                parts.append(
                    f"<figure {attrs}><figcaption><b>{LANGUAGE_LABELS[language]}</b> · "
                    f"<code>{escape(item['function'])}</code> in {escape(block['file'])}</figcaption>"
                    f"<pre><code>{escape(block['source'])}</code></pre></figure>"
                )
        code.append(f'<div class="code-pair">{"".join(parts)}</div>')
    return (
        f'<section class="figure" id="{escape(fig["id"], quote=True)}" data-figure="{escape(fig["id"], quote=True)}" '
        f'data-status="{_status(fig["passed"])}">'
        f"<h2>{number}. {escape(fig['title'])} {_badge(fig['passed'])}</h2>"
        f'<p class="caption">{escape(fig["caption"])}</p>'
        f'<div class="series"><table class="panels"><thead><tr><th></th>{head}</tr></thead>'
        f"<tbody>{''.join(rows)}</tbody></table></div>"
        f"{''.join(code)}</section>"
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
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{escape(report['title'])}</title><style>{CSS}</style></head>\n"
        f'<body data-status="{_status(report["passed"])}">'
        f"<header><h1>{escape(report['title'])} {_badge(report['passed'])}</h1>"
        "<p>PV112 lecture 5, <i>Lighting and materials</i>: each figure rendered by WebGPU (wgpu on Vulkan) and by "
        "OpenGL (moderngl), the two images compared pixel by pixel, and each compared with a float64 evaluation of "
        "the same equation on the same pixels. The magnified difference is black where the APIs agree exactly.</p>"
        f"<p>{len(figures)} figures, {report['panel_count']} panels at {size[0]}×{size[1]}, rendered in "
        f"{report['seconds']:.1f} s; {verdict}.</p>"
        f"<p>Backends: {backends}. Generated by {escape(report['generator'])} on {escape(report['created'])}; "
        'the same data is in <a href="report.json">report.json</a>.</p>'
        f'<p class="legend">{LEGEND}</p></header>'
        f'<nav><ol style="list-style:none;padding:0;margin:0">{toc}</ol></nav>\n'
        f"{sections}\n<footer><p>Rebuild with <code>wgpu-lighting gallery --out DIR</code>; "
        "docs/gallery.md says what each figure shows and how the panels are made.</p></footer>"
        "</body></html>\n"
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
