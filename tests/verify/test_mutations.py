"""The cross-check catches real errors: plant a known bug in one GLSL function (through
GLRenderer's test-only ``overrides``, never in the shipped files) and the comparison must FAIL,
and the reference must say which backend is wrong where it can see the bug."""

from __future__ import annotations

import re
from dataclasses import replace

import pytest

from wgpu_lighting.backends.gl import GLRenderer
from wgpu_lighting.scene.library import get_scene
from wgpu_lighting.scene.model import DirectionalLight
from wgpu_lighting.shaders.glsl_stage import module_text
from wgpu_lighting.verify import crosscheck as cc

pytestmark = pytest.mark.gpu

SIZE = (128, 128)


def replace_function(module: str, name: str, new_function: str) -> str:
    """The GLSL module ``module`` with the definition of function ``name`` swapped for ``new_function``."""
    text = module_text(module)
    pattern = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*\s+" + name + r"\s*\([^;{]*\)\s*\{.*?^\}\n", re.M | re.S)
    swapped, count = pattern.subn(new_function.strip() + "\n", text)
    assert count == 1, f"{name} is not defined once in glsl/{module}.glsl"
    return swapped


@pytest.fixture
def mutant():
    """Make a GLRenderer with some modules swapped; closed after the test."""
    made = []

    def make(**overrides: str) -> GLRenderer:
        renderer = GLRenderer(overrides=overrides)
        made.append(renderer)
        return renderer

    yield make
    for renderer in made:
        renderer.close()


def check(scene, renderer):
    return cc.crosscheck(scene, backends=("wgpu", "moderngl"), size=SIZE, renderers={"moderngl": renderer})


def assert_caught_and_attributed(report, term: str):
    assert not report.passed, report.table()
    assert not report.pairs[("wgpu", "moderngl")].passed, report.table()
    assert report.runs["wgpu"].vs_reference.passed, report.table()
    assert not report.runs["moderngl"].vs_reference.passed, "the reference blames the OpenGL port\n" + report.table()
    assert_named(report, term)


def assert_named(report, term: str):
    """The attribution names the planted bug's term, for the mutant only (verify/attribution.py)."""
    assert set(report.attributions) == {"moderngl"}, report.rules_text()
    assert report.attributions["moderngl"].term == term, report.attributions["moderngl"].summary()
    assert report.to_dict()["attributions"]["moderngl"]["term"] == term


def test_the_unmutated_port_passes(mutant):
    assert check(get_scene("nonuniform_scale"), mutant()).passed


# A light from behind and to the right: the visible sphere has a wide band where N.L < 0 but
# R.V > 0 (Phong) or N.H > 0 (Blinn-Phong), which only the gate keeps dark.
BACK_LIGHT = DirectionalLight(direction=(0.9, 0.3, -0.5))
NO_GATE = "float specular_gate(float n_dot_l) {\n    return 1.0;\n}"


@pytest.mark.parametrize("model", ["phong", "blinn_phong"])
@pytest.mark.parametrize("frequency", ["per_pixel", "per_vertex"])
def test_a_port_without_the_specular_gate_fails(mutant, model, frequency):
    scene = replace(get_scene("default"), lights=(BACK_LIGHT,))
    scene = replace(
        scene, objects=(replace(scene.objects[0], material=replace(scene.objects[0].material, shininess=4.0)),)
    )
    scene = scene.with_lighting(model=model, frequency=frequency)
    renderer = mutant(specular=replace_function("specular", "specular_gate", NO_GATE))
    report = check(scene, renderer)
    assert_caught_and_attributed(report, "specular")
    assert report.attributions["moderngl"].change.how == "without its gate"
    assert report.pairs[("wgpu", "moderngl")].max_abs_255 >= 7  # measured: 7-8/255 Phong, more for Blinn-Phong


MODEL_VIEW_NORMALS = "vec3 view_normal(vec3 n_local) {\n    return mat3(object_.view_from_local) * n_local;\n}"


def test_normals_moved_by_the_model_view_matrix_fail_on_a_non_uniform_scale(mutant):
    scene = get_scene("nonuniform_scale")  # scale (1.7, 0.6, 1): M and M^-T differ in direction
    renderer = mutant(spaces=replace_function("spaces", "view_normal", MODEL_VIEW_NORMALS))
    report = check(scene, renderer)
    assert not report.passed
    pair = report.pairs[("wgpu", "moderngl")]
    assert not pair.passed and pair.share_above_small > 0.05, report.table()
    # Per pixel the G-buffer comes from the same (mutated) vertex stage, so the reference on it
    # agrees with the wrong image: only the backend-against-backend comparison sees this bug.
    assert report.runs["moderngl"].vs_reference.passed
    # ...and the pair's failing pixels are named from that G-buffer: its normals are the model-view's
    assert_named(report, "normal")
    assert report.attributions["moderngl"].change.how == "in the wrong space"


def test_normals_moved_by_the_model_view_matrix_are_blamed_per_vertex(mutant):
    # Per vertex the reference lights the mesh's own vertices with the CPU's normal matrix.
    scene = get_scene("nonuniform_scale").with_lighting(frequency="per_vertex")
    renderer = mutant(spaces=replace_function("spaces", "view_normal", MODEL_VIEW_NORMALS))
    report = check(scene, renderer)
    assert_caught_and_attributed(report, "normal")
    assert report.attributions["moderngl"].change.how == "in the wrong space"


def test_the_same_mutation_is_harmless_on_a_uniform_scale(mutant):
    # The control: a rotation times a uniform scale moves normals correctly, so nothing fails.
    renderer = mutant(spaces=replace_function("spaces", "view_normal", MODEL_VIEW_NORMALS))
    assert check(get_scene("default"), renderer).passed


PLAIN_POW = "float safe_pow(float base, float exponent) {\n    return pow(max(base, 0.0), exponent);\n}"


def test_plain_pow_fails_where_shininess_is_zero(mutant):
    # x^0 must be 1 for every x >= 0; llvmpipe's pow(0, 0) is 0 (docs/spec.md section 7).
    scene = get_scene("default")
    matte = replace(scene.objects[0].material, shininess=0.0, specular=(0.3, 0.3, 0.3))
    scene = replace(scene, objects=(replace(scene.objects[0], material=matte),)).with_lighting(model="phong")
    renderer = mutant(math=replace_function("math", "safe_pow", PLAIN_POW))
    assert_caught_and_attributed(check(scene, renderer), "specular")


def test_a_swapped_spot_condition_fails(mutant):
    # WGSL select(f, t, c) ported as c ? f : t (the operand order trap): the cone turns inside out.
    swapped = (
        "float spot_effect(vec3 l_view, Light light) {\n"
        "    float cos_angle = dot(-l_view, light.spot_direction);\n"
        "    return cos_angle >= light.cos_cutoff ? 0.0 : safe_pow(cos_angle, light.spot_exponent);\n}"
    )
    renderer = mutant(light_spot=replace_function("light_spot", "spot_effect", swapped))
    report = check(get_scene("light_spot"), renderer)
    assert_caught_and_attributed(report, "spot")
    assert report.attributions["moderngl"].change.how == "cone inside out"
