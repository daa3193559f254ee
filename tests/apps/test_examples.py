"""Every script in examples/ and the README's Python example run as a user would run them (and
benchmarks/gpu_normals.py, which was one), each judged for what it claims: the image it wrote is
the one the same scene gives through the API, bit for bit, and that scene passes against the
float64 reference (wl.compare, the judge of every backend)."""

from __future__ import annotations

import re
import runpy
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import wgpu_lighting as wl

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))


def _run(args: list[str], cwd: Path) -> str:
    done = subprocess.run([sys.executable, *args], cwd=cwd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, f"{args} failed:\n{done.stdout}\n{done.stderr}"
    return done.stdout


def _assert_lit_image(path: Path) -> None:
    image = np.asarray(Image.open(path).convert("RGB")).astype(int)
    # A lit object shows a range of shades; a blank or failed render is one flat colour.
    assert image.max() - image.min() > 60, f"{path.name} looks blank"


def test_there_are_examples():
    assert {p.stem for p in EXAMPLES} >= {"render_builtin", "custom_scene", "mesh_from_file"}


@pytest.mark.gpu
@pytest.mark.parametrize("script", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(script: Path, tmp_path: Path):
    _run([str(script)], tmp_path)
    pngs = sorted(tmp_path.glob("*.png"))
    for png in pngs:
        _assert_lit_image(png)
    assert pngs, f"{script.name} wrote no image"


@pytest.mark.gpu
def test_the_gpu_normals_benchmark_runs(tmp_path: Path):
    printed = _run([str(ROOT / "benchmarks" / "gpu_normals.py"), "3"], tmp_path)
    assert "with_gpu_normals: a Mesh with normals" in printed


@pytest.mark.gpu
def test_readme_python_example_runs(tmp_path: Path):
    readme = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", readme, flags=re.S)
    assert blocks, "README.md has no Python example"
    (tmp_path / "readme_example.py").write_text(blocks[0])
    _run(["readme_example.py"], tmp_path)
    for png in tmp_path.glob("*.png"):
        _assert_lit_image(png)
    assert list(tmp_path.glob("*.png")), "the README example wrote no image"


def _assert_same_image(path: Path, expected: np.ndarray) -> None:
    written = np.asarray(Image.open(path).convert("RGBA"))
    assert written.shape == expected.shape, (path.name, written.shape, expected.shape)
    differ = int(np.count_nonzero(np.any(written != expected, axis=-1)))
    assert differ == 0, f"{path.name}: {differ} pixels differ from the same scene rendered through the API"


def _assert_passes_the_reference(scene, size) -> None:
    comparison = wl.compare(scene, backends=["wgpu"], size=size)
    assert comparison.passed, comparison.failures


def _script_namespace(script: Path, folder: Path, monkeypatch, *args: str) -> dict:
    """The script run in this process (in ``folder``, with ``args``), for the scene it built."""
    monkeypatch.chdir(folder)
    monkeypatch.setattr(sys, "argv", [str(script), *args])
    return runpy.run_path(str(script), run_name="__main__")


@pytest.mark.gpu
def test_render_builtin_writes_the_builtin_scene_that_passes_the_reference(tmp_path, monkeypatch):
    _run([str(ROOT / "examples" / "render_builtin.py"), "light_spot", "spot.png"], tmp_path)
    _assert_same_image(tmp_path / "spot.png", wl.render("light_spot", size=(320, 240)).image)
    _assert_passes_the_reference(wl.get_scene("light_spot"), (320, 240))


@pytest.mark.gpu
def test_custom_scene_writes_both_frequencies_and_its_scene_passes_the_reference(tmp_path, monkeypatch):
    namespace = _script_namespace(ROOT / "examples" / "custom_scene.py", tmp_path, monkeypatch, "custom")
    scene, size = namespace["scene"], namespace["size"]
    for frequency in ("per_pixel", "per_vertex"):
        drawn = scene.with_lighting(frequency=frequency)
        _assert_same_image(tmp_path / f"custom_{frequency}.png", wl.render(drawn, size).image)
        _assert_passes_the_reference(drawn, size)


@pytest.mark.gpu
def test_mesh_from_file_writes_its_saved_scene_framed_and_lit(tmp_path):
    _run([str(ROOT / "examples" / "mesh_from_file.py")], tmp_path)
    scene = wl.load_scene(tmp_path / "capsule_scene.toml")  # the TOML it saved beside the mesh
    image = wl.render(scene, size=(256, 256)).image
    _assert_same_image(tmp_path / "mesh_from_file.png", image)
    _assert_passes_the_reference(scene, (256, 256))
    # framed: the capsule fills much of the view and is cut by no edge
    drawn = np.any(image[..., :3] != image[0, 0, :3], axis=-1)
    assert drawn.mean() > 0.2, f"the mesh covers {drawn.mean():.0%} of the image"
    assert not (drawn[0].any() or drawn[-1].any() or drawn[:, 0].any() or drawn[:, -1].any()), (
        "the mesh is cut by an edge"
    )


@pytest.mark.gpu
def test_the_readme_first_example_writes_the_spot_scene(tmp_path):
    readme = (ROOT / "README.md").read_text()
    first = re.findall(r"```python\n(.*?)```", readme, flags=re.S)[0]
    assert 'wl.render(wl.get_scene("light_spot"), size=(512, 512)).save("spot.png")' in first
    (tmp_path / "first.py").write_text(first)
    _run(["first.py"], tmp_path)
    _assert_same_image(tmp_path / "spot.png", wl.render(wl.get_scene("light_spot"), size=(512, 512)).image)
