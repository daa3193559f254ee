"""Every built-in scene passes `compare` on wgpu, moderngl and wgpu-gl, at the command's default
size and at 128x96 (issue 12, item 15b): 54 scenes x 2 sizes, three backends and the reference
each (measured: about 11 s of test time on lavapipe and llvmpipe, FLIP left out: the verdicts are
what it reads)."""

from __future__ import annotations

import pytest

from wgpu_lighting.scene.library import get_scene, scene_names
from wgpu_lighting.verify import crosscheck as cc

pytestmark = pytest.mark.gpu

SIZES = [(256, 256), (128, 96)]


@pytest.mark.slow
@pytest.mark.parametrize("size", SIZES, ids=[f"{w}x{h}" for w, h in SIZES])
@pytest.mark.parametrize("name", scene_names())
def test_every_built_in_scene_passes_compare_on_every_backend(name, size, tmp_path):
    report = cc.crosscheck(get_scene(name), backends=cc.DEFAULT_BACKENDS, size=size, flip=False)
    for backend in ("wgpu", "moderngl"):
        assert report.runs[backend].available, report.table()
    if not report.passed:
        cc.write_report(report, tmp_path)
    assert report.passed, report.table() + f"\npictures in {tmp_path}"
    if not report.runs["wgpu-gl"].available:
        pytest.skip(f"no wgpu OpenGL adapter here: {report.runs['wgpu-gl'].error}")
    assert len(report.pairs) == 3
