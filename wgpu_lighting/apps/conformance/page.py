"""The HTML matrix of a results document: scenes down, columns (backend, adapter, driver) across,
each cell the verdict at each sample count. A verdict is a link to its case's panel (the image,
the reference on its G-buffer, their difference, the metrics, what each rule excused and the
term the attribution names), shown by CSS ``:target`` alone: one file with relative image links,
no script, no server, nothing fetched from the network.
"""

from __future__ import annotations

import html
from collections.abc import Mapping
from typing import Any

from ...verify.metrics import HEATMAP_LEGEND

NOTHING_JUDGED = " \u2205"
STYLE = """
body{font-family:system-ui,sans-serif;margin:12px;font-size:14px}
table.matrix{border-collapse:collapse}
.matrix th,.matrix td{border:1px solid #bbb;padding:2px 4px;text-align:center;white-space:nowrap}
.matrix thead th{position:sticky;top:0;background:#eee;font-weight:normal;max-width:12em;white-space:normal;
vertical-align:top;font-size:12px}
.matrix th.scene{position:sticky;left:0;background:#f6f6f6;text-align:left;font-weight:normal}
.matrix a{display:inline-block;min-width:5.2em;margin:1px;padding:1px 3px;border-radius:3px;text-decoration:none;
color:#000;font-size:12px}
.pass{background:#9e9}.fail{background:#f66}.error{background:#c33;color:#fff!important}.stale{background:#fa4}
.xfail{background:#cbe}.flaky{background:#ee6}.skip{background:#ddd}.refused{background:#eee;color:#777!important}
.small{color:#555;font-size:12px}
@media (max-width:1400px){.matrix td a{display:block}.matrix thead th{max-width:9em}}
.case{display:none}
.case:target{display:block;position:fixed;inset:4% 6%;overflow:auto;background:#fff;border:2px solid #333;
padding:12px;box-shadow:0 0 0 100vmax rgba(0,0,0,.45);z-index:2}
.case img{width:256px;image-rendering:pixelated;border:1px solid #999}
.case figure{display:inline-block;margin:4px}
.case table td,.case table th{border:1px solid #ccc;padding:1px 6px;text-align:left}
.case table{border-collapse:collapse;margin:6px 0}
.close{float:right;font-size:18px}
"""


def matrix_page(document: Mapping[str, Any]) -> str:
    columns = document["columns"]
    cells: dict[tuple[str, str], list[tuple[int, Mapping[str, Any]]]] = {}
    for number, case in enumerate(document["cases"]):
        cells.setdefault((case["scene"], case["column"]), []).append((number, case))
    scenes = list(dict.fromkeys([*document["scenes"], *(case["scene"] for case in document["cases"])]))
    head = "".join(_column_head(column) for column in columns)
    rows = []
    for scene in scenes:
        row = "".join(_cell(cells.get((scene, column["key"]), [])) for column in columns)
        rows.append(f"<tr><th class='scene'>{html.escape(scene)}</th>{row}</tr>")
    panels = "".join(_panel(number, case) for number, case in enumerate(document["cases"]))
    summary = document["summary"]
    title = f"conformance: {'PASS' if summary['passed'] else 'FAIL'}"
    return (
        f"<!doctype html><html lang='en'><head><meta charset='utf-8'><title>{title}</title>"
        f"<style>{STYLE}</style></head><body><h1>{title}</h1>{_overview(document)}"
        f"<table class='matrix'><thead><tr><th class='scene'>scene</th>{head}</tr></thead>"
        f"<tbody>{''.join(rows)}</tbody></table>{_columns_table(document)}{panels}</body></html>\n"
    )


def _overview(document: Mapping[str, Any]) -> str:
    summary = document["summary"]
    counts = " ".join(
        f"<span class='{verdict}' style='padding:1px 4px'>{verdict} {count}</span>"
        for verdict, count in summary["verdicts"].items()
        if count
    )
    size = "x".join(map(str, document["size"]))
    shard = document["shard"]
    where = f"; shard {shard['index']}/{shard['count']}" if shard else ""
    merged = f"; merged from {', '.join(map(html.escape, document['merged_from']))}" if document["merged_from"] else ""
    unexpected = "".join(f"<li>{html.escape(line)}</li>" for line in summary["unexpected"][:50])
    missing = "".join(
        f"<li>{html.escape(u['backend'])}: did not start here: {html.escape(u['why'])}</li>"
        for u in document["unavailable"]
    )
    return (
        f"<p>{summary['cases']} cases at {size}, {document['workers']} worker(s), {document['wall_s']:.1f} s"
        f"{where}{merged}; expectations: {html.escape(str(document['expectations'] or 'none'))}</p><p>{counts}</p>"
        + (f"<p>Unexpected:</p><ul>{unexpected}</ul>" if unexpected else "")
        + (f"<ul>{missing}</ul>" if missing else "")
        + "<p class='small'>Each cell: the verdict at 1 and 4 samples; click one for its images and metrics. "
        "\u2205: the judge's rules left no pixel of it to judge (at 4 samples, every pixel lay next to a triangle "
        "edge).</p>"
    )


def _column_head(column: Mapping[str, Any]) -> str:
    tip = f"{column['adapter']} / {column['driver']} on {column['host']}"
    return (
        f"<th title='{html.escape(tip)}'><b>{html.escape(column['backend'])}</b><br>"
        f"<span class='small'>{html.escape(column['adapter'])}<br>{html.escape(column['driver'])}</span></th>"
    )


def _cell(cases: list[tuple[int, Mapping[str, Any]]]) -> str:
    links = "".join(
        f"<a class='{c['verdict']}' href='#case{n}' title='{html.escape(_tip(c))}'>"
        f"{c['samples']}\u00d7 {c['verdict']}{NOTHING_JUDGED if c['judged'] == 0 else ''}</a>"
        for n, c in sorted(cases, key=lambda item: item[1]["samples"])
    )
    return f"<td>{links or '<span class=small>-</span>'}</td>"


def _tip(case: Mapping[str, Any]) -> str:
    """A cell's tooltip: the case, and, where the rules left no pixel to judge, that it passed on nothing."""
    return case["id"] + ("; no pixel was left to judge (\u2205)" if case["judged"] == 0 else "")


def _panel(number: int, case: Mapping[str, Any]) -> str:
    figures = "".join(
        f"<figure><img loading='lazy' src='{html.escape(path)}' alt='{html.escape(role)}'>"
        f"<figcaption>{html.escape(role)}</figcaption></figure>"
        for role, path in case["images"].items()
    )
    legend = HEATMAP_LEGEND.format(floor=1, levels=8)  # run.images_of draws diff_heatmap's defaults
    legend = f"<p class='small'>difference: {html.escape(legend)}</p>" if "difference" in case["images"] else ""
    return (
        f"<section class='case' id='case{number}'><a class='close' href='#'>close \u00d7</a>"
        f"<h2>{html.escape(case['scene'])} on {html.escape(case['backend'])}, {case['samples']} sample(s): "
        f"<span class='{case['verdict']}'>{case['verdict']}</span></h2>"
        f"<p class='small'>{html.escape(case['column'])}</p>{_facts(case)}{figures}{legend}</section>"
    )


def _facts(case: Mapping[str, Any]) -> str:
    rows = [("outcome", case["outcome"]), ("attempts", case["attempts"]), ("wall time", f"{case['wall_s']:.3f} s")]
    if case["reason"]:
        rows.append(("why", case["reason"]))
    if case["expectation"]:
        expected = case["expectation"]
        rows.append(("expected", f"{expected['status']}: {expected['reason']} ({expected['where']})"))
    if case["gbuffer_source"] and case["gbuffer_source"] != case["backend"]:
        rows.append(("judged on", f"{case['gbuffer_source']}'s G-buffer"))
    found = case["metrics"] or {}
    for label, key, form in (("max difference", "max_abs_255", "{:.2f}/255"), ("PSNR", "psnr", "{:.1f} dB")):
        if found.get(key) is not None:
            rows.append((label, form.format(found[key])))
    if found:
        rows.append(("over 1/255", f"{found['above_small']} of {found['compared']} pixels"))
    if case["judged"] is not None:
        rows.append(("pixels judged", case["judged"]))
    excused = ", ".join(f"{rule} {count}" for rule, count in case["excused"].items() if count)
    rows.append(("excused by rule", excused or "none"))
    if case["attribution"]:
        named = case["attribution"]
        term = " ".join(str(named[key]) for key in ("term", "how") if named.get(key)) or named.get("note") or "?"
        rows.append(("attribution", f"{case['attribution']['pixels']} failing pixels: {term}"))
    body = "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(str(v))}</td></tr>" for k, v in rows)
    return f"<table>{body}</table>"


def _columns_table(document: Mapping[str, Any]) -> str:
    rows = "".join(
        f"<tr><td>{html.escape(c['backend'])}</td><td>{html.escape(c['adapter'])}</td><td>{html.escape(c['driver'])}</td>"
        f"<td>{html.escape(', '.join(f'{k} {v}' for k, v in c['versions'].items()))}</td>"
        f"<td>{html.escape(c['host'])}</td></tr>"
        for c in document["columns"]
    )
    return (
        "<h2>Columns</h2><table class='matrix'><thead><tr><th>backend</th><th>adapter</th><th>driver</th>"
        f"<th>versions</th><th>host</th></tr></thead><tbody>{rows}</tbody></table>"
    )
