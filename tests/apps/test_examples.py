"""Every script in examples/ and the README's Python example run as a user would run them (and
benchmarks/gpu_normals.py, which was one)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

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


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(script: Path, tmp_path: Path):
    _run([str(script)], tmp_path)
    pngs = sorted(tmp_path.glob("*.png"))
    for png in pngs:
        _assert_lit_image(png)
    assert pngs, f"{script.name} wrote no image"


def test_the_gpu_normals_benchmark_runs(tmp_path: Path):
    printed = _run([str(ROOT / "benchmarks" / "gpu_normals.py"), "3"], tmp_path)
    assert "with_gpu_normals: a Mesh with normals" in printed


def test_readme_python_example_runs(tmp_path: Path):
    readme = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", readme, flags=re.S)
    assert blocks, "README.md has no Python example"
    (tmp_path / "readme_example.py").write_text(blocks[0])
    _run(["readme_example.py"], tmp_path)
    for png in tmp_path.glob("*.png"):
        _assert_lit_image(png)
    assert list(tmp_path.glob("*.png")), "the README example wrote no image"
