"""The benchmark's error-against-time plots keep their tick labels apart (issue 17): a log axis
spanning less than a decade, as a quick run's times do, got a 10^x label on every minor tick."""

from __future__ import annotations

import pytest

from wgpu_lighting.apps.bench.speed_error import readable_log_ticks


@pytest.mark.parametrize("span", [(0.18, 6.5), (0.4, 1.3), (0.05, 400.0), (2.0, 2.2)])
def test_log_tick_labels_do_not_overlap(span):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(7.5, 5.2))
    try:
        axes.plot(span, (1.0, 2.0))
        axes.set_xscale("log")
        readable_log_ticks(axes.xaxis)
        figure.canvas.draw()
        renderer = figure.canvas.get_renderer()
        low, high = sorted(axes.get_xlim())
        labels = [
            t for t in axes.xaxis.get_ticklabels(which="both") if t.get_text() and low <= t.get_position()[0] <= high
        ]
        boxes = sorted((t.get_window_extent(renderer) for t in labels), key=lambda b: b.x0)
        assert len(boxes) >= 2 or span[1] / span[0] < 1.5, [t.get_text() for t in labels]
        for left, right in zip(boxes, boxes[1:], strict=False):
            assert left.x1 < right.x0, [t.get_text() for t in labels]
        assert all("^" not in t.get_text() and "times" not in t.get_text() for t in labels)  # plain numbers
    finally:
        plt.close(figure)
