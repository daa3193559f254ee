"""The live page's JavaScript ports against the Python they mirror, on every built-in scene the page
can show, in Chromium: the cull decision (state.js windowCull against frame.plan's, which is
geometry.topology.window_cull), the scene checks (checkScene against scene.model's rules, by the
path each names) and the TOML export (toToml against scene.files.dumps_scene: the same layout and values).

Both sides read the same input: the preset state the page was built with (bundle.scene_state),
which Python reads back with scene_from_dict. CI has Chromium (ci/setup.sh): a missing one fails."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

import pytest

from wgpu_lighting.apps.live.page import write_live_page
from wgpu_lighting.errors import SceneError
from wgpu_lighting.frame.plan import plan_frame
from wgpu_lighting.scene.files import dumps_scene, loads_scene, scene_from_dict
from wgpu_lighting.scene.library import get_scene, scene_names

pytestmark = [pytest.mark.xdist_group("live_page_ports"), pytest.mark.browser]

SHOWN = [name for name in scene_names() if get_scene(name).lighting.color_material == "off"]
"""The page draws no colour material (bundle.scene_state refuses it by name), so those scenes
have no preset; every other built-in scene is one."""

PORTS = """() => {
    const data = JSON.parse(document.getElementById("live-data").textContent);
    const S = globalThis.WgpuLightingState;
    const out = {};
    for (const preset of data.presets) {
        if (!preset.id.startsWith("scene/")) continue;
        const state = preset.state;
        out[preset.id.slice(6)] = {
            state,
            culls: state.objects.map((o) => S.windowCull(state, o, S.findMesh(data, o.mesh, o.normals), data)),
            toml: S.toToml(state),
        };
    }
    return out;
}"""

CHECK = """(states) => states.map((state) => {
    try { globalThis.WgpuLightingState.checkScene(state); return null; }
    catch (error) { return error.message; }
})"""


@pytest.fixture(scope="module")
def page(tmp_path_factory, chromium):
    index: Path = write_live_page(
        tmp_path_factory.mktemp("ports") / "page", scenes=[(get_scene(n), None) for n in SHOWN], figures=False
    )
    opened = chromium.new_page()  # in the worker's one Chromium (tests/conftest.py)
    errors: list[str] = []
    opened.on("pageerror", lambda e: errors.append(str(e)))
    opened.goto(index.as_uri())
    opened.evaluate("window.wgpuLighting.ready")
    assert not errors, errors
    yield opened
    opened.close()


@pytest.fixture(scope="module")
def ported(page) -> dict:
    found = page.evaluate(PORTS)
    assert sorted(found) == sorted(SHOWN)
    return found


@pytest.mark.parametrize("name", SHOWN)
def test_window_cull_decides_as_the_frame_plan(ported, name):
    state = ported[name]["state"]
    plan = plan_frame(scene_from_dict(state), (64, 64))
    assert ported[name]["culls"] == [obj.cull for obj in plan.objects]


def test_the_scenes_cover_every_cull_decision(ported):
    # the parity above means little unless the scenes reach each answer, mirrors included
    seen = {cull for found in ported.values() for cull in found["culls"]}
    assert seen == {"none", "back", "front"}, seen


def _layout(text: str) -> list[str]:
    """Each line's table header or key, in order, an array's rows as "row": the document's layout
    without its values."""
    return ["row" if line.startswith(" ") else line.split(" = ", 1)[0] for line in text.splitlines()]


@pytest.mark.parametrize("name", SHOWN)
def test_the_toml_export_writes_what_dumps_scene_writes(ported, name):
    # The same tables and keys in the same order, and the same values as TOML reads them: numbers
    # are compared as numbers, since JavaScript writes the float 1.0 as 1 and 1e-5 as 0.00001.
    scene = scene_from_dict(ported[name]["state"])
    written, python = ported[name]["toml"], dumps_scene(scene)
    assert _layout(written) == _layout(python)
    assert tomllib.loads(written) == tomllib.loads(python)
    assert loads_scene(written) == scene


def _broken(state: dict) -> list[dict]:
    """The state with each of scene.model's cross-field rules broken once, where it applies."""
    out = []

    def changed(edit) -> None:
        next_state = copy.deepcopy(state)
        edit(next_state)
        out.append(next_state)

    for i, light in enumerate(state["lights"]):
        vector = {"directional": "direction", "spot": "spot_direction"}.get(light["kind"])
        if vector:
            changed(lambda s, i=i, vector=vector: s["lights"][i].__setitem__(vector, [0.0, 0.0, 0.0]))
        if light["kind"] != "directional":
            changed(lambda s, i=i: s["lights"][i].__setitem__("attenuation", [0.0, 0.0, 0.0]))
    changed(lambda s: s["camera"].__setitem__("target", list(s["camera"]["eye"])))
    thresholds = state["lighting"]["toon_thresholds"]
    if len(thresholds) >= 2:
        changed(lambda s: s["lighting"]["toon_thresholds"].__setitem__(1, s["lighting"]["toon_thresholds"][0]))
    changed(lambda s: (s["lighting"].__setitem__("model", "toon"), s.__setitem__("lights", [])))
    return out


def _python_verdict(state: dict) -> str | None:
    try:
        scene_from_dict(state)
    except SceneError as error:
        return error.path
    return None


@pytest.mark.parametrize("name", SHOWN)
def test_check_scene_refuses_what_python_refuses_by_the_same_path(page, ported, name):
    state = ported[name]["state"]
    states = [state, *_broken(state)]
    messages = page.evaluate(CHECK, states)
    assert messages[0] is None, messages[0]
    for broken, message in zip(states[1:], messages[1:], strict=True):
        path = _python_verdict(broken)
        assert path is not None, "the break is not one Python refuses"
        assert message is not None, f"checkScene let through what Python refuses at {path}"
        assert message.split(": ", 1)[0] == path, (message, path)
