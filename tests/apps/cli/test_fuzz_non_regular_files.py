"""Every kind of file that is not a regular file, at every place the command line reads or writes
a path (issue 25): the scene, a mesh, the files a mesh names (an OBJ's mtllib, an MTL's map_Kd, a
glTF's buffer), a mesh given as the scene, ``-o`` and ``--out``. The kinds are a FIFO (``open()``
blocks on it), a folder, a character device (a link to /dev/zero, which never ends), a symbolic
link loop and a dangling link. The space is small, so it is covered whole rather than sampled:
9 places x 5 kinds.

Each case runs the command in a process of its own with a timeout, so a hang fails the test. Each
must end in one of two ways: refused, exit 2, one line naming the file (no traceback), nothing
written; or, where the input is in fact usable (a folder given as ``--out``, a dangling link given
as an output, a missing texture, which trimesh skips), done, with no temporary left behind."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.slow, pytest.mark.gpu]

TIMEOUT_S = 90  # a refusal takes a second or two; a hang takes forever

KINDS = ("fifo", "folder", "char_device", "link_loop", "dangling_link")

TRIANGLE_OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n"
GLTF = (
    '{"asset": {"version": "2.0"}, "buffers": [{"uri": "b.bin", "byteLength": 36}],'
    ' "bufferViews": [{"buffer": 0, "byteLength": 36}],'
    ' "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",'
    ' "min": [0, 0, 0], "max": [1, 1, 0]}],'
    ' "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "nodes": [{"mesh": 0}],'
    ' "scenes": [{"nodes": [0]}], "scene": 0}'
)


def make_special(path: Path, kind: str) -> None:
    """Put a file of ``kind`` at ``path``."""
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "folder":
        path.mkdir()
    elif kind == "char_device":
        path.symlink_to("/dev/zero")
    elif kind == "link_loop":
        path.symlink_to(path.name)  # relative: the link names itself
    elif kind == "dangling_link":
        path.symlink_to(path.with_name("nothing-here"))
    else:  # pragma: no cover
        raise AssertionError(kind)


def scene_naming(folder: Path, mesh: str, from_file: bool = False) -> Path:
    scene = folder / "s.toml"
    lines = f'[[objects]]\nmesh = {{ path = "{mesh}" }}\n' + ('material = "from_file"\n' if from_file else "")
    scene.write_text(lines)
    return scene


def place_scene(folder: Path, kind: str) -> tuple[list[str], str]:
    make_special(folder / "s.toml", kind)
    return ["render", str(folder / "s.toml"), "-o", str(folder / "x.png"), "--size", "8x8"], "s.toml"


def place_mesh(folder: Path, kind: str) -> tuple[list[str], str]:
    make_special(folder / "m.obj", kind)
    scene = scene_naming(folder, "m.obj")
    return ["render", str(scene), "-o", str(folder / "x.png"), "--size", "8x8"], "m.obj"


def place_mesh_as_the_scene(folder: Path, kind: str) -> tuple[list[str], str]:
    make_special(folder / "m.obj", kind)
    return ["render", str(folder / "m.obj"), "-o", str(folder / "x.png"), "--size", "8x8"], "m.obj"


def place_mtllib(folder: Path, kind: str) -> tuple[list[str], str]:
    make_special(folder / "m.mtl", kind)
    (folder / "a.obj").write_text("mtllib m.mtl\n" + TRIANGLE_OBJ)
    scene = scene_naming(folder, "a.obj")
    return ["render", str(scene), "-o", str(folder / "x.png"), "--size", "8x8"], "m.mtl"


def place_map_kd(folder: Path, kind: str) -> tuple[list[str], str]:
    make_special(folder / "t.png", kind)
    (folder / "m.mtl").write_text("newmtl red\nKd 1 0 0\nmap_Kd t.png\n")
    (folder / "a.obj").write_text("mtllib m.mtl\nusemtl red\n" + TRIANGLE_OBJ)
    scene = scene_naming(folder, "a.obj", from_file=True)
    return ["render", str(scene), "-o", str(folder / "x.png"), "--size", "8x8"], "t.png"


def place_gltf_buffer(folder: Path, kind: str) -> tuple[list[str], str]:
    make_special(folder / "b.bin", kind)
    (folder / "m.gltf").write_text(GLTF)
    scene = scene_naming(folder, "m.gltf")
    return ["render", str(scene), "-o", str(folder / "x.png"), "--size", "8x8"], "b.bin"


def place_render_o(folder: Path, kind: str) -> tuple[list[str], str]:
    make_special(folder / "x.png", kind)
    return ["render", "default", "-o", str(folder / "x.png"), "--size", "8x8"], "x.png"


def place_scene_o(folder: Path, kind: str) -> tuple[list[str], str]:
    make_special(folder / "out.toml", kind)
    return ["scene", "default", "-o", str(folder / "out.toml")], "out.toml"


def place_compare_out(folder: Path, kind: str) -> tuple[list[str], str]:
    make_special(folder / "report", kind)
    return ["compare", "default", "--backends", "moderngl", "--size", "8x8", "--out", str(folder / "report")], "report"


PLACES = {
    "scene": place_scene,
    "mesh": place_mesh,
    "mesh as the scene": place_mesh_as_the_scene,
    "mtllib": place_mtllib,
    "map_Kd": place_map_kd,
    "gltf_buffer": place_gltf_buffer,
    "render -o": place_render_o,
    "scene -o": place_scene_o,
    "compare --out": place_compare_out,
}

USABLE = {
    ("compare --out", "folder"),  # an output folder: what --out names
    ("render -o", "dangling_link"),  # replaced like a file
    ("scene -o", "dangling_link"),
    ("mtllib", "dangling_link"),  # a missing MTL: trimesh draws without it
    ("mtllib", "char_device"),  # a link out of the mesh's folder: trimesh's rule skips it, as missing
    ("map_Kd", "dangling_link"),  # a missing texture: the MTL's Kd is the material
    ("map_Kd", "char_device"),
}
"""The (place, kind) pairs that are usable input, and are done rather than refused."""


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("place", list(PLACES))
def test_a_non_regular_file_anywhere_is_refused_or_used_in_seconds(tmp_path, place, kind):
    argv, named = PLACES[place](tmp_path, kind)
    before = set(os.listdir(tmp_path))
    result = subprocess.run(
        [sys.executable, "-m", "wgpu_lighting.apps.cli", *argv],
        capture_output=True,
        text=True,
        timeout=TIMEOUT_S,  # TimeoutExpired: the command hung on it
        stdin=subprocess.DEVNULL,
    )
    assert "Traceback" not in result.stderr, result.stderr
    left = set(os.listdir(tmp_path)) - before
    assert not [name for name in left if name.endswith(".tmp")], f"a temporary was left behind: {left}"
    if (place, kind) in USABLE:
        assert result.returncode in (0, 1), (result.returncode, result.stderr)
        return
    lines = result.stderr.splitlines()
    assert result.returncode == 2, (result.returncode, result.stdout, result.stderr)
    assert len(lines) == 1 and lines[0].startswith("wgpu-lighting: error: "), result.stderr
    assert named in lines[0], lines[0]
    assert not left, f"written although refused: {left}"
