"""Framing, up axes, camera-placed lights and materials from mesh files (issue 17): the scene
model and the file format, without a GPU. Rendered checks are in tests/apps/cli/test_render_fit.py."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import trimesh

from wgpu_lighting.errors import SceneError
from wgpu_lighting.scene.files import SceneFileError, dumps_scene, load_scene, loads_scene
from wgpu_lighting.scene.framing import bounding_sphere, fit_camera
from wgpu_lighting.scene.model import (
    Camera,
    DirectionalLight,
    Material,
    MeshFile,
    PointLight,
    Scene,
    SceneObject,
    SpotLight,
)

FAR_AND_TINY = (30.0, -12.0, 7.0), 0.01


def sphere_file(folder, centre=FAR_AND_TINY[0], radius=FAR_AND_TINY[1], name="tiny.obj"):
    mesh = trimesh.creation.icosphere(subdivisions=2, radius=radius)
    mesh.apply_translation(centre)
    mesh.export(folder / name)
    return folder / name


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _angle_seen(camera: Camera, centre, radius) -> float:
    """Half the angle the sphere subtends from the eye, in degrees."""
    return math.degrees(math.asin(radius / np.linalg.norm(np.subtract(centre, camera.eye))))


@pytest.mark.parametrize("aspect", [1.0, 2.0, 0.5])
def test_a_fitted_perspective_camera_holds_the_sphere_in_the_narrower_field_of_view(aspect):
    camera = Camera(eye=(1.0, 2.0, 3.0), target=(0.0, 0.5, 0.0), fov_y=40.0)
    centre, radius = (5.0, -3.0, 2.0), 0.25
    fitted = camera.fitted_to(centre, radius, aspect)
    assert fitted.fit and fitted.target == centre
    assert np.allclose(_unit(np.subtract(fitted.target, fitted.eye)), _unit(np.subtract(camera.target, camera.eye)))
    half_x = math.degrees(math.atan(math.tan(math.radians(20.0)) * aspect))
    narrower = min(20.0, half_x)
    seen = _angle_seen(fitted, centre, radius)
    assert narrower / 1.1 < seen < narrower  # fills it, within the margin, and no more
    distance = np.linalg.norm(np.subtract(centre, fitted.eye))
    assert 0 < fitted.near < distance - radius and fitted.far > distance + radius


def test_a_fitted_orthographic_camera_holds_the_sphere_in_its_view_volume():
    camera = Camera(projection="orthographic")
    fitted = camera.fitted_to((1.0, 1.0, 1.0), 3.0, aspect=0.5)
    assert fitted.ortho_height * 0.5 >= 2 * 3.0  # the narrower width holds the diameter
    distance = np.linalg.norm(np.subtract((1.0, 1.0, 1.0), fitted.eye))
    assert 0 < fitted.near < distance - 3.0 and fitted.far > distance + 3.0


def test_fit_camera_centres_a_far_tiny_mesh_and_keeps_the_direction(tmp_path):
    path = sphere_file(tmp_path)
    camera = Camera(eye=(0.0, 1.0, 4.0))
    scene = Scene((SceneObject(MeshFile(str(path))),), camera=camera)
    centre, radius = bounding_sphere(scene)
    assert np.allclose(centre, FAR_AND_TINY[0], atol=1e-9) and radius == pytest.approx(FAR_AND_TINY[1], rel=1e-6)
    fitted = fit_camera(scene).camera
    assert np.allclose(fitted.target, FAR_AND_TINY[0], atol=1e-9)
    assert np.allclose(_unit(np.subtract(fitted.target, fitted.eye)), _unit(np.subtract(camera.target, camera.eye)))
    assert _angle_seen(fitted, centre, radius) == pytest.approx(22.5 / 1.05, rel=0.01)


def test_the_bounding_sphere_follows_the_model_matrix_and_holds_every_object(tmp_path):
    path = sphere_file(tmp_path, centre=(0.0, 0.0, 0.0), radius=1.0)
    moved = ((2.0, 0.0, 0.0, 10.0), (0.0, 2.0, 0.0, 0.0), (0.0, 0.0, 2.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    scene = Scene((SceneObject(MeshFile(str(path)), model=moved), SceneObject(MeshFile(str(path)))))
    centre, radius = bounding_sphere(scene)
    assert np.allclose(centre, (5.5, 0.0, 0.0), atol=1e-9) and radius == pytest.approx(6.5, rel=1e-3)


def test_a_scene_whose_vertices_coincide_cannot_be_framed():
    from wgpu_lighting.geometry.mesh import Mesh

    point = Mesh(np.zeros((3, 3)), np.array([[0, 1, 2]]), name="point")
    with pytest.raises(SceneError, match="camera.fit: every vertex"):
        fit_camera(Scene((SceneObject(point),)))


# --- up_axis --------------------------------------------------------------------------------------


def test_up_axis_z_stands_a_z_up_file_up(tmp_path):
    trimesh.creation.box(extents=(0.2, 0.4, 2.0)).export(tmp_path / "tall_in_z.obj")  # tall along its z
    for up_axis, tall in (("y", 2), ("z", 1)):
        obj = SceneObject(MeshFile(str(tmp_path / "tall_in_z.obj")), up_axis=up_axis)
        from wgpu_lighting.scene.meshes import local_positions

        matrix = np.array(obj.world_from_local)
        world = local_positions(obj) @ matrix[:3, :3].T + matrix[:3, 3]
        extent = np.ptp(world, axis=0)
        assert np.argmax(extent) == tall, (up_axis, extent)
        assert np.linalg.det(matrix[:3, :3]) == pytest.approx(1.0)  # a turn: the winding stays
    turned = SceneObject(MeshFile("x.obj"), up_axis="z")
    assert np.allclose(np.array(turned.world_from_local)[:3, :3] @ (0, 0, 1), (0, 1, 0))  # file +z is world +y
    assert np.allclose(np.array(turned.world_from_local)[:3, :3] @ (0, 1, 0), (0, 0, -1))


def test_up_axis_comes_after_nothing_and_before_the_model():
    model = ((1.0, 0.0, 0.0, 5.0), (0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    obj = SceneObject(MeshFile("x.obj"), model=model, up_axis="z")
    p = np.array(obj.world_from_local) @ (0.0, 0.0, 1.0, 1.0)
    assert np.allclose(p, (5.0, 1.0, 0.0, 1.0))


def test_a_bad_up_axis_is_named_in_the_file():
    with pytest.raises(SceneError, match=r"objects\[0\].up_axis: 'x'"):
        loads_scene('[[objects]]\nmesh = { builtin = "cube" }\nup_axis = "x"\n')


# --- lights placed by the camera ------------------------------------------------------------------


def test_a_camera_offset_places_the_light_in_the_cameras_frame_in_units_of_its_distance():
    camera = Camera(eye=(0.0, 0.0, 10.0), target=(0.0, 0.0, 0.0))
    scene = Scene((SceneObject(MeshFile("x.obj")),), lights=(PointLight(camera_offset=(0.5, 1.0, 0.0)),), camera=camera)
    assert np.allclose(scene.lights[0].position, (5.0, 10.0, 10.0))  # right and up of the eye, 10 units away
    moved = replace(scene, camera=Camera(eye=(0.0, 0.0, -1.0)))  # from behind, one unit away
    assert np.allclose(moved.lights[0].position, (-0.5, 1.0, -1.0))


def test_a_spot_follows_the_camera_too_and_other_lights_stay():
    lights = (SpotLight(camera_offset=(0.0, 0.0, 0.0)), DirectionalLight(), PointLight(position=(1.0, 2.0, 3.0)))
    scene = Scene((SceneObject(MeshFile("x.obj")),), lights=lights, camera=Camera(eye=(3.0, 0.0, 0.0)))
    assert np.allclose(scene.lights[0].position, (3.0, 0.0, 0.0))
    assert scene.lights[1:] == lights[1:]


def test_a_camera_light_in_a_file_is_written_without_its_derived_position_and_reads_back():
    text = '[[lights]]\nkind = "point"\ncamera_offset = [0.3, 0.4, 0.0]\n[[objects]]\nmesh = { builtin = "cube" }\n'
    scene = loads_scene(text)
    written = dumps_scene(scene)
    assert "camera_offset = [0.3, 0.4, 0.0]" in written and "position" not in written.split("[[lights]]")[1]
    assert loads_scene(written) == scene
    assert "camera_offset" not in dumps_scene(Scene((SceneObject(MeshFile("x.obj")),)))  # TOML has no null


def test_a_light_with_both_a_position_and_a_camera_offset_is_refused():
    with pytest.raises(SceneError, match=r"lights\[0\].position: the light has a camera_offset"):
        loads_scene(
            '[[lights]]\nkind = "point"\nposition = [1, 2, 3]\ncamera_offset = [0, 0, 0]\n'
            '[[objects]]\nmesh = { builtin = "cube" }\n'
        )


# --- camera.fit in a scene file -------------------------------------------------------------------


def test_camera_fit_in_a_file_frames_the_scene_when_it_is_read(tmp_path):
    sphere_file(tmp_path)
    (tmp_path / "s.toml").write_text('[camera]\nfit = true\n[[objects]]\nmesh = { path = "tiny.obj" }\n')
    scene = load_scene(tmp_path / "s.toml")
    assert scene.camera.fit and np.allclose(scene.camera.target, FAR_AND_TINY[0], atol=1e-9)
    again = loads_scene(dumps_scene(scene))
    assert np.allclose(again.camera.eye, scene.camera.eye, rtol=1e-12)  # refitted on reading, within rounding


def test_camera_fit_with_a_missing_mesh_names_the_file_and_the_object(tmp_path):
    (tmp_path / "s.toml").write_text('[camera]\nfit = true\n[[objects]]\nmesh = { path = "gone.obj" }\n')
    with pytest.raises(SceneFileError, match=r"s.toml: objects\[0\].mesh.path: .*gone.obj' does not exist"):
        load_scene(tmp_path / "s.toml")


# --- material = "from_file" -----------------------------------------------------------------------

TRIANGLE = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


def test_an_obj_with_its_mtl_gives_ka_kd_ks_ns(tmp_path):
    (tmp_path / "red.mtl").write_text("newmtl red\nKa 0.1 0.2 0.3\nKd 0.8 0.1 0.05\nKs 0.5 0.6 0.7\nNs 40\n")
    (tmp_path / "red.obj").write_text("mtllib red.mtl\nusemtl red\n" + TRIANGLE)
    (tmp_path / "s.toml").write_text('[[objects]]\nmesh = { path = "red.obj" }\nmaterial = "from_file"\n')
    material = load_scene(tmp_path / "s.toml").objects[0].material
    assert material == Material(
        ambient=(0.1, 0.2, 0.3), diffuse=(0.8, 0.1, 0.05), specular=(0.5, 0.6, 0.7), shininess=40
    )


def test_a_glb_gives_its_base_colour_factor_as_the_diffuse_colour(tmp_path):
    box = trimesh.creation.box()
    pbr = trimesh.visual.material.PBRMaterial(baseColorFactor=[0.2, 0.4, 0.6, 1.0], metallicFactor=0.7)
    box.visual = trimesh.visual.TextureVisuals(material=pbr)
    box.export(tmp_path / "blue.glb")
    scene = loads_scene('[[objects]]\nmesh = { path = "blue.glb" }\nmaterial = "from_file"\n', base_dir=tmp_path)
    material = scene.objects[0].material
    assert np.allclose(material.diffuse, (0.2, 0.4, 0.6), atol=0.5 / 255)  # trimesh keeps the factor in 8 bits
    assert material.specular == Material().specular and material.ambient == Material().ambient


@pytest.mark.parametrize(
    ("files", "said"),
    [
        ({"plain.obj": TRIANGLE}, "holds no material"),
        ({"plain.obj": "mtllib nowhere.mtl\nusemtl x\n" + TRIANGLE}, "is the .mtl beside it"),
    ],
)
def test_a_file_without_a_material_is_named(tmp_path, files, said):
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    (tmp_path / "s.toml").write_text('[[objects]]\nmesh = { path = "plain.obj" }\nmaterial = "from_file"\n')
    with pytest.raises(SceneFileError) as error:
        load_scene(tmp_path / "s.toml")
    assert "s.toml: objects[0].mesh.path: " in str(error.value) and "plain.obj" in str(error.value)
    assert said in str(error.value)


def test_a_glb_without_a_material_is_named(tmp_path):
    trimesh.creation.box().export(tmp_path / "grey.glb")
    with pytest.raises(SceneError, match=r"grey.glb' holds no material"):
        loads_scene('[[objects]]\nmesh = { path = "grey.glb" }\nmaterial = "from_file"\n', base_dir=tmp_path)


def test_from_file_needs_a_file_and_other_strings_are_refused():
    with pytest.raises(SceneError, match=r'objects\[0\].material: "from_file" needs a mesh read from a file'):
        loads_scene('[[objects]]\nmesh = { builtin = "cube" }\nmaterial = "from_file"\n')
    with pytest.raises(SceneError, match=r"objects\[0\].material: 'shiny' is neither a table nor \"from_file\""):
        loads_scene('[[objects]]\nmesh = { builtin = "cube" }\nmaterial = "shiny"\n')


def test_parts_with_different_materials_are_refused_by_name(tmp_path):
    (tmp_path / "two.mtl").write_text("newmtl red\nKd 1 0 0\nnewmtl green\nKd 0 1 0\n")
    (tmp_path / "two.obj").write_text(
        "mtllib two.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nusemtl red\nf 1 2 3\nusemtl green\nf 2 4 3\n"
    )
    with pytest.raises(SceneError, match=r"different materials \(green, red\)"):
        loads_scene('[[objects]]\nmesh = { path = "two.obj" }\nmaterial = "from_file"\n', base_dir=tmp_path)
