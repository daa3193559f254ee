"""Image metrics for comparing two renderings of one scene, with a two-part tolerance.

Images are H x W x 4 (RGBA), uint8 or float in [0, 1], top row first. Every metric is in units
of the full range (1.0 = 255 levels); ``*_255`` properties give the same number in levels.

Only pixels covered in *both* images are compared channel by channel: along a silhouette the two
APIs may legally rasterize an edge pixel differently (docs/spec.md section 6), so a pixel covered by
one image only is counted apart and judged by its own share. Coverage comes from G-buffers when
the caller has them (``mask_a`` / ``mask_b``) or, failing that, from "differs from the
background colour" (:func:`coverage_from_background`), which misses a lit pixel that happens to
equal the background.

The tolerance has two parts, as in Filament's image tests: the largest per-channel difference
anywhere (``max_abs``) and the share of compared pixels allowed above a smaller one (``small``).
"""

from __future__ import annotations

import importlib.util
import math
import os
from collections.abc import Iterator, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import atomic
from ..extras import require

# Differences of uint8 images are multiples of 1/255 computed in float64; "above 1/255" must not
# catch 1/255 itself because of the last bit.
_EPS = 1e-6

TOON_THRESHOLD_TOLERANCE = 1e-4
"""Toon pixels whose float64 intensity is this close to a band threshold may fall in either band
on a GPU: its float32 intensity differs by rounding of P, N and L (about 1e-6, and a per-vertex
intensity interpolates a float32 value). Comparisons with the reference leave them out and
count them (:func:`near_toon_threshold`)."""


def near_toon_threshold(intensity: np.ndarray, thresholds: Sequence[float]) -> np.ndarray:
    """Where ``intensity`` (gbuffer_reference.toon_intensity_gbuffer's) is within TOON_THRESHOLD_TOLERANCE
    of one of ``thresholds`` (Lighting.toon_thresholds): the pixels float32 may put in either
    band. NaN (no reference) is near nothing."""
    intensity = np.asarray(intensity, dtype=np.float64)
    near = np.zeros(intensity.shape, dtype=bool)
    for threshold in thresholds:
        near |= np.abs(intensity - threshold) < TOON_THRESHOLD_TOLERANCE
    return near


MSAA_EDGE_MAX_255 = 128
"""The largest difference allowed between two backends' 4x MSAA resolve of an edge pixel, in
levels: two of the four samples on different surfaces (half the contrast, at most 127.5). One
straight edge moves at most one sample between the 4x pattern and its y-flip (64/255 at full
contrast); corners and thin features move more. Measured (docs/api-differences.md): 102/255 at
most over every built-in scene, per pixel and per vertex, on lavapipe and llvmpipe (three backends) at
256x256 (toon_bands_teapot per vertex: toon bands are high contrast), 67/255 without toon."""


@dataclass(frozen=True)
class Tolerance:
    """How far two images may differ and still agree.

    - ``max_abs``: the largest per-channel difference allowed on any pixel covered in both;
    - ``small`` and ``max_share_above_small``: the share of compared pixels whose largest
      channel difference exceeds ``small`` must not pass this;
    - ``max_share_coverage_mismatch``: pixels covered by one image only, as a share of the pixels
      covered by either (silhouette edges);
    - ``max_flip_mean``: an optional bound on the mean FLIP error over the compared pixels.

    The defaults are for backend against backend on the same machine: two compilers (naga + SPIR-V
    versus Mesa's GLSL front end) round float32 arithmetic differently, which moves a value across
    a unorm8 rounding boundary in a few pixels. Measured on every built-in scene and the 48-variant
    matrix: at most 1/255 and no pixel above 1/255 (docs/api-differences.md); the defaults allow one
    level more, and every planted bug in tests/verify/test_mutations.py exceeds them by far.
    """

    max_abs: float = 2 / 255
    small: float = 1 / 255
    max_share_above_small: float = 0.001
    max_share_coverage_mismatch: float = 0.002
    max_flip_mean: float | None = None

    @classmethod
    def reference(cls) -> Tolerance:
        """GPU (float32, unorm8) against the float64 reference on the GPU's own G-buffer pixels:
        the same bounds, and no one-sided pixels, since both sides use one G-buffer's coverage.
        Measured on the built-in scenes: at most 0.5/255, the unorm8 rounding itself."""
        return cls(max_share_coverage_mismatch=0.0)

    @classmethod
    def msaa_edges(cls) -> Tolerance:
        """Backend against backend on 4x MSAA edge pixels (crosscheck's ``edges``): each API places
        its sample pattern in its own, y-flipped, framebuffer coordinates, so an edge pixel
        resolves a different share of each surface. Only the largest difference is bounded;
        any share of edge pixels may exceed 1/255. Measured: see MSAA_EDGE_MAX_255."""
        return cls(
            max_abs=MSAA_EDGE_MAX_255 / 255,
            max_share_above_small=1.0,
            max_share_coverage_mismatch=0.0,
        )

    @classmethod
    def exact(cls) -> Tolerance:
        return cls(max_abs=0.0, small=0.0, max_share_above_small=0.0, max_share_coverage_mismatch=0.0)

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["max_abs_255"] = self.max_abs * 255
        out["small_255"] = self.small * 255
        return out


@dataclass(frozen=True)
class Comparison:
    """What :func:`compare` measured. Differences are per channel, in [0, 1] units, over the pixels
    covered in both images (``compared``); ``only_a`` / ``only_b`` are pixels one image covers
    and the other does not."""

    shape: tuple[int, int]
    compared: int
    only_a: int
    only_b: int
    max_abs: float
    mean_abs: float
    rmse: float
    psnr: float  # dB; inf when the images are equal on the compared pixels
    above_small: int
    above_max: int
    flip_mean: float | None  # None when flip_evaluator is not installed or nothing was compared
    worst_pixel: tuple[int, int] | None  # (row, column) of the largest difference, top row first
    tolerance: Tolerance = field(default_factory=Tolerance)

    @property
    def union(self) -> int:
        return self.compared + self.only_a + self.only_b

    @property
    def share_above_small(self) -> float:
        return self.above_small / self.compared if self.compared else 0.0

    @property
    def share_coverage_mismatch(self) -> float:
        return (self.only_a + self.only_b) / self.union if self.union else 0.0

    @property
    def max_abs_255(self) -> float:
        return self.max_abs * 255

    @property
    def failures(self) -> list[str]:
        """One line per tolerance rule broken; empty when the images agree."""
        tol = self.tolerance
        out = []
        if self.max_abs > tol.max_abs + _EPS:
            out.append(f"max difference {self.max_abs_255:.2f}/255 > {tol.max_abs * 255:.2f}/255 at {self.worst_pixel}")
        if self.share_above_small > tol.max_share_above_small:
            out.append(
                f"{self.above_small} pixels ({self.share_above_small:.4%}) differ by more than "
                f"{tol.small * 255:.2f}/255; at most {tol.max_share_above_small:.4%} allowed"
            )
        if self.share_coverage_mismatch > tol.max_share_coverage_mismatch:
            out.append(
                f"{self.only_a} pixels covered by the first image only and {self.only_b} by the second "
                f"({self.share_coverage_mismatch:.4%} > {tol.max_share_coverage_mismatch:.4%})"
            )
        if tol.max_flip_mean is not None and self.flip_mean is not None and self.flip_mean > tol.max_flip_mean:
            out.append(f"mean FLIP error {self.flip_mean:.5f} > {tol.max_flip_mean:.5f}")
        return out

    @property
    def passed(self) -> bool:
        return not self.failures

    def summary(self) -> str:
        flip = "n/a" if self.flip_mean is None else f"{self.flip_mean:.5f}"
        psnr = "inf" if math.isinf(self.psnr) else f"{self.psnr:.1f}"
        return (
            f"max {self.max_abs_255:.2f}/255, mean {self.mean_abs * 255:.4f}/255, RMSE {self.rmse * 255:.4f}/255, "
            f"PSNR {psnr} dB, above {self.tolerance.small * 255:g}/255: {self.above_small} "
            f"({self.share_above_small:.4%}), one-sided coverage {self.only_a}+{self.only_b}, "
            f"FLIP {flip}, compared {self.compared} px"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (PSNR of equal images is None: JSON has no infinity)."""
        return {
            "passed": self.passed,
            "failures": self.failures,
            "shape": list(self.shape),
            "compared": self.compared,
            "only_a": self.only_a,
            "only_b": self.only_b,
            "share_coverage_mismatch": self.share_coverage_mismatch,
            "max_abs": self.max_abs,
            "max_abs_255": self.max_abs_255,
            "mean_abs": self.mean_abs,
            "rmse": self.rmse,
            "psnr": None if math.isinf(self.psnr) else self.psnr,
            "above_small": self.above_small,
            "share_above_small": self.share_above_small,
            "above_max": self.above_max,
            "flip_mean": self.flip_mean,
            "worst_pixel": None if self.worst_pixel is None else list(self.worst_pixel),
            "tolerance": self.tolerance.to_dict(),
        }


IMAGE_BAND_ROWS = 256
"""Rows of an image that compare, diff_heatmap, as_uint8 and coverage_from_background widen to
float64 at once. Every step of theirs is per pixel (or, for compare's figures, over the pixels in
row order), so bands give the whole image's values bit for bit, and the float64 copies (32 bytes a
pixel for each side and for their difference, some 130 MB each at 2048x2048) stay a band's size."""


def row_bands(height: int, rows: int | None = None) -> Iterator[slice]:
    """Consecutive slices of ``rows`` rows (IMAGE_BAND_ROWS unless given) that cover ``height``
    rows, top first."""
    rows = IMAGE_BAND_ROWS if rows is None else rows  # read at the call: tests change it
    return (slice(top, min(top + rows, height)) for top in range(0, height, rows))


def image_array(image: np.ndarray) -> np.ndarray:
    """An H x W x 3 or 4 image of uint8 or float pixels as an array, unconverted; a ValueError
    for any other shape or type."""
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] not in (3, 4):
        raise ValueError(f"expected an H x W x 3 or 4 image, got shape {image.shape}")
    if image.dtype != np.uint8 and not np.issubdtype(image.dtype, np.floating):
        raise ValueError(f"expected uint8 or float pixels, got {image.dtype}")
    return image


def as_float(image: np.ndarray) -> np.ndarray:
    """An image as float64 in [0, 1]: uint8 is divided by 255, floats are taken as they are (a
    float64 one is returned itself, not copied: callers only read it). One image-sized array is
    made at most; callers that can, widen a band of rows at a time (:data:`IMAGE_BAND_ROWS`)."""
    image = image_array(image)
    if image.dtype == np.uint8:
        widened = image.astype(np.float64)
        widened /= 255.0  # in place: the same values as image / 255.0, without a second array
        return widened
    return np.asarray(image, dtype=np.float64)


def as_uint8(image: np.ndarray) -> np.ndarray:
    """An image as uint8, rounding floats to nearest as both APIs do when writing unorm8."""
    image = np.asarray(image)
    if image.dtype == np.uint8:
        return image
    if image.ndim < 2:
        return _rounded_to_uint8(image)
    out = np.empty(image.shape, dtype=np.uint8)
    for rows in row_bands(image.shape[0]):  # the clipped and scaled copies stay a band's size
        out[rows] = _rounded_to_uint8(image[rows])
    return out


def _rounded_to_uint8(values: np.ndarray) -> np.ndarray:
    return np.round(np.clip(np.nan_to_num(values, nan=0.0), 0.0, 1.0) * 255.0).astype(np.uint8)


def coverage_from_background(image: np.ndarray, background: Sequence[float] | np.ndarray) -> np.ndarray:
    """Pixels that differ from the background colour (RGBA or RGB in [0, 1]) in any channel by
    more than half a level. A lit pixel that equals the background counts as uncovered."""
    pixels = image_array(image)
    bg = np.asarray(background, dtype=np.float64)[: pixels.shape[2]]
    bg = np.round(bg * 255.0) / 255.0  # the background as it was stored
    covered = np.empty(pixels.shape[:2], dtype=bool)
    for rows in row_bands(pixels.shape[0]):
        covered[rows] = np.any(np.abs(as_float(pixels[rows]) - bg) > 0.5 / 255.0, axis=2)
    return covered


FLIP_HALO_PX = 32
"""Pixels around each band FLIP sees besides the band: more than its filters reach (at its
default 67 pixels a degree they reach under 10; a band's error map with 8 equals the whole
image's)."""
FLIP_BAND_ROWS = 256
"""Rows of the image FLIP evaluates at once."""


def flip_available() -> bool:
    """Whether the FLIP metric's package (the ``flip`` extra) is installed."""
    return importlib.util.find_spec("flip_evaluator") is not None


def _flip_mean(a: np.ndarray, b: np.ndarray, mask: np.ndarray) -> float | None:
    if not mask.any():
        return None
    try:
        import flip_evaluator
    except ImportError:
        return None
    # FLIP reads LDR pixels as display (sRGB-encoded) values, which is what our unorm8 targets hold.
    # It is evaluated in bands of rows over the mask's bounding box, each with FLIP_HALO_PX more
    # on every side: its filters reach fewer pixels than that, so each band's error map is the
    # whole image's there, and FLIP's own buffers (about 140 bytes a pixel) stay a band's size.
    rows, columns = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    left, right = max(int(columns[0]) - FLIP_HALO_PX, 0), min(int(columns[-1]) + 1 + FLIP_HALO_PX, mask.shape[1])
    total = 0.0
    for top in range(int(rows[0]), int(rows[-1]) + 1, FLIP_BAND_ROWS):
        bottom = min(top + FLIP_BAND_ROWS, int(rows[-1]) + 1)
        above, below = max(top - FLIP_HALO_PX, 0), min(bottom + FLIP_HALO_PX, mask.shape[0])
        ref, test = (
            np.ascontiguousarray(np.clip(as_float(image[above:below, left:right])[..., :3], 0.0, 1.0), np.float32)
            for image in (a, b)
        )
        error_map, _, _ = flip_evaluator.evaluate(ref, test, "LDR", applyMagma=False, computeMeanError=False)
        errors = np.asarray(error_map).reshape(below - above, right - left)[top - above : bottom - above]
        total += float(errors[mask[top:bottom, left:right]].sum(dtype=np.float64))
    return total / int(mask.sum())


def _coverage(mask_a, a, mask_b, b, shape, background) -> tuple[np.ndarray, np.ndarray]:
    """compare's two coverage masks: as given, else from the background colour, else everything;
    a mask given for one image only serves both."""

    def resolve(mask, image):
        if mask is not None:
            mask = np.asarray(mask, dtype=bool)
            if mask.shape != shape:
                raise ValueError(f"mask shape {mask.shape} does not match image {shape}")
            return mask
        if background is not None:
            return coverage_from_background(image, background)
        return None

    ma, mb = resolve(mask_a, a), resolve(mask_b, b)
    if ma is None and mb is None:
        ma = mb = np.ones(shape, dtype=bool)
    elif ma is None:
        ma = mb
    elif mb is None:
        mb = ma
    return ma, mb


def _statistics(a: np.ndarray, b: np.ndarray, channels: int, both: np.ndarray, tolerance: Tolerance):
    """compare's figures over the pixels ``both`` cover: max, mean and RMS difference, the worst
    pixel (row, column) and the pixels above ``small`` and ``max_abs``. The two images are widened
    and differenced a band of rows at a time; the covered pixels' differences are gathered in row
    order, as one array, so the mean and RMS sum the very values a whole-image difference would,
    in the same order."""
    if not both.any():
        return 0.0, 0.0, 0.0, None, 0, 0
    pixel_diff = np.empty(both.shape)
    d = np.empty((int(both.sum()), channels))  # the differences of the pixels ``both`` covers
    filled = 0
    for rows in row_bands(both.shape[0]):
        diff = np.subtract(as_float(a[rows])[..., :channels], as_float(b[rows])[..., :channels])
        np.abs(diff, out=diff)
        diff[np.isnan(diff)] = 1.0  # NaN in a float image is a difference, not a pass
        pixel_diff[rows] = diff.max(axis=2)
        taken = diff[both[rows]]
        d[filled : filled + len(taken)] = taken
        filled += len(taken)
    worst = np.where(both, pixel_diff, -1.0)
    row, column = np.unravel_index(int(np.argmax(worst)), both.shape)
    max_abs, mean_abs = float(d.max()), float(d.mean())
    np.multiply(d, d, out=d)  # squared in place: the values of d * d without a second array
    return (
        max_abs,
        mean_abs,
        float(math.sqrt(float(np.mean(d)))),
        (int(row), int(column)),
        int((pixel_diff[both] > tolerance.small + _EPS).sum()),
        int((pixel_diff[both] > tolerance.max_abs + _EPS).sum()),
    )


def compare(
    a: np.ndarray,
    b: np.ndarray,
    *,
    mask_a: np.ndarray | None = None,
    mask_b: np.ndarray | None = None,
    background: tuple[float, ...] | None = None,
    tolerance: Tolerance = Tolerance(),
    flip: bool = True,
) -> Comparison:
    """Compare image ``a`` (the reference side, for FLIP) with image ``b``.

    Coverage: ``mask_a`` / ``mask_b`` (H x W bool) when given, else from ``background`` when given,
    else every pixel is covered. A mask given for one image only serves both. ``flip`` False
    leaves the mean FLIP error out, unless ``tolerance`` bounds it: a bound is never skipped.
    """
    a, b = image_array(a), image_array(b)
    if a.shape[:2] != b.shape[:2]:
        raise ValueError(f"image sizes differ: {a.shape[:2]} and {b.shape[:2]}")
    channels = min(a.shape[2], b.shape[2])
    shape = a.shape[:2]

    ma, mb = _coverage(mask_a, a, mask_b, b, shape, background)
    both = ma & mb

    compared = int(both.sum())
    max_abs, mean_abs, rmse, worst_pixel, above_small, above_max = _statistics(a, b, channels, both, tolerance)
    if tolerance.max_flip_mean is not None:
        # a FLIP bound must be checked, never skipped for want of the metric: refuse without it
        require("flip_evaluator", "flip", "a tolerance with max_flip_mean")
    flip_mean = _flip_mean(a, b, both) if flip or tolerance.max_flip_mean is not None else None
    psnr = math.inf if rmse == 0.0 else 20.0 * math.log10(1.0 / rmse)
    return Comparison(
        shape=(int(shape[0]), int(shape[1])),
        compared=compared,
        only_a=int((ma & ~mb).sum()),
        only_b=int((mb & ~ma).sum()),
        max_abs=max_abs,
        mean_abs=mean_abs,
        rmse=rmse,
        psnr=psnr,
        above_small=above_small,
        above_max=above_max,
        flip_mean=flip_mean,
        worst_pixel=worst_pixel,
        tolerance=tolerance,
    )


# --- pictures of a difference -------------------------------------------------------------------


HEATMAP_BELOW_FLOOR = (0.16, 0.2, 0.42)
"""The dim blue of a difference no larger than the heat map's floor: rounding, within tolerance."""
HEATMAP_ONE_SIDED = (0.0, 1.0, 1.0)
"""Cyan: a pixel covered by one image only (a silhouette pixel)."""
HEATMAP_LEGEND = (
    "black: equal; dim blue: differs by at most {floor:g}/255 (unorm8 rounding, within tolerance); "
    "red, then yellow, then white: above {floor:g}/255, white from {levels:g}/255; "
    "cyan: a pixel only one image covers"
)
"""What the colours of :func:`diff_heatmap` mean; ``.format(floor=..., levels=...)`` in levels."""


def heatmap_scale(floor: float = 1.0, levels: float = 8.0) -> str:
    """The scale of a :func:`diff_heatmap` for a file name: ``ramp1to8`` is dim blue up to 1/255,
    then red to white at 8/255 (:data:`HEATMAP_LEGEND`), so a file read alone says its scale."""
    return f"ramp{floor:g}to{levels:g}"


def _ramp(t: np.ndarray) -> np.ndarray:
    """Black -> red -> yellow -> white for t in [0, 1]."""
    t = np.clip(t, 0.0, 1.0)
    r = np.clip(3.0 * t, 0.0, 1.0)
    g = np.clip(3.0 * t - 1.0, 0.0, 1.0)
    b = np.clip(3.0 * t - 2.0, 0.0, 1.0)
    return np.stack([r, g, b], axis=-1)


def diff_heatmap(
    a: np.ndarray,
    b: np.ndarray,
    *,
    mask_a: np.ndarray | None = None,
    mask_b: np.ndarray | None = None,
    levels: float = 8.0,
    floor: float = 1.0,
) -> np.ndarray:
    """H x W x 4 uint8: the largest channel difference, in levels of 1/255. Equal is black; a
    difference of at most ``floor`` levels (the tolerance's ``small``: rounding, and 0.5/255 is the
    unorm8 rounding against the float64 reference) is a dim blue, so that a passing comparison
    does not look like failure; above it the ramp starts at red and reaches white at ``levels``.
    Pixels covered by one image only are cyan. :data:`HEATMAP_LEGEND` says this in words.
    Drawn a band of rows at a time (:data:`IMAGE_BAND_ROWS`): every pixel's colour is its own."""
    a, b = image_array(a), image_array(b)
    channels = min(a.shape[2], b.shape[2])
    one_sided = None
    if mask_a is not None or mask_b is not None:
        ma = np.asarray(mask_a if mask_a is not None else mask_b, dtype=bool)
        mb = np.asarray(mask_b if mask_b is not None else mask_a, dtype=bool)
        one_sided = ma ^ mb
    out = np.empty(a.shape[:2] + (4,), dtype=np.uint8)
    for rows in row_bands(a.shape[0]):
        d = np.abs(as_float(a[rows])[..., :channels] - as_float(b[rows])[..., :channels])
        d = np.where(np.isnan(d), 1.0, d).max(axis=2) * 255.0
        above = d > floor + _EPS * 255.0
        span = max(levels - floor, 1e-9)
        t = np.where(above, 0.3 + 0.7 * np.clip((d - floor) / span, 0.0, 1.0), 0.0)
        rgb = _ramp(t)
        rgb[(d > _EPS * 255.0) & ~above] = HEATMAP_BELOW_FLOOR
        if one_sided is not None:
            rgb[one_sided[rows]] = HEATMAP_ONE_SIDED
        out[rows] = as_uint8(np.concatenate([rgb, np.ones(rgb.shape[:2] + (1,))], axis=2))
    return out


def side_by_side(
    *images: np.ndarray, gap: int = 4, gap_colour: tuple[int, int, int, int] = (128, 128, 128, 255)
) -> np.ndarray:
    """The images left to right with a grey gap, alpha made opaque so the PNG shows what is stored."""
    tiles = [as_uint8(np.asarray(i)) for i in images]
    tiles = [
        np.concatenate([t, np.full(t.shape[:2] + (1,), 255, np.uint8)], 2) if t.shape[2] == 3 else t for t in tiles
    ]
    height = max(t.shape[0] for t in tiles)
    parts = []
    for i, tile in enumerate(tiles):
        if i:
            parts.append(np.tile(np.array(gap_colour, np.uint8), (height, gap, 1)))
        pad = np.tile(np.array(gap_colour, np.uint8), (height, tile.shape[1], 1))
        pad[: tile.shape[0]] = tile
        pad[..., 3] = 255
        parts.append(pad)
    return np.concatenate(parts, axis=1)


def write_png(path: str | os.PathLike, image: np.ndarray) -> Path:
    """Write an image (top row first, uint8 or float in [0, 1]) as PNG atomically."""
    return atomic.write_png(path, as_uint8(np.asarray(image)))


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write a text file atomically."""
    return atomic.write_text(path, text)


def write_failure_images(
    a: np.ndarray,
    b: np.ndarray,
    name: str,
    out_dir: str | os.PathLike,
    *,
    mask_a: np.ndarray | None = None,
    mask_b: np.ndarray | None = None,
    labels: tuple[str, str] = ("a", "b"),
) -> dict[str, Path]:
    """Both images, the magnified difference and a side-by-side of the three, under ``out_dir``."""
    out = Path(out_dir)
    heat = diff_heatmap(a, b, mask_a=mask_a, mask_b=mask_b)
    return {
        labels[0]: write_png(out / f"{name}-{labels[0]}.png", a),
        labels[1]: write_png(out / f"{name}-{labels[1]}.png", b),
        "diff": write_png(out / f"{name}-diff.png", heat),
        "side_by_side": write_png(out / f"{name}-side-by-side.png", side_by_side(a, b, heat)),
    }


def assert_images_match(
    a: np.ndarray,
    b: np.ndarray,
    name: str,
    out_dir: str | os.PathLike,
    *,
    mask_a: np.ndarray | None = None,
    mask_b: np.ndarray | None = None,
    background: tuple[float, ...] | None = None,
    tolerance: Tolerance = Tolerance(),
    labels: tuple[str, str] = ("a", "b"),
) -> Comparison:
    """For tests: compare, and on failure write the images and their difference to ``out_dir``
    and raise AssertionError with the metrics and where the pictures are."""
    result = compare(a, b, mask_a=mask_a, mask_b=mask_b, background=background, tolerance=tolerance)
    if not result.passed:
        if mask_a is None and background is not None:
            mask_a = coverage_from_background(a, background)
        if mask_b is None and background is not None:
            mask_b = coverage_from_background(b, background)
        paths = write_failure_images(a, b, name, out_dir, mask_a=mask_a, mask_b=mask_b, labels=labels)
        raise AssertionError(
            f"{name}: {labels[0]} and {labels[1]} differ: "
            + "; ".join(result.failures)
            + f"\n  {result.summary()}\n  pictures: {paths['side_by_side']}"
        )
    return result
