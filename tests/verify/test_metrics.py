"""The image metrics on synthetic images: known differences give known numbers."""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest
from PIL import Image

from wgpu_lighting.verify.metrics import (
    HEATMAP_BELOW_FLOOR,
    HEATMAP_LEGEND,
    Tolerance,
    as_uint8,
    assert_images_match,
    compare,
    coverage_from_background,
    diff_heatmap,
    side_by_side,
    write_png,
)


def flat(value, shape=(10, 20)):
    return np.full(shape + (4,), value, dtype=np.uint8)


def test_identical_images_agree_exactly():
    a = np.random.default_rng(1).integers(0, 256, (16, 16, 4), dtype=np.uint8)
    result = compare(a, a.copy())
    assert result.passed
    assert result.max_abs == 0.0 and result.mean_abs == 0.0 and result.rmse == 0.0
    assert math.isinf(result.psnr) and result.to_dict()["psnr"] is None
    assert result.compared == 256 and result.above_small == 0
    assert result.flip_mean == pytest.approx(0.0, abs=1e-7)


def test_one_level_everywhere_gives_known_numbers():
    a, b = flat(100), flat(101)
    result = compare(a, b)
    assert result.max_abs_255 == pytest.approx(1.0)
    assert result.mean_abs == pytest.approx(1 / 255)
    assert result.rmse == pytest.approx(1 / 255)
    assert result.psnr == pytest.approx(20 * math.log10(255), abs=1e-9)
    assert result.above_small == 0  # "above 1/255" is strictly above
    assert result.passed


def test_share_of_pixels_above_small():
    a = flat(50, (10, 10))
    b = a.copy()
    b[0, :3, 0] = 52  # three pixels 2/255 off in one channel
    result = compare(a, b)
    assert result.above_small == 3 and result.share_above_small == pytest.approx(0.03)
    assert result.max_abs_255 == pytest.approx(2.0)
    assert result.mean_abs == pytest.approx(3 * 2 / 255 / 400)
    assert result.rmse == pytest.approx(math.sqrt(3 * (2 / 255) ** 2 / 400))
    assert result.worst_pixel == (0, 0)
    assert not result.passed and "differ by more than" in result.failures[0]
    assert compare(a, b, tolerance=Tolerance(max_share_above_small=0.03)).passed


def test_max_abs_rule():
    a = flat(10, (100, 100))
    b = a.copy()
    b[40, 60, 2] = 13  # one pixel, 3 levels: within the share, above max_abs
    result = compare(a, b)
    assert result.share_above_small == pytest.approx(1e-4)
    assert result.above_max == 1 and result.worst_pixel == (40, 60)
    assert [f for f in result.failures if f.startswith("max difference")]
    assert compare(a, b, tolerance=Tolerance(max_abs=3 / 255)).passed


def test_coverage_masks_exclude_one_sided_pixels():
    a, b = flat(0), flat(0)
    a[2:5, 2:5] = 200  # a 3x3 square
    b[2:5, 2:6] = 200  # one column wider
    bg = (0.0, 0.0, 0.0, 0.0)
    result = compare(a, b, background=bg)
    assert result.compared == 9 and result.only_a == 0 and result.only_b == 3
    assert result.max_abs == 0.0
    assert result.share_coverage_mismatch == pytest.approx(3 / 12)
    assert not result.passed and "covered by" in result.failures[0]
    assert compare(a, b, background=bg, tolerance=Tolerance(max_share_coverage_mismatch=0.25)).passed
    # explicit masks win over the background
    mask = np.zeros((10, 20), bool)
    mask[2:5, 2:5] = True
    assert compare(a, b, mask_a=mask, mask_b=mask).passed


def test_coverage_from_background_is_half_a_level():
    image = flat(0, (2, 2))
    image[0, 0, 0] = 1
    mask = coverage_from_background(image, (0.0, 0.0, 0.0, 0.0))
    assert mask.tolist() == [[True, False], [False, False]]
    assert coverage_from_background(flat(128, (1, 1)), (128 / 255, 128 / 255, 128 / 255, 128 / 255)).sum() == 0


def test_float_and_uint8_images_agree():
    rng = np.random.default_rng(3)
    f = rng.random((8, 8, 4))
    result = compare(f, as_uint8(f))
    assert result.max_abs <= 0.5 / 255 + 1e-12  # round to nearest
    assert result.passed


def test_nan_counts_as_a_full_difference():
    a = np.zeros((4, 4, 4))
    b = a.copy()
    b[1, 1, 0] = np.nan
    result = compare(a, b, flip=False)
    assert result.max_abs == 1.0 and not result.passed


def test_flip_grows_with_the_error():
    rng = np.random.default_rng(5)
    a = rng.integers(0, 256, (32, 32, 4), dtype=np.uint8)
    small = np.clip(a.astype(int) + 2, 0, 255).astype(np.uint8)
    large = np.clip(a.astype(int) + 60, 0, 255).astype(np.uint8)
    assert 0 < compare(a, small).flip_mean < compare(a, large).flip_mean
    assert compare(a, large, tolerance=Tolerance(max_abs=1, max_share_above_small=1, max_flip_mean=0.01)).failures


def test_flip_left_out_is_still_measured_where_a_tolerance_bounds_it():
    rng = np.random.default_rng(5)
    a = rng.integers(0, 256, (32, 32, 4), dtype=np.uint8)
    large = np.clip(a.astype(int) + 60, 0, 255).astype(np.uint8)
    assert compare(a, large, flip=False).flip_mean is None
    bounded = Tolerance(max_abs=1, max_share_above_small=1, max_flip_mean=0.01)
    measured = compare(a, large, tolerance=bounded, flip=False)
    assert measured.flip_mean == compare(a, large).flip_mean and measured.failures


def test_a_flip_bound_without_the_flip_extra_is_refused_not_skipped(monkeypatch):
    """The FLIP column may be n/a, but a tolerance that bounds FLIP must be checked: without
    flip-evaluator it is a MissingDependency naming the extra, never a silent pass."""
    from wgpu_lighting.errors import MissingDependency
    from wgpu_lighting.verify import metrics

    monkeypatch.setitem(sys.modules, "flip_evaluator", None)  # as if not installed
    monkeypatch.setattr(metrics.importlib.util, "find_spec", lambda name, *a: None)
    a = flat(0, (4, 4))
    assert compare(a, a).flip_mean is None and not metrics.flip_available()
    with pytest.raises(MissingDependency, match=r"pip install 'wgpu-lighting\[flip\]'"):
        compare(a, a, tolerance=Tolerance(max_flip_mean=0.01))


def test_shape_mismatch_is_an_error():
    with pytest.raises(ValueError, match="sizes differ"):
        compare(flat(0, (2, 2)), flat(0, (2, 3)))


def test_to_dict_is_json():
    result = compare(flat(1), flat(3))
    data = json.loads(json.dumps(result.to_dict()))
    assert data["passed"] is False and data["max_abs_255"] == pytest.approx(2.0)
    assert data["tolerance"]["small_255"] == pytest.approx(1.0)


def test_heatmap_and_side_by_side():
    a = flat(0, (4, 4))
    b = a.copy()
    b[0, 0, 0] = 1
    b[3, 3, 0] = 255
    mask = np.ones((4, 4), bool)
    mask_b = mask.copy()
    mask_b[2, 2] = False
    heat = diff_heatmap(a, b, mask_a=mask, mask_b=mask_b)
    assert heat.shape == (4, 4, 4) and heat.dtype == np.uint8
    assert heat[1, 1, :3].tolist() == [0, 0, 0]
    assert heat[0, 0, :3].tolist() == [41, 51, 107]  # one level: rounding, a dim blue, not red
    assert heat[3, 3, :3].tolist() == [255, 255, 255]
    assert heat[2, 2, :3].tolist() == [0, 255, 255]
    composite = side_by_side(a, b, heat, gap=2)
    assert composite.shape == (4, 16, 4)


def test_heatmap_ramp_starts_above_the_floor():
    """0.5/255 (unorm8 rounding against the float64 reference) and 1/255 are dim blue; the red
    that says "look here" starts above the floor and white is reached at ``levels``."""
    a = np.zeros((1, 6, 4))
    b = a.copy()
    b[0, :, 0] = np.array([0.0, 0.5, 1.0, 2.0, 8.0, 30.0]) / 255
    heat = diff_heatmap(a, b, levels=8.0, floor=1.0)[0, :, :3].tolist()
    blue = [round(c * 255) for c in HEATMAP_BELOW_FLOOR]
    assert heat[0] == [0, 0, 0] and heat[1] == blue and heat[2] == blue
    assert heat[3][0] == 255 and heat[3][2] == 0  # red-orange: above tolerance
    assert heat[4] == heat[5] == [255, 255, 255]
    assert diff_heatmap(a, b, floor=0.0)[0, 1, 0] > 200  # floor 0: every difference is on the ramp
    assert "dim blue" in HEATMAP_LEGEND.format(floor=1, levels=8)


def test_write_png_round_trips(tmp_path):
    image = np.random.default_rng(0).integers(0, 256, (5, 7, 4), dtype=np.uint8)
    path = write_png(tmp_path / "x" / "img.png", image)
    assert np.array_equal(np.asarray(Image.open(path)), image)
    assert [p.name for p in path.parent.iterdir()] == ["img.png"]  # no temporary left behind


def test_assert_images_match_writes_pictures_on_failure(tmp_path):
    a = flat(0, (8, 8))
    b = a.copy()
    b[4, 4] = 40
    assert_images_match(a, a, "same", tmp_path)
    assert not list(tmp_path.iterdir())
    with pytest.raises(AssertionError, match=r"max difference 40\.00/255"):
        assert_images_match(a, b, "case", tmp_path, labels=("wgpu", "gl"))
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["case-diff.png", "case-gl.png", "case-side-by-side.png", "case-wgpu.png"]


def test_near_toon_threshold_takes_one_tolerance_either_side():
    from wgpu_lighting.verify.metrics import TOON_THRESHOLD_TOLERANCE, near_toon_threshold

    half = 0.5 * TOON_THRESHOLD_TOLERANCE
    intensity = np.array([0.5 - half, 0.5 + half, 0.5 + 2 * TOON_THRESHOLD_TOLERANCE, 0.2, np.nan])
    assert near_toon_threshold(intensity, (0.9, 0.5, 0.2)).tolist() == [True, True, False, True, False]


@pytest.mark.parametrize("band_rows", [1, 3, 7])
def test_bands_of_rows_give_the_whole_images_figures_bit_for_bit(monkeypatch, band_rows):
    """compare, diff_heatmap, as_uint8 and coverage_from_background widen a band of rows at a
    time (IMAGE_BAND_ROWS, for compare's memory): every band size gives what the whole image
    gives, to the last bit of the mean and RMS (the covered pixels' differences are summed in the
    same order), on a uint8 image against a float one with NaN and values out of range."""
    from wgpu_lighting.verify import metrics

    rng = np.random.default_rng(7)
    rendered = rng.integers(0, 256, (23, 11, 4), dtype=np.uint8)
    reference = rendered / 255.0 + rng.normal(0.0, 0.01, rendered.shape)
    reference[3, 4, 1] = np.nan
    reference[9, 2] = 1.3
    covered = rng.random(rendered.shape[:2]) < 0.8
    other = rng.integers(0, 256, rendered.shape, dtype=np.uint8)

    def everything():
        return (
            compare(reference, rendered, mask_a=covered, mask_b=covered & (rendered[..., 0] > 9)),
            compare(rendered, other, background=(0.1, 0.2, 0.3, 1.0), flip=False),
            diff_heatmap(reference, rendered, mask_a=covered, mask_b=~covered),
            as_uint8(reference),
            coverage_from_background(rendered, (0.5, 0.5, 0.5, 1.0)),
        )

    monkeypatch.setattr(metrics, "IMAGE_BAND_ROWS", 10_000)
    whole = everything()
    assert whole[0].mean_abs > 0.0 and whole[0].compared > 100  # something to sum
    monkeypatch.setattr(metrics, "IMAGE_BAND_ROWS", band_rows)
    banded = everything()
    assert banded[:2] == whole[:2]  # every figure, exactly
    for found, expected in zip(banded[2:], whole[2:], strict=True):
        assert np.array_equal(found, expected)
