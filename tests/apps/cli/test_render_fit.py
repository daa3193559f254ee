"""``render --fit``, ``camera.fit``, ``up_axis`` and a camera-placed light, judged on the rendered
image (issue 17): a mesh far off-centre and tiny fills a third of the frame, a z-up file stands
up, and a fitted mesh with a lamp on the camera is lit."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from PIL import Image

from wgpu_lighting.apps import cli

pytestmark = pytest.mark.gpu

BACKGROUND = 0


def covered(path) -> np.ndarray:
    """Which pixels the object covers (the background is black, the default grey material is not)."""
    rgb = np.asarray(Image.open(path).convert("RGB")).astype(int)
    return rgb.max(axis=2) > BACKGROUND


def extent(mask: np.ndarray) -> tuple[int, int]:
    """(width, height) in pixels of the covered pixels' bounding box."""
    rows, cols = np.nonzero(mask)
    return int(cols.max() - cols.min() + 1), int(rows.max() - rows.min() + 1)


def test_render_fit_makes_a_far_tiny_mesh_cover_a_third_of_the_frame(tmp_path, capsys):
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.004)
    sphere.apply_translation((250.0, -40.0, 90.0))
    sphere.export(tmp_path / "speck.obj")
    (tmp_path / "s.toml").write_text('[[objects]]\nmesh = { path = "speck.obj" }\n')
    assert cli.main(["render", str(tmp_path / "s.toml"), "-o", str(tmp_path / "as_is.png"), "--size", "96x64"]) == 0
    assert not covered(tmp_path / "as_is.png").any()  # out of the default view altogether
    argv = ["render", str(tmp_path / "s.toml"), "--fit", "-o", str(tmp_path / "fit.png"), "--size", "96x64"]
    assert cli.main(argv) == 0
    mask = covered(tmp_path / "fit.png")
    assert mask.mean() >= 1 / 3, mask.mean()
    width, height = extent(mask)
    assert height >= 0.85 * 64 and height <= 64 and width < 96  # the narrower side (height) holds it


def test_camera_fit_in_the_file_is_fitted_to_the_size_render_draws(tmp_path):
    trimesh.creation.icosphere(subdivisions=3, radius=30.0).export(tmp_path / "big.obj")
    (tmp_path / "s.toml").write_text('[camera]\nfit = true\n[[objects]]\nmesh = { path = "big.obj" }\n')
    assert cli.main(["render", str(tmp_path / "s.toml"), "-o", str(tmp_path / "tall.png"), "--size", "48x96"]) == 0
    mask = covered(tmp_path / "tall.png")
    width, height = extent(mask)
    assert 0.85 * 48 <= width <= 48 and height < 96  # a tall frame: the width is the narrower side
    assert not mask[0].any() and not mask[-1].any() and not mask[:, 0].any() and not mask[:, -1].any()


def test_a_z_up_file_stands_up_with_up_axis(tmp_path):
    trimesh.creation.box(extents=(0.3, 0.3, 2.0)).export(tmp_path / "post.obj")  # a post, tall along its z
    shapes = {}
    for up_axis in ("y", "z"):
        (tmp_path / f"{up_axis}.toml").write_text(
            "[camera]\nfit = true\neye = [4.0, 0.0, 0.0]\n"  # seen from the side, +y up in the image
            f'[[objects]]\nmesh = {{ path = "post.obj" }}\nup_axis = "{up_axis}"\n'
        )
        out = tmp_path / f"{up_axis}.png"
        assert cli.main(["render", str(tmp_path / f"{up_axis}.toml"), "-o", str(out), "--size", "64x64"]) == 0
        shapes[up_axis] = extent(covered(out))
    (lying_w, lying_h), (standing_w, standing_h) = shapes["y"], shapes["z"]
    assert lying_w > 3 * lying_h, shapes  # read as y-up, the post lies along the image's horizontal
    assert standing_h > 3 * standing_w, shapes


def test_a_fitted_mesh_with_a_lamp_on_the_camera_is_lit_from_the_viewers_side(tmp_path):
    trimesh.creation.icosphere(subdivisions=3, radius=0.05).export(tmp_path / "ball.obj")
    (tmp_path / "s.toml").write_text(
        "[camera]\nfit = true\neye = [0.0, 0.0, -3.0]\n"  # looking along +z: the default light (+z) is behind
        '[[lights]]\nkind = "point"\ncamera_offset = [0.0, 0.0, 0.0]\n'
        '[[objects]]\nmesh = { path = "ball.obj" }\n[objects.material]\ndiffuse = [0.8, 0.8, 0.8]\n'
    )
    assert cli.main(["render", str(tmp_path / "s.toml"), "-o", str(tmp_path / "lit.png"), "--size", "48x48"]) == 0
    rgb = np.asarray(Image.open(tmp_path / "lit.png").convert("RGB")).astype(int)
    centre = rgb[24, 24]
    assert centre.min() > 0.75 * 255, centre  # a headlight: the middle faces the lamp (0.2 ambient + 0.8 diffuse)
