"""The live page's folder: ``index.html``, one file that opens straight from disk with nothing
fetched. The page data (:func:`wgpu_lighting.apps.live.bundle.page_data`) is embedded as JSON,
the renderer (``backends/browser/js``: webgpu.js, webgl2.js) and the page's own scripts
(``apps/live/js``) are inlined as classic scripts, since Chromium refuses module imports from
``file://``. The folder is built beside the old one and swapped in whole
(:func:`wgpu_lighting.atomic.replace_folder`), so a failed build leaves nothing half written.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from html import escape
from importlib.resources import files
from pathlib import Path
from typing import Any

from ... import atomic
from ...extras import require
from ...scene.model import Scene
from . import bundle

RENDERER_SCRIPTS = ("webgpu.js", "webgl2.js")
"""The browser backends' renderer (issue 15), in ``wgpu_lighting/backends/browser/js``."""
PAGE_SCRIPTS = ("packing.js", "state.js", "views.js", "controls.js", "live.js")
"""The page's own scripts, in ``apps/live/js``, in the order they must run."""
PAGE_FILES = frozenset({"index.html"})
"""What a live folder holds. The whole folder is replaced, so one holding anything else is refused."""


def _own_file(name: str) -> str:
    return files(__package__ or "wgpu_lighting.apps.live").joinpath(name).read_text(encoding="utf-8")


def _script_text(folder: Any, name: str) -> str:
    text = folder.joinpath(name).read_text(encoding="utf-8")
    if "</script" in text.lower():  # pragma: no cover - a guard for whoever edits the scripts
        raise ValueError(f"{name} holds '</script', which would end its inline <script> early")
    return text


def scripts() -> str:
    """Every script the page runs, inlined, renderer first."""
    renderer = files("wgpu_lighting.backends").joinpath("browser", "js")
    own = files(__package__ or "wgpu_lighting.apps.live").joinpath("js")
    parts = [(renderer, name) for name in RENDERER_SCRIPTS] + [(own, name) for name in PAGE_SCRIPTS]
    return "\n".join(f"<script>\n// ---- {name}\n{_script_text(folder, name)}\n</script>" for folder, name in parts)


def embedded_json(data: Any) -> str:
    """JSON safe inside <script type="application/json">: no "</" or "<!--" can end or confuse it."""
    return json.dumps(data, separators=(",", ":")).replace("</", "<\\/").replace("<!--", "\\u003c!--")


def render_html(data: dict[str, Any]) -> str:
    from ...verify.metrics import HEATMAP_LEGEND

    legend = HEATMAP_LEGEND.format(floor=data["heat"]["floor"], levels=data["heat"]["levels"]).split("; cyan")[0]
    formatters = require("pygments.formatters", "gallery", "the live page's highlighted shader code")
    css = _own_file("page.css") + formatters.HtmlFormatter().get_style_defs(".highlight")
    return (
        '<!doctype html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>Lighting and materials, live: WebGPU and WebGL2</title>\n<style>{css}</style>\n</head>\n<body>\n"
        + _own_file("page.html").replace("LEGEND", escape(legend))
        + f'<script type="application/json" id="live-data">{embedded_json(data)}</script>\n'
        + scripts()
        + "\n</body>\n</html>\n"
    )


def write_live_page(
    out_dir: str | os.PathLike, scenes: Sequence[tuple[Scene, str | None]] = (), figures: bool = True
) -> Path:
    """Build the page for ``scenes`` (each with the folder its mesh paths are relative to) and
    the gallery's figures into ``out_dir``; returns the path of index.html."""
    out = Path(out_dir)
    atomic.refuse_foreign_folder(out, PAGE_FILES, "a live page", label="--out ")
    html = render_html(bundle.page_data(scenes, figures))  # every error before the folder is touched

    def build(folder: Path) -> None:
        atomic.write_text(folder / "index.html", html)

    atomic.replace_folder(out, build)
    return out / "index.html"
