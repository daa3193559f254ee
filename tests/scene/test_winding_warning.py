"""An inward-wound closed mesh renders nearly black (issue 17): resolve_mesh says so with an
InvertedWindingWarning, found once per mesh, and the CLI prints it as one line."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from wgpu_lighting.apps import cli
from wgpu_lighting.errors import InvertedWindingWarning
from wgpu_lighting.geometry.builtin import cube
from wgpu_lighting.geometry.mesh import Mesh
from wgpu_lighting.geometry.topology import solidity
from wgpu_lighting.scene.meshes import resolve_mesh, winding_problem
from wgpu_lighting.scene.model import SceneObject

CUBE = cube()
INVERTED = Mesh(CUBE.positions, CUBE.indices[:, ::-1], None, "inverted")


def write_obj(path, mesh: Mesh) -> None:
    lines = [f"v {x:g} {y:g} {z:g}" for x, y, z in mesh.positions]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in mesh.indices]
    path.write_text("\n".join(lines) + "\n")


def test_a_cube_with_reversed_triangles_warns_once_found():
    with pytest.warns(InvertedWindingWarning, match=r"^'inverted': its triangles wind clockwise seen from outside"):
        drawn = resolve_mesh(SceneObject(INVERTED))
    assert solidity(drawn).inward == 1 and not solidity(drawn).solid
    assert solidity(drawn) is solidity(drawn)  # cached per Mesh, with the cull decision


@pytest.mark.parametrize("normals", ["given", "face", "area"])
def test_every_normal_source_that_follows_the_winding_warns(normals):
    with pytest.warns(InvertedWindingWarning):
        resolve_mesh(SceneObject(INVERTED, normals=normals))


def test_outward_open_and_outward_normalled_meshes_do_not_warn():
    outward_normals = Mesh(CUBE.positions, CUBE.indices[:, ::-1], CUBE.normals, "outward normals")
    open_box = Mesh(CUBE.positions, CUBE.indices[:-2, ::-1], None, "open")
    with warnings.catch_warnings():
        warnings.simplefilter("error", InvertedWindingWarning)
        for mesh in (CUBE, outward_normals, open_box):
            resolve_mesh(SceneObject(mesh))


def test_one_inward_piece_of_two_is_counted():
    n = CUBE.vertex_count
    two = Mesh(np.vstack([CUBE.positions, CUBE.positions + 5.0]), np.vstack([CUBE.indices, INVERTED.indices + n]))
    assert winding_problem(two).startswith("1 of its 2 closed pieces: its triangles wind clockwise")


@pytest.mark.gpu
def test_the_cli_prints_one_line_naming_the_object(tmp_path, capsys):
    write_obj(tmp_path / "inverted.obj", INVERTED)
    scene = tmp_path / "s.toml"
    scene.write_text('[[objects]]\nmesh = { builtin = "cube" }\n\n[[objects]]\nmesh = { path = "inverted.obj" }\n')
    with warnings.catch_warnings():
        warnings.simplefilter("error", InvertedWindingWarning)  # the CLI prints it, it does not re-warn
        assert cli.main(["render", str(scene), "-o", str(tmp_path / "out.png"), "--size", "32x32"]) == 0
    err = capsys.readouterr().err
    assert err == (
        "wgpu-lighting: warning: objects[1]: its triangles wind clockwise seen from outside (inward normals); "
        "the scene will look dark — flip the winding, or set lighting.two_sided = true\n"
    )
    scene.write_text("[lighting]\ntwo_sided = true\n\n" + scene.read_text())
    assert cli.main(["render", str(scene), "-o", str(tmp_path / "out.png"), "--size", "32x32"]) == 0
    assert capsys.readouterr().err == ""  # two-sided lighting lights the outer back faces
