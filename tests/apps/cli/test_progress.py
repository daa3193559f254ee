"""Progress bars appear on a terminal only: a log or a CI job's stderr gets no bar (issue 17)."""

from __future__ import annotations

import io
import sys

import pytest

from wgpu_lighting.apps.bench import speed_error
from wgpu_lighting.apps.gallery import figures


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.mark.parametrize("stderr_is_a_terminal", [False, True])
def test_the_gallery_bar_only_on_a_terminal(monkeypatch, stderr_is_a_terminal):
    stream = Terminal() if stderr_is_a_terminal else io.StringIO()
    monkeypatch.setattr(sys, "stderr", stream)
    bar = figures._progress(3, True)
    assert (bar is not None) == stderr_is_a_terminal
    if bar is not None:
        bar.update(3)
        bar.close()
        assert "gallery" in stream.getvalue()
    assert figures._progress(3, False) is None  # --no-progress wins on a terminal too


@pytest.mark.parametrize("stderr_is_a_terminal", [False, True])
def test_the_bench_bar_only_on_a_terminal(monkeypatch, stderr_is_a_terminal):
    stream = Terminal() if stderr_is_a_terminal else io.StringIO()
    monkeypatch.setattr(sys, "stderr", stream)
    for progress in (None, True):
        bar = speed_error.progress_bar(2, progress)
        assert bar.disable == (not stderr_is_a_terminal)  # read before close(), which disables it
        bar.update(2)
        bar.close()
    bar = speed_error.progress_bar(2, False)
    assert bar.disable
    bar.close()
    assert ("bench" in stream.getvalue()) == stderr_is_a_terminal
