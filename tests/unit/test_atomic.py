"""Output files are written whole or not at all, with the mode a plain open() would give."""

import os

import numpy as np
import pytest
from PIL import Image

from wgpu_lighting import atomic


def test_a_png_is_written_whole_and_readable_by_others(tmp_path):
    path = atomic.write_png(tmp_path / "sub" / "a.png", np.full((3, 5, 4), 200, np.uint8))
    assert np.asarray(Image.open(path)).shape == (3, 5, 4)
    umask = os.umask(0)
    os.umask(umask)
    assert os.stat(path).st_mode & 0o777 == 0o666 & ~umask
    assert [p.name for p in path.parent.iterdir()] == ["a.png"]


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "report.json"
    target.write_text("old")

    def fail(file):
        file.write(b"half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        atomic.write_with(target, fail)
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["report.json"]


def test_a_float_image_is_refused_rather_than_wrapped(tmp_path):
    with pytest.raises(TypeError, match="uint8"):
        atomic.write_png(tmp_path / "f.png", np.zeros((2, 2, 4), np.float32))
    assert not list(tmp_path.iterdir())


def test_an_image_of_the_wrong_shape_is_refused_by_name(tmp_path):
    with pytest.raises(ValueError, match=r"HxW, HxWx3 or HxWx4 image, got shape \(2, 2, 2\)"):
        atomic.write_png(tmp_path / "two.png", np.zeros((2, 2, 2), np.uint8))
    assert not list(tmp_path.iterdir())
