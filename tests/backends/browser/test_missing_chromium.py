"""Without a Chromium the browser tests FAIL, never skip: a suite that passed without running
them would say nothing about the browser backends or the pages. Each test runs pytest on one
browser test in a subprocess whose WGPU_LIGHTING_CHROMIUM names no executable."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]

pytestmark = pytest.mark.browser

ONE_OF_EACH = [
    "tests/backends/browser/test_backends.py::test_both_apis_run_on_swiftshader",  # the backends' renderers
    "tests/apps/live/test_live_page_ports.py::test_the_scenes_cover_every_cull_decision",  # a page of ours
]


@pytest.mark.parametrize("test", ONE_OF_EACH, ids=["backend", "page"])
def test_a_missing_chromium_fails_the_browser_test(test, tmp_path):
    env = {**os.environ, "WGPU_LIGHTING_CHROMIUM": str(tmp_path / "no-chromium")}
    done = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", test],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    summary = done.stdout.strip().splitlines()[-1]
    assert done.returncode == 1, done.stdout[-2000:]
    assert ("1 failed" in summary or "1 error" in summary) and "skipped" not in summary, summary
    assert "no-chromium is not an executable file" in done.stdout, done.stdout[-2000:]
