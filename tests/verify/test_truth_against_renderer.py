"""The analytic truth judging the wgpu renderer: per-vertex error falls as the mesh refines."""

from __future__ import annotations

import itertools
from dataclasses import replace

import pytest

from wgpu_lighting.apps.bench import speed_error as bench
from wgpu_lighting.verify import truth

pytestmark = pytest.mark.gpu


def test_finer_tessellation_never_increases_per_vertex_error(renderer):
    # The lecture's case: a close point light on a sphere lit per vertex. Each finer mesh is
    # at least as close to the truth, up to the noise of rasterization and 8-bit rounding. (Not
    # so for any two meshes: a coarse one whose vertex sits on the highlight can beat a finer
    # one whose vertices straddle it, so the meshes here refine one another.)
    point = replace(bench.BASE, frequency="per_vertex", resolution=128)
    reference_truth = truth.analytic_truth(bench.bench_scene(point), (128, 128))
    errors = []
    for segments in (6, 12, 24, 48, 96, 192):  # doubling: each mesh holds the vertices of the one before
        scene = bench.bench_scene(replace(point, tessellation=segments))
        image = renderer.render(scene, (128, 128))
        errors.append(bench.error_against(reference_truth, image, scene.background)["rmse_255"])
    noise = 0.25  # 1/255 units
    assert all(b <= a + noise for a, b in itertools.pairwise(errors)), errors
    assert errors[-1] < errors[0] / 4, errors
