"""The curated API's three verbs: :func:`render`, :func:`compare` and :func:`live`, and what they
give back. ``import wgpu_lighting as wl`` reaches them as ``wl.render`` and so on (the package's
``__init__`` imports this module on first use, so ``import wgpu_lighting`` stays cheap).

Each result shows itself in a notebook: a :class:`~.frame.result.Frame` as its PNG, a
:class:`Comparison` as HTML (each backend's image, the reference, every pair's difference
magnified, the metrics, and the pixels each of the judge's rules excused), a :class:`LivePage` as
the live lecture page in an iframe (its HTML given inline through ``srcdoc``: no server, nothing
from the network) over a static snapshot of the scene for viewers that run no script.
"""

from __future__ import annotations

import base64
import io
import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from html import escape
from pathlib import Path
from typing import Any

import numpy as np

from .errors import SceneError, image_size
from .frame.result import Frame
from .scene.model import Scene

DIFFERENCE_GAIN = 32
"""How much a comparison's shown difference is magnified (the gallery's and the README's 32)."""
SceneLike = Scene | str | os.PathLike[str]


def as_scene(scene: SceneLike) -> Scene:
    """A Scene as it is; a string or path: a built-in scene's name, else a scene file (TOML) or a
    mesh file (framed, with a default lamp: scene.mesh_scene), as the command line reads them."""
    if isinstance(scene, Scene):
        return scene
    from .scene.library import SCENES, get_scene

    if isinstance(scene, str) and scene in SCENES:
        return get_scene(scene)
    if isinstance(scene, (str, os.PathLike)):
        from .scene.mesh_scene import kind_of_path, mesh_scene

        text = os.fspath(scene)
        if kind_of_path(text) == "mesh":
            return mesh_scene(text)
        if text.endswith(".toml") or os.path.lexists(text):
            from .scene.files import load_scene

            return load_scene(text)
        return get_scene(text)  # an unknown name: the error lists the close matches
    raise SceneError(
        "scene", f"expected a Scene, a built-in scene's name or a scene or mesh file's path, not {type(scene).__name__}"
    )


def png_bytes(image: np.ndarray) -> bytes:
    """An (H, W, 4) or (H, W, 3) uint8 image as PNG bytes."""
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image)).save(buffer, format="PNG")
    return buffer.getvalue()


def _data_uri(image: np.ndarray) -> str:
    return "data:image/png;base64," + base64.b64encode(png_bytes(image)).decode("ascii")


def render(
    scene: SceneLike,
    size: Sequence[int] = (256, 256),
    backend: str = "wgpu",
    *,
    msaa: int = 1,
    outputs: Sequence[str] = ("colour",),
) -> Frame:
    """Draw ``scene`` (a Scene, a built-in scene's name or a scene file) with the registered
    backend ``backend`` (one shared instance per name, made on first use) at ``size`` (width,
    height): a :class:`~.frame.result.Frame`, whose ``image`` is (H, W, 4) uint8 RGBA, top row
    first, and which shows itself as a PNG in a notebook. A backend that cannot start here raises
    BackendUnavailable saying what to install; one that cannot draw the scene, its SceneError."""
    from .backends import get_renderer
    from .frame.plan import plan_frame

    drawn = as_scene(scene)
    width, height = image_size(size)
    if drawn.camera.fit:  # framed for this frame's aspect, as the command line does
        from .scene.framing import fit_camera

        drawn = fit_camera(drawn, aspect=width / height)
    renderer = get_renderer(backend)
    refused = renderer.refusal(drawn)
    if refused is not None:
        raise refused
    make_plan = getattr(renderer, "plan", None)  # ours plan with their own normals and culling
    options: dict[str, Any] = {"samples": msaa, "outputs": tuple(outputs)}
    if callable(make_plan):
        plan = make_plan(drawn, (width, height), **options)
    else:
        plan = plan_frame(drawn, (width, height), **options)
    return renderer.render(plan)


@dataclass(frozen=True, eq=False)
class Comparison:
    """What :func:`compare` found: ``report`` is the judge's
    :class:`~.verify.crosscheck.CrossCheckReport`; ``passed`` and ``failures`` its verdict."""

    report: Any

    @property
    def passed(self) -> bool:
        return bool(self.report.passed)

    @property
    def failures(self) -> list[str]:
        return list(self.report.failures)

    @property
    def images(self) -> dict[str, np.ndarray]:
        """Each backend that drew: its (H, W, 4) uint8 image."""
        return {name: run.image for name, run in self.report.runs.items() if run.image is not None}

    def to_dict(self) -> dict[str, Any]:
        return self.report.to_dict()

    def __repr__(self) -> str:
        verdict = "PASS" if self.passed else "FAIL"
        return f"<Comparison of {', '.join(self.report.runs)} on {self.report.scene}: {verdict}>"

    def _repr_html_(self) -> str:
        return comparison_html(self)


def compare(
    scene: SceneLike,
    backends: Sequence[str] | None = None,
    size: Sequence[int] = (128, 128),
    *,
    msaa: int = 1,
) -> Comparison:
    """Draw ``scene`` with each of ``backends`` (compare's default set when None) and judge them
    against each other and the float64 reference, as ``wgpu-lighting compare`` does: a
    :class:`Comparison`, which shows itself as HTML in a notebook. A backend that cannot start is
    reported in it (and fails it), not raised."""
    from .backends import DEFAULT_COMPARE
    from .verify.crosscheck import crosscheck

    drawn = as_scene(scene)
    names = tuple(backends) if backends is not None else DEFAULT_COMPARE
    return Comparison(crosscheck(drawn, names, size, msaa=msaa))


def _difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| of the colour channels magnified DIFFERENCE_GAIN times, opaque, as uint8."""
    difference = np.abs(a[..., :3].astype(np.int32) - b[..., :3].astype(np.int32)) * DIFFERENCE_GAIN
    out = np.empty(a.shape[:2] + (4,), np.uint8)
    out[..., :3] = np.clip(difference, 0, 255)
    out[..., 3] = 255
    return out


def _reference_image(run: Any) -> np.ndarray | None:
    reference = getattr(run, "reference", None)
    if reference is None:
        return None
    return np.round(np.clip(np.asarray(reference, np.float64), 0.0, 1.0) * 255.0).astype(np.uint8)


def _figure(image: np.ndarray, caption: str, width: int) -> str:
    return (
        f'<figure style="display:inline-block;margin:0 8px 8px 0;text-align:center">'
        f'<img src="{_data_uri(image)}" width="{width}" style="image-rendering:pixelated" alt="{escape(caption)}">'
        f"<figcaption>{escape(caption)}</figcaption></figure>"
    )


def _number(value: Any) -> str:
    if isinstance(value, float):
        return "inf" if math.isinf(value) else f"{value:.4g}"
    return escape(str(value))


METRIC_COLUMNS = ("compared", "max_abs_255", "rmse", "psnr", "share_above_small", "flip_mean", "passed")


def _metric(values: dict[str, Any], column: str) -> str:
    """One cell of the metrics table: the JSON holds an infinite PSNR (equal images) as None."""
    if column == "psnr" and values.get("psnr") is None and values.get("compared"):
        return "inf"
    return _number(values.get(column))


def comparison_html(comparison: Comparison) -> str:
    """The comparison as one HTML fragment: the images, the magnified differences, the metrics,
    what each rule excused, and the verdict with its failures."""
    report = comparison.report
    data = report.to_dict()
    width = max(128, min(256, int(report.size[0])))
    verdict = "PASS" if comparison.passed else "FAIL"
    parts = [
        '<div class="wgpu-lighting-comparison">',
        f"<h3>{escape(str(report.scene))}: {escape(str(report.model))}, {escape(str(report.frequency))}, "
        f"{report.size[0]}x{report.size[1]}: <b>{verdict}</b></h3>",
        "<div>",
    ]
    for name, run in report.runs.items():
        if run.image is not None:
            parts.append(_figure(run.image, name, width))
        else:
            parts.append(f"<p><b>{escape(name)}</b>: did not draw ({escape(str(run.error or 'unavailable'))})</p>")
    references = [image for image in map(_reference_image, report.runs.values()) if image is not None]
    if references:  # each backend's reference is on its own G-buffer: the first one shown
        parts.append(_figure(references[0], "float64 reference", width))
    parts.append("</div><div>")
    for a, b in report.pairs:
        image_a, image_b = report.runs[a].image, report.runs[b].image
        if image_a is not None and image_b is not None:
            parts.append(_figure(_difference(image_a, image_b), f"|{a} - {b}| x {DIFFERENCE_GAIN}", width))
    parts.append("</div>")
    rows = [(label, values) for label, values in data.get("pairs", {}).items()]
    rows += [
        (f"{name} vs reference", run["vs_reference"])
        for name, run in data.get("backends", {}).items()
        if run.get("vs_reference") is not None
    ]
    parts.append("<table><tr><th>comparison</th>" + "".join(f"<th>{c}</th>" for c in METRIC_COLUMNS) + "</tr>")
    for label, values in rows:
        cells = "".join(f"<td>{_metric(values, column)}</td>" for column in METRIC_COLUMNS)
        parts.append(f"<tr><td>{escape(label)}</td>{cells}</tr>")
    parts.append("</table>")
    accounts = data.get("accounts") or {}
    named = list(data.get("rules") or [])  # the judge's order, then any rule only an account names
    rules = named + sorted({r for a in accounts.values() for r in (a.get("excused") or {})} - set(named))
    if accounts:
        parts.append(
            "<p>Pixels judged, and those each of the judge's rules excused "
            f"(rules: {escape(', '.join(data.get('rules') or []) or 'none')}):</p>"
        )
        parts.append("<table><tr><th>comparison</th><th>judged</th>" + "".join(f"<th>{escape(r)}</th>" for r in rules))
        parts.append("</tr>")
        for label, account in accounts.items():
            excused = account.get("excused") or {}
            cells = "".join(f"<td>{int(excused.get(rule, 0))}</td>" for rule in rules)
            parts.append(f"<tr><td>{escape(label)}</td><td>{_number(account.get('judged'))}</td>{cells}</tr>")
        parts.append("</table>")
    else:  # a report without per-rule accounts: the pixels it left out, as it counts them
        counted = {
            key: data[key]
            for key in ("excluded_ambiguous_pixels", "reference_splits", "snapped_edge_pixels")
            if key in data
        }
        parts.append(f"<p>Pixels excused: {escape(json.dumps(counted))}</p>")
    if comparison.failures:
        parts.append("<ul>" + "".join(f"<li>{escape(f)}</li>" for f in comparison.failures) + "</ul>")
    parts.append("</div>")
    return "\n".join(parts)


@dataclass(frozen=True, eq=False)
class LivePage:
    """The live lecture page of a scene: ``html`` the whole self-contained page, ``snapshot`` the
    scene drawn by the wgpu backend (what a viewer that runs no script shows)."""

    html: str
    snapshot: np.ndarray
    height: int = 820

    def iframe(self) -> str:
        """The page in an iframe (its HTML inline in ``srcdoc``) over the snapshot, which shows
        where the iframe is stripped (a viewer that renders no active content)."""
        return (
            f'<div style="position:relative;width:100%;height:{self.height}px">'
            f'<img src="{_data_uri(self.snapshot)}" alt="the scene, drawn by wgpu" '
            'style="position:absolute;left:0;top:0">'
            f'<iframe srcdoc="{escape(self.html, quote=True)}" title="wgpu-lighting live page" '
            'style="position:absolute;left:0;top:0;width:100%;height:100%;border:0;background:#fff">'
            "</iframe></div>"
        )

    def _repr_mimebundle_(self, include: Any = None, exclude: Any = None) -> dict[str, Any]:
        return {
            "text/html": self.iframe(),
            "image/png": base64.b64encode(png_bytes(self.snapshot)).decode("ascii"),
        }

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the page (it opens from disk) to ``path``."""
        from . import atomic

        atomic.write_text(path, self.html)
        return Path(path)


def live(scene: SceneLike, *, figures: bool = False, snapshot_size: Sequence[int] = (320, 240)) -> LivePage:
    """The live lecture page with ``scene`` as its first preset (and the gallery's figures after it
    when ``figures``): a :class:`LivePage`, shown inline in a notebook. Needs Pygments (the
    ``notebook`` or ``gallery`` extra) for the page's highlighted shader code."""
    from .extras import require

    require("pygments", "notebook", "wl.live (the live page's highlighted shader code)")
    from .apps.live import bundle, page

    drawn = as_scene(scene)
    html = page.render_html(bundle.page_data([(drawn, None)], figures=figures))
    frame = render(drawn, snapshot_size)
    assert frame.image is not None, "a colour plan's frame has its image"
    return LivePage(html, frame.image)
