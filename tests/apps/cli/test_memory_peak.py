"""compare's memory at 2048x2048 (issue 25), per pixel and per vertex: in a fresh process, its
maximum resident set stays under 2 GB (about 500 bytes a pixel with Python, numpy and the drivers
loaded) and under what apps/memory_budget.py estimates before it draws, so the estimate never
lets through a size that would not fit. benchmarks/memory_peaks.py measures every size; this
keeps the largest honest."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from wgpu_lighting.apps import memory_budget

pytestmark = [pytest.mark.slow, pytest.mark.gpu]

SIZE = (2048, 2048)
LIMIT_BYTES = 2_000_000_000


def peak_resident_bytes(argv: list[str]) -> tuple[int, str]:
    """The maximum resident set of one command line run in a child process (its own rusage, by
    wait4: another child of this worker cannot raise it), and what it printed."""
    child = subprocess.Popen(
        [sys.executable, "-m", "wgpu_lighting.apps.cli", *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    assert child.stdout is not None
    printed = child.stdout.read()
    _, status, usage = os.wait4(child.pid, 0)
    child.returncode = os.waitstatus_to_exitcode(status)  # reaped here: Popen must not wait again
    assert child.returncode == 0, printed[-3000:]
    return usage.ru_maxrss * 1024, printed  # Linux reports kilobytes


@pytest.mark.parametrize("form", [[], ["--per-vertex"]], ids=["per_pixel", "per_vertex"])
def test_compare_at_2048_fits_in_2_gb_and_under_its_estimate(form, tmp_path):
    width, height = SIZE
    peak, printed = peak_resident_bytes(
        ["compare", "default", *form, "--size", f"{width}x{height}", "--out", str(tmp_path / "report")]
    )
    assert "overall: PASS" in printed, printed[-3000:]
    estimate = memory_budget.estimate("compare", SIZE)
    assert peak <= estimate, f"peak {peak / 1e9:.2f} GB is above the estimate {estimate / 1e9:.2f} GB"
    assert peak < LIMIT_BYTES, f"peak {peak / 1e9:.2f} GB at {width}x{height}: {peak / (width * height):.0f} B/px"
