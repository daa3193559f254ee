"""wl.render, wl.compare and what they return, through the public API alone (issue 24): a scene
given every way a user has one, the Frame that shows and saves itself, the refusals by name."""

from __future__ import annotations

import io

import numpy as np
import pytest
import trimesh
from PIL import Image

import wgpu_lighting as wl

pytestmark = pytest.mark.gpu


def _lit(image: np.ndarray) -> bool:
    return int(image[..., :3].max()) - int(image[..., :3].min()) > 60


def test_a_scene_by_name_object_file_and_mesh_file_renders(tmp_path):
    sphere = tmp_path / "ball.obj"
    trimesh.creation.icosphere(subdivisions=2).export(sphere)
    scene_file = tmp_path / "scene.toml"
    wl.save_scene(wl.get_scene("light_point"), scene_file)
    for given in ("light_point", wl.get_scene("light_point"), scene_file, str(sphere)):
        frame = wl.render(given, size=(80, 60))
        assert isinstance(frame, wl.Frame) and frame.image.shape == (60, 80, 4) and _lit(frame.image), given
    by_name, by_file = wl.render("light_point", (80, 60)), wl.render(scene_file, (80, 60))
    assert np.array_equal(by_name.image, by_file.image)


def test_a_frame_shows_and_saves_its_image(tmp_path):
    frame = wl.render("default", size=(64, 48))
    shown = np.asarray(Image.open(io.BytesIO(frame._repr_png_())))
    assert np.array_equal(shown, frame.image)
    frame.save(tmp_path / "frame.png")
    assert np.array_equal(np.asarray(Image.open(tmp_path / "frame.png")), frame.image)
    assert repr(frame).startswith("<Frame 64x48: image;")


def test_a_frame_without_a_colour_image_shows_none_and_refuses_to_save(tmp_path):
    frame = wl.render("default", size=(32, 32), outputs=("float",))
    assert frame.image is None and frame.float_image.shape == (32, 32, 4) and frame._repr_png_() is None
    with pytest.raises(ValueError, match="no colour image"):
        frame.save(tmp_path / "x.png")


def test_refusals_name_what_is_wrong():
    with pytest.raises(ValueError, match="unknown backend 'no-such'"):
        wl.render("default", backend="no-such")
    with pytest.raises(wl.SceneError, match="frequency"):  # the fixed function lights per vertex only
        wl.render(wl.get_scene("default").with_lighting(frequency="per_pixel"), (32, 32), backend="fixed-function")
    with pytest.raises(wl.SceneError, match="expected a Scene"):
        wl.render(42)
    with pytest.raises(wl.RenderError, match="width and height must be at least 1"):
        wl.render("default", size=(0, 10))


def test_compare_judges_and_shows_every_backend():
    comparison = wl.compare("light_spot", backends=["wgpu", "moderngl"], size=(64, 64))
    assert comparison.passed and not comparison.failures
    assert set(comparison.images) == {"wgpu", "moderngl"}
    assert comparison.to_dict()["passed"] is True
    page = comparison._repr_html_()
    assert page.count("<img ") == 4 and "<b>PASS</b>" in page  # two images, the reference, the difference


def test_equal_images_show_an_infinite_psnr_not_none():
    """The JSON holds PSNR inf as None; the notebook's table says inf (wgpu and moderngl agree
    to the bit on light_spot at 128x128)."""
    page = wl.compare("light_spot", backends=["wgpu", "moderngl"], size=(128, 128))._repr_html_()
    assert "<td>inf</td>" in page and "<td>None</td>" not in page
