"""Speed against error of the many-light paths as the light count grows
(``wgpu-lighting bench-lights``).

For each light count, :func:`~wgpu_lighting.backends.wgpu.light_paths.many_lights` (seeded) is drawn by the
forward path (counts up to MAX_LIGHTS: the Lights uniform holds no more), the forward_list path
(the same render pass with the lights from the storage list: every count), the deferred path
(every light at every pixel: the exact all-lights result) and the tiled path at several epsilons.
Rounds alternate every configuration, so a shared machine's load falls on all of them alike;
the figures are medians. Error is against the deferred image: the largest difference in 1/255
steps on any pixel, and the share of pixels that differ by more than one step.
"""

from __future__ import annotations

import io
import os
import platform
import statistics
import sys
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
import wgpu

from ... import atomic
from ...backends.wgpu.device import open_gpu
from ...backends.wgpu.light_paths import LightPaths
from ...checks import format_number
from ...errors import SceneError
from ...scene.library import MAX_MANY_LIGHTS, many_lights
from ...scene.model import MAX_LIGHTS

COUNTS = (1, 4, 8, 16, 64, 256, 1024, 4096)
EPSILONS = (0.0, 1 / 255, 4 / 255, 16 / 255)


@dataclass
class Row:
    count: int
    path: str
    epsilon: float | None
    gpu_ms: float | None
    wall_ms: float
    max_error: float  # in 1/255 steps, against deferred
    share_above_1: float  # share of pixels more than one step off
    mean_tile_lights: float | None


def _config_names(count: int, paths: Sequence[str], epsilons: Sequence[float]) -> list[tuple[str, float | None]]:
    out: list[tuple[str, float | None]] = []
    if "forward" in paths and count <= MAX_LIGHTS:
        out.append(("forward", None))
    if "forward" in paths or "forward_list" in paths:
        out.append(("forward_list", None))
    if "deferred" in paths:
        out.append(("deferred", None))
    if "tiled" in paths:
        out += [("tiled", e) for e in epsilons]
    return out


def run(
    counts: Sequence[int] = COUNTS,
    epsilons: Sequence[float] = EPSILONS,
    *,
    size=(256, 256),
    rounds: int = 3,
    paths: Sequence[str] = ("forward", "forward_list", "deferred", "tiled"),
    seed: int = 0,
    progress=None,
) -> list[Row]:
    if max(counts, default=0) > MAX_MANY_LIGHTS:  # before the device opens
        raise SceneError("counts", f"{format_number(max(counts))} is more than MAX_MANY_LIGHTS ({MAX_MANY_LIGHTS})")
    lighting = LightPaths()
    rows = []
    for count in counts:
        lit = many_lights(count, seed)
        exact = lighting.render(lit, size, path="deferred").astype(int)
        covered = lighting.renderer.render_gbuffer(lit.scene, size).covered
        configs = _config_names(count, paths, epsilons)
        times: dict[tuple, list] = {c: [] for c in configs}
        images: dict[tuple, np.ndarray] = {}
        tile_lights: dict[tuple, float] = {}
        for c in configs:  # warm-up: pipelines, buffers, uploads
            lighting.render(lit, size, path=c[0], epsilon=c[1] or 0.0)
        for _ in range(rounds):
            for c in configs:
                images[c] = lighting.render(lit, size, path=c[0], epsilon=c[1] or 0.0)
                timing = lighting.last_timing
                assert timing is not None, "render() sets last_timing"
                times[c].append((timing.gpu_ms, timing.wall_ms))
                if c[0] == "tiled":
                    counts_ = lighting.tile_counts()
                    tile_lights[c] = float(counts_[counts_ > 0].mean()) if (counts_ > 0).any() else 0.0
        for c in configs:
            diff = np.abs(images[c].astype(int) - exact)[..., :3].max(-1)[covered]
            gpu = [t[0] for t in times[c] if t[0] is not None]
            rows.append(
                Row(
                    count,
                    c[0],
                    c[1],
                    statistics.median(gpu) if gpu else None,
                    statistics.median(t[1] for t in times[c]),
                    float(diff.max(initial=0)),
                    float((diff > 1).mean()) if diff.size else 0.0,
                    tile_lights.get(c),
                )
            )
            if progress:
                progress(rows[-1])
    return rows


def crossover(rows: Sequence[Row], epsilon: float) -> int | None:
    """The smallest light count from which tiled (at ``epsilon``) is faster (GPU time) than
    deferred at every measured count."""
    return faster_from(rows, "tiled", "deferred", epsilon)


def faster_from(
    rows: Sequence[Row], path: str, than: str, epsilon: float | None = None, than_epsilon: float | None = None
) -> int | None:
    """The smallest light count from which ``path`` (at ``epsilon``) is faster (GPU time) than
    ``than`` at every measured count where both were drawn."""
    by = {(r.count, r.path, r.epsilon): r for r in rows}
    counts = sorted(c for c in {r.count for r in rows} if (c, path, epsilon) in by and (c, than, than_epsilon) in by)
    faster = {c for c in counts if _ms(by[(c, path, epsilon)]) < _ms(by[(c, than, than_epsilon)])}
    for c in counts:
        if all(k in faster for k in counts if k >= c):
            return c
    return None


def _ms(row: Row) -> float:
    return row.gpu_ms if row.gpu_ms is not None else row.wall_ms


def machine() -> str:
    gpu = open_gpu(None)
    return (
        f"{platform.machine()}, {platform.processor() or 'cpu'} x{_cores()}, {gpu.description}, "
        f"wgpu {wgpu.__version__}, Python {platform.python_version()}, numpy {np.__version__}"
    )


def _cores() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def format_table(rows: Sequence[Row]) -> str:
    lines = [
        "| lights | path | epsilon | GPU ms | wall ms | max error (/255) | pixels > 1/255 | lights per tile |",
        "|---:|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        eps = "" if r.epsilon is None else ("0" if r.epsilon == 0 else f"{r.epsilon * 255:g}/255")
        gpu = "" if r.gpu_ms is None else f"{r.gpu_ms:.1f}"
        tiles = "" if r.mean_tile_lights is None else f"{r.mean_tile_lights:.1f}"
        lines.append(
            f"| {r.count} | {r.path} | {eps} | {gpu} | {r.wall_ms:.1f} | {r.max_error:.0f} | "
            f"{r.share_above_1:.2%} | {tiles} |"
        )
    return "\n".join(lines)


def plot(rows: Sequence[Row], path: str, title: str = "") -> bool:
    """Time and error against light count, one curve per path/epsilon, in the image format the
    extension of ``path`` names (atomic.write_image); False without matplotlib."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    series: dict[str, list[Row]] = {}
    for r in rows:
        label = r.path if r.epsilon is None else f"tiled, eps {r.epsilon * 255:g}/255"
        series.setdefault(label, []).append(r)
    fig, (ax_t, ax_e) = plt.subplots(1, 2, figsize=(11, 4.2))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for n, (label, rs) in enumerate(series.items()):
        rs = sorted(rs, key=lambda r: r.count)
        style = {"marker": "o", "label": label, "color": colours[n % len(colours)]}
        ax_t.plot([r.count for r in rs], [_ms(r) for r in rs], **style)
        if not label.startswith("deferred"):  # the reference itself
            ax_e.plot([r.count for r in rs], [max(r.max_error, 0.1) for r in rs], **style)
    for ax in (ax_t, ax_e):
        ax.set_xscale("log", base=2)
        ax.set_xlabel("lights")
        ax.grid(True, which="both", alpha=0.3)
    ax_t.set_yscale("log")
    ax_t.set_ylabel("GPU time per frame (ms, median)")
    ax_e.set_yscale("log")
    ax_e.set_ylabel("max error vs all lights (1/255 steps; 0 drawn at 0.1)")
    ax_t.legend(fontsize=8)
    ax_e.legend(fontsize=8)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=90)
    plt.close(fig)
    from PIL import Image

    atomic.write_image(path, np.asarray(Image.open(buffer).convert("RGBA")))
    return True


def report(rows: Sequence[Row], size, rounds: int) -> str:
    text = [
        f"machine: {machine()}",
        f"scene: many_lights(count, seed), {size[0]}x{size[1]}, {rounds} alternating rounds, medians",
        "",
        format_table(rows),
        "",
    ]
    for eps in sorted({r.epsilon for r in rows if r.path == "tiled" and r.epsilon is not None}):
        c = crossover(rows, eps)
        text.append(
            f"tiled (eps {eps * 255:g}/255) faster than deferred from {c} lights"
            if c
            else f"tiled (eps {eps * 255:g}/255) never consistently faster than deferred"
        )
        c = faster_from(rows, "tiled", "forward_list", eps)
        text.append(
            f"tiled (eps {eps * 255:g}/255) faster than forward_list from {c} lights"
            if c
            else f"tiled (eps {eps * 255:g}/255) never consistently faster than forward_list"
        )
    c = faster_from(rows, "forward_list", "deferred")
    text.append(
        f"forward_list faster than deferred from {c} lights"
        if c
        else "forward_list never consistently faster than deferred"
    )
    return "\n".join(text)


def rows_as_dicts(rows: Sequence[Row]) -> list[dict]:
    return [asdict(r) for r in rows]


if __name__ == "__main__":  # a quick run
    out = run(progress=lambda r: print(r, file=sys.stderr))
    print(report(out, (256, 256), 3))
