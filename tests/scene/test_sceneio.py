"""Scene files: exact round trips, mesh paths relative to the file, atomic saves, file errors."""

from __future__ import annotations

import dataclasses
import os
import re
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from wgpu_lighting.checks import FLOAT32_MAX
from wgpu_lighting.errors import SceneError
from wgpu_lighting.geometry.mesh import Mesh
from wgpu_lighting.scene.files import SceneFileError, dumps_scene, load_scene, loads_scene, save_scene, scene_to_dict
from wgpu_lighting.scene.library import get_scene, scene_names
from wgpu_lighting.scene.meshes import resolve_mesh
from wgpu_lighting.scene.model import (
    FREQUENCIES,
    REFLECTION_MODELS,
    BuiltinMesh,
    Material,
    MeshFile,
    Scene,
    SceneObject,
)

DOCS = Path(__file__).resolve().parents[2] / "docs" / "scene-files.md"


@pytest.mark.parametrize("name", scene_names())
def test_every_builtin_scene_round_trips_exactly(name):
    scene = get_scene(name)
    assert loads_scene(dumps_scene(scene)) == scene


@pytest.mark.parametrize("model", REFLECTION_MODELS)
@pytest.mark.parametrize("frequency", FREQUENCIES)
def test_derived_scenes_round_trip(model, frequency):
    scene = get_scene("lights_all_kinds").with_lighting(model=model, frequency=frequency, local_viewer=False)
    assert loads_scene(dumps_scene(scene)) == scene


finite = st.floats(min_value=-FLOAT32_MAX, max_value=FLOAT32_MAX)  # what reaches the GPU


@settings(max_examples=60, deadline=None)
@given(
    colour=st.tuples(finite, finite, finite),
    shininess=st.floats(min_value=0, max_value=FLOAT32_MAX),
    segments=st.integers(min_value=3, max_value=10**12),
    radius=st.floats(min_value=1e-300, max_value=1e38),
)
def test_any_float_round_trips_with_repr_precision(colour, shininess, segments, radius):
    mesh = BuiltinMesh.of("uv_sphere", segments=segments, radius=radius)
    scene = Scene(objects=(SceneObject(mesh, material=Material(diffuse=colour, shininess=shininess)),))
    back = loads_scene(dumps_scene(scene))
    assert back == scene
    assert type(dict(back.objects[0].mesh.params)["segments"]) is int  # parameters keep the type written


def test_awkward_floats_round_trip():
    values = (0.1 + 0.2, 5e-324, -0.0, FLOAT32_MAX, 1 / 3)
    material = Material(emission=values[:3], ambient=values[2:], shininess=values[4])
    scene = Scene(objects=(SceneObject(BuiltinMesh.of("cube"), material=material),))
    back = loads_scene(dumps_scene(scene))
    assert back.objects[0].material.emission == values[:3]
    assert back == scene


def test_no_lights_round_trips_and_a_missing_list_means_the_default():
    scene = dataclasses.replace(get_scene("default"), lights=())
    text = dumps_scene(scene)
    assert "\nlights = []\n" in text
    assert loads_scene(text).lights == ()
    assert loads_scene('[[objects]]\nmesh = { builtin = "cube" }\n').lights == Scene(objects=(scene.objects[0],)).lights


def test_back_material_is_written_only_when_set():
    two_sided = get_scene("two_sided")
    assert "[objects.back_material]" not in dumps_scene(get_scene("default"))
    assert all(obj.back_material is not None for obj in loads_scene(dumps_scene(two_sided)).objects)


def test_written_file_reads_well():
    text = dumps_scene(get_scene("default"))
    assert 'mesh = { builtin = "uv_sphere", rings = 32, segments = 64 }' in text
    assert "\n[camera]\n" in text and "\n[lighting]\n" in text and "\n[[lights]]\nkind = " in text
    assert "\n[[objects]]\n" in text and "\n[objects.material]\n" in text
    assert "model = [\n    [1.0, 0.0, 0.0, 0.0],\n" in text
    assert "diffuse = [0.8, 0.12, 0.1]" in text


def test_strings_are_escaped():
    scene = dataclasses.replace(get_scene("default"), name='quote " and \\ back', description="line\nbreak\ttab ü")
    assert loads_scene(dumps_scene(scene)) == scene


def test_the_documented_example_loads():
    block = re.search(r"```toml\n(.*?)```", DOCS.read_text(), re.S).group(1)
    scene = loads_scene(block)
    assert [light.kind for light in scene.lights] == ["directional", "spot"]
    assert scene.objects[1].mesh == MeshFile("meshes/bunny.obj")
    assert scene.objects[0].back_material == Material(diffuse=(0.1, 0.6, 0.6))


# --- mesh paths ---------------------------------------------------------------------------------------


def _write_obj(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    trimesh.Trimesh(
        vertices=[[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], faces=[[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]
    ).export(path)
    return path


SCENE_WITH_FILE = """\
name = "tetrahedron"

[[objects]]
name = "tet"
mesh = { path = "meshes/tet.obj" }

[objects.material]
specular = [0.5, 0.5, 0.5]
shininess = 32
"""


def test_relative_mesh_path_is_resolved_against_the_scene_folder(tmp_path, monkeypatch):
    obj = _write_obj(tmp_path / "meshes" / "tet.obj")
    (tmp_path / "scene.toml").write_text(SCENE_WITH_FILE)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # the working directory must not matter

    scene = load_scene(tmp_path / "scene.toml")
    path = scene.objects[0].mesh.path
    assert path == str(obj) and os.path.isabs(path)
    assert len(trimesh.load(path, force="mesh").faces) == 4


def test_save_writes_mesh_paths_relative_to_the_new_file(tmp_path):
    _write_obj(tmp_path / "meshes" / "tet.obj")
    (tmp_path / "scene.toml").write_text(SCENE_WITH_FILE)
    scene = load_scene(tmp_path / "scene.toml")

    save_scene(scene, tmp_path / "copy.toml")
    assert 'mesh = { path = "meshes/tet.obj" }' in (tmp_path / "copy.toml").read_text()
    assert load_scene(tmp_path / "copy.toml") == scene

    (tmp_path / "sub").mkdir()
    save_scene(scene, tmp_path / "sub" / "copy.toml")
    assert 'mesh = { path = "../meshes/tet.obj" }' in (tmp_path / "sub" / "copy.toml").read_text()
    assert load_scene(tmp_path / "sub" / "copy.toml") == scene


def test_loads_keeps_paths_without_a_base_and_resolves_with_one(tmp_path):
    text = '[[objects]]\nmesh = { path = "meshes/tet.obj" }\n'
    assert loads_scene(text).objects[0].mesh == MeshFile("meshes/tet.obj")
    assert loads_scene(text, base_dir=tmp_path).objects[0].mesh == MeshFile(str(tmp_path / "meshes" / "tet.obj"))
    absolute = f'[[objects]]\nmesh = {{ path = "{tmp_path / "x.obj"}" }}\n'
    assert loads_scene(absolute, base_dir="/somewhere/else").objects[0].mesh == MeshFile(str(tmp_path / "x.obj"))


def test_dumps_relative_paths_only_below_a_common_folder(tmp_path):
    inside = Scene(objects=(SceneObject(MeshFile(str(tmp_path / "m" / "a.obj"))),))
    assert 'path = "m/a.obj"' in dumps_scene(inside, base_dir=tmp_path)
    assert f'path = "{tmp_path / "m" / "a.obj"}"' in dumps_scene(inside)
    unrelated = Scene(objects=(SceneObject(MeshFile("/no-such-root-folder/a.obj")),))
    assert 'path = "/no-such-root-folder/a.obj"' in dumps_scene(unrelated, base_dir=tmp_path)
    relative = Scene(objects=(SceneObject(MeshFile("a.obj")),))
    assert 'path = "a.obj"' in dumps_scene(relative, base_dir=tmp_path)


def test_a_loaded_scene_resolves_its_mesh_through_geometry(tmp_path):
    _write_obj(tmp_path / "meshes" / "tet.obj")
    (tmp_path / "scene.toml").write_text(SCENE_WITH_FILE)
    scene = load_scene(tmp_path / "scene.toml")
    mesh = resolve_mesh(scene.objects[0], None)
    assert mesh.triangle_count == 4


# --- in-memory meshes and atomic saves ---------------------------------------------------------------------


def _in_memory_scene() -> Scene:
    mesh = Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], name="tri")
    return Scene(objects=(SceneObject(BuiltinMesh.of("cube")), SceneObject(mesh)))


IN_MEMORY_MESSAGE = (
    "objects[1].mesh: an in-memory Mesh ('tri', 3 vertices) cannot be written to TOML; "
    "export it to a file (e.g. OBJ with trimesh) and use MeshFile(path)"
)


def test_an_in_memory_mesh_cannot_be_written():
    with pytest.raises(SceneError, match=f"^{re.escape(IN_MEMORY_MESSAGE)}$"):
        dumps_scene(_in_memory_scene())


def test_save_leaves_no_temporary_file(tmp_path):
    save_scene(get_scene("default"), tmp_path / "scene.toml")
    save_scene(get_scene("two_sided"), tmp_path / "scene.toml")  # replacing an existing file too
    assert sorted(os.listdir(tmp_path)) == ["scene.toml"]
    assert load_scene(tmp_path / "scene.toml") == get_scene("two_sided")


def test_failed_save_does_not_clobber(tmp_path):
    target = tmp_path / "scene.toml"
    save_scene(get_scene("default"), target)
    before = target.read_bytes()
    with pytest.raises(SceneError):
        save_scene(_in_memory_scene(), target)
    assert target.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["scene.toml"]


def test_save_failing_at_the_replace_removes_its_temporary_file(tmp_path, monkeypatch):
    target = tmp_path / "scene.toml"
    save_scene(get_scene("default"), target)
    before = target.read_bytes()

    def broken_replace(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError):
        save_scene(get_scene("two_sided"), target)
    assert target.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["scene.toml"]


def test_save_keeps_the_permissions_of_the_file_it_replaces(tmp_path):
    target = tmp_path / "scene.toml"
    save_scene(get_scene("default"), target)
    os.chmod(target, 0o640)
    save_scene(get_scene("default"), target)
    assert os.stat(target).st_mode & 0o777 == 0o640


# --- errors from files ----------------------------------------------------------------------------------------


def test_file_errors_name_the_file_and_keep_path_and_rule(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[[lights]]\nkind = "spot"\nspot_cutoff = 120\n\n[[objects]]\nmesh = { builtin = "cube" }\n')
    with pytest.raises(SceneFileError) as caught:
        load_scene(bad)
    assert str(caught.value) == f"{bad}: lights[0].spot_cutoff: 120 is not in [0, 90] and not 180"
    assert (caught.value.file, caught.value.path, caught.value.rule) == (
        str(bad),
        "lights[0].spot_cutoff",
        "120 is not in [0, 90] and not 180",
    )
    assert isinstance(caught.value, SceneError)


def test_toml_syntax_errors_name_the_file_and_line(tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text('name = "x"\n\n[camera\neye = [0, 0, 4]\n')
    with pytest.raises(SceneFileError) as caught:
        load_scene(bad)
    message = str(caught.value)
    assert message.startswith(f"{bad}: invalid TOML: ")
    assert "line 3" in message


def test_a_file_that_is_not_utf8(tmp_path):
    bad = tmp_path / "latin1.toml"
    bad.write_bytes('name = "café"\n'.encode("latin-1"))
    with pytest.raises(SceneFileError, match="is not UTF-8 text"):
        load_scene(bad)


def test_a_missing_file_is_an_os_error(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_scene(tmp_path / "missing.toml")


def test_scene_to_dict_is_plain_data():
    doc = scene_to_dict(get_scene("lights_all_kinds"))
    assert [light["kind"] for light in doc["lights"]] == ["directional", "point", "spot"]
    assert isinstance(doc["objects"][0]["model"], list) and isinstance(doc["objects"][0]["model"][0], list)
    assert np.allclose(doc["camera"]["up"], [0.0, 1.0, 0.0])


# --- the registry the files are made from ----------------------------------------------------------------------


def test_registry_covers_every_model_and_frequency():
    from wgpu_lighting.scene.library import grid_scene_name

    for model in REFLECTION_MODELS:
        for frequency in FREQUENCIES:
            lighting = get_scene(grid_scene_name(model, frequency)).lighting
            assert (lighting.model, lighting.frequency) == (model, frequency)


def test_registry_has_the_scenes_the_project_needs():
    kinds = {
        name: get_scene(name).light_kinds
        for name in ("light_directional", "light_point", "light_spot", "lights_all_kinds")
    }
    assert kinds == {
        "light_directional": {"directional"},
        "light_point": {"point"},
        "light_spot": {"spot"},
        "lights_all_kinds": {"directional", "point", "spot"},
    }
    default = get_scene("default")
    assert (default.lighting.model, default.objects[0].mesh.name) == ("blinn_phong", "uv_sphere")
    two_sided = get_scene("two_sided")
    assert two_sided.lighting.two_sided and all(o.back_material not in (None, o.material) for o in two_sided.objects)
    assert (
        get_scene("teapot_toon").lighting.model == "toon" and get_scene("teapot_toon").objects[0].mesh.name == "teapot"
    )
    assert get_scene("coarse_sphere_per_vertex").lighting.frequency == "per_vertex"
    assert len(get_scene("multi_object").objects) >= 3
    model = np.array(get_scene("nonuniform_scale").objects[0].model)[:3, :3]
    assert not np.allclose(model @ model.T, np.eye(3) * (model @ model.T)[0, 0])  # not a similarity


@pytest.mark.parametrize("name", scene_names())
def test_every_registered_scene_is_described_and_drawable(name):
    scene = get_scene(name)
    assert scene.name == name and scene.description and "\n" not in scene.description and len(scene.description) <= 100
    for obj in scene.objects:
        assert resolve_mesh(obj).triangle_count > 0
        if scene.lighting.model in ("phong", "blinn_phong"):
            assert max(obj.material.specular) >= 0.5 and 16 <= obj.material.shininess <= 64
    assert scene.camera.eye[0] % 1 != 0 and scene.camera.target[0] % 1 != 0  # off the axes: no edge on pixel centres


def test_unknown_scene_name_lists_the_close_matches():
    with pytest.raises(
        SceneError, match=r"^unknown scene 'two_side'; did you mean two_sided\? known scenes: default, "
    ):
        get_scene("two_side")
