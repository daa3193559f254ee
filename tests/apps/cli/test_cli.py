"""The command line, in-process through cli.main(argv) where that is enough and through
``python -m wgpu_lighting`` where the process boundary (exit status, stderr, entry point) matters."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from wgpu_lighting import __version__
from wgpu_lighting.apps import cli
from wgpu_lighting.scene.files import load_scene, loads_scene
from wgpu_lighting.scene.library import SCENES, get_scene, scene_names


def run(*args: str, cwd: str | None = None) -> subprocess.CompletedProcess:
    env = dict(os.environ, NODEVICE_SELECT="1")
    return subprocess.run(
        [sys.executable, "-m", "wgpu_lighting", *args], capture_output=True, text=True, timeout=120, cwd=cwd, env=env
    )


def test_help_lists_the_commands():
    result = run("--help")
    assert result.returncode == 0
    for command in ("info", "scenes", "scene"):
        assert f"    {command} " in result.stdout


def test_version():
    result = run("--version")
    assert (result.returncode, result.stdout.strip()) == (0, f"wgpu-lighting {__version__}")


def test_no_command_is_a_usage_error():
    result = run()
    assert result.returncode == 2
    assert "wgpu-lighting: error: the following arguments are required: COMMAND" in result.stderr


def test_scenes_prints_one_line_per_scene(capsys):
    assert cli.main(["scenes"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == list(scene_names())
    for line, entry in zip(lines, SCENES.values(), strict=True):
        assert line.endswith("  " + entry.description)


def test_scenes_json(capsys):
    assert cli.main(["scenes", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert [(s["name"], s["description"]) for s in listed] == [(e.name, e.description) for e in SCENES.values()]


@pytest.mark.parametrize("name", scene_names())
def test_scene_prints_toml_that_loads_back_equal(name, capsys):
    assert cli.main(["scene", name]) == 0
    assert loads_scene(capsys.readouterr().out) == get_scene(name)


def test_scene_through_the_process_boundary():
    result = run("scene", "two_sided")
    assert result.returncode == 0, result.stderr
    assert loads_scene(result.stdout) == get_scene("two_sided")


def test_scene_accepts_a_toml_path_and_writes_with_output(tmp_path, capsys):
    source = tmp_path / "mine.toml"
    source.write_text('name = "mine"\n[[objects]]\nmesh = { path = "m.obj" }\n')
    assert cli.main(["scene", str(source)]) == 0
    printed = loads_scene(capsys.readouterr().out)
    assert printed == load_scene(source)
    assert printed.objects[0].mesh.path == str(tmp_path / "m.obj")

    (tmp_path / "out").mkdir()
    target = tmp_path / "out" / "copy.toml"
    assert cli.main(["scene", str(source), "-o", str(target)]) == 0
    assert capsys.readouterr().out == f"wrote {target}\n"
    assert 'path = "../m.obj"' in target.read_text()
    assert load_scene(target) == load_scene(source)


def test_bad_scene_name_exits_2_with_a_message():
    result = run("scene", "defualt")
    assert result.returncode == 2
    assert result.stderr.startswith(
        "wgpu-lighting: error: unknown scene 'defualt'; did you mean default? known scenes: default, "
    )
    assert "Traceback" not in result.stderr and result.stdout == ""


def test_bad_scene_file_exits_2_naming_file_and_path(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[[lights]]\nkind = "spot"\nspot_cutof = 20\n[[objects]]\nmesh = { builtin = "cube" }\n')
    assert cli.main(["scene", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"wgpu-lighting: error: {bad}: lights[0].spot_cutof: unknown key; known: kind, position, ")
    assert err.count("\n") == 1


def test_missing_scene_file_exits_2(tmp_path, capsys):
    assert cli.main(["scene", str(tmp_path / "missing.toml")]) == 2
    assert capsys.readouterr().err == f"wgpu-lighting: error: {tmp_path / 'missing.toml'}: No such file or directory\n"


@pytest.mark.gpu
def test_info_json_names_a_vulkan_adapter_and_the_gl_context():
    result = run("info", "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["python"]["version"] == ".".join(str(part) for part in sys.version_info[:3])
    assert set(report["packages"]) >= {"wgpu", "numpy", "trimesh", "Pillow", "moderngl", "Pygments"}
    assert all(report["packages"].values())
    vulkan = [a for a in report["wgpu"]["adapters"] if a["backend_type"] == "Vulkan"]
    assert vulkan, report["wgpu"]
    assert any("llvmpipe" in a["summary"] and a["summary"].endswith("via Vulkan") for a in vulkan)
    assert report["opengl"]["error"] is None and "llvmpipe" in report["opengl"]["renderer"]
    assert report["opengl"]["version"].startswith(("3.3", "4."))
    assert report["hints"] == []


@pytest.mark.gpu
def test_info_text(capsys):
    assert cli.main(["info"]) == 0
    out = capsys.readouterr().out
    assert "wgpu adapters:" in out and "via Vulkan" in out and "GL_RENDERER" in out


def test_a_new_command_is_one_function(monkeypatch, capsys):
    def add_hello(subparsers):
        parser = subparsers.add_parser("hello", help="say hello")
        cli.add_scene_argument(parser)
        parser.set_defaults(run=lambda args: print(cli.scene_from_argument(args.scene).name) or 0)

    monkeypatch.setattr(cli, "COMMANDS", [*cli.COMMANDS, add_hello])
    assert cli.main(["hello", "teapot_toon"]) == 0
    assert capsys.readouterr().out == "teapot_toon\n"


def test_shader_prints_the_variant_the_renderer_compiles(capsys, renderer):
    from wgpu_lighting.shaders.variants import ShaderKey

    assert cli.main(["shader", "light_spot"]) == 0
    printed = capsys.readouterr().out
    key = ShaderKey.for_scene(get_scene("light_spot"))
    header, _, body = printed.partition("\n\n")
    assert header.startswith(f"// {key.label}: ") and body == key.source()
    shown = [line.removeprefix("// ---- ") for line in body.splitlines() if line.startswith("// ---- ")]
    assert shown[0] == "wgsl/types.wgsl"
    assert "wgsl/light_spot.wgsl" in shown
    assert "wgsl/light_point.wgsl" not in shown  # only what the scene needs
    renderer.device.create_shader_module(code=body)  # what was printed compiles as it is


def test_shader_glsl_prints_both_stages_with_the_options_applied(capsys):
    from wgpu_lighting.shaders.glsl_stage import stage_source
    from wgpu_lighting.shaders.variants import ShaderKey

    assert cli.main(["shader", "light_spot", "--glsl", "--frequency", "per_vertex", "--model", "phong"]) == 0
    printed = capsys.readouterr().out
    key = ShaderKey.for_scene(get_scene("light_spot").with_lighting(frequency="per_vertex", model="phong"))
    assert key.frequency == "per_vertex" and key.model == "phong"
    for stage in ("vertex", "fragment"):
        assert f"// ==== {stage} stage of {key.label}\n" + stage_source(key, stage) in printed
    assert "// ---- glsl/phong.glsl" in printed


@pytest.mark.gpu
def test_render_with_the_wgpu_gl_backend(tmp_path, capsys):
    out = tmp_path / "gl.png"
    assert cli.main(["render", "default", "-o", str(out), "--size", "32x32", "--backend", "wgpu-gl"]) == 0
    assert out.stat().st_size > 0 and "forward path, 1 light, " in capsys.readouterr().out
