"""benchmarks/overshading.py measures what docs/benchmark.md says about shading each pixel once
(issue 27): its invocation count and its shade-once prototypes must be right for its figures to
mean anything. These check what it draws and counts, never how long it takes."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

BENCHMARKS = Path(__file__).resolve().parents[3] / "benchmarks"

pytestmark = pytest.mark.gpu


@pytest.fixture(scope="module")
def overshading():
    sys.path.insert(0, str(BENCHMARKS))  # the benchmark imports its siblings (peer_common, raw_wgpu_peer)
    try:
        import overshading

        yield overshading
    finally:
        sys.path.remove(str(BENCHMARKS))


@pytest.mark.parametrize("rows_cols", [(8, 16), (40, 80)], ids=["big triangles", "small triangles"])
def test_every_shade_once_prototype_draws_the_forward_image(overshading, rows_cols):
    bench = overshading.Bench(*rows_cols, size=96)
    forward, _ = bench.frame("forward")
    lit = forward[..., :3].max(axis=-1) > 0
    assert 0.2 < lit.mean() < 0.9, "the sphere should cover part of the image"
    for mode in ("visibility", "visibility_unindexed", "visibility_fragment"):
        image, _ = bench.frame(mode)
        difference = np.abs(image.astype(int) - forward.astype(int)).max()
        assert difference <= 1, f"{mode} differs from the lit pass by {difference}/255"


def test_the_invocation_count_grows_as_triangles_shrink(overshading):
    # Each covered pixel runs the fragment stage at least once; pixel-sized triangles run whole
    # quads for each, so the count per covered pixel rises with the tessellation.
    per_pixel = []
    for rows_cols in [(4, 8), (60, 120)]:
        bench = overshading.Bench(*rows_cols, size=96)
        image, invocations = bench.frame("forward", count_invocations=True)
        covered = int((image[..., :3].max(axis=-1) > 0).sum())
        assert invocations >= covered
        per_pixel.append(invocations / covered)
    assert per_pixel[1] > 1.5 * per_pixel[0], per_pixel
