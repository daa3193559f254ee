"""Every command's exit status (issue 17): 0 success or pass, 1 a comparison or check failed, 2 bad
input or a missing component, stated under every command's --help and tested here for each case
a command has. Cases tested elsewhere, with the run they need anyway: compare's three in
test_compare_exit_status.py, gallery's three in test_gallery.py, bench's and bench-peers' 0 in
test_bench.py and test_bench_peers.py."""

from __future__ import annotations

import argparse

import pytest

from wgpu_lighting.apps import cli
from wgpu_lighting.errors import BackendUnavailable


def usage_status(argv: list[str]) -> int:
    """The status argparse exits with for a usage error."""
    with pytest.raises(SystemExit) as exit_:
        cli.main(argv)
    return int(exit_.value.code)


def commands() -> dict[str, argparse.ArgumentParser]:
    parser = cli.build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def test_the_statuses_and_the_helper():
    assert (cli.PASSED, cli.FAILED, cli.BROKEN) == (0, 1, 2)
    assert cli.exit_status(True) == 0 and cli.exit_status(False) == 1


@pytest.mark.parametrize("name", sorted(commands()))
def test_every_commands_help_states_the_rule(name):
    text = commands()[name].format_help()
    table = text[text.index("exit status:") :]
    assert "\n  0  " in table and "\n  1  " in table and "\n  2  bad input" in table.replace("the test is broken: ", "")
    checks = {"compare": "a comparison failed", "gallery": "a figure fails", "hardcases": "a case fails"}
    checks["conformance"] = "a case is unexpected"
    assert (checks[name] if name in checks else "checks nothing") in table


def test_the_top_level_help_states_the_rule():
    assert "exit status:\n  0  " in cli.build_parser().format_help()


def test_a_command_added_later_gets_the_rule_and_a_missing_module_is_status_2(monkeypatch, capsys):
    def add_needs_a_module(subparsers):
        parser = subparsers.add_parser("needs-a-module", help="imports what is not installed")

        def run(args):
            raise ModuleNotFoundError("No module named 'no_such_module'", name="no_such_module")

        parser.set_defaults(run=run, fails_when="it finds a difference")

    monkeypatch.setattr(cli, "COMMANDS", [*cli.COMMANDS, add_needs_a_module])
    assert "1  it finds a difference" in commands()["needs-a-module"].format_help()
    assert cli.main(["needs-a-module"]) == 2
    assert "the Python module 'no_such_module' is not installed here" in capsys.readouterr().err


# --- 0 and 2 of the commands that check nothing -------------------------------------------------


def test_info(capsys):
    assert cli.main(["info", "--json"]) == 0
    assert usage_status(["info", "--no-such-option"]) == 2


def test_scenes(capsys):
    assert cli.main(["scenes"]) == 0
    assert usage_status(["scenes", "extra"]) == 2


def test_scene(tmp_path, capsys):
    assert cli.main(["scene", "default"]) == 0
    assert cli.main(["scene", str(tmp_path / "absent.toml")]) == 2
    assert "absent.toml" in capsys.readouterr().err


def test_shader(capsys):
    assert cli.main(["shader", "default"]) == 0
    assert cli.main(["shader", "no_such_scene"]) == 2


@pytest.mark.gpu
def test_render(tmp_path, monkeypatch, capsys):
    out = str(tmp_path / "out.png")
    assert cli.main(["render", "default", "-o", out, "--size", "16x16"]) == 0
    scene = tmp_path / "s.toml"
    scene.write_text('[[objects]]\nmesh = { path = "nowhere.obj" }\n')
    assert cli.main(["render", str(scene), "-o", out, "--size", "16x16"]) == 2  # a missing mesh file
    assert "nowhere.obj" in capsys.readouterr().err
    assert cli.main(["render", "default", "-o", out, "--size", "16x16", "--adapter", "no-such-gpu"]) == 2

    def no_gl(name, **options):
        raise BackendUnavailable(f"{name}: planted: no OpenGL context")

    monkeypatch.setattr(cli, "make_renderer", no_gl)  # a missing component: OpenGL
    assert cli.main(["render", "default", "-o", out, "--size", "16x16", "--backend", "moderngl"]) == 2
    assert "no OpenGL context" in capsys.readouterr().err


def test_bench_refuses_bad_input_with_2(tmp_path, capsys):
    taken = tmp_path / "a-file"
    taken.write_text("")
    assert cli.main(["bench", "--quick", "--out", str(taken), "--no-progress"]) == 2
    assert "a-file" in capsys.readouterr().err


@pytest.mark.gpu
def test_bench_lights(tmp_path, capsys):
    argv = ["bench-lights", "--counts", "2", "--epsilons", "0", "--rounds", "1", "--size", "16x16"]
    assert cli.main([*argv, "--paths", "deferred,tiled"]) == 0
    assert cli.main([*argv[:1], "--counts", "0"]) == 2


def test_bench_peers_refuses_bad_input_with_2(capsys):
    assert cli.main(["bench-peers", "--rounds", "0"]) == 2
    assert "--rounds: 0 must be >= 1" in capsys.readouterr().err


# --- hardcases: all three -----------------------------------------------------------------------


@pytest.mark.gpu
def test_hardcases(monkeypatch, capsys):
    from wgpu_lighting.verify import hardcases

    one = ["hardcases", "--backends", "wgpu", "--case", "shininess_0", "--size", "16x16"]
    assert cli.main(one) == 0
    real = hardcases.run_case

    def failing(case, backend, renderer, size):
        result = real(case, backend, renderer, size)
        result.passed, result.failures = False, ["planted failure"]
        return result

    monkeypatch.setattr(hardcases, "run_case", failing)
    assert cli.main(one) == 1
    monkeypatch.setattr(hardcases, "run_case", real)
    assert cli.main(["hardcases", "--case", "no_such_case"]) == 2
    assert cli.main(["hardcases", "--backends", "vulkan9"]) == 2
    # the fixed function has no G-buffer to judge its float output on (its Capabilities say so)
    capsys.readouterr()
    assert cli.main(["hardcases", "--backends", "fixed-function", "--case", "shininess_0", "--size", "16x16"]) == 2
    assert "fixed-function has no G-buffer: " in capsys.readouterr().err

    def unavailable(name):
        raise BackendUnavailable(f"{name}: planted: no OpenGL context")

    monkeypatch.setattr(hardcases, "get_renderer", unavailable)
    capsys.readouterr()
    assert cli.main(one) == 2  # a backend that cannot start says nothing about the guards
    assert "could not be run: wgpu unavailable" in capsys.readouterr().err
