"""How much memory a command will take for its image size, checked before anything is drawn.

``compare`` holds every backend's image, float image and G-buffer, the reference on each and the
judge's masks at once, so its memory grows with the pixel count: measured with ``/usr/bin/time
-v`` (maximum resident set) on the ``default`` scene, three backends, lavapipe and llvmpipe; more
backends, and the browser backends with Chromium's processes, add their own share. A
size whose estimate exceeds the budget is refused with the largest square size that fits, rather
than found out by the kernel's OOM killer minutes later.

The budget is the memory this process can have now: the kernel's ``MemAvailable`` (what can be
allocated without swapping), lowered to what the cgroup's ``memory.max`` leaves (a container's
limit), and ``WGPU_LIGHTING_MEMORY_BUDGET`` (``2G``, ``1500M``, or bytes) replaces it. Elsewhere
than Linux: half the physical memory.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

from ..backends.contract import CACHED_TARGET_PIXELS
from ..errors import SceneError
from ..inputs import format_bytes

BUDGET_ENV = "WGPU_LIGHTING_MEMORY_BUDGET"

FIXED_BYTES = {"compare": 180 << 20, "render": 160 << 20}
"""Python, numpy, wgpu, Mesa's lavapipe and llvmpipe, loaded, before any pixel: the maximum
resident set at 16x16 (compare 178 MB, render 150 MB)."""

BYTES_PER_PIXEL = {"compare": 420, "render": 17}
"""Growth with the pixel count, measured (maximum resident set less the fixed part) and rounded
up: compare took 0.99 to 1.01 GB at 1448x1448 and 1.74 GB at 2048x2048, 370 to 390 a pixel, per
vertex 0.98 and 1.71 GB (the reference's per-vertex weights are solved a band at a time) (three images
and two G-buffers, the float64 reference on each G-buffer, what the drivers keep for the frame, the
judge's masks; its float64 copies of the images and its pair rules' bounds are a band of rows at
a time); render 8192x8192 took 1.24 GB, 16 a pixel (the colour target, its readback, the image
and the PNG encoder's rows)."""

BYTES_PER_CACHED_PIXEL = {"compare": 100, "render": 0}
"""Up to CACHED_TARGET_PIXELS (1024x1024) each renderer keeps its frame's render targets for the
next frame, and Mesa keeps what they took: compare 1024x1024 took 0.69 to 0.70 GB, 475 to 490 a pixel."""

BYTES_PER_EXTRA_SAMPLE = {"compare": 40, "render": 8}
"""Each sample past the first adds a multisampled colour and depth target (4 + 4 bytes) per
backend drawing it, while the frame is drawn."""

COMPARED_BACKENDS = 3
"""compare's BYTES_PER_PIXEL is for its default three backends (wgpu, moderngl, wgpu-gl) or fewer."""
BYTES_PER_MORE_BACKEND_PIXEL = 150
"""Each backend compared past COMPARED_BACKENDS: its images and G-buffer and the reference on it
(moderngl beside wgpu alone added 143 a pixel at 2048x2048)."""

BROWSER_BACKENDS = frozenset({"browser-webgpu", "browser-webgl2"})
BROWSER_FIXED_BYTES = {"compare": 560 << 20, "render": 400 << 20}
"""Chromium's processes and Playwright's driver, started, the first browser backend's (they share
one browser), summed over the processes (PSS): compare wgpu with both browsers at 16x16 took 0.71
GB, 0.53 GB more than without them; render 0.52 GB."""
BYTES_PER_BROWSER_PIXEL = {"compare": 200, "render": 50}
"""Each browser backend drawn, over a native one: its page's targets and read-backs in Chromium,
the slices they come back in and a G-buffer of its own the judge lights, over every process
(PSS): compare wgpu with both browsers took 2.29 GB at 1448x1448 and 3.62 GB at 2048x2048 (at
most 760 a pixel beyond the browsers' fixed part, against 420 + 2 x 200); render 4096x4096 took
1.54 GB (61 a pixel against 17 + 50)."""


def _browsers(backends: Sequence[str]) -> int:
    return sum(1 for name in backends if name in BROWSER_BACKENDS)


def _fixed(command: str, backends: Sequence[str]) -> int:
    return FIXED_BYTES[command] + (BROWSER_FIXED_BYTES[command] if _browsers(backends) else 0)


def _per_pixel(command: str, pixels: int, samples: int, backends: Sequence[str] = ()) -> int:
    cached = BYTES_PER_CACHED_PIXEL[command] if pixels <= CACHED_TARGET_PIXELS else 0
    more = max(len(backends) - COMPARED_BACKENDS, 0) * BYTES_PER_MORE_BACKEND_PIXEL if command == "compare" else 0
    browsers = _browsers(backends) * BYTES_PER_BROWSER_PIXEL[command]
    return BYTES_PER_PIXEL[command] + cached + more + browsers + BYTES_PER_EXTRA_SAMPLE[command] * (samples - 1)


def estimate(command: str, size: tuple[int, int], samples: int = 1, backends: Sequence[str] = ()) -> int:
    """Bytes ``command`` (compare or render) is expected to need at ``size`` and ``samples`` with
    ``backends`` (the names it draws with; none given: the command's default ones)."""
    pixels = size[0] * size[1]
    return _fixed(command, backends) + _per_pixel(command, pixels, samples, backends) * pixels


def _meminfo_available() -> int | None:
    try:
        with open("/proc/meminfo", encoding="ascii") as file:
            for line in file:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def _cgroup_left() -> int | None:
    """What the cgroup (v2) memory limit leaves this process's group, or None without a limit."""
    try:
        with open("/sys/fs/cgroup/memory.max", encoding="ascii") as file:
            limit = file.read().strip()
        if limit == "max":
            return None
        with open("/sys/fs/cgroup/memory.current", encoding="ascii") as file:
            used = int(file.read().strip())
        return max(int(limit) - used, 0)
    except (OSError, ValueError):
        return None


def parse_size(text: str) -> int:
    """``2G``, ``1500M``, ``512k`` (binary units) or a whole number of bytes."""
    units = {"k": 1 << 10, "m": 1 << 20, "g": 1 << 30, "t": 1 << 40}
    cleaned = text.strip().lower().removesuffix("b").removesuffix("i")
    scale = units.get(cleaned[-1:], 1)
    number = cleaned[:-1] if scale != 1 else cleaned
    try:
        value = float(number)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise SceneError(BUDGET_ENV, f"{text!r} is not a size such as 2G, 1500M or a number of bytes")
    return int(value * scale)


def budget() -> tuple[int, str]:
    """(bytes, what they are) of the memory a command may take (see the module)."""
    given = os.environ.get(BUDGET_ENV, "").strip()
    if given:
        return parse_size(given), f"{BUDGET_ENV}={given}"
    available = _meminfo_available()
    if available is None:
        pages, page_size = os.sysconf("SC_PHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
        return pages * page_size // 2, f"half the physical memory; {BUDGET_ENV} sets another"
    left = _cgroup_left()
    if left is not None and left < available:
        return left, f"what the cgroup's memory.max leaves; {BUDGET_ENV} sets another"
    return available, f"the memory available now (MemAvailable); {BUDGET_ENV} sets another"


def largest_square(command: str, limit: int, samples: int = 1, backends: Sequence[str] = ()) -> int:
    """The side of the largest square image ``command`` fits in ``limit`` bytes (0: none)."""
    room = limit - _fixed(command, backends)
    if room <= 0:
        return 0
    side = math.isqrt(room // _per_pixel(command, CACHED_TARGET_PIXELS + 1, samples, backends))
    if side * side <= CACHED_TARGET_PIXELS:  # small enough that the renderers keep their targets
        side = math.isqrt(room // _per_pixel(command, 1, samples, backends))
    return side


def check(
    command: str, size: tuple[int, int], samples: int = 1, option: str = "--size", backends: Sequence[str] = ()
) -> None:
    """A SceneError under ``option`` when ``command`` at ``size`` with ``backends`` would not fit
    the budget, naming the estimate, the budget and the largest square size that would fit."""
    need = estimate(command, size, samples, backends)
    limit, source = budget()
    if need <= limit:
        return
    side = largest_square(command, limit, samples, backends)
    fits = f"the largest square that fits is {side}x{side}" if side else "no image fits"
    per_pixel = _per_pixel(command, size[0] * size[1], samples, backends)
    raise SceneError(
        option,
        f"{size[0]}x{size[1]} would need about {format_bytes(need)} for {command} "
        f"({_fixed(command, backends) >> 20} MiB and {per_pixel} bytes a pixel), more than the memory budget of "
        f"{format_bytes(limit)} ({source}); {fits}",
    )
