"""A scene's name never chooses where `compare --out` writes (issue 12, item 1): file names come
from a safe form of it, and every file stays inside the folder."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from wgpu_lighting.scene.files import save_scene
from wgpu_lighting.scene.library import get_scene
from wgpu_lighting.verify import crosscheck as cc

pytestmark = pytest.mark.gpu

SIZE = (24, 16)


def files_under(folder: Path) -> set[Path]:
    return {p.resolve() for p in folder.rglob("*") if p.is_file()}


def hostile_names(tmp_path: Path) -> list[str]:
    # An absolute path into tmp_path (not /some/other/dir: a failing run must not litter /),
    # a climb out of the folder, a NUL, a lone "..", and a hidden-file name.
    return [str(tmp_path / "some" / "other" / "dir" / "x"), "../x", "../../x", "a\0b", "..", ".bashrc", "-rf"]


@pytest.mark.parametrize("index", range(7))
def test_every_file_of_a_report_stays_inside_the_folder(tmp_path, index):
    name = hostile_names(tmp_path)[index]
    scene = replace(get_scene("default"), name=name)
    report = cc.crosscheck(scene, backends=("wgpu", "moderngl"), size=SIZE)
    out = tmp_path / "deep" / "out"
    written = cc.write_report(report, out)
    inside = out.resolve()
    assert len(written) == 9 and written["html"].name.endswith("-report.html")  # 7 PNGs, the page, the JSON
    for path in written.values():
        assert path.resolve().parent == inside, path
        assert not path.name.startswith((".", "-")) and "\0" not in path.name
    assert files_under(tmp_path) == files_under(out), "nothing written beside or above the folder"


def test_file_stems():
    assert cc.file_stem("/some/other/dir/x") == "some_other_dir_x"
    assert cc.file_stem("../x") == "x"
    assert cc.file_stem("a\0b") == "a_b"
    assert cc.file_stem("..") == cc.file_stem("") == cc.file_stem("///") == "scene"
    assert cc.file_stem("two_sided") == "two_sided"  # a built-in scene's name is kept as it is
    assert len(cc.file_stem("x" * 1000)) == cc.MAX_STEM


def test_a_caller_may_name_the_files_after_the_scene_file(tmp_path):
    report = cc.crosscheck(replace(get_scene("default"), name="../x"), backends=("wgpu",), size=SIZE)
    written = cc.write_report(report, tmp_path, stem="../my scene")
    assert written["wgpu"] == tmp_path / "my_scene-wgpu.png"


def test_the_cli_compare_command_keeps_a_scene_files_name_inside_out(tmp_path, capsys):
    from wgpu_lighting.apps.cli import main

    scene_file = tmp_path / "files" / "s.toml"
    scene_file.parent.mkdir()
    save_scene(replace(get_scene("default"), name="../../escaped"), scene_file)
    out = tmp_path / "files" / "out"
    status = main(["compare", str(scene_file), "--backends", "wgpu,moderngl", "--size", "24x16", "--out", str(out)])
    assert status == 0, capsys.readouterr().out
    assert files_under(tmp_path) == files_under(out) | {scene_file.resolve()}
    assert (out / "s-wgpu.png").is_file()  # named after the scene file, not its (hostile) name
