"""The wheel, installed into a fresh venv with the core alone (issue 24): it holds the shaders
(wgsl/, glsl/) and the pages' scripts, pulls none of the extras' packages, renders the README's
example, a built-in scene and TOML scenes with mesh files in every claimed format, and every
missing extra says which command brings it (the command line: exit 2 and the pip command;
Python: BackendUnavailable or MissingDependency).

The venv's packages come from PyPI (pip's cache makes a rerun quick); the wheel is built from a
copy of the sources, so the build leaves nothing in the tree.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import trimesh
from PIL import Image

pytestmark = [pytest.mark.xdist_group("core_install"), pytest.mark.slow, pytest.mark.gpu]

ROOT = Path(__file__).resolve().parents[2]
SOURCES = ("wgpu_lighting", "wgsl", "glsl", "pyproject.toml", "README.md", "LICENSE")
EXTRAS_PACKAGES = {
    "moderngl",
    "pyopengl",
    "playwright",
    "pygments",
    "matplotlib",
    "tqdm",
    "flip-evaluator",
    "scipy",
    "ipykernel",
    "nbclient",
    "dask",
    "distributed",
    "jsonschema",
    "pytest-xdist",
    "pytest",
}
"""What the extras bring (and scipy, the tests'): none of it may come with the core."""
CORE = {"wgpu", "numpy", "pyglm", "trimesh", "charset-normalizer", "pillow", "tomli-w"}


def _run(args: list[str], cwd: Path, check: bool = True, timeout: float = 900) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    done = subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)
    if check:
        assert done.returncode == 0, f"{args} failed ({done.returncode}):\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    return done


@pytest.fixture(scope="module")
def core(tmp_path_factory) -> dict:
    """The wheel and a fresh venv with it installed, core dependencies only."""
    work = tmp_path_factory.mktemp("core-install")
    source = work / "source"
    source.mkdir()
    for name in SOURCES:
        copy = shutil.copytree if (ROOT / name).is_dir() else shutil.copy2
        copy(
            ROOT / name,
            source / name,
            **({"ignore": shutil.ignore_patterns("__pycache__")} if copy is shutil.copytree else {}),
        )
    wheels = work / "wheels"
    _run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(wheels), str(source)], work)
    (wheel,) = wheels.glob("wgpu_lighting-*.whl")
    venv = work / "venv"
    _run([sys.executable, "-m", "venv", str(venv)], work)
    python = venv / "bin" / "python"
    _run([str(python), "-m", "pip", "install", "-q", str(wheel)], work)
    listed = json.loads(_run([str(python), "-m", "pip", "list", "--format", "json"], work).stdout)
    return {"work": work, "wheel": wheel, "python": python, "cli": venv / "bin" / "wgpu-lighting", "packages": listed}


def _lit(path: Path) -> bool:
    image = np.asarray(Image.open(path).convert("RGB")).astype(int)
    return image.max() - image.min() > 60  # a lit object shows a range of shades; a failed render is flat


def test_the_wheel_holds_the_shaders_and_the_scripts(core):
    names = set(zipfile.ZipFile(core["wheel"]).namelist())
    wgsl = {Path(n).name for n in names if n.startswith("wgpu_lighting/wgsl/") and n.endswith(".wgsl")}
    glsl = {Path(n).name for n in names if n.startswith("wgpu_lighting/glsl/") and n.endswith(".glsl")}
    assert wgsl == {p.name for p in (ROOT / "wgsl").glob("*.wgsl")}
    assert glsl == {p.name for p in (ROOT / "glsl").glob("*.glsl")}
    for folder in ("wgpu_lighting/backends/browser/js/", "wgpu_lighting/apps/live/js/"):
        assert any(n.startswith(folder) and n.endswith(".js") for n in names), f"{folder} is not in the wheel"
    assert "wgpu_lighting/py.typed" in names and not any(n.startswith(("wgsl/", "glsl/", "tests/")) for n in names)


def test_the_core_pulls_no_extra(core):
    installed = {p["name"].lower().replace("_", "-") for p in core["packages"]}
    assert CORE <= installed, f"missing from the core: {CORE - installed}"
    assert not installed & EXTRAS_PACKAGES, f"the core pulled {sorted(installed & EXTRAS_PACKAGES)}"


def test_the_readme_example_and_a_builtin_scene_render(core):
    work = core["work"]
    (work / "readme.py").write_text(
        "import wgpu_lighting as wl\n\n"
        'wl.render(wl.get_scene("light_spot"), size=(128, 128)).save("spot.png")\n'
        'report = wl.compare("light_spot", backends=["wgpu", "moderngl"], size=(64, 64))\n'
        'print(report.report.runs["moderngl"].error)\n'
    )
    printed = _run([str(core["python"]), "readme.py"], work).stdout
    assert _lit(work / "spot.png")
    assert "pip install 'wgpu-lighting[gl]'" in printed  # moderngl reported as missing, with its command
    _run([str(core["cli"]), "render", "light_point", "--size", "96x96", "-o", "point.png"], work)
    assert _lit(work / "point.png")


def _mesh_files(folder: Path) -> list[Path]:
    """A small closed mesh in each claimed format, and an OBJ that is Latin-1, not UTF-8."""
    mesh = trimesh.creation.icosphere(subdivisions=2)
    files = []
    for name in ("ball.obj", "ball.ply", "ball.stl", "ball.glb"):
        mesh.export(folder / name)
        files.append(folder / name)
    latin = folder / "latin.obj"
    latin.write_bytes(b"# mod\xe8le en Latin-1\n" + (folder / "ball.obj").read_bytes())
    files.append(latin)
    return files


@pytest.mark.parametrize("kind", ["obj", "ply", "stl", "glb", "latin-1 obj"])
def test_a_scene_file_with_a_mesh_file_renders(core, kind):
    work = core["work"] / f"scene-{kind.replace(' ', '-')}"
    work.mkdir()
    files = {p.suffix[1:] if p.stem != "latin" else "latin-1 obj": p for p in _mesh_files(work)}
    (work / "scene.toml").write_text(
        "[camera]\neye = [0.0, 0.5, 3.0]\n\n"
        '[[lights]]\nkind = "point"\nposition = [2.0, 2.0, 3.0]\n\n'
        f'[[objects]]\nmesh = {{ path = "{files[kind].name}" }}\n'
    )
    _run([str(core["cli"]), "render", "scene.toml", "--size", "96x96", "-o", "out.png"], work)
    assert _lit(work / "out.png")


MISSING = [
    (["render", "light_point", "--backend", "moderngl", "-o", "x.png"], "pip install 'wgpu-lighting[gl]'"),
    (
        ["render", "light_point", "--backend", "fixed-function", "-o", "x.png"],
        "pip install 'wgpu-lighting[fixed-function]'",
    ),
    (["render", "light_point", "--backend", "browser-webgpu", "-o", "x.png"], "pip install 'wgpu-lighting[browser]'"),
    (["gallery", "--out", "gallery", "--figure", "components"], "pip install 'wgpu-lighting[gallery]'"),
    (["live", "--out", "live"], "pip install 'wgpu-lighting[gallery]'"),
]


@pytest.mark.parametrize("args, command", MISSING, ids=[" ".join(a[:3]) for a, _ in MISSING])
def test_a_missing_extra_is_exit_2_with_its_pip_command(core, args, command):
    work = core["work"]
    done = _run([str(core["cli"]), *args], work, check=False)
    assert done.returncode == 2, done.stderr
    assert command in done.stderr and "Traceback" not in done.stderr
    assert not (work / "x.png").exists() and not (work / "gallery").exists() and not (work / "live").exists()


def test_info_says_which_extra_brings_each_missing_package(core):
    printed = _run([str(core["cli"]), "info"], core["work"]).stdout
    for extra in ("gl", "fixed-function", "browser", "gallery", "flip"):
        assert printed.count(f"pip install 'wgpu-lighting[{extra}]'") == 1, printed


def test_a_missing_extra_in_python_is_its_error_with_its_pip_command(core):
    work = core["work"]
    (work / "missing.py").write_text(
        "import wgpu_lighting as wl\n"
        'pairs = (("moderngl", "gl"), ("fixed-function", "fixed-function"), ("browser-webgl2", "browser"))\n'
        "for backend, extra in pairs:\n"
        "    try:\n"
        '        wl.render("light_point", size=(32, 32), backend=backend)\n'
        "    except wl.BackendUnavailable as error:\n"
        "        assert f\"pip install 'wgpu-lighting[{extra}]'\" in str(error), error\n"
        "    else:\n"
        '        raise AssertionError(f"{backend} drew without its extra")\n'
        "try:\n"
        '    wl.live("light_point")\n'
        "except wl.MissingDependency as error:\n"
        "    assert \"pip install 'wgpu-lighting[notebook]'\" in str(error), error\n"
        "else:\n"
        '    raise AssertionError("wl.live ran without Pygments")\n'
        'print("all refused")\n'
    )
    assert _run([str(core["python"]), "missing.py"], work).stdout.strip() == "all refused"


EXTRA_STEPS = [
    # (extra, what now works: a command line, or Python printing "works")
    ("gl", ["render", "light_point", "--size", "64x64", "--backend", "moderngl", "-o", "gl.png"]),
    (
        "fixed-function",
        ["render", "coarse_sphere_per_vertex", "--size", "64x64", "--backend", "fixed-function", "-o", "ff.png"],
    ),
    ("notebook", 'page = wl.live("light_point"); assert \'id="live-data"\' in page.html; print("works")'),
    ("gallery", ["bench-lights", "--counts", "1", "--paths", "forward", "--rounds", "1", "--plot", "lights.png"]),
    # FLIP is a column of a comparison that judges without it: the table says it is missing
    ("flip", ["compare", "light_point", "--backends", "wgpu,moderngl", "--size", "48x48"]),
    ("browser", ["render", "light_point", "--size", "48x48", "--backend", "browser-webgl2", "-o", "browser.png"]),
]


def test_each_extra_brings_its_feature(core, tmp_path):
    """In a venv of its own, one extra after another: each step's feature refuses with its pip
    command before the extra is installed and works after."""
    # a copy of the core venv (its interpreter a link to the same Python, its packages its own):
    # the core install again without a second venv and pip run. Its scripts' #! lines name the
    # core venv's Python, so the command line runs as a module of the copy's
    venv = tmp_path / "venv"
    shutil.copytree(core["python"].parent.parent, venv, symlinks=True)
    python = venv / "bin" / "python"
    for extra, feature in EXTRA_STEPS:
        if isinstance(feature, list):
            command = [str(python), "-m", "wgpu_lighting.apps.cli", *feature]
        else:
            command = [str(python), "-c", "import wgpu_lighting as wl\n" + feature]
        before = _run(command, tmp_path, check=False)
        if extra == "flip":
            assert "FLIP n/a: flip-evaluator is not installed (pip install 'wgpu-lighting[flip]')" in before.stdout
        else:
            assert before.returncode != 0, f"{extra}: worked before its extra was installed"
            assert f"wgpu-lighting[{extra}]" in before.stderr, f"{extra}: {before.stderr[-1500:]}"
        _run([str(python), "-m", "pip", "install", "-q", f"{core['wheel']}[{extra}]"], tmp_path)
        after = _run(command, tmp_path)
        assert isinstance(feature, list) or after.stdout.strip().endswith("works"), after.stdout
        if extra == "flip":
            assert "FLIP n/a" not in after.stdout and "wgpu vs moderngl" in after.stdout, after.stdout
