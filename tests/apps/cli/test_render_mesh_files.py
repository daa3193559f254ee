"""A mesh file where a scene is expected (issue 25): ``render bunny.obj`` draws it framed with a
default lamp, as ``pv.read(f).plot()`` does; ``compare`` judges it; a suffix that is neither a
scene nor a mesh is refused by name; a textured glTF draws in its texture's colours (baked to
vertex colours, drawn with a colour material); a Draco-compressed glTF names the missing decoder.
Every file is made here with trimesh."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh
from PIL import Image

from wgpu_lighting.apps import cli
from wgpu_lighting.scene.files import dumps_scene, loads_scene
from wgpu_lighting.scene.mesh_scene import MESH_SUFFIXES, mesh_scene


def rgb(path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def covered(path) -> np.ndarray:
    return rgb(path).max(axis=2) > 0  # the background is black


def off_centre_tiny_sphere() -> trimesh.Trimesh:
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=0.01)
    sphere.apply_translation((40.0, -7.0, 3.0))  # where the default camera would not see it
    return sphere


@pytest.mark.gpu
@pytest.mark.parametrize("suffix", [".obj", ".ply", ".stl", ".glb"])
def test_render_a_mesh_file_draws_it_framed_and_lit(tmp_path, suffix, capsys):
    path = tmp_path / f"ball{suffix}"
    off_centre_tiny_sphere().export(path)
    out = tmp_path / "ball.png"
    assert cli.main(["render", str(path), "-o", str(out), "--size", "96x64"]) == 0
    mask = covered(out)
    rows, cols = np.nonzero(mask)
    height = rows.max() - rows.min() + 1
    assert 0.8 * 64 <= height <= 64, height  # fitted: the sphere fills the narrower side
    assert abs((cols.min() + cols.max()) / 2 - 47.5) <= 2 and abs((rows.min() + rows.max()) / 2 - 31.5) <= 2
    lit = rgb(out)[mask].max(axis=1)
    assert lit.max() > 150 and lit.std() > 10, "lit by the lamp, with shading across the sphere"


@pytest.mark.gpu
def test_compare_a_mesh_file_passes(tmp_path, capsys):
    path = tmp_path / "ball.obj"
    off_centre_tiny_sphere().export(path)
    assert cli.main(["compare", str(path), "--backends", "wgpu,moderngl", "--size", "64x48"]) == 0
    assert "overall: PASS" in capsys.readouterr().out


def test_an_unknown_suffix_is_refused_naming_it_and_the_accepted_ones(tmp_path, capsys):
    path = tmp_path / "ball.xyz"
    path.write_text("0 0 0\n")
    assert cli.main(["render", str(path), "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert "'.xyz'" in err and ".toml" in err and all(s in err for s in MESH_SUFFIXES)
    assert not (tmp_path / "x.png").exists()


def test_a_broken_mesh_file_is_refused_naming_it(tmp_path, capsys):
    path = tmp_path / "broken.ply"
    path.write_text("not a ply\n")
    assert cli.main(["render", str(path), "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert "broken.ply" in err and "PLY" in err


def textured_box() -> trimesh.Trimesh:
    """A unit box whose texture is red on its -x half and blue on its +x half (a 2x1 image; the
    vertices' u picks one texel each)."""
    box = trimesh.creation.box()
    uv = np.column_stack([np.where(box.vertices[:, 0] > 0, 0.75, 0.25), np.full(len(box.vertices), 0.5)])
    image = Image.fromarray(np.array([[[255, 0, 0], [0, 0, 255]]], dtype=np.uint8))
    box.visual = trimesh.visual.TextureVisuals(uv=uv, image=image)
    return box


@pytest.mark.gpu
@pytest.mark.parametrize("suffix", [".glb", ".obj"])  # a glTF base colour texture; an MTL's map_Kd
def test_a_textured_file_renders_in_its_colours(tmp_path, suffix, capsys):
    path = tmp_path / f"box{suffix}"
    textured_box().export(path)
    scene = mesh_scene(path)
    assert scene.lighting.color_material == "ambient_and_diffuse"
    out = tmp_path / "box.png"
    assert cli.main(["render", str(path), "-o", str(out), "--size", "64x64"]) == 0
    image, mask = rgb(out), covered(out)
    cols = np.nonzero(mask)[1]
    left = image[:, cols.min() : cols.min() + 4][mask[:, cols.min() : cols.min() + 4]]
    right = image[:, cols.max() - 3 : cols.max() + 1][mask[:, cols.max() - 3 : cols.max() + 1]]
    # seen from +z, the -x face's edge is on the left: red there, blue on the right
    assert (left[:, 0] > 2 * left[:, 2]).all() and (right[:, 2] > 2 * right[:, 0]).all()
    # and judged: the reference interpolates the baked colours on the same pixels
    assert cli.main(["compare", str(path), "--backends", "wgpu,moderngl", "--size", "64x64"]) == 0


def test_a_mesh_without_colours_draws_without_a_colour_material(tmp_path):
    path = tmp_path / "ball.stl"
    trimesh.creation.icosphere(subdivisions=1).export(path)
    assert mesh_scene(path).lighting.color_material == "off"


@pytest.mark.gpu
def test_a_ply_with_vertex_colours_drives_the_diffuse_term_from_a_scene_file(tmp_path, capsys):
    box = trimesh.creation.box()
    box.visual.vertex_colors = np.tile([0, 255, 0, 255], (len(box.vertices), 1))
    box.export(tmp_path / "green.ply")
    text = (
        '[lighting]\ncolor_material = "diffuse"\n'
        '[[lights]]\nkind = "directional"\ndirection = [0.0, 0.0, 1.0]\n'
        '[[objects]]\nmesh = { path = "green.ply" }\n'
        "material = { ambient = [0.0, 0.0, 0.0], diffuse = [1.0, 0.0, 0.0] }\n"
    )
    (tmp_path / "s.toml").write_text(text)
    out = tmp_path / "s.png"
    assert cli.main(["render", str(tmp_path / "s.toml"), "-o", str(out), "--size", "32x32"]) == 0
    centre = rgb(out)[16, 16]
    assert centre[1] > 150 and centre[0] == 0, centre  # the file's green replaced the material's red diffuse
    assert cli.main(["compare", str(tmp_path / "s.toml"), "--backends", "wgpu,moderngl", "--size", "32x32"]) == 0


def test_color_material_in_a_scene_file_is_checked_by_name():
    with pytest.raises(Exception, match=r"lighting\.color_material.*'glow' is not one of"):
        loads_scene('[lighting]\ncolor_material = "glow"\n[[objects]]\nmesh = { builtin = "cube" }\n')
    with pytest.raises(Exception, match=r"lighting\.color_material.*toon"):
        loads_scene(
            '[lighting]\nmodel = "toon"\ncolor_material = "diffuse"\n[[objects]]\nmesh = { builtin = "cube" }\n'
        )
    scene = loads_scene('[lighting]\ncolor_material = "emission"\n[[objects]]\nmesh = { builtin = "cube" }\n')
    assert scene.lighting.color_material == "emission"
    assert loads_scene(dumps_scene(scene)).lighting.color_material == "emission"


def test_a_draco_compressed_gltf_names_the_missing_decoder(tmp_path, capsys):
    document = {
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_draco_mesh_compression"],
        "extensionsRequired": ["KHR_draco_mesh_compression"],
        "scenes": [{"nodes": [0]}],
        "scene": 0,
        "nodes": [{"mesh": 0}],
        "meshes": [
            {
                "primitives": [
                    {
                        "attributes": {"POSITION": 0},
                        "indices": 1,
                        "extensions": {"KHR_draco_mesh_compression": {"bufferView": 0, "attributes": {"POSITION": 0}}},
                    }
                ]
            }
        ],
        # the compressed data's accessors have no bufferView: without a decoder they read as zeros
        "accessors": [
            {"componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"componentType": 5125, "count": 3, "type": "SCALAR"},
        ],
        "bufferViews": [{"buffer": 0, "byteLength": 4}],
        "buffers": [{"byteLength": 4, "uri": "data:application/octet-stream;base64,AAAAAA=="}],
    }
    path = tmp_path / "draco.gltf"
    path.write_text(json.dumps(document))
    assert cli.main(["render", str(path), "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert "draco.gltf" in err and "KHR_draco_mesh_compression" in err and "Draco decoder" in err
    assert "one point" not in err
    scene_file = tmp_path / "s.toml"
    scene_file.write_text('[[objects]]\nmesh = { path = "draco.gltf" }\n')
    assert cli.main(["render", str(scene_file), "-o", str(tmp_path / "y.png")]) == 2
    assert "KHR_draco_mesh_compression" in capsys.readouterr().err


def test_from_file_on_a_file_with_colours_but_no_material_points_to_color_material(tmp_path):
    box = trimesh.creation.box()
    box.visual.vertex_colors = np.tile([0, 255, 0, 255], (len(box.vertices), 1))
    box.export(tmp_path / "green.ply")
    with pytest.raises(Exception, match=r'holds vertex colours or a texture.*color_material = "ambient_and_diffuse"'):
        loads_scene('[[objects]]\nmesh = { path = "green.ply" }\nmaterial = "from_file"\n', base_dir=tmp_path)
