"""Every validation rule of the scene model, the mesh and the scene-file reader: one bad input
each, with the exact message a user sees."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from wgpu_lighting.checks import FLOAT32_MAX
from wgpu_lighting.errors import SceneError
from wgpu_lighting.geometry.mesh import Mesh
from wgpu_lighting.scene.files import loads_scene
from wgpu_lighting.scene.model import (
    MAX_LIGHTS,
    BuiltinMesh,
    Camera,
    DirectionalLight,
    Lighting,
    Material,
    PointLight,
    Scene,
    SceneObject,
    SpotLight,
)

NAN, INF = math.nan, math.inf
SPHERE = SceneObject(BuiltinMesh.of("uv_sphere"))
OBJECT_TOML = '\n[[objects]]\nmesh = { builtin = "uv_sphere" }\n'


def rejects(message: str):
    """pytest.raises for a SceneError whose text is exactly ``message``."""
    return pytest.raises(SceneError, match=f"^{re.escape(message)}$")


# --- finite numbers -----------------------------------------------------------------------------


def test_nan_in_a_colour():
    with rejects("diffuse[0]: NaN is not allowed"):
        Material(diffuse=(NAN, 0.0, 0.0))


def test_inf_in_a_light_colour():
    with rejects("specular[2]: inf is not allowed (values must be finite)"):
        DirectionalLight(specular=(1.0, 1.0, INF))


def test_inf_in_a_position():
    with rejects("position[1]: inf is not allowed (values must be finite)"):
        PointLight(position=(0.0, INF, 0.0))


def test_nan_in_the_camera():
    with rejects("eye[2]: NaN is not allowed"):
        Camera(eye=(0.0, 0.0, NAN))


def test_minus_inf_in_a_matrix():
    model = ((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, -INF), (0, 0, 0, 1))
    with rejects("model[2][3]: -inf is not allowed (values must be finite)"):
        SceneObject(BuiltinMesh.of("cube"), model=model)


def test_nan_in_a_matrix():
    model = ((1, 0, 0, 0), (0, NAN, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1))
    with rejects("model[1][1]: NaN is not allowed"):
        SceneObject(BuiltinMesh.of("cube"), model=model)


def test_a_matrix_needs_four_rows_of_four():
    with rejects("model[1]: has 3 components; it needs 4"):
        SceneObject(BuiltinMesh.of("cube"), model=((1, 0, 0, 0), (0, 1, 0), (0, 0, 1, 0), (0, 0, 0, 1)))


# --- lights ---------------------------------------------------------------------------------------


def test_negative_attenuation_component():
    with rejects("attenuation[1]: -0.5 is negative; k0, k1, k2 must be >= 0"):
        PointLight(attenuation=(1.0, -0.5, 0.0))


def test_all_zero_attenuation():
    with rejects("attenuation: (0, 0, 0) divides by zero; at least one of k0, k1, k2 must be > 0"):
        SpotLight(attenuation=(0.0, 0.0, 0.0))


@pytest.mark.parametrize("cutoff", [120.0, -1.0, 90.5, 179.9, 181.0])
def test_spot_cutoff_out_of_range(cutoff):
    text = f"{cutoff:g}"
    with rejects(f"spot_cutoff: {text} is not in [0, 90] and not 180"):
        SpotLight(spot_cutoff=cutoff)


@pytest.mark.parametrize("cutoff", [0.0, 45, 90.0, 180.0])
def test_spot_cutoff_in_range_is_accepted(cutoff):
    assert SpotLight(spot_cutoff=cutoff).spot_cutoff == float(cutoff)


def test_negative_spot_exponent():
    with rejects("spot_exponent: -2 is negative; it must be >= 0"):
        SpotLight(spot_exponent=-2.0)


def test_zero_length_direction():
    with rejects("direction: (0, 0, 0) has zero length; a direction must be non-zero"):
        DirectionalLight(direction=(0.0, 0.0, 0.0))


def test_zero_length_spot_direction():
    with rejects("spot_direction: (0, 0, 0) has zero length; a direction must be non-zero"):
        SpotLight(spot_direction=(0.0, -0.0, 0.0))


def test_too_many_lights():
    with rejects(f"lights: has {MAX_LIGHTS + 1} lights; at most {MAX_LIGHTS} are supported"):
        Scene(objects=(SPHERE,), lights=(DirectionalLight(),) * (MAX_LIGHTS + 1))


def test_max_lights_is_accepted():
    assert len(Scene(objects=(SPHERE,), lights=(PointLight(),) * MAX_LIGHTS).lights) == MAX_LIGHTS


def test_a_light_must_be_a_light():
    with rejects("lights[0]: Material is not a light"):
        Scene(objects=(SPHERE,), lights=(Material(),))


# --- materials --------------------------------------------------------------------------------------


def test_negative_shininess():
    with rejects("shininess: -1 is negative; it must be >= 0"):
        Material(shininess=-1.0)


def test_shininess_zero_and_huge_are_accepted():
    assert Material(shininess=0).shininess == 0.0
    assert Material(shininess=10000).shininess == 10000.0


@pytest.mark.parametrize(
    "value, text",
    [
        (10**400, "100000...000000 (an integer of 401 digits)"),
        (-(10**5000) - 7, "-100000...000007 (an integer of 5001 digits)"),
    ],
    ids=["401 digits", "5001 digits"],  # str() refuses integers of more than 4300 digits
)
def test_an_integer_beyond_the_largest_float_is_refused_by_name(value, text):
    with rejects(f"shininess: {text} is too large (values must be finite)"):
        Material(shininess=value)


def test_a_400_digit_integer_in_a_file_is_refused_by_its_path():
    with rejects(
        "objects[0].material.shininess: 999999...999999 (an integer of 400 digits) is too large (values must be finite)"
    ):
        loads_scene(OBJECT_TOML + "[objects.material]\nshininess = " + "9" * 400 + "\n")


def test_an_integer_too_long_for_python_to_read_is_a_toml_error():
    with rejects("invalid TOML: Exceeds the limit (4300 digits) for integer string conversion: value has 5000 digits"):
        loads_scene("background = " + "9" * 5000 + "\n")


def test_arrays_nested_too_deeply_are_a_toml_error():
    with rejects("invalid TOML: arrays or inline tables nested too deeply to read"):
        loads_scene("background = " + "[" * 2000 + "]" * 2000 + "\n")


def test_a_value_that_refuses_float_is_not_a_number():
    with rejects("shininess: array([1., 2.]) is not a number"):
        Material(shininess=np.array([1.0, 2.0]))


@pytest.mark.parametrize("alpha, text", [(1.5, "1.5"), (-0.1, "-0.1")])
def test_alpha_out_of_range(alpha, text):
    with rejects(f"alpha: {text} is not in [0, 1]"):
        Material(alpha=alpha)


def test_colours_above_one_are_accepted():
    assert Material(diffuse=(2.0, -0.5, 1.0)).diffuse == (2.0, -0.5, 1.0)


def test_a_colour_needs_three_components():
    with rejects("ambient: has 2 components; it needs 3"):
        Material(ambient=(0.1, 0.2))


def test_a_colour_must_be_a_sequence():
    with rejects("ambient: 'red' is not a sequence of 3 numbers"):
        Material(ambient="red")


# --- camera -------------------------------------------------------------------------------------------


def test_zero_length_up():
    with rejects("up: (0, 0, 0) has zero length; a direction must be non-zero"):
        Camera(up=(0.0, 0.0, 0.0))


def test_eye_equals_target():
    with rejects("target: equals eye; the camera has no view direction"):
        Camera(eye=(1.0, 2.0, 3.0), target=(1.0, 2.0, 3.0))


def test_up_parallel_to_the_view_direction():
    with rejects("up: (0, 2, 0) is parallel to the view direction"):
        Camera(eye=(0.0, 5.0, 0.0), target=(0.0, 0.0, 0.0), up=(0.0, 2.0, 0.0))


@pytest.mark.parametrize("near, text", [(0.0, "0"), (-1.0, "-1")])
def test_near_not_positive(near, text):
    with rejects(f"near: {text} must be > 0"):
        Camera(near=near)


@pytest.mark.parametrize("far", [10.0, 5.0])
def test_near_not_below_far(far):
    with rejects(f"far: {far:g} must be greater than near (10)"):
        Camera(near=10.0, far=far)


@pytest.mark.parametrize("fov, text", [(0.0, "0"), (180.0, "180"), (-5.0, "-5"), (200.0, "200")])
def test_fov_out_of_range(fov, text):
    with rejects(f"fov_y: {text} is not in (0, 180)"):
        Camera(fov_y=fov)


def test_unknown_projection():
    with rejects("projection: 'fisheye' is not one of 'perspective', 'orthographic'"):
        Camera(projection="fisheye")


# --- lighting -----------------------------------------------------------------------------------------


@pytest.mark.parametrize("thresholds, index, text", [((0.5, 0.5, 0.25), 1, "0.5"), ((0.9, 0.5, 0.6), 2, "0.6")])
def test_toon_thresholds_not_decreasing(thresholds, index, text):
    with rejects(f"toon_thresholds[{index}]: {text} is not below the one before; thresholds must decrease"):
        Lighting(toon_thresholds=thresholds)


def test_wrong_number_of_toon_colours():
    with rejects("toon_colours: has 3 colours; 3 thresholds need 4"):
        Lighting(toon_colours=((1.0, 1.0, 1.0),) * 3)


def test_too_many_toon_bands():
    with rejects(f"toon_colours: has 9 bands; at most {Lighting.MAX_TOON_BANDS} are supported"):
        Lighting(toon_thresholds=tuple(0.9 - 0.1 * i for i in range(8)), toon_colours=((0.5, 0.5, 0.5),) * 9)


def test_toon_thresholds_must_be_a_sequence():
    with rejects("toon_thresholds: 0.5 is not a sequence"):
        Lighting(toon_thresholds=0.5)


def test_unknown_reflection_model():
    with rejects("model: 'pbr' is not one of 'lambert', 'phong', 'blinn_phong', 'toon'"):
        Lighting(model="pbr")


def test_flag_must_be_a_bool():
    with rejects("two_sided: 1 is not true or false"):
        Lighting(two_sided=1)


def test_toon_needs_a_light():
    with rejects("lighting.model: toon needs at least one light for its intensity"):
        Scene(objects=(SPHERE,), lights=(), lighting=Lighting(model="toon"))


def test_with_lighting_reports_under_lighting():
    scene = Scene(objects=(SPHERE,))
    with rejects("lighting.frequency: 'per_face' is not one of 'per_vertex', 'per_pixel'"):
        scene.with_lighting(frequency="per_face")


# --- scene --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "background, message",
    [
        ((0.0, 0.0, 0.0, 2.0), "background[3]: 2 is not in [0, 1]"),
        ((0.0, -0.5, 0.0, 1.0), "background[1]: -0.5 is not in [0, 1]"),
        ((0.0, 0.0, 0.0), "background: has 3 components; it needs 4"),
    ],
)
def test_background_out_of_range(background, message):
    with rejects(message):
        Scene(objects=(SPHERE,), background=background)


def test_camera_and_lighting_must_be_their_types():
    with rejects("camera: dict is not a Camera"):
        Scene(objects=(SPHERE,), camera={"eye": (0, 0, 4)})
    with rejects("lighting: str is not a Lighting"):
        Scene(objects=(SPHERE,), lighting="toon")


def test_no_objects():
    with rejects("objects: the scene has no objects to draw"):
        Scene(objects=())


def test_objects_must_be_a_sequence():
    with rejects("objects: 5 is not a sequence"):
        Scene(objects=5)


def test_scene_name_must_be_a_string():
    with rejects("name: 5 is not a string"):
        Scene(objects=(SPHERE,), name=5)


def test_unknown_normal_source():
    with rejects("normals: 'smooth' is not one of 'given', 'face', 'uniform', 'area', 'angle'"):
        SceneObject(BuiltinMesh.of("cube"), normals="smooth")


def test_builtin_mesh_parameters_are_numbers():
    with rejects("params.segments: True is not a number"):
        BuiltinMesh.of("uv_sphere", segments=True)


# --- meshes (mesh.py) ---------------------------------------------------------------------------------


TRIANGLE = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]


def test_mesh_without_vertices():
    with rejects("mesh.positions: the mesh is empty (no vertices)"):
        Mesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.uint32))


def test_mesh_without_triangles():
    with rejects("mesh.indices: the mesh is empty (no triangles)"):
        Mesh(TRIANGLE, np.zeros((0, 3), dtype=np.uint32))


@pytest.mark.parametrize("bad", [3, -1])
def test_index_out_of_range(bad):
    with rejects(f"mesh.indices[0][2]: {bad} is out of range for 3 vertices"):
        Mesh(TRIANGLE, [[0, 1, bad]])


def test_indices_must_make_whole_triangles():
    with rejects("mesh.indices: 4 indices do not make whole triangles"):
        Mesh(TRIANGLE, [0, 1, 2, 0])


def test_nan_in_mesh_positions():
    with rejects("bunny.positions[1][1]: NaN is not allowed (1 bad rows)"):
        Mesh([[0, 0, 0], [1, NAN, 0], [0, 1, 0]], [[0, 1, 2]], name="bunny")


def test_inf_in_mesh_normals():
    normals = [[0, 0, 1], [0, 0, 1], [0, INF, 1]]
    with rejects("mesh.normals[2][1]: inf is not allowed (1 bad rows)"):
        Mesh(TRIANGLE, [[0, 1, 2]], normals=normals)


def test_nan_in_mesh_normals():
    normals = [[0, 0, NAN], [0, 0, 1], [0, 0, 1]]
    with rejects("mesh.normals[0][2]: NaN is not allowed (1 bad rows)"):
        Mesh(TRIANGLE, [[0, 1, 2]], normals=normals)


def test_mesh_normals_must_match_positions():
    with rejects("mesh.normals: shape (2, 3) does not match positions (3, 3)"):
        Mesh(TRIANGLE, [[0, 1, 2]], normals=[[0, 0, 1], [0, 0, 1]])


# --- scene files: unknown keys at every depth ------------------------------------------------------------


@pytest.mark.parametrize(
    "text, message",
    [
        (
            'nmae = "x"\n' + OBJECT_TOML,
            "nmae: unknown key; known: objects, lights, camera, lighting, background, name, description; "
            "did you mean name?",
        ),
        (
            "[camera]\nfovy = 30\n" + OBJECT_TOML,
            "camera.fovy: unknown key; known: eye, target, up, projection, fov_y, ortho_height, near, far, "
            "fit; did you mean fov_y?",
        ),
        (
            "[lighting]\ntwo_side = true\n" + OBJECT_TOML,
            "lighting.two_side: unknown key; known: model, frequency, local_viewer, two_sided, global_ambient, "
            "toon_thresholds, toon_colours, color_material; did you mean two_sided?",
        ),
        (
            '[[lights]]\nkind = "point"\n[[lights]]\nkind = "spot"\nspot_cutof = 20\n' + OBJECT_TOML,
            "lights[1].spot_cutof: unknown key; known: kind, position, spot_direction, spot_cutoff, spot_exponent, "
            "attenuation, ambient, diffuse, specular, camera_offset; did you mean spot_cutoff?",
        ),
        (
            '[[lights]]\nkind = "directional"\nposition = [1, 2, 3]\n' + OBJECT_TOML,
            "lights[0].position: unknown key; known: kind, direction, ambient, diffuse, specular",
        ),
        (
            OBJECT_TOML + "colour = 3\n",
            "objects[0].colour: unknown key; known: mesh, model, material, back_material, normals, name, cull, up_axis",
        ),
        (
            OBJECT_TOML + "[objects.material]\nshinyness = 3\n",
            "objects[0].material.shinyness: unknown key; known: emission, ambient, diffuse, specular, shininess, "
            "alpha; did you mean shininess?",
        ),
        (
            OBJECT_TOML + OBJECT_TOML + "[objects.back_material]\nspecularity = 3\n",
            "objects[1].back_material.specularity: unknown key; known: emission, ambient, diffuse, specular, "
            "shininess, alpha; did you mean specular?",
        ),
        ('[[objects]]\nmesh = { path = "a.obj", scale = 2 }\n', "objects[0].mesh.scale: unknown key; known: path"),
        (
            '[[objects]]\nmesh = { builtin = "uv_sphere", segmnets = 8 }\n',
            "objects[0].mesh.segmnets: unknown key; known: builtin, radius, segments, rings; did you mean segments?",
        ),
        (
            '[[objects]]\nmesh = { builtin = "torus", radius = 3 }\n',
            "objects[0].mesh.radius: unknown key; known: builtin, major_radius, minor_radius, segments, sides; "
            "did you mean minor_radius?",
        ),
    ],
)
def test_toml_unknown_keys(text, message):
    with rejects(message):
        loads_scene(text)


# --- scene files: wrong types --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text, message",
    [
        (
            OBJECT_TOML + '[objects.material]\nshininess = "high"\n',
            "objects[0].material.shininess: 'high' is not a number",
        ),
        (
            OBJECT_TOML + "[objects.material]\ndiffuse = 0.5\n",
            "objects[0].material.diffuse: 0.5 is not a sequence of 3 numbers",
        ),
        (
            OBJECT_TOML + "[objects.material]\ndiffuse = { r = 1 }\n",
            "objects[0].material.diffuse: {'r': 1} is not a sequence of 3 numbers",
        ),
        (
            OBJECT_TOML + "[objects.material]\nalpha = 1979-05-27\n",
            "objects[0].material.alpha: datetime.date(1979, 5, 27) is not a number",
        ),
        ("[lighting]\nlocal_viewer = 1\n" + OBJECT_TOML, "lighting.local_viewer: 1 is not true or false"),
        ("[lighting]\ntoon_thresholds = 0.5\n" + OBJECT_TOML, "lighting.toon_thresholds: 0.5 is not a sequence"),
        ("camera = 5\n" + OBJECT_TOML, "camera: 5 is not a table"),
        ("name = 5\n" + OBJECT_TOML, "name: 5 is not a string"),
        ('description = ["a"]\n' + OBJECT_TOML, "description: ['a'] is not a string"),
        ('[lights]\nkind = "point"\n' + OBJECT_TOML, "lights: is a table; write one [[lights]] table per item"),
        ("lights = 3\n" + OBJECT_TOML, "lights: 3 is not an array of tables ([[lights]])"),
        ("lights = [1]\n" + OBJECT_TOML, "lights[0]: 1 is not a table"),
        (
            "[[lights]]\ndirection = [1, 2, 3]\n" + OBJECT_TOML,
            "lights[0].kind: missing; one of 'directional', 'point', 'spot'",
        ),
        (
            '[[lights]]\nkind = "sun"\n' + OBJECT_TOML,
            "lights[0].kind: 'sun' is not one of 'directional', 'point', 'spot'",
        ),
        ("objects = 3\n", "objects: 3 is not an array of tables ([[objects]])"),
        ("", "objects: the scene has no objects to draw"),
        (
            '[[objects]]\nname = "x"\n',
            'objects[0].mesh: missing; write mesh = { builtin = "uv_sphere" } or mesh = { path = "file.obj" }',
        ),
        (
            '[[objects]]\nmesh = "cube"\n',
            'objects[0].mesh: \'cube\' is not a table; write { builtin = "uv_sphere" } or { path = "file.obj" }',
        ),
        (
            '[[objects]]\nmesh = { path = "a.obj", builtin = "cube" }\n',
            "objects[0].mesh: needs exactly one of builtin (a built-in mesh name) or path (a mesh file)",
        ),
        ("[[objects]]\nmesh = { builtin = 3 }\n", "objects[0].mesh.builtin: 3 is not a mesh name"),
        ("[[objects]]\nmesh = { path = 3 }\n", "objects[0].mesh.path: 3 is not a file path"),
        (
            '[[objects]]\nmesh = { builtin = "uv_sphere", segments = "many" }\n',
            "objects[0].mesh.segments: 'many' is not a number",
        ),
        (OBJECT_TOML + 'model = "identity"\n', "objects[0].model: 'identity' is not a 4x4 matrix"),
        (
            OBJECT_TOML + "model = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]\n",
            "objects[0].model: has 3 rows; a 4x4 matrix needs 4",
        ),
        (OBJECT_TOML + "name = 3\n", "objects[0].name: 3 is not a string"),
    ],
)
def test_toml_wrong_types(text, message):
    with rejects(message):
        loads_scene(text)


# --- scene files: every rule comes back under its path ---------------------------------------------------------


@pytest.mark.parametrize(
    "text, message",
    [
        (
            '[[lights]]\nkind = "point"\n[[lights]]\nkind = "point"\n[[lights]]\nkind = "spot"\nspot_cutoff = 120\n'
            + OBJECT_TOML,
            "lights[2].spot_cutoff: 120 is not in [0, 90] and not 180",
        ),
        (
            OBJECT_TOML + OBJECT_TOML + "[objects.material]\nshininess = -1\n",
            "objects[1].material.shininess: -1 is negative; it must be >= 0",
        ),
        (OBJECT_TOML + "[objects.back_material]\nalpha = 2\n", "objects[0].back_material.alpha: 2 is not in [0, 1]"),
        (
            OBJECT_TOML + "model = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [inf, 0, 0, 1]]\n",
            "objects[0].model[3][0]: inf is not allowed (values must be finite)",
        ),
        (
            OBJECT_TOML + "[objects.material]\nemission = [0, nan, 0]\n",
            "objects[0].material.emission[1]: NaN is not allowed",
        ),
        (
            '[[lights]]\nkind = "point"\nattenuation = [0, 0, 0]\n' + OBJECT_TOML,
            "lights[0].attenuation: (0, 0, 0) divides by zero; at least one of k0, k1, k2 must be > 0",
        ),
        (
            '[[lights]]\nkind = "point"\nattenuation = [1, -1, 0]\n' + OBJECT_TOML,
            "lights[0].attenuation[1]: -1 is negative; k0, k1, k2 must be >= 0",
        ),
        (
            '[[lights]]\nkind = "spot"\nspot_direction = [0, 0, 0]\n' + OBJECT_TOML,
            "lights[0].spot_direction: (0, 0, 0) has zero length; a direction must be non-zero",
        ),
        (
            '[[lights]]\nkind = "directional"\ndiffuse = [1, -inf, 1]\n' + OBJECT_TOML,
            "lights[0].diffuse[1]: -inf is not allowed (values must be finite)",
        ),
        ("[camera]\nnear = 0\n" + OBJECT_TOML, "camera.near: 0 must be > 0"),
        ("[camera]\neye = [0, 0, 0]\n" + OBJECT_TOML, "camera.target: equals eye; the camera has no view direction"),
        (
            '[lighting]\nmodel = "pbr"\n' + OBJECT_TOML,
            "lighting.model: 'pbr' is not one of 'lambert', 'phong', 'blinn_phong', 'toon'",
        ),
        (
            "[lighting]\ntoon_colours = [[1, 1, 1], [1, nan, 1], [0, 0, 0], [0, 0, 0]]\n" + OBJECT_TOML,
            "lighting.toon_colours[1][1]: NaN is not allowed",
        ),
        ("background = [0, 0, 0, 2]\n" + OBJECT_TOML, "background[3]: 2 is not in [0, 1]"),
        (
            "lights = [" + ", ".join(['{ kind = "point" }'] * 9) + "]\n" + OBJECT_TOML,
            "lights: has 9 lights; at most 8 are supported",
        ),
        (
            'lights = []\n[lighting]\nmodel = "toon"\n' + OBJECT_TOML,
            "lighting.model: toon needs at least one light for its intensity",
        ),
    ],
)
def test_toml_errors_are_reported_under_their_path(text, message):
    with rejects(message):
        loads_scene(text)


def test_toml_unknown_builtin_mesh():
    with rejects(
        "objects[0].mesh.builtin: 'sphere' is not a built-in mesh; "
        "known: uv_sphere, colour_sphere, icosphere, cube, torus, plane, teapot"
    ):
        loads_scene('[[objects]]\nmesh = { builtin = "sphere" }\n')


def test_toml_syntax_error_names_the_line():
    with rejects("invalid TOML: Invalid value (at line 2, column 8)"):
        loads_scene("background = [0, 0, 0, 1]\nname = \n" + OBJECT_TOML)


def test_a_value_beyond_float32_is_refused_by_name():
    # It would reach the GPU as infinity (every value is packed as float32).
    with pytest.raises(SceneError, match=r"^shininess: 1e\+308 is beyond float32's range"):
        Material(shininess=1e308)
    with pytest.raises(SceneError, match=r"^position\[0\]: -1e\+39 is beyond float32's range"):
        PointLight(position=(-1e39, 0.0, 0.0))
    assert Material(shininess=FLOAT32_MAX).shininess == FLOAT32_MAX
