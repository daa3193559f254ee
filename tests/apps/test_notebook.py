"""The example notebook (examples/lighting.ipynb) runs headless on this environment's kernel, and
each result displays itself (issue 24): the frame as a lit PNG of its size, the comparison as HTML
holding each image, the magnified difference, the metrics and the rules' counts, the live page
as an iframe holding the whole page inline, with a PNG snapshot for viewers that run no script."""

from __future__ import annotations

import base64
import html
import io
import re
from pathlib import Path

import nbformat
import numpy as np
import pytest
from nbclient import NotebookClient
from PIL import Image

pytestmark = [pytest.mark.xdist_group("notebook"), pytest.mark.gpu]

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOK = ROOT / "examples" / "lighting.ipynb"


@pytest.fixture(scope="module")
def executed(tmp_path_factory):
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    assert not any(cell.get("outputs") for cell in notebook.cells if cell.cell_type == "code"), (
        "the notebook is kept without outputs: the test makes them"
    )
    folder = tmp_path_factory.mktemp("notebook")
    NotebookClient(
        notebook, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(folder)}}
    ).execute()
    return {cell.source.strip(): cell.outputs for cell in notebook.cells if cell.cell_type == "code"}


def _result(executed, source_end: str) -> dict:
    """The data of the execute_result of the code cell whose source ends with ``source_end``."""
    (outputs,) = [outputs for source, outputs in executed.items() if source.endswith(source_end)]
    (result,) = [output for output in outputs if output.output_type == "execute_result"]
    return result["data"]


def _png(encoded: str) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(base64.b64decode(encoded))).convert("RGB")).astype(int)


def _lit(image: np.ndarray) -> bool:
    return image.max() - image.min() > 60  # a lit object shows a range of shades; a failed render is flat


def test_the_frame_shows_as_its_png(executed):
    data = _result(executed, "\nframe")
    image = _png(data["image/png"])
    assert image.shape == (240, 320, 3) and _lit(image)
    assert data["text/plain"].startswith("<Frame 320x240: image;")


def test_the_comparison_shows_images_difference_metrics_and_rules(executed):
    data = _result(executed, "\ncomparison")
    page = data["text/html"]
    images = re.findall(r'<img src="data:image/png;base64,([^"]+)"[^>]*alt="([^"]+)"', page)
    shown = {alt: _png(encoded) for encoded, alt in images}
    assert set(shown) == {"wgpu", "moderngl", "float64 reference", "|wgpu - moderngl| x 32"}
    assert all(image.shape == (128, 128, 3) for image in shown.values())
    assert _lit(shown["wgpu"]) and _lit(shown["moderngl"]) and _lit(shown["float64 reference"])
    assert "<b>PASS</b>" in page and "light_spot" in page
    for row in ("wgpu vs moderngl", "wgpu vs reference", "moderngl vs reference"):
        assert f"<tr><td>{row}</td>" in page
    assert "<th>max_abs_255</th>" in page and "<th>psnr</th>" in page
    assert "rules excused" in page and "<th>judged</th>" in page


def test_the_live_page_shows_inline_over_a_snapshot(executed):
    data = _result(executed, 'wl.live("light_spot")')
    frame = data["text/html"]
    srcdoc = re.search(r'<iframe srcdoc="([^"]*)"', frame)
    assert srcdoc, "no iframe with the page inline"
    page = html.unescape(srcdoc[1])
    assert page.startswith("<!doctype html>") and '<script type="application/json" id="live-data">' in page
    assert not re.search(r'<(?:script|link|img)[^>]+(?:src|href)="(?:https?:)?//', page), (
        "the page loads from the network"
    )
    snapshot = _png(data["image/png"])
    assert snapshot.shape == (240, 320, 3) and _lit(snapshot)
    assert f"base64,{data['image/png']}" in frame  # the same snapshot lies beneath the iframe
