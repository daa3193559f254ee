"""The cross-check catches a planted bug in a browser twin (the test-only ``overrides`` of the
browser renderers, never the shipped files), as tests/verify/test_mutations.py does for the
OpenGL port: the comparison FAILS and the reference blames the browser where it can see the bug."""

from __future__ import annotations

import re
from dataclasses import replace

import pytest

from wgpu_lighting.backends.browser.renderer import WebGL2Renderer, WebGPURenderer
from wgpu_lighting.scene.library import get_scene
from wgpu_lighting.scene.model import DirectionalLight
from wgpu_lighting.shaders import shader_text
from wgpu_lighting.verify import crosscheck as cc

pytestmark = pytest.mark.browser

SIZE = (128, 128)
BACK_LIGHT = DirectionalLight(direction=(0.9, 0.3, -0.5))  # N.L < 0 where R.V > 0: only the gate keeps it dark

MUTANTS = {
    "no specular gate": {
        "browser-webgpu": ("specular", "specular_gate", "fn specular_gate(n_dot_l: f32) -> f32 {\n    return 1.0;\n}"),
        "browser-webgl2": ("specular", "specular_gate", "float specular_gate(float n_dot_l) {\n    return 1.0;\n}"),
    },
    "model-view normals": {
        "browser-webgpu": (
            "spaces",
            "view_normal",
            "fn view_normal(n_local: vec3<f32>) -> vec3<f32> {\n"
            "    let m = object.view_from_local;\n"
            "    return mat3x3<f32>(m[0].xyz, m[1].xyz, m[2].xyz) * n_local;\n}",
        ),
        "browser-webgl2": (
            "spaces",
            "view_normal",
            "vec3 view_normal(vec3 n_local) {\n    return mat3(object_.view_from_local) * n_local;\n}",
        ),
    },
}


def mutated(backend: str, module: str, function: str, new_function: str):
    language = "wgsl" if backend == "browser-webgpu" else "glsl"
    text = shader_text(language, module)
    head = r"^fn\s+" if language == "wgsl" else r"^[A-Za-z_]\w*\s+"
    pattern = re.compile(head + function + r"\s*\([^;{]*\)[^{]*\{.*?^\}\n", re.M | re.S)
    swapped, count = pattern.subn(new_function.strip() + "\n", text)
    assert count == 1, f"{function} is not defined once in {language}/{module}.{language}"
    make = WebGPURenderer if backend == "browser-webgpu" else WebGL2Renderer
    return make(overrides={module: swapped})


@pytest.fixture
def mutant():
    made = []

    def make(backend: str, mutation: str):
        renderer = mutated(backend, *MUTANTS[mutation][backend])
        made.append(renderer)
        return renderer

    yield make
    for renderer in made:
        renderer.close()


def gate_scene(model: str, frequency: str):
    scene = replace(get_scene("default"), lights=(BACK_LIGHT,))
    material = replace(scene.objects[0].material, shininess=4.0)
    scene = replace(scene, objects=(replace(scene.objects[0], material=material),))
    return scene.with_lighting(model=model, frequency=frequency)


def assert_named(report, backend: str, term: str, how: str):
    """The attribution (verify/attribution.py) names the planted bug's term, for the mutant only."""
    assert set(report.attributions) == {backend}, report.rules_text()
    change = report.attributions[backend].change
    assert change is not None and (change.term, change.how) == (term, how), report.attributions[backend].summary()


def check(scene, backend, renderer):
    backends = ("wgpu", "moderngl", backend) if scene.lighting.frequency == "per_vertex" else ("wgpu", backend)
    return cc.crosscheck(scene, backends=backends, size=SIZE, renderers={backend: renderer})


@pytest.mark.parametrize("backend", ["browser-webgpu", "browser-webgl2"])
@pytest.mark.parametrize("frequency", ["per_pixel", "per_vertex"])
def test_a_browser_twin_without_the_specular_gate_fails(mutant, backend, frequency):
    report = check(gate_scene("phong", frequency), backend, mutant(backend, "no specular gate"))
    assert not report.passed, report.table()
    assert not report.pairs[("wgpu", backend)].passed, report.table()
    assert report.runs["wgpu"].vs_reference.passed, report.table()
    assert not report.runs[backend].vs_reference.passed, "the reference blames the browser\n" + report.table()
    assert_named(report, backend, "specular", "without its gate")


@pytest.mark.parametrize("backend", ["browser-webgpu", "browser-webgl2"])
def test_a_browser_twin_with_model_view_normals_fails(mutant, backend):
    scene = get_scene("nonuniform_scale")  # scale (1.7, 0.6, 1): M and M^-T differ in direction
    report = check(scene, backend, mutant(backend, "model-view normals"))
    pair = report.pairs[("wgpu", backend)]
    assert not report.passed and not pair.passed and pair.share_above_small > 0.05, report.table()
    assert_named(report, backend, "normal", "in the wrong space")  # from its G-buffer's normals
    per_vertex = check(scene.with_lighting(frequency="per_vertex"), backend, mutant(backend, "model-view normals"))
    assert not per_vertex.passed and not per_vertex.runs[backend].vs_reference.passed, per_vertex.table()
    assert_named(per_vertex, backend, "normal", "in the wrong space")


@pytest.mark.parametrize("backend", ["browser-webgpu", "browser-webgl2"])
def test_the_unmutated_twins_pass_the_same_checks(backend, webgpu, webgl2):
    renderer = webgpu if backend == "browser-webgpu" else webgl2
    for frequency in ("per_pixel", "per_vertex"):
        report = check(gate_scene("phong", frequency), backend, renderer)
        assert report.passed, report.table()
