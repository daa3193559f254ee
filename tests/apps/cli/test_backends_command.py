"""`wgpu-lighting backends`: every registered backend, whether it starts here and on what, or why
not and what to install; and the commands that take backend names take the registry's.

The listing must work exactly where something is missing (that is what it is for), so the
missing parts are made missing: Chromium by a WGPU_LIGHTING_CHROMIUM that is no executable,
moderngl and Playwright by a poisoned import, each in a subprocess of its own, and in this process a browser session
that cannot start, a module that is not installed and a factory that fails its own way."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest
from doubles import WrappedBackend

from wgpu_lighting import backends
from wgpu_lighting.apps import cli
from wgpu_lighting.errors import BackendUnavailable, SceneError

REPO = Path(__file__).resolve().parents[3]
WITHOUT_MODERNGL = """
import sys
sys.modules["moderngl"] = None  # `import moderngl` now raises ImportError, as where it is not installed
from wgpu_lighting.apps.cli import main
status = main(["backends"])
print("=" * 20, flush=True)
sys.exit(status or main(["backends", "--json"]))
"""


@pytest.mark.gpu
def test_it_lists_every_backend_where_chromium_and_moderngl_are_missing(tmp_path):
    not_executable = tmp_path / "chromium"
    not_executable.write_text("#!/bin/sh\n")
    env = {**os.environ, "WGPU_LIGHTING_CHROMIUM": str(not_executable)}
    done = subprocess.run(
        [sys.executable, "-c", WITHOUT_MODERNGL], cwd=REPO, env=env, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    text, _, as_json = done.stdout.partition("=" * 20 + "\n")
    listed = {entry["name"]: entry for entry in json.loads(as_json)}
    assert list(listed) == list(backends.backend_names())  # the registry's order, ours first

    moderngl = listed["moderngl"]
    assert not moderngl["available"] and "moderngl" in moderngl["why"]
    assert moderngl["install"] == backends.INSTALL["moderngl"] and moderngl["info"] is None
    for browser in ("browser-webgpu", "browser-webgl2"):
        assert not listed[browser]["available"], listed[browser]
        assert f"WGPU_LIGHTING_CHROMIUM={not_executable} is not an executable file" in listed[browser]["why"]
        assert listed[browser]["install"] == backends.INSTALL[browser]
    wgpu = listed["wgpu"]
    assert wgpu["available"] and wgpu["info"]["adapter"] and wgpu["why"] is None and wgpu["install"] is None
    assert wgpu["capabilities"]["shader_language"] == "wgsl" and "colour" in wgpu["capabilities"]["outputs"]
    assert wgpu["builtin"] and wgpu["entry_point"] == "wgpu_lighting.backends.wgpu:Renderer"

    lines = text.splitlines()
    names = [line.split()[0] for line in lines if not line.startswith(" ")][:-1]
    assert names == list(listed)
    at = lines.index(next(line for line in lines if line.startswith("moderngl ")))
    assert "  cannot start: " in lines[at] and lines[at + 1].strip() == f"install: {backends.INSTALL['moderngl']}"
    at = lines.index(next(line for line in lines if line.startswith("wgpu ")))
    assert f"  starts: {wgpu['info']['adapter']}" in lines[at]
    assert lines[at + 1].strip().startswith("outputs colour, float, gbuffer") and "wgsl shaders" in lines[at + 1]
    assert lines[at + 2].strip().startswith("draws lambert, phong, blinn_phong, toon; per_vertex, per_pixel")
    starting = sum(entry["available"] for entry in listed.values())
    assert lines[-1] == f"{len(listed)} backends registered, {starting} start here"


WITHOUT_PLAYWRIGHT = """
import sys
sys.modules["playwright"] = None  # `import playwright.sync_api` now raises ImportError
from wgpu_lighting.apps.cli import main
sys.exit(main(["backends", "--json"]))
"""


@pytest.mark.gpu
def test_it_lists_the_browsers_as_needing_playwright_where_it_is_missing():
    done = subprocess.run(
        [sys.executable, "-c", WITHOUT_PLAYWRIGHT], cwd=REPO, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    listed = {entry["name"]: entry for entry in json.loads(done.stdout)}
    for browser in ("browser-webgpu", "browser-webgl2"):
        assert not listed[browser]["available"]
        assert "playwright is not installed" in listed[browser]["why"], listed[browser]["why"]
        assert "pip install 'wgpu-lighting[browser]'" in listed[browser]["install"]
    assert all(listed[name]["available"] for name in ("wgpu", "moderngl", "fixed-function"))


def exploding(**options):
    raise RuntimeError("planted: this factory fails its own way")


@pytest.fixture
def registered(monkeypatch):
    """Replace the registry (its cache) by the entries given: ``registered(name=entry, ...)``."""

    def register(**entries):
        monkeypatch.setattr(backends, "_registry", dict(entries))

    return register


def entry(name: str, load=None, value: str | None = None):
    """An entry point as importlib.metadata gives one; ``load`` what it loads (None: its module)."""
    if load is None:
        from importlib.metadata import EntryPoint

        return EntryPoint(name, value or f"{name}:Backend", backends.ENTRY_POINT_GROUP)
    return SimpleNamespace(name=name, value=value, module=value.partition(":")[0], dist=None, load=lambda: load)


@pytest.mark.gpu
def test_a_third_partys_backend_that_cannot_start_is_listed_with_its_module(registered, capsys):
    registered(
        wgpu=backends.registry()["wgpu"],
        **{
            "not-installed": entry("not-installed", value="no_such_module_of_wgpu_lighting:Backend"),
            "exploding": entry("exploding", load=exploding, value="exploding_backend:Backend"),
        },
    )
    assert cli.main(["backends"]) == 0  # listed, even though two cannot start
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("wgpu           starts: ")
    assert lines[3] == (
        "not-installed  cannot start: not-installed: cannot import its module (No module named "
        "'no_such_module_of_wgpu_lighting'); install the package that registers 'not-installed'"
    )
    assert (
        lines[4]
        == "               install: install the package that provides it (module no_such_module_of_wgpu_lighting)"
    )
    assert lines[5] == "exploding      cannot start: RuntimeError: planted: this factory fails its own way"
    assert lines[6] == "               install: install the package that provides it (module exploding_backend)"
    assert lines[7:] == ["3 backends registered, 1 start here"]


def test_a_browser_that_cannot_start_is_listed_with_why_and_what_to_install(registered, monkeypatch, capsys):
    from wgpu_lighting.backends.browser import renderer

    def no_browser():
        raise BackendUnavailable("planted: no Chromium here")

    monkeypatch.setattr(renderer, "browser_session", no_browser)
    monkeypatch.setattr(backends, "_RENDERERS", {})  # not the process's browser, if it has one
    registered(**{"browser-webgpu": backends.registry()["browser-webgpu"]})
    assert cli.main(["backends", "--json"]) == 0
    [listed] = json.loads(capsys.readouterr().out)
    assert listed == {
        "name": "browser-webgpu",
        "builtin": True,
        "entry_point": "wgpu_lighting.backends.browser.renderer:WebGPURenderer",
        "available": False,
        "info": None,
        "capabilities": None,
        "why": "planted: no Chromium here",
        "install": backends.INSTALL["browser-webgpu"],
    }


def test_an_unreadable_registry_is_status_2(monkeypatch, capsys):
    def unreadable():
        raise BackendUnavailable("the wgpu_lighting.backends entry points lack wgpu: planted")

    monkeypatch.setattr(backends, "registry", unreadable)
    assert cli.main(["backends"]) == 2
    captured = capsys.readouterr()
    assert captured.err == "wgpu-lighting: error: the wgpu_lighting.backends entry points lack wgpu: planted\n"
    assert not captured.out
    with pytest.raises(SystemExit):
        cli.main(["backends", "--help"])
    table = capsys.readouterr().out.partition("exit status:")[2]
    assert "  2  bad input" in table and "a backend that cannot start is listed, with status 0" in table


# --- the names other commands take are the registry's --------------------------------------------


def test_a_name_no_backend_has_is_refused_with_the_registrys_names(tmp_path, capsys):
    known = ", ".join(backends.backend_names())
    assert cli.main(["render", "default", "-o", str(tmp_path / "x.png"), "--backend", "nope"]) == 2
    assert capsys.readouterr().err == f"wgpu-lighting: error: --backend: nope is not one of {known}\n"
    assert cli.main(["compare", "default", "--backends", "wgpu,nope"]) == 2
    assert capsys.readouterr().err == f"wgpu-lighting: error: --backends: nope is not one of {known}\n"
    assert not list(tmp_path.iterdir())


class Delegating(WrappedBackend):
    """A third party's backend meeting the Protocol alone (no PlanRenderer, no render(scene))."""

    def __init__(self):  # takes no options: --adapter is refused
        super().__init__(backends.get_renderer("wgpu"), name="delegating")


@pytest.mark.gpu
def test_render_draws_with_a_third_partys_backend_through_the_contract(registered, tmp_path, capsys):
    registered(wgpu=backends.registry()["wgpu"], delegating=entry("delegating", load=Delegating, value="d:Delegating"))
    out = tmp_path / "d.png"
    assert cli.main(["render", "default", "-o", str(out), "--size", "24x16", "--backend", "delegating"]) == 0
    adapter = backends.get_renderer("wgpu").info().adapter
    assert capsys.readouterr().out.startswith(f"wrote {out} (24x16, {adapter}, ")  # not wgpu's light paths
    assert out.stat().st_size > 0
    # an option only the wgpu backends take: the backend says so (make_renderer), status 2
    assert cli.main(["render", "default", "-o", str(out), "--backend", "delegating", "--adapter", "gl"]) == 2
    assert "backend 'delegating' takes none of adapter" in capsys.readouterr().err


class PerVertexOnly(Delegating):
    """A third party's backend that lights per vertex only, and says so by its refusal."""

    def refusal(self, scene, base_dir=None):
        if scene.lighting.frequency != "per_vertex":
            return SceneError("lighting.frequency", f"{scene.lighting.frequency}: this backend lights per vertex only")
        return None


@pytest.mark.gpu
def test_compare_refuses_a_scene_a_named_backend_refuses_before_drawing(registered, monkeypatch, capsys):
    registered(wgpu=backends.registry()["wgpu"], delegating=entry("delegating", load=PerVertexOnly, value="d:P"))
    monkeypatch.setattr(backends, "_RENDERERS", {})
    assert cli.main(["compare", "default", "--size", "24x16", "--backends", "wgpu,delegating"]) == 2
    captured = capsys.readouterr()
    assert "delegating: lighting.frequency: per_pixel: this backend lights per vertex only" in captured.err
    assert "overall" not in captured.out  # refused before anything was drawn or compared
    assert cli.main(["compare", "default", "--size", "24x16", "--backends", "wgpu,delegating", "--per-vertex"]) == 0
