"""Mesh files are checked as read (issue 12, items 4 and 7): NaN, Inf and bad indices are
refused by name instead of dropped, a file that is not its format says so, and a missing
optional module of trimesh is reported as the installation's gap, not the file's fault."""

from __future__ import annotations

import struct
import sys

import numpy as np
import pytest

from wgpu_lighting.errors import MissingDependency, SceneError
from wgpu_lighting.scene.meshes import resolve_mesh
from wgpu_lighting.scene.model import MeshFile, SceneObject

QUAD_STRIP = "v 0 0 0\nv {x} 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\nf 1 2 3\nf 1 3 4\nf 2 5 6\nf 2 6 3\n"


def ply(vertices: list[str], faces: list[str], normals: bool = False) -> str:
    props = "property float x\nproperty float y\nproperty float z\n"
    if normals:
        props += "property float nx\nproperty float ny\nproperty float nz\n"
    return (
        f"ply\nformat ascii 1.0\nelement vertex {len(vertices)}\n{props}"
        f"element face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n"
        + "".join(v + "\n" for v in vertices)
        + "".join(f + "\n" for f in faces)
    )


def load(path) -> object:
    return resolve_mesh(SceneObject(MeshFile(str(path))))


def refused(path, match: str) -> SceneError:
    with pytest.raises(SceneError, match=match) as caught:
        load(path)
    assert caught.value.path == "mesh.path" and repr(str(path)) in str(caught.value)
    return caught.value


@pytest.mark.parametrize("value,kind", [("nan", "NaN"), ("inf", "Inf"), ("-inf", "-Inf")])
def test_a_non_finite_obj_vertex_is_refused_by_number(tmp_path, value, kind):
    # trimesh drops such a vertex and every triangle using it: 1 of 4 triangles was drawn
    path = tmp_path / "nan.obj"
    path.write_text(QUAD_STRIP.format(x=value))
    error = refused(path, f"vertex 2 is {kind}")
    assert str(error) == f"mesh.path: {str(path)!r}: vertex 2 is {kind}: ({value}, 0, 0)"


def test_a_nan_ply_vertex_is_refused_not_called_empty(tmp_path):
    path = tmp_path / "nan.ply"
    path.write_text(ply(["0 0 0", "nan 0 0", "1 1 0"], ["3 0 1 2"]))
    error = refused(path, "vertex 2 is NaN")
    assert "holds no triangles" not in str(error)


def test_an_inf_off_vertex_is_refused(tmp_path):
    path = tmp_path / "inf.off"
    path.write_text("OFF\n4 2 0\n0 0 0\ninf 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n")
    refused(path, "vertex 2 is Inf")


def test_non_finite_normals_in_the_file_are_refused(tmp_path):
    obj = tmp_path / "normals.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nvn 0 0 1\nvn nan 0 1\nvn 0 0 1\nf 1//1 2//2 3//3\n")
    refused(obj, "the normal of vertex 2 is NaN")
    with_normals = tmp_path / "normals.ply"
    with_normals.write_text(ply(["0 0 0 0 0 1", "1 0 0 0 0 1", "1 1 0 0 0 inf"], ["3 0 1 2"], normals=True))
    refused(with_normals, "the normal of vertex 3 is Inf")


def test_an_index_out_of_range_is_refused(tmp_path):
    path = tmp_path / "index.ply"
    path.write_text(ply(["0 0 0", "1 0 0", "1 1 0"], ["3 0 1 2", "3 0 1 7"]))
    refused(path, "triangle 2 refers to vertex 8, but there are 3 vertices")


def test_random_bytes_named_stl_are_not_an_stl_file(tmp_path):
    path = tmp_path / "noise.stl"
    path.write_bytes(np.random.default_rng(12).integers(0, 256, 3000, dtype=np.uint8).tobytes())
    error = refused(path, "is not an STL file")
    assert "charset_normalizer" not in str(error) and "module" not in str(error)
    assert "3000 bytes" in str(error) and "'solid'" in str(error)


@pytest.mark.parametrize(
    "name,match",
    [("noise.ply", "is not a PLY file"), ("noise.obj", "is not an OBJ file: OBJ is text"), ("empty.stl", "is empty")],
)
def test_other_files_that_are_not_their_format(tmp_path, name, match):
    path = tmp_path / name
    noise = b"" if name.startswith("empty") else b"\x00\x01binary\xff" * 64
    path.write_bytes(noise)
    refused(path, match)


def test_a_missing_optional_module_of_trimesh_is_a_dependency_error(tmp_path, monkeypatch):
    # A Latin-1 OBJ is a good file that trimesh reads only with charset_normalizer.
    path = tmp_path / "latin.obj"
    path.write_bytes("# caf\xe9\nv 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n".encode("latin-1"))
    monkeypatch.setitem(sys.modules, "charset_normalizer", None)  # import fails: as if not installed
    with pytest.raises(MissingDependency) as caught:
        load(path)
    message = str(caught.value)
    assert "'charset_normalizer'" in message and "pip install charset-normalizer" in message
    assert not isinstance(caught.value, SceneError), "the file is not at fault"


def _binary_stl(triangles: np.ndarray) -> bytes:
    out = bytearray(b"solid but binary".ljust(80, b" ") + struct.pack("<I", len(triangles)))
    for triangle in triangles:
        out += struct.pack("<12fH", 0.0, 0.0, 1.0, *triangle.ravel(), 0)
    return bytes(out)


def test_good_files_still_read_and_an_stl_soup_is_still_welded(tmp_path):
    # Two triangles of a square as an STL soup: 6 corners welded to 4 (a header saying "solid"
    # does not make a binary STL an ASCII one).
    square = np.array([[[0, 0, 0], [1, 0, 0], [1, 1, 0]], [[0, 0, 0], [1, 1, 0], [0, 1, 0]]], dtype=np.float32)
    stl = tmp_path / "square.stl"
    stl.write_bytes(_binary_stl(square))
    mesh = load(stl)
    assert (mesh.vertex_count, mesh.triangle_count) == (4, 2)
    obj = tmp_path / "strip.obj"
    obj.write_text(QUAD_STRIP.format(x=1))
    assert load(obj).triangle_count == 4


# --- Triangle strips (issue 17): trimesh 5 reads a PLY 'tristrips' element into its raw
# metadata but makes a point cloud of the file, which was "it holds no triangles".

STRIP_GRID = ["0 0 0", "1 0 0", "0 1 0", "1 1 0", "0 2 0", "1 2 0"]


def strip_ply(strips: list[list[int]], vertices: list[str] = STRIP_GRID) -> str:
    return (
        f"ply\nformat ascii 1.0\nelement vertex {len(vertices)}\nproperty float x\nproperty float y\n"
        f"property float z\nelement tristrips {len(strips)}\nproperty list int int vertex_indices\nend_header\n"
        + "".join(v + "\n" for v in vertices)
        + "".join(f"{len(s)} " + " ".join(map(str, s)) + "\n" for s in strips)
    )


def binary_strip_ply(strips: list[list[int]]) -> bytes:
    header = (
        f"ply\nformat binary_little_endian 1.0\nelement vertex {len(STRIP_GRID)}\nproperty float x\n"
        f"property float y\nproperty float z\nelement tristrips {len(strips)}\n"
        "property list int int vertex_indices\nend_header\n"
    )
    body = b"".join(struct.pack("<3f", *map(float, v.split())) for v in STRIP_GRID)
    body += b"".join(struct.pack(f"<i{len(s)}i", len(s), *s) for s in strips)
    return header.encode() + body


def upward(mesh) -> np.ndarray:
    p = mesh.positions[mesh.indices]
    return np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2] > 0.0


@pytest.mark.parametrize(
    "strips",
    [
        [[0, 1, 2, 3, 4, 5]],
        [[0, 1, 2, 3, -1, 2, 3, 4, 5]],
        [[0, 1, 2, 3], [2, 3, 4, 5]],
        [[0, 1, 2, 3, 3, 2, 2, 3, 4, 5]],
    ],
    ids=["one strip", "restart", "two strips", "stitched"],
)
def test_a_tristrips_ply_reads_as_triangles_that_keep_one_winding(tmp_path, strips):
    path = tmp_path / "strips.ply"
    path.write_text(strip_ply(strips))
    mesh = load(path)
    assert len(mesh.indices) == 4  # the 1 x 2 grid of quads; stitches have no area and are dropped
    assert upward(mesh).all()  # alternate triangles swapped, so all face +z like the first


@pytest.mark.parametrize("strips", [[[0, 1, 2, 3, 4, 5]], [[0, 1, 2, 3], [2, 3, 4, 5]]], ids=["one", "equal lengths"])
def test_a_binary_tristrips_ply_reads_as_triangles(tmp_path, strips):
    path = tmp_path / "strips.ply"
    path.write_bytes(binary_strip_ply(strips))
    mesh = load(path)
    assert len(mesh.indices) == 4 and upward(mesh).all()


def test_a_binary_ply_of_strips_of_different_lengths_names_what_is_unsupported(tmp_path):
    path = tmp_path / "strips.ply"
    path.write_bytes(binary_strip_ply([[0, 1, 2, 3], [2, 3, 4]]))
    refused(path, "binary 'tristrips' lists may differ in length, which trimesh's binary PLY reader does not support")


def test_a_ply_without_faces_or_strips_names_its_elements(tmp_path):
    path = tmp_path / "edges.ply"
    path.write_text(
        "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
        "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n0 0 0\n1 0 0\n0 1\n"
    )
    refused(path, r"its elements are vertex \(2\), edge \(1\), and we read triangles only from 'face' and 'tristrips'")


def test_a_mesh_file_is_read_once_until_it_changes(tmp_path, monkeypatch):
    import trimesh

    from wgpu_lighting.scene.meshes import resolve_mesh
    from wgpu_lighting.scene.model import MeshFile, SceneObject

    path = tmp_path / "tet.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    reads = []
    real = trimesh.load_scene
    monkeypatch.setattr(trimesh, "load_scene", lambda *a, **k: reads.append(a) or real(*a, **k))
    obj = SceneObject(MeshFile(str(path)))
    first = resolve_mesh(obj)
    again = resolve_mesh(obj)
    assert len(reads) == 1 and (again.positions == first.positions).all()  # the check and the draw share one read
    path.write_text(path.read_text() + "v 2 2 2\nf 2 3 5\n")  # edited: another size
    assert len(resolve_mesh(obj).positions) == 5 and len(reads) == 2
