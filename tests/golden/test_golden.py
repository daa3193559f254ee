"""A few committed pictures, compared on lavapipe only: they catch any change to what a scene
looks like (a scene edited in the registry, a shader's term dropped) that the cross-check and
the reference cannot, because both backends and the reference would change together.

Regenerate with `python tests/golden/update.py` when a change is meant to alter them."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from wgpu_lighting.scene.library import get_scene
from wgpu_lighting.verify.metrics import Tolerance, assert_images_match

pytestmark = pytest.mark.gpu

FOLDER = Path(__file__).resolve().parent
_spec = importlib.util.spec_from_file_location("golden_update", FOLDER / "update.py")
golden = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(golden)


def test_golden_images_are_made_on_lavapipe(renderer):
    # Other adapters round and rasterize differently; these pictures are lavapipe's.
    assert "llvmpipe" in renderer.description and "Vulkan" in renderer.description


@pytest.mark.parametrize("name", golden.SCENES)
def test_scene_looks_as_committed(renderer, name, tmp_path):
    expected = np.asarray(Image.open(FOLDER / f"{name}.png").convert("RGBA"))
    image = renderer.render(get_scene(name), golden.SIZE)
    # Same adapter, same code: the images should be identical; allow one level for a Mesa update.
    assert_images_match(
        image,
        expected,
        name,
        tmp_path,
        labels=("now", "committed"),
        tolerance=Tolerance(
            max_abs=1 / 255, small=0.5 / 255, max_share_above_small=0.0, max_share_coverage_mismatch=0.0
        ),
    )
