"""The command line against hostile and careless input (issue 12): every refusal is one line,
``wgpu-lighting: error: <message>`` naming the value, exit status 2, before any rendering, and
nothing written; a valid command writes what its options name."""

from __future__ import annotations

import os
import stat
import time
from pathlib import Path

import pytest
from PIL import Image

from wgpu_lighting.apps import cli
from wgpu_lighting.apps.bench import light_count
from wgpu_lighting.errors import SceneError
from wgpu_lighting.scene.library import MAX_MANY_LIGHTS, many_lights

DOCS = Path(__file__).resolve().parents[3] / "docs"
SPHERE_TOML = '[[objects]]\nmesh = { builtin = "uv_sphere" }\n'


def refused(capsys, argv: list[str]) -> str:
    """Run the command; assert it exits 2 with one error line and no other output; the message."""
    assert cli.main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("wgpu-lighting: error: "), captured.err
    assert "Traceback" not in captured.err and not captured.out
    return lines[0].removeprefix("wgpu-lighting: error: ")


@pytest.fixture
def no_rendering(monkeypatch):
    """Fail the test if the command gets as far as making a renderer."""

    def make_renderer(*args, **kwargs):
        raise AssertionError("the command started rendering before refusing its arguments")

    monkeypatch.setattr(cli, "make_renderer", make_renderer)


# --- -o: what a target may be (items 2, 5, 8) ---------------------------------------------------


def test_render_refuses_to_replace_a_fifo(tmp_path, capsys, no_rendering):
    fifo = tmp_path / "out.png"
    os.mkfifo(fifo)
    message = refused(capsys, ["render", "default", "-o", str(fifo)])
    assert message == f"{fifo}: is a FIFO, not a regular file; refusing to replace it"
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and [p.name for p in tmp_path.iterdir()] == ["out.png"]


def test_render_refuses_to_replace_a_character_device(capsys, no_rendering):
    message = refused(capsys, ["render", "default", "-o", os.devnull, "--size", "8x8"])
    assert message == f"{os.devnull}: is a character device, not a regular file; refusing to replace it"
    assert stat.S_ISCHR(os.lstat(os.devnull).st_mode)


def test_every_command_refuses_a_fifo_when_it_writes(tmp_path, capsys):
    fifo = tmp_path / "scene.toml"
    os.mkfifo(fifo)
    assert refused(capsys, ["scene", "default", "-o", str(fifo)]).startswith(f"{fifo}: is a FIFO")
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_a_folder_as_output_names_the_folder_not_a_temporary(tmp_path, capsys, no_rendering):
    folder = tmp_path / "d"
    folder.mkdir()
    assert refused(capsys, ["render", "default", "-o", str(folder)]) == f"{folder}: is a folder; give a file name"
    assert not list(folder.iterdir()) and [p.name for p in tmp_path.iterdir()] == ["d"]


def test_an_empty_output_name_is_refused(tmp_path, capsys, monkeypatch, no_rendering):
    monkeypatch.chdir(tmp_path)
    assert refused(capsys, ["render", "default", "-o", ""]) == "'' is not a file name"
    assert not list(tmp_path.iterdir())


@pytest.mark.gpu
def test_a_nul_in_a_scene_name_under_compare_is_no_traceback(tmp_path, capsys):
    scene = tmp_path / "nul.toml"
    scene.write_text('name = "a\\u0000b"\n' + SPHERE_TOML)
    status = cli.main(
        ["compare", str(scene), "--backends", "moderngl", "--size", "16x16", "--out", str(tmp_path / "o")]
    )
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.splitlines()) <= 1
    if status == 2:  # refused: the name holds a NUL, and nothing was written
        assert "NUL" in err and not (tmp_path / "o").exists()
    else:  # the name was made safe (issue 12 item 1): the files stay under --out
        assert status in (0, 1) and all("\0" not in p.name for p in (tmp_path / "o").iterdir())


# --- Image formats (item 14) --------------------------------------------------------------------


@pytest.mark.gpu
@pytest.mark.parametrize(("name", "pillow_format"), [("out.png", "PNG"), ("out.jpg", "JPEG"), ("out.webp", "WEBP")])
def test_render_writes_the_format_the_extension_names(tmp_path, capsys, name, pillow_format):
    assert cli.main(["render", "default", "-o", str(tmp_path / name), "--size", "16x16"]) == 0
    with Image.open(tmp_path / name) as image:
        assert image.format == pillow_format and image.size == (16, 16)
    assert [p.name for p in tmp_path.iterdir()] == [name]


def test_render_refuses_an_extension_it_does_not_write_before_rendering(tmp_path, capsys, no_rendering):
    message = refused(capsys, ["render", "default", "-o", str(tmp_path / "out.gif")])
    assert (
        message == f"'{tmp_path / 'out.gif'}': '.gif' is not an image format this writes; use .png, .jpg, .jpeg, .webp"
    )
    assert not list(tmp_path.iterdir())


def test_render_help_says_what_jpeg_does_with_alpha(capsys):
    with pytest.raises(SystemExit):
        cli.main(["render", "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    assert "JPEG has no alpha: the alpha channel is dropped" in help_text


# --- Light counts (item 13) ---------------------------------------------------------------------


def test_render_refuses_a_million_lights_before_any_work(tmp_path, capsys, no_rendering, monkeypatch):
    monkeypatch.setattr(cli, "many_lights", lambda *a: pytest.fail("made the lights before refusing the count"))
    start = time.perf_counter()
    message = refused(capsys, ["render", "many_lights:1000000", "-o", str(tmp_path / "x.png")])
    assert message == f"many_lights:COUNT: 1000000 is more than MAX_MANY_LIGHTS ({MAX_MANY_LIGHTS})"
    assert time.perf_counter() - start < 1.0 and not list(tmp_path.iterdir())


def test_bench_lights_refuses_a_count_above_the_maximum_before_any_work(capsys, monkeypatch):
    monkeypatch.setattr(light_count, "LightPaths", lambda: pytest.fail("opened a device before refusing the count"))
    message = refused(capsys, ["bench-lights", "--counts", f"8,{10**8}"])
    assert message == f"--counts: 100000000 is more than MAX_MANY_LIGHTS ({MAX_MANY_LIGHTS})"
    with pytest.raises(SceneError, match=rf"^counts: {MAX_MANY_LIGHTS + 1} is more than MAX_MANY_LIGHTS"):
        light_count.run([MAX_MANY_LIGHTS + 1])


def test_the_light_maximum_is_stated_and_documented():
    with pytest.raises(SceneError, match=rf"^count: {MAX_MANY_LIGHTS + 1} is more than MAX_MANY_LIGHTS"):
        many_lights(MAX_MANY_LIGHTS + 1)
    assert len(many_lights(MAX_MANY_LIGHTS).lights) == MAX_MANY_LIGHTS
    assert f"MAX_MANY_LIGHTS` = {MAX_MANY_LIGHTS}" in (DOCS / "many-lights.md").read_text(encoding="utf-8")


# --- Scene files that used to end in a traceback (item 5) ---------------------------------------


def test_a_2000_deep_array_is_one_line(tmp_path, capsys, no_rendering):
    scene = tmp_path / "deep.toml"
    scene.write_text("background = " + "[" * 2000 + "]" * 2000 + "\n" + SPHERE_TOML)
    message = refused(capsys, ["render", str(scene), "-o", str(tmp_path / "x.png")])
    assert message == f"{scene}: invalid TOML: arrays or inline tables nested too deeply to read"


def test_a_400_digit_integer_is_one_line_naming_its_path(tmp_path, capsys, no_rendering):
    scene = tmp_path / "big.toml"
    scene.write_text(SPHERE_TOML + "[objects.material]\nshininess = 1" + "0" * 399 + "\n")
    message = refused(capsys, ["render", str(scene), "-o", str(tmp_path / "x.png")])
    assert message == (
        f"{scene}: objects[0].material.shininess: 100000...000000 (an integer of 400 digits) is too large "
        "(values must be finite)"
    )


# --- Mesh errors name the file and the object (item 6) ------------------------------------------

BAD_SEGMENTS = (
    '[[objects]]\nmesh = { builtin = "plane" }\n\n[[objects]]\nmesh = { builtin = "uv_sphere", segments = 2.5 }\n'
)


@pytest.mark.parametrize("backend", ["wgpu", "moderngl"])
def test_a_mesh_error_at_render_time_names_the_file_and_the_object(tmp_path, capsys, backend):
    scene = tmp_path / "s.toml"
    scene.write_text(BAD_SEGMENTS)
    message = refused(capsys, ["render", str(scene), "-o", str(tmp_path / "x.png"), "--backend", backend])
    assert message == f"{scene}: objects[1].mesh.segments: 2.5 is not an integer"
    assert [p.name for p in tmp_path.iterdir()] == ["s.toml"]


def test_a_missing_mesh_file_names_the_file_and_the_object_under_compare(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text('[[objects]]\nmesh = { path = "gone.obj" }\n')
    message = refused(capsys, ["compare", str(scene), "--backends", "moderngl"])
    assert message == f"{scene}: objects[0].mesh.path: '{tmp_path / 'gone.obj'}' does not exist"
