"""The conformance suite: the same assertions for every backend, ours or a third party's.

One module, parametrised over the registry (``backends.backend_names()``) or over the names
``--backend NAME`` gives (repeatable; conftest.py). A new backend is one module and one
entry-point line, and then all of this runs on it without a line of test code
(test_plugins.py proves it on two plugin distributions, one with a planted bug):

- it starts, or says why not and what to install: a backend this machine lacks is reported, not
  failed (the machine's set-up is not the backend's conformance);
- the contract's shape: a ``Backend``, ``Capabilities``, a ``BackendInfo`` naming its adapter,
  ``close()`` twice and ``with``; a frame holds every output its plan asks for, and an output
  the capabilities do not list is a LightingError, not a wrong array;
- every built-in scene, in its own form and in the other lighting frequency where the backend
  lights so, is either drawn right (within the reference tolerance of the float64 reference on
  a G-buffer: its own, or the first built-in backend's that can judge it where its own cannot)
  or refused by a SceneError naming a field of the scene, which ``render(plan)`` raises too;
- for a backend that runs our shaders (``Capabilities.shader_language``), a bug planted in one
  shader module of that language through ``make_renderer(name, overrides=...)`` is caught by
  the reference and blamed on that backend, while the same scene passes without it.

Which tests exist depends on what each backend says of itself, so the backends are started
when this module is collected (the process's shared instances, which the tests then use), and
asked there which scenes they refuse. A backend whose sweep would take longer than
SWEEP_BUDGET_S, by its own frame time measured then, sweeps QUICK_SCENES instead (the
browsers: a frame is ~0.15 s plus the page; tests/backends/browser/test_browser_scenes.py sweeps them
fully); ``--full-sweep`` sweeps everything everywhere. No test is skipped: a test left without
parameters for the backends asked is deselected (conftest.py).

Measured on the 2-core machine, shared (idle to busy): wgpu's 111 tests (106 scene forms) take
2-5 s, moderngl's 1-5 s, wgpu-gl's 3-9 s, the fixed function's (41 forms drawn, 54 refused)
1-4 s, each browser's 8-16 s (at 64x48 a browser frame is fast enough for the full sweep); the
module, 661 tests, 26-56 s.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np
import pytest

from wgpu_lighting import backends
from wgpu_lighting.backends import Availability, availability, backend_names, get_renderer, make_renderer
from wgpu_lighting.backends.contract import Backend, BackendInfo, Capabilities, lighting_refusal
from wgpu_lighting.errors import LightingError, SceneError
from wgpu_lighting.frame.plan import OUTPUTS, plan_frame
from wgpu_lighting.frame.result import Frame, GBuffer, Timing
from wgpu_lighting.scene.library import get_scene, scene_names
from wgpu_lighting.scene.model import FREQUENCIES, DirectionalLight, Scene
from wgpu_lighting.shaders import shader_text
from wgpu_lighting.verify.crosscheck import crosscheck

pytestmark = pytest.mark.gpu

SIZE = (64, 48)
"""Small, to keep the sweep fast, and not square, so that a backend that ignores the plan's
aspect ratio fails."""
SWEEP_BUDGET_S = 20.0
"""The longest a backend's scene sweep may take by its measured frame time (two frames a form:
the image and the G-buffer) before it sweeps QUICK_SCENES instead."""
QUICK_SCENES = (
    "default",
    "sphere_lambert_per_pixel",
    "sphere_phong_per_vertex",
    "sphere_toon_per_pixel",
    "lights_all_kinds",
    "two_sided",
    "teapot_toon",
    "nonuniform_scale",
    "multi_object",
    "hard_mirror",
    "hard_light_behind",
)
"""What a slow backend sweeps: every model, both frequencies (each scene is also drawn in its
other form), every light kind, two-sided lighting, a non-uniform scale, several objects, a
mirroring model matrix and the light behind the surface the specular gate is for."""


# --- what the backends say of themselves, asked once at collection -------------------------------


@dataclass
class Probe:
    """One backend as the collection found it: whether it started (its Availability, or what
    it raised that is no LightingError) and which scene forms it draws and which it refuses."""

    name: str
    found: Availability | None = None
    failure: str | None = None
    accepted: list[tuple[str, str]] = field(default_factory=list)
    refused: list[tuple[str, str]] = field(default_factory=list)
    quick: bool = False

    @property
    def started(self) -> bool:
        return self.found is not None and self.found.available


_probes: dict[str, Probe] = {}


def scene_form(scene_name: str, form: str) -> Scene:
    """A built-in scene as it is (``own``) or lit at another frequency (``per_vertex``, ``per_pixel``)."""
    scene = get_scene(scene_name)
    return scene if form == "own" else scene.with_lighting(frequency=form)


def forms_of(scene_name: str, capabilities: Capabilities) -> list[str]:
    """The forms of a scene a backend is swept in: its own, and each other frequency it lights at."""
    own = get_scene(scene_name).lighting.frequency
    return ["own"] + [f for f in FREQUENCIES if f != own and f in capabilities.frequencies]


def refusal_of(backend: Backend, scene: Scene) -> SceneError | None:
    """Why the backend will not draw the scene: its own refusal, else its capabilities'."""
    refused = backend.refusal(scene)
    return refused if refused is not None else lighting_refusal(backend.capabilities, scene)


def probe(name: str, full_sweep: bool) -> Probe:
    found = _probes.get(name)
    if found is not None:
        return found
    result = _probes[name] = Probe(name)
    try:
        result.found = availability(name)
    except Exception as error:  # a backend that cannot start must say so with BackendUnavailable
        result.failure = f"{type(error).__name__}: {error}"
        return result
    if not result.started:
        return result
    backend = get_renderer(name)
    for scene_name in scene_names():
        for form in forms_of(scene_name, backend.capabilities):
            drawn = refusal_of(backend, scene_form(scene_name, form)) is None
            (result.accepted if drawn else result.refused).append((scene_name, form))
    if result.accepted and not full_sweep:
        seconds = frame_seconds(backend, scene_form(*result.accepted[0]))
        frames = 2 if backend.capabilities.judged_gbuffer else 1
        result.quick = too_slow_to_sweep(len(result.accepted), frames * seconds)
        if result.quick:
            result.accepted = [(s, f) for s, f in result.accepted if s in QUICK_SCENES]
            result.refused = [(s, f) for s, f in result.refused if s in QUICK_SCENES]
    return result


def too_slow_to_sweep(forms: int, seconds_a_form: float, budget: float = SWEEP_BUDGET_S) -> bool:
    """Whether sweeping ``forms`` scene forms at ``seconds_a_form`` would take longer than ``budget``."""
    return forms * seconds_a_form > budget


def frame_seconds(backend: Backend, scene: Scene) -> float:
    """One frame's time at SIZE, the second of two (the first compiles the shaders); 0 for a
    backend that cannot draw it: its whole sweep then runs, and fails test by test, not here."""
    plan = plan_frame(scene, SIZE)
    times = []
    for _ in range(2):
        start = time.perf_counter()
        try:
            backend.render(plan)
        except Exception:  # the tests say what is wrong; the collection goes on
            return 0.0
        times.append(time.perf_counter() - start)
    return times[-1]


def asked(config: pytest.Config) -> list[str]:
    return list(dict.fromkeys(config.getoption("backend", default=None) or backend_names()))


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    full_sweep = bool(metafunc.config.getoption("full_sweep", default=False))
    probes = [probe(name, full_sweep) for name in asked(metafunc.config)]
    started = [p for p in probes if p.started]
    cases: dict[str, list[Any]] = {
        "backend_name": [pytest.param(p.name, id=p.name) for p in probes],
        "started": [pytest.param(p.name, id=p.name) for p in started],
        "accepted": [pytest.param((p.name, s, f), id=f"{p.name}-{s}-{f}") for p in started for s, f in p.accepted],
        "refused": [pytest.param((p.name, s, f), id=f"{p.name}-{s}-{f}") for p in started for s, f in p.refused],
        "planted": [
            pytest.param((p.name, label), id=f"{p.name}-{label.replace(' ', '_')}")
            for p in started
            for label, mutation in MUTATIONS.items()
            if mutation.applies_to(get_renderer(p.name))
        ],
    }
    for argname, params in cases.items():
        if argname in metafunc.fixturenames:
            if not params:  # deselected by conftest.py (NOTHING_TO_CHECK), not skipped
                params = [pytest.param(None, id="nothing", marks=pytest.mark.nothing_to_check)]
            metafunc.parametrize(argname, params)


# --- the judge ---------------------------------------------------------------------------------


def judges(name: str, capabilities: Capabilities, scene: Scene) -> tuple[str, ...]:
    """The backends to draw beside ``name`` so that the reference can judge it: none where its
    own G-buffer can (rgba32float, and per vertex with triangle indices), else the first of our
    built-in backends that starts here and has such a G-buffer."""
    per_vertex = scene.lighting.frequency == "per_vertex"
    if capabilities.judged_gbuffer and (capabilities.triangles or not per_vertex):
        return ()
    for candidate in backends.BUILTIN:
        if candidate == name or candidate not in backend_names():
            continue
        found = probe(candidate, full_sweep=True)
        if found.started and found.found is not None:
            other = found.found.capabilities
            if other.judged_gbuffer and other.triangles and refusal_of(get_renderer(candidate), scene) is None:
                return (candidate,)
    pytest.fail(f"no backend here has a G-buffer to judge {name} on (it has none of its own that can)")


def judged(name: str, backend: Backend, scene: Scene) -> Any:
    """The cross-check of ``backend`` (as ``name``) against the reference, with its judges."""
    return crosscheck(
        scene,
        backends=(*judges(name, backend.capabilities, scene), name),
        size=SIZE,
        renderers={name: backend},
        flip=False,  # the verdicts and the blamed term are what it reads
    )


# --- it starts, or says why not -------------------------------------------------------------------


def test_it_starts_or_says_why_and_what_to_install(backend_name):
    name = backend_name
    found = _probes[name]
    assert found.failure is None, f"starting {name} raised {found.failure}, not BackendUnavailable"
    assert found.found is not None
    if found.started:
        assert found.found.adapter, f"{name} started but names no adapter"
        return
    assert found.found.why, f"{name} cannot start and does not say why"
    if name in backends.BUILTIN:  # a third party's hint is its entry point's module (wgpu-lighting backends)
        assert found.found.install == backends.INSTALL[name] and found.found.install


# --- the contract's shape ------------------------------------------------------------------------


def test_the_contract_shape(started):
    backend = get_renderer(started)
    assert isinstance(backend, Backend)
    assert backend.name == started, "a backend's name is its registry name"
    assert isinstance(backend.capabilities, Capabilities)
    assert set(backend.capabilities.outputs) <= set(OUTPUTS) and backend.capabilities.outputs
    info = backend.info()
    assert isinstance(info, BackendInfo) and info.adapter, info


def test_close_twice_and_with(started):
    """A backend of its own (not the shared one): ``with`` gives it back and closes it, and
    closing it again is fine."""
    backend = make_renderer(started)
    with backend as entered:
        assert entered is backend
    backend.close()
    backend.close()


def test_a_frame_holds_what_its_plan_asks_for(started):
    """Each output its capabilities list, at each sample count it takes: the frame of the plan
    drawn, with that output's array (shape, dtype) and the others None; an output it lacks is a
    LightingError, not a wrong array."""
    backend = get_renderer(started)
    capabilities = backend.capabilities
    accepted = _probes[started].accepted
    assert accepted, f"{started} draws no built-in scene"
    scene = scene_form(*accepted[0])
    width, height = SIZE
    for output, samples, fmt in plans_to_draw(capabilities):
        formats = {"float": {"float_format": fmt}, "gbuffer": {"gbuffer_format": fmt}}.get(output, {})
        plan = plan_frame(scene, SIZE, samples=samples, outputs=(output,), **formats)
        frame = backend.render(plan)
        assert isinstance(frame, Frame) and frame.plan is plan
        assert isinstance(frame.timing, Timing) and frame.timing.wall_ms >= 0.0
        drawn = {"colour": frame.image, "float": frame.float_image, "gbuffer": frame.gbuffer}
        assert [o for o, value in drawn.items() if value is not None] == [output], f"{output}: {drawn}"
        if output == "colour":
            assert frame.image.shape == (height, width, 4) and frame.image.dtype == np.uint8
        elif output == "float":
            assert frame.float_image.shape == (height, width, 4) and frame.float_image.dtype == np.float32
        else:
            gbuffer = frame.gbuffer
            assert isinstance(gbuffer, GBuffer) and gbuffer.position.shape == (height, width, 3)
            assert gbuffer.covered.shape == (height, width) and gbuffer.covered.any()
            assert (gbuffer.triangle is not None) == (capabilities.triangles and fmt == "rgba32float")
    for output in [o for o in OUTPUTS if o not in capabilities.outputs]:
        with pytest.raises(LightingError):
            backend.render(plan_frame(scene, SIZE, outputs=(output,)))


def plans_to_draw(capabilities: Capabilities) -> list[tuple[str, int, str]]:
    """(output, samples, format) of every frame the capabilities promise: each output in each of
    its formats at one sample, and the colour and float images at each further sample count in
    the formats it multisamples (the G-buffer is always single-sampled)."""
    promised = [("colour", 1, "rgba8unorm")] if "colour" in capabilities.outputs else []
    if "float" in capabilities.outputs:
        promised += [("float", 1, fmt) for fmt in capabilities.float_formats]
    if "gbuffer" in capabilities.outputs:
        promised += [("gbuffer", 1, fmt) for fmt in capabilities.gbuffer_formats]
    single = list(promised)
    for samples in [s for s in capabilities.sample_counts if s > 1]:
        promised += [(o, samples, f) for o, _, f in single if o != "gbuffer" and f in capabilities.multisampled_formats]
    return promised


# --- every built-in scene: drawn right, or refused by a field -------------------------------------


@pytest.mark.slow
def test_a_scene_it_draws_passes_against_the_reference(accepted):
    name, scene_name, form = accepted
    backend = get_renderer(name)
    scene = scene_form(scene_name, form)
    report = judged(name, backend, scene)
    run = report.runs[name]
    assert run.available and run.error is None, report.table()
    assert run.vs_reference is not None, f"{name} was not judged against the reference\n{report.table()}"
    assert run.vs_reference.passed, report.table()


def test_a_scene_it_refuses_is_refused_by_a_field(refused):
    name, scene_name, form = refused
    backend = get_renderer(name)
    scene = scene_form(scene_name, form)
    refusal = refusal_of(backend, scene)
    assert isinstance(refusal, SceneError), refusal
    assert refusal.path and names_a_field(scene, refusal.path), f"{refusal.path!r} is no field of the scene"
    assert refusal.rule, "a refusal says why"
    output = next(o for o in OUTPUTS if o in backend.capabilities.outputs)
    with pytest.raises(SceneError) as raised:
        backend.render(plan_frame(scene, SIZE, outputs=(output,)))
    assert (raised.value.path, raised.value.rule) == (refusal.path, refusal.rule)


def names_a_field(scene: Scene, path: str) -> bool:
    """Whether ``path`` (``lights[0].attenuation``, ``lighting.model``) leads to a value of the
    scene: each name an attribute, each ``[i]`` an index that exists."""
    value: Any = scene
    for name, index in re.findall(r"([A-Za-z_]\w*)|\[(\d+)\]", path):
        try:
            value = getattr(value, name) if name else value[int(index)]
        except (AttributeError, IndexError, TypeError):
            return False
    head = re.match(r"[A-Za-z_]\w*", path)
    return head is not None and head.group() in {f.name for f in fields(Scene)}


def test_a_slow_backend_sweeps_the_quick_scenes_by_its_frame_time():
    assert set(QUICK_SCENES) <= set(scene_names())
    assert too_slow_to_sweep(106, 2 * 0.15)  # a browser at 0.15 s a frame: 32 s
    assert not too_slow_to_sweep(106, 2 * 0.005)  # lavapipe at 64x48: 1 s


def test_names_a_field_reads_paths_as_the_scene_errors_write_them():
    scene = get_scene("lights_all_kinds")
    assert names_a_field(scene, "lights[2].attenuation") and names_a_field(scene, "lighting.model")
    assert names_a_field(scene, "objects[0].material.shininess")
    assert not names_a_field(scene, "lights[9]") and not names_a_field(scene, "lighting.colour")
    assert not names_a_field(scene, "") and not names_a_field(scene, "fixed-function")


# --- a planted shader bug is caught -----------------------------------------------------------------


@dataclass(frozen=True)
class Mutation:
    """A known bug: ``function`` of shader module ``module`` replaced, in each language, and the
    scene that shows it against the reference (tests/verify/test_mutations.py,
    tests/backends/browser/test_browser_mutations.py)."""

    module: str
    function: str
    replacements: dict[str, str]
    scene: Callable[[], Scene]

    def applies_to(self, backend: Backend) -> bool:
        language = backend.capabilities.shader_language
        return language in self.replacements and refusal_of(backend, self.scene()) is None

    def overrides(self, language: str) -> dict[str, str]:
        """``overrides`` for make_renderer: the module's text with the function swapped."""
        text = shader_text(language, self.module)
        head = r"^fn\s+" if language == "wgsl" else r"^[A-Za-z_]\w*\s+"
        pattern = re.compile(head + self.function + r"\s*\([^;{]*\)[^{]*\{.*?^\}\n", re.M | re.S)
        swapped, count = pattern.subn(self.replacements[language].strip() + "\n", text)
        assert count == 1, f"{self.function} is not defined once in {language}/{self.module}.{language}"
        return {self.module: swapped}


def gate_scene() -> Scene:
    """A light from behind and to the right, shininess 4: a wide band of the sphere has N.L < 0
    where R.V > 0, which only the specular gate keeps dark."""
    scene = replace(get_scene("default"), lights=(DirectionalLight(direction=(0.9, 0.3, -0.5)),))
    material = replace(scene.objects[0].material, shininess=4.0)
    scene = replace(scene, objects=(replace(scene.objects[0], material=material),))
    return scene.with_lighting(model="phong", frequency="per_pixel")


MUTATIONS = {
    "no specular gate": Mutation(
        "specular",
        "specular_gate",
        {
            "wgsl": "fn specular_gate(n_dot_l: f32) -> f32 {\n    return 1.0;\n}",
            "glsl": "float specular_gate(float n_dot_l) {\n    return 1.0;\n}",
        },
        gate_scene,
    ),
    "model-view normals": Mutation(
        "spaces",
        "view_normal",
        {
            "wgsl": "fn view_normal(n_local: vec3<f32>) -> vec3<f32> {\n"
            "    let m = object.view_from_local;\n"
            "    return mat3x3<f32>(m[0].xyz, m[1].xyz, m[2].xyz) * n_local;\n}",
            "glsl": "vec3 view_normal(vec3 n_local) {\n    return mat3(object_.view_from_local) * n_local;\n}",
        },
        # per vertex: the reference lights the mesh's vertices with the CPU's normal matrix (per
        # pixel the G-buffer comes from the same mutated vertex stage and agrees with the image)
        lambda: get_scene("nonuniform_scale").with_lighting(frequency="per_vertex"),
    ),
}


def test_a_planted_shader_bug_is_caught_and_blamed(planted):
    name, label = planted
    mutation = MUTATIONS[label]
    scene = mutation.scene()
    honest = judged(name, get_renderer(name), scene)  # the control: without the mutation it passes
    control = honest.runs[name].vs_reference
    assert control is not None and control.passed, f"{name} fails this scene unmutated\n{honest.table()}"
    language = get_renderer(name).capabilities.shader_language
    assert language is not None
    with make_renderer(name, overrides=mutation.overrides(language)) as mutant:
        report = judged(name, mutant, scene)
    run = report.runs[name]
    assert run.available and run.error is None, report.table()
    assert run.vs_reference is not None and not run.vs_reference.passed, f"{label} was not caught\n{report.table()}"
    for judge in report.runs.keys() - {name}:  # the judges are honest: the blame is the mutant's
        assert report.runs[judge].vs_reference is None or report.runs[judge].vs_reference.passed, report.table()
