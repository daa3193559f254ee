"""``compare``'s exit status: 0 pass, 1 the images disagree, 2 the comparison could not be made
(bad input, a backend asked for that cannot start, a render that failed), so that a CI job can
tell "the shaders disagree" from "the test is broken"."""

from __future__ import annotations

import pytest
from doubles import Brightened, WrappedBackend

from wgpu_lighting.apps import cli
from wgpu_lighting.errors import BackendUnavailable, RenderError
from wgpu_lighting.verify import crosscheck

SMALL = ["--size", "24x24"]


class Failing(WrappedBackend):
    """A real backend (its capabilities, its refusals) whose every render fails."""

    def render(self, plan):
        raise RenderError("planted failure")


def patch_renderers(monkeypatch, replace):
    real = crosscheck.get_renderer

    def get_renderer(name):
        return replace(name, real)

    monkeypatch.setattr(crosscheck, "get_renderer", get_renderer)


@pytest.mark.gpu
def test_agreement_exits_0(capsys):
    assert cli.main(["compare", "default", "--backends", "moderngl", *SMALL]) == 0
    assert "overall: PASS" in capsys.readouterr().out


@pytest.mark.gpu
def test_a_disagreement_exits_1(monkeypatch, capsys):
    patch_renderers(monkeypatch, lambda name, real: Brightened(real(name)) if name == "moderngl" else real(name))
    assert cli.main(["compare", "default", "--backends", "moderngl", *SMALL]) == 1
    captured = capsys.readouterr()
    assert "overall: FAIL" in captured.out and "error" not in captured.err


def test_a_missing_mesh_file_exits_2(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text('[[objects]]\nmesh = { path = "nowhere.obj" }\n')
    assert cli.main(["compare", str(scene), "--backends", "moderngl", *SMALL]) == 2
    assert "nowhere.obj" in capsys.readouterr().err


def test_a_missing_scene_and_a_bad_option_exit_2(tmp_path, capsys):
    assert cli.main(["compare", str(tmp_path / "absent.toml"), *SMALL]) == 2
    with pytest.raises(SystemExit) as exit_:
        cli.main(["compare", "default", "--size", "huge"])
    assert exit_.value.code == 2


def unavailable_gl(name, real):
    if name == "wgpu-gl":
        raise BackendUnavailable("wgpu-gl: planted: no OpenGL adapter")
    return real(name)


def test_a_backend_asked_for_that_cannot_start_exits_2(monkeypatch, capsys):
    patch_renderers(monkeypatch, unavailable_gl)
    assert cli.main(["compare", "default", "--backends", "moderngl,wgpu-gl", *SMALL]) == 2
    err = capsys.readouterr().err
    assert "could not be made" in err and "wgpu-gl unavailable" in err


@pytest.mark.gpu
def test_without_backends_an_unavailable_one_is_left_out(monkeypatch, capsys):
    patch_renderers(monkeypatch, unavailable_gl)
    assert cli.main(["compare", "default", *SMALL]) == 0
    assert "unavailable" in capsys.readouterr().out


@pytest.mark.gpu
def test_a_render_that_fails_exits_2(monkeypatch, capsys):
    patch_renderers(monkeypatch, lambda name, real: Failing(real(name)) if name == "moderngl" else real(name))
    assert cli.main(["compare", "default", "--backends", "moderngl", *SMALL]) == 2
    assert "planted failure" in capsys.readouterr().err


def test_the_help_states_the_exit_status(capsys):
    with pytest.raises(SystemExit):
        cli.main(["compare", "--help"])
    out = capsys.readouterr().out
    for line in ("0  every comparison passed", "1  the APIs disagree", "2  the test is broken"):
        assert line in out
