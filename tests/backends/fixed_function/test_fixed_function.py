"""The fixed-function backend (issue 14): OpenGL's own glLight/glMaterial lighting, judged like
the other backends, against wgpu, moderngl and the reference, with its API differences shown
where they are predicted rather than hidden (docs/api-differences.md, "The fixed function")."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from wgpu_lighting.apps import cli
from wgpu_lighting.backends import fixed_function as ff
from wgpu_lighting.errors import RenderError, SceneError
from wgpu_lighting.scene.library import get_scene, scene_names
from wgpu_lighting.scene.model import DirectionalLight, Material, PointLight, SpotLight
from wgpu_lighting.verify import crosscheck as cc
from wgpu_lighting.verify.metrics import Tolerance

pytestmark = pytest.mark.gpu

SIZE = (128, 96)
BACKENDS = ("wgpu", "moderngl", "fixed-function")

# Guards of ours that the fixed function does not have: it follows the GL equation as written,
# so these scenes are refused (the field that names the case) rather than drawn wrong.
GUARDS_IT_LACKS = {
    "hard_light_on_surface": ("lights[0].position", "d = 0"),
    "hard_attenuation_tiny": ("lights[0].attenuation", "cap the factor"),
}
# Precision: OpenGL moves GL_POSITION by the modelview in float32 (our renderers: float64 on the CPU).
FAR_FROM_ORIGIN = "hard_far_from_origin"


def per_vertex(name: str):
    return get_scene(name).with_lighting(frequency="per_vertex")


def drawable() -> list[str]:
    return [n for n in scene_names() if ff.refusal(per_vertex(n)) is None]


@pytest.fixture(scope="module")
def fixed():
    from wgpu_lighting.backends import get_renderer

    return get_renderer("fixed-function")


def test_the_drawable_scenes_are_the_blinn_phong_and_lambert_ones():
    names = drawable()
    assert len(names) >= 35
    for name in scene_names():
        scene = get_scene(name)
        if scene.lighting.model in ("phong", "toon"):
            assert name not in names
    assert "hard_singular_matrix" not in names


def test_every_blinn_phong_and_lambert_scene_is_drawn_or_refused_for_a_named_reason():
    """Issue 14: every built-in Blinn-Phong or Lambert scene passes compare in its per-vertex form
    (the test below), but for the refusals that name a case the fixed function cannot draw."""
    named_refusals = {"hard_singular_matrix": "objects[0].model"} | {n: f for n, (f, _) in GUARDS_IT_LACKS.items()}
    drawn = set(drawable())
    for name in scene_names():
        if get_scene(name).lighting.model not in ("blinn_phong", "lambert"):
            continue
        if name in named_refusals:
            assert name not in drawn and ff.refusal(per_vertex(name)).path == named_refusals[name]
        else:
            assert name in drawn, f"{name}: {ff.refusal(per_vertex(name))}"


@pytest.mark.parametrize("name", drawable())
def test_every_drawable_scene_passes_compare_in_its_per_vertex_form(name, tmp_path):
    report = cc.crosscheck(per_vertex(name), backends=BACKENDS, size=SIZE, flip=False)  # the verdicts only
    if not report.passed:
        cc.write_report(report, tmp_path)
    assert report.passed, report.table() + f"\npictures in {tmp_path}"
    run = report.runs["fixed-function"]
    assert run.gbuffer_source == "wgpu" and "no G-buffer of its own" in (run.gbuffer_note or "")
    assert run.vs_reference is not None and run.vs_reference.passed
    for pair in (("wgpu", "fixed-function"), ("moderngl", "fixed-function")):
        assert report.pairs[pair].max_abs_255 <= 1.0 + 1e-9, report.table()


@pytest.mark.parametrize("name", sorted(GUARDS_IT_LACKS))
def test_a_guard_the_fixed_function_lacks_is_refused_and_would_show_as_a_difference(name, monkeypatch):
    """Refused by the field, since drawn anyway (the refusal taken away) the fixed function
    differs from wgpu and the reference, while wgpu and moderngl agree (the guard)."""
    field, why = GUARDS_IT_LACKS[name]
    refused = ff.refusal(per_vertex(name))
    assert refused is not None and refused.path == field and why in refused.rule
    monkeypatch.setattr(ff, "_guard_refusal", lambda scene, base_dir: None)
    report = cc.crosscheck(per_vertex(name), backends=BACKENDS, size=SIZE)
    assert report.pairs[("wgpu", "moderngl")].passed
    assert not report.pairs[("wgpu", "fixed-function")].passed, why
    assert not report.runs["fixed-function"].vs_reference.passed


def test_the_guard_refusals_look_at_the_vertices_only():
    """A light just off the plane's vertex, and an attenuation floor met at every vertex, draw."""
    scene = per_vertex("hard_light_on_surface")
    assert ff.refusal(replace(scene, lights=(replace(scene.lights[0], position=(0.0, 0.0, 1e-3)),))) is None
    tiny = per_vertex("hard_attenuation_tiny")
    assert ff.refusal(replace(tiny, lights=(replace(tiny.lights[0], attenuation=(0.0, 0.0, 1e-5)),))) is None


def test_far_from_the_origin_lights_are_placed_relative_to_the_eye():
    """GL_POSITION is moved by a float32 modelview: with the view loaded as it is, 1e5 from the
    origin, the fixed function is off the reference on more pixels than the share allowed.
    Placing the lights relative to the eye (light - eye in float64, the view's rotation loaded)
    passes; composing the modelview on the GPU as well (glMultMatrixd after the view) is far
    worse: that is why view_from_local is multiplied in float64 and loaded whole."""
    scene = per_vertex(FAR_FROM_ORIGIN)
    assert ff.needs_camera_relative_lights(scene) and not ff.needs_camera_relative_lights(per_vertex("light_spot"))
    assert "glLoadMatrixd(view_rotation)" in ff.scene_calls(scene)
    view_loaded = ff.FixedFunctionRenderer()
    view_loaded.CAMERA_RELATIVE = False
    try:
        report = cc.crosscheck(scene, backends=BACKENDS, size=SIZE, renderers={"fixed-function": view_loaded})
    finally:
        view_loaded.close()
    for pair in (("wgpu", "fixed-function"), ("moderngl", "fixed-function")):
        assert report.pairs[pair].passed
    against = report.runs["fixed-function"].vs_reference
    assert against.max_abs_255 <= 2.0 and not against.passed
    composed = ff.FixedFunctionRenderer()
    composed.COMPOSE_ON_GPU = True
    try:
        worse = cc.crosscheck(scene, backends=BACKENDS, size=SIZE, renderers={"fixed-function": composed})
    finally:
        composed.close()
    assert worse.pairs[("wgpu", "fixed-function")].max_abs_255 > 50


# --- refusals ------------------------------------------------------------------------------------


def _sphere(**material):
    scene = get_scene("sphere_blinn_phong_per_vertex")
    return replace(scene, objects=(replace(scene.objects[0], **material),))


REFUSALS = {
    "per_pixel": (lambda: get_scene("light_spot"), "lighting.frequency", "per vertex only"),
    "phong": (lambda: get_scene("sphere_phong_per_vertex"), "lighting.model", "half vector"),
    "toon": (lambda: get_scene("sphere_toon_per_vertex"), "lighting.model", "no bands"),
    "shininess": (
        lambda: _sphere(material=Material(specular=(1, 1, 1), shininess=300.0)),
        "objects[0].material.shininess",
        "above 128",
    ),
    "back shininess": (
        lambda: _sphere(back_material=Material(shininess=129.0)).with_lighting(two_sided=True),
        "objects[0].back_material.shininess",
        "above 128",
    ),
    "spot exponent": (
        lambda: replace(per_vertex("light_spot"), lights=(SpotLight(position=(0, 2, 2), spot_exponent=200.0),)),
        "lights[0].spot_exponent",
        "above 128",
    ),
    "singular": (lambda: per_vertex("hard_singular_matrix"), "objects[0].model", "inverse transpose"),
}


@pytest.mark.parametrize("case", sorted(REFUSALS))
def test_a_scene_it_cannot_draw_is_refused_naming_the_field(case, fixed):
    make, path, why = REFUSALS[case]
    refused = ff.refusal(make())
    assert refused is not None and refused.path == path and why in refused.rule
    with pytest.raises(SceneError, match=path.replace("[", r"\[").replace("]", r"\]")):
        fixed.render(make(), SIZE)


def test_more_lights_than_gl_max_lights_is_refused():
    scene = per_vertex("lights_all_kinds")
    refused = ff.refusal(scene, max_lights=2)
    assert refused is not None and refused.path == "lights" and "GL_MAX_LIGHTS is 2" in refused.rule


def test_a_plan_drawn_frame_after_frame_is_checked_once(fixed, monkeypatch):
    """The guard refusals look at every vertex: a plan drawn again is not checked again."""
    checked = []
    refusal = fixed.refusal

    def counted(scene, base_dir=None):
        checked.append(scene)
        return refusal(scene, base_dir)

    monkeypatch.setattr(fixed, "refusal", counted)
    plan = fixed.plan(per_vertex("two_sided"), SIZE)
    for _ in range(3):
        fixed.render(plan)
    assert checked == [plan.scene]


def test_capabilities_leave_the_gbuffer_out_and_info_names_the_driver(fixed):
    caps = fixed.capabilities
    assert caps.outputs == {"colour", "float"} and caps.shader_language is None
    assert caps.models == {"lambert", "blinn_phong"} and caps.frequencies == {"per_vertex"}
    with pytest.raises(RenderError, match="cannot produce gbuffer"):
        fixed.render_gbuffer(per_vertex("two_sided"), SIZE)
    info = fixed.info()
    assert info.name == "fixed-function" and fixed.description == f"fixed function on {info.adapter} ({info.driver})"
    assert info.versions["PyOpenGL"]


def test_one_plan_draws_colour_and_float_as_the_single_output_calls_do(fixed):
    scene = per_vertex("two_sided")
    frame = fixed.render(fixed.plan(scene, SIZE, outputs=("colour", "float"), samples=4))
    assert fixed.last_timing is frame.timing and frame.gbuffer is None
    assert np.array_equal(frame.image, fixed.render(scene, SIZE, msaa=4))
    assert np.array_equal(frame.float_image, fixed.render_float(scene, SIZE, msaa=4))


def test_lambert_ignores_shininess_beyond_the_range(fixed):
    scene = _sphere(material=Material(shininess=1000.0)).with_lighting(model="lambert")
    assert ff.refusal(scene) is None
    assert fixed.render(scene, SIZE).shape == (96, 128, 4)


# --- shininess 0 ---------------------------------------------------------------------------------

SHININESS_0 = Material(ambient=(0.1, 0.1, 0.1), diffuse=(0.3, 0.3, 0.3), specular=(0.5, 0.5, 0.5), shininess=0.0)
AT = (1.5, 1.5, 2.5)
LIGHTS_0 = {
    "directional": (DirectionalLight(direction=(0.5, 0.6, 0.7)), False),
    "point, attenuation (1, 0, 0)": (PointLight(position=AT), False),
    "spot, cutoff 180": (SpotLight(position=AT, spot_cutoff=180.0), False),
    "point, attenuation (1, 0.1, 0)": (PointLight(position=AT, attenuation=(1.0, 0.1, 0.0)), True),
    "spot, cutoff 40": (SpotLight(position=AT, spot_direction=(-1.5, -1.5, -2.5), spot_cutoff=40.0), True),
}
# x^x is smallest at x = 1/e: the specular term 1 * s_m * s_l loses at most s_m s_l (1 - e^(-1/e)).
LARGEST_LOSS_255 = 255 * 0.5 * (1.0 - math.exp(-1.0 / math.e))


@pytest.mark.parametrize("label", list(LIGHTS_0))
def test_shininess_0_under_an_attenuated_or_spot_light_is_n_dot_l_to_the_n_dot_l(label):
    """Mesa's fixed function takes (N.L)^(N.L) for x^0 where the light is attenuated or a spot
    (llvmpipe's pow(0, 0) is 0 besides); the GL equation, the reference and our shaders take 1.
    Where predicted, the fixed function is darker, by at most s_m s_l (1 - e^(-1/e)); elsewhere
    it agrees. No built-in scene meets the case (docs/api-differences.md)."""
    light, predicted = LIGHTS_0[label]
    scene = replace(_sphere(material=SHININESS_0), lights=(light,))
    report = cc.crosscheck(scene, backends=BACKENDS, size=SIZE)
    assert report.pairs[("wgpu", "moderngl")].passed
    pair = report.pairs[("wgpu", "fixed-function")]
    if not predicted:
        assert pair.passed, report.table()
        return
    assert not pair.passed
    assert 0.75 * LARGEST_LOSS_255 < pair.max_abs_255 <= LARGEST_LOSS_255 + 1.5
    wgpu, fixed = (report.runs[n].image.astype(int) for n in ("wgpu", "fixed-function"))
    covered = report.runs["wgpu"].covered
    assert (fixed[covered][:, :3] - wgpu[covered][:, :3]).max() <= 1  # darker, never brighter


def test_no_built_in_scene_meets_the_shininess_0_case():
    for name in drawable():
        scene = per_vertex(name)
        if scene.lighting.model != "blinn_phong":
            continue
        quirky = [
            i
            for i, light in enumerate(scene.lights)
            if (isinstance(light, SpotLight) and light.spot_cutoff != 180.0)
            or (not isinstance(light, DirectionalLight) and tuple(light.attenuation) != (1.0, 0.0, 0.0))
        ]
        for obj in scene.objects:
            if quirky and obj.material.shininess == 0.0 and any(obj.material.specular):
                pytest.fail(f"{name} meets Mesa's shininess 0 case: give it a tolerance named for it")


# --- the state and its mutations ------------------------------------------------------------------


def _lights_without_view(calls):
    """A planted bug: the lights placed with the identity, not the view, loaded."""
    identity = ff.Matrix("identity", np.eye(4))
    return [
        ff.Call("glLoadMatrixd", (identity,))
        if c.function == "glLoadMatrixd" and c.args[0].name == "view_from_world"
        else c
        for c in calls
    ]


def _lights_in_eye_space_twice(scene, aspect, **placement):
    """A planted bug: eye-space light values given with the view loaded, so moved twice."""
    from wgpu_lighting.shading.transforms import view_lights

    eye = view_lights(scene)
    moved = []
    for light, v in zip(scene.lights, eye, strict=True):
        if isinstance(light, DirectionalLight):
            moved.append(replace(light, direction=tuple(v.position[:3])))
        else:
            moved.append(replace(light, position=tuple(v.position[:3])))
    return ORIGINAL_FRAME_CALLS(replace(scene, lights=tuple(moved)), aspect, **placement)


ORIGINAL_FRAME_CALLS = ff.frame_calls
MUTATIONS = {
    "not moved by the view": lambda scene, aspect, **placement: _lights_without_view(
        ORIGINAL_FRAME_CALLS(scene, aspect, **placement)
    ),
    "in eye space twice": _lights_in_eye_space_twice,
}


@pytest.mark.parametrize("mutation", sorted(MUTATIONS))
@pytest.mark.parametrize("name", ["lights_all_kinds", "coarse_spot_per_vertex"])
def test_a_wrong_light_transform_fails_the_comparison(mutation, name, monkeypatch):
    monkeypatch.setattr(ff, "frame_calls", MUTATIONS[mutation])
    report = cc.crosscheck(per_vertex(name), backends=BACKENDS, size=SIZE)
    assert not report.pairs[("wgpu", "fixed-function")].passed
    assert not report.runs["fixed-function"].vs_reference.passed


def test_the_calls_printed_are_those_made():
    scene = per_vertex("lights_all_kinds")
    text = ff.scene_calls(scene)
    assert "glLightfv(GL_LIGHT2, GL_SPOT_DIRECTION, {-0.4, -1, -0.3});" in text
    assert text.index("glLoadMatrixd(view_from_world);") < text.index("GL_POSITION")
    assert "glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, 0);" in text
    mirrored = ff.scene_calls(per_vertex("hard_mirror"))
    assert "glFrontFace(GL_CW);" in mirrored


def test_render_float_gives_the_clamped_per_vertex_colours(fixed):
    scene = per_vertex("hard_bright_colours")
    image = fixed.render(scene, SIZE).astype(np.float64) / 255
    floats = fixed.render_float(scene, SIZE)
    assert floats.dtype == np.float32 and floats.max() <= 1.0 + 1e-5  # clamped, then interpolated
    assert np.abs(floats - image).max() <= 0.5 / 255 + 1e-6
    msaa = fixed.render(scene, SIZE, msaa=4)
    assert msaa.shape == image.shape


# --- one process, three EGL users ------------------------------------------------------------------


def test_pyopengl_moderngl_and_wgpu_share_the_process():
    """PyOpenGL's EGL context beside moderngl's and wgpu's own (and wgpu's OpenGL adapter): each
    backend in turn, twice, and every image agrees."""
    scene = per_vertex("two_sided")
    backends = ("wgpu", "moderngl", "wgpu-gl", "fixed-function")
    first = cc.crosscheck(scene, backends=backends, size=SIZE, tolerance=Tolerance())
    second = cc.crosscheck(scene, backends=tuple(reversed(backends)), size=SIZE)
    assert first.passed, first.table()
    assert second.passed, second.table()
    assert np.array_equal(first.runs["fixed-function"].image, second.runs["fixed-function"].image)


# --- the command line ------------------------------------------------------------------------------


def test_compare_per_vertex_runs_the_fixed_function(capsys):
    status = cli.main(["compare", "light_spot", "--backends", "wgpu,moderngl,fixed-function", "--per-vertex",
                       "--size", "128x96"])  # fmt: skip
    out = capsys.readouterr().out
    assert status == 0, out
    assert "fixed-function vs reference (on wgpu G-buffer)" in out and "(blinn_phong, per_vertex)" in out


def test_compare_says_what_to_add_for_a_per_pixel_scene(capsys):
    status = cli.main(["compare", "light_spot", "--backends", "wgpu,fixed-function", "--size", "64x48"])
    err = capsys.readouterr().err
    assert status == cli.ERROR_STATUS
    assert "fixed-function: lighting.frequency: per_pixel" in err and "--per-vertex" in err


def test_compare_default_backends_leave_the_fixed_function_out():
    assert "fixed-function" not in cc.DEFAULT_BACKENDS


def test_render_with_the_fixed_function(tmp_path, capsys):
    out = tmp_path / "ff.png"
    args = ["render", "coarse_sphere_per_vertex", "--backend", "fixed-function", "--size", "64x48"]
    assert cli.main([*args, "--output", str(out)]) == 0
    assert out.exists() and "fixed function on" in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.parametrize("name", drawable())
def test_every_drawable_scene_passes_compare_at_the_default_size(name):
    """The same, at compare's default size (a test a scene: pytest-xdist's workers share them)."""
    report = cc.crosscheck(per_vertex(name), backends=BACKENDS, flip=False)  # the verdicts only
    assert report.passed, f"{name}:\n{report.table()}"
