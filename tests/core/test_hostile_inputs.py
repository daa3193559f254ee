"""Inputs that are not what they claim and limits nobody set (issue 25): a FIFO, a device, a
sparse file or a link loop where a file is read, a browser that never answers, an image size that
would not fit in memory, a scene of 20,000 objects. Each is refused in one line naming the file or
the limit, exit status 2, before anything is drawn or written. The commands that could hang run
in a subprocess with a timeout, so that a regression fails the test instead of hanging it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from wgpu_lighting.apps import cli, memory_budget
from wgpu_lighting.errors import SceneError
from wgpu_lighting.scene.files import MAX_SCENE_FILE_BYTES, load_scene, loads_scene
from wgpu_lighting.scene.model import MAX_OBJECTS, NEAREST_NEAR_OF_FAR, Camera

SPHERE_TOML = '[[objects]]\nmesh = { builtin = "uv_sphere" }\n'
TRIANGLE_OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
SUBPROCESS_TIMEOUT_S = 120  # a hang fails here, long after any refusal (which takes about a second)


def refused(capsys, argv: list[str]) -> str:
    """Run the command; assert it exits 2 with one error line and no traceback; the message."""
    assert cli.main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("wgpu-lighting: error: "), captured.err
    return lines[0].removeprefix("wgpu-lighting: error: ")


def run_cli(args: list[str], env: dict[str, str] | None = None, cwd: Path | None = None):
    """The command in a process of its own; a hang is a failure (TimeoutExpired), not a hung test."""
    return subprocess.run(
        [sys.executable, "-m", "wgpu_lighting.apps.cli", *args],
        capture_output=True,
        text=True,
        timeout=SUBPROCESS_TIMEOUT_S,
        env={**os.environ, **(env or {})},
        cwd=cwd,
    )


def one_error_line(result) -> str:
    assert result.returncode == 2, (result.returncode, result.stdout, result.stderr)
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("wgpu-lighting: error: "), result.stderr
    return lines[0].removeprefix("wgpu-lighting: error: ")


@pytest.fixture
def no_rendering(monkeypatch):
    def make_renderer(*args, **kwargs):
        raise AssertionError("the command started rendering before refusing its input")

    monkeypatch.setattr(cli, "make_renderer", make_renderer)


# --- The scene argument --------------------------------------------------------------------------


def test_a_fifo_scene_is_refused_not_waited_on(tmp_path):
    fifo = tmp_path / "scene.toml"
    os.mkfifo(fifo)
    message = one_error_line(run_cli(["render", str(fifo), "-o", str(tmp_path / "x.png")]))
    assert message == f"{fifo}: is a FIFO, not a regular file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.toml"]


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
def test_an_endless_device_as_the_scene_is_refused_unread(tmp_path, capsys, no_rendering, device):
    message = refused(capsys, ["render", device, "-o", str(tmp_path / "x.png")])
    assert message == f"{device}: is a character device, not a regular file"


def test_a_sparse_3_gb_scene_file_is_refused_by_its_size_before_it_is_read(tmp_path, capsys, no_rendering):
    sparse = tmp_path / "huge.toml"
    with open(sparse, "wb") as file:
        file.truncate(3 << 30)  # no block written: the size is all there is
    message = refused(capsys, ["render", str(sparse), "-o", str(tmp_path / "x.png")])
    limit = MAX_SCENE_FILE_BYTES >> 20
    assert message == f"{sparse}: is 3 GiB, more than the {limit} MiB MAX_SCENE_FILE_BYTES allows"


def test_a_scene_link_loop_is_reported_as_a_loop(tmp_path, capsys, no_rendering):
    loop = tmp_path / "loop"
    loop.symlink_to(loop)
    message = refused(capsys, ["render", str(loop), "-o", str(tmp_path / "x.png")])
    assert message == f"{loop}: is a symbolic link loop (following its links never reaches a file)"


def test_a_scene_just_under_the_size_limit_is_still_read(tmp_path):
    scene = tmp_path / "padded.toml"
    scene.write_text(SPHERE_TOML + "#" * (MAX_SCENE_FILE_BYTES - len(SPHERE_TOML) - 1) + "\n")
    assert len(load_scene(scene).objects) == 1


# --- The files a mesh file names -----------------------------------------------------------------


def _scene_of(folder: Path, mesh: str, from_file: bool = False) -> Path:
    scene = folder / "s.toml"
    scene.write_text(f'[[objects]]\nmesh = {{ path = "{mesh}" }}\n' + ('material = "from_file"\n' if from_file else ""))
    return scene


def test_an_obj_naming_a_fifo_mtl_is_refused_naming_both(tmp_path):
    os.mkfifo(tmp_path / "m.mtl")
    (tmp_path / "a.obj").write_text("mtllib m.mtl\n" + TRIANGLE_OBJ)
    message = one_error_line(run_cli(["render", str(_scene_of(tmp_path, "a.obj")), "-o", str(tmp_path / "x.png")]))
    assert message.endswith(
        f"objects[0].mesh.path: '{tmp_path / 'a.obj'}' names 'm.mtl', which is a FIFO, not a regular file"
    )
    assert not (tmp_path / "x.png").exists()


def test_an_mtl_naming_a_fifo_texture_is_refused(tmp_path):
    os.mkfifo(tmp_path / "t.png")
    (tmp_path / "m.mtl").write_text("newmtl red\nKd 1 0 0\nmap_Kd t.png\n")
    (tmp_path / "a.obj").write_text("mtllib m.mtl\nusemtl red\nvt 0 0\nvt 1 0\nvt 0 1\n" + TRIANGLE_OBJ)
    scene = _scene_of(tmp_path, "a.obj", from_file=True)
    message = one_error_line(run_cli(["render", str(scene), "-o", str(tmp_path / "x.png")]))
    assert message.endswith("names 't.png', which is a FIFO, not a regular file")


GLTF = (
    '{"asset": {"version": "2.0"}, "buffers": [{"uri": "BUFFER", "byteLength": 36}],'
    ' "bufferViews": [{"buffer": 0, "byteLength": 36}],'
    ' "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",'
    ' "min": [0, 0, 0], "max": [1, 1, 0]}],'
    ' "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "nodes": [{"mesh": 0}],'
    ' "scenes": [{"nodes": [0]}], "scene": 0}'
)


def test_a_gltf_buffer_that_is_a_fifo_is_refused(tmp_path):
    os.mkfifo(tmp_path / "b.bin")
    (tmp_path / "m.gltf").write_text(GLTF.replace("BUFFER", "b.bin"))
    message = one_error_line(run_cli(["render", str(_scene_of(tmp_path, "m.gltf")), "-o", str(tmp_path / "x.png")]))
    assert message.endswith("names 'b.bin', which is a FIFO, not a regular file")


def test_a_gltf_whose_buffer_is_missing_names_it(tmp_path, capsys, no_rendering):
    (tmp_path / "m.gltf").write_text(GLTF.replace("BUFFER", "gone.bin"))
    message = refused(capsys, ["render", str(_scene_of(tmp_path, "m.gltf")), "-o", str(tmp_path / "x.png")])
    assert message.endswith(f"'{tmp_path / 'm.gltf'}' names 'gone.bin', which is not beside it")


@pytest.mark.gpu
def test_a_gltf_with_its_buffer_beside_it_still_draws(tmp_path, capsys):
    import numpy as np

    (tmp_path / "b.bin").write_bytes(np.array([0, 0, 0, 1, 0, 0, 0, 1, 0], dtype="<f4").tobytes())
    (tmp_path / "m.gltf").write_text(GLTF.replace("BUFFER", "b.bin"))
    scene = _scene_of(tmp_path, "m.gltf")
    assert cli.main(["render", str(scene), "-o", str(tmp_path / "x.png"), "--size", "16x16"]) == 0


def test_obj_index_0_is_refused_naming_file_and_line(tmp_path, capsys, no_rendering):
    (tmp_path / "z.obj").write_text("# a comment\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n")
    message = refused(capsys, ["render", str(_scene_of(tmp_path, "z.obj")), "-o", str(tmp_path / "x.png")])
    assert message == (
        f"{tmp_path / 's.toml'}: objects[0].mesh.path: '{tmp_path / 'z.obj'}' line 5 ('f 0 1 2'): index 0 names "
        "no vertex (OBJ counts from 1, and from -1 back from the last)"
    )


@pytest.mark.parametrize("face", ["f 1/0/1 2/1/2 3/1/3", "f 1//0 2//1 3//1", "f -0 1 2"])
def test_obj_index_0_is_found_in_any_slot(tmp_path, capsys, no_rendering, face):
    (tmp_path / "z.obj").write_text(f"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n{face}\n")
    assert "line 6" in refused(capsys, ["render", str(_scene_of(tmp_path, "z.obj")), "-o", str(tmp_path / "x.png")])


@pytest.mark.gpu
def test_obj_indices_like_10_and_negative_ones_are_fine(tmp_path, capsys):
    (tmp_path / "a.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n" + "v 0 0 1\n" * 7 + "f 10 -9 -8\n")
    assert cli.main(["render", str(_scene_of(tmp_path, "a.obj")), "-o", str(tmp_path / "x.png"), "--size", "8x8"]) == 0


def test_a_mesh_link_loop_is_reported_as_a_loop(tmp_path, capsys, no_rendering):
    (tmp_path / "loop.obj").symlink_to(tmp_path / "loop.obj")
    message = refused(capsys, ["render", str(_scene_of(tmp_path, "loop.obj")), "-o", str(tmp_path / "x.png")])
    assert message.endswith(
        "'loop.obj' is a symbolic link loop (following its links never reaches a file)".replace(
            "'loop.obj'", f"'{tmp_path / 'loop.obj'}'"
        )
    )


# --- Limits: objects, near, memory ---------------------------------------------------------------


def test_20000_objects_are_refused_with_the_count_and_the_limit_before_any_is_built(tmp_path, capsys, no_rendering):
    scene = tmp_path / "many.toml"
    scene.write_text(SPHERE_TOML * 20_000)
    start = time.perf_counter()
    message = refused(capsys, ["render", str(scene), "-o", str(tmp_path / "x.png")])
    seconds = time.perf_counter() - start
    assert message == (
        f"{scene}: objects: has 20000 objects; at most MAX_OBJECTS = {MAX_OBJECTS} "
        "(merge the pieces into one mesh file)"
    )
    print(f"20,000 objects refused in {seconds:.2f} s")


def test_max_objects_themselves_are_accepted():
    assert len(loads_scene(SPHERE_TOML * MAX_OBJECTS).objects) == MAX_OBJECTS
    with pytest.raises(SceneError, match=r"^objects: has 1001 objects"):
        loads_scene(SPHERE_TOML * (MAX_OBJECTS + 1))


def test_a_near_float32_rounds_to_zero_is_refused():
    with pytest.raises(SceneError, match=r"^near: 1e-300 is too small for far = 100: float32"):
        Camera(near=1e-300)
    smallest = 100.0 * NEAREST_NEAR_OF_FAR
    assert Camera(near=smallest).near == smallest  # the limit itself is fine
    with pytest.raises(SceneError, match=r"^near: "):
        Camera(near=smallest * 0.5)


def test_the_near_rule_is_said_in_the_scene_file_terms(tmp_path, capsys, no_rendering):
    scene = tmp_path / "near.toml"
    scene.write_text("[camera]\nnear = 1e-300\n" + SPHERE_TOML)
    assert refused(capsys, ["render", str(scene), "-o", str(tmp_path / "x.png")]).startswith(
        f"{scene}: camera.near: 1e-300 is too small for far = 100"
    )


def test_compare_refuses_a_size_beyond_the_memory_budget_naming_the_largest_that_fits(
    tmp_path, capsys, monkeypatch, no_rendering
):
    monkeypatch.setenv(memory_budget.BUDGET_ENV, "2G")
    monkeypatch.setattr("wgpu_lighting.verify.crosscheck.crosscheck", lambda *a, **k: pytest.fail("compared"))
    message = refused(capsys, ["compare", "default", "--size", "4096x4096"])
    side = memory_budget.largest_square("compare", 2 << 30)
    assert message.startswith("--size: 4096x4096 would need about ")
    assert message.endswith(
        f"more than the memory budget of 2 GiB ({memory_budget.BUDGET_ENV}=2G); "
        f"the largest square that fits is {side}x{side}"
    )
    assert (
        memory_budget.estimate("compare", (side, side))
        <= 2 << 30
        < memory_budget.estimate("compare", (side + 1, side + 1))
    )


def test_render_refuses_a_size_beyond_the_memory_budget(tmp_path, capsys, monkeypatch, no_rendering):
    monkeypatch.setenv(memory_budget.BUDGET_ENV, "1G")
    message = refused(capsys, ["render", "default", "--size", "16384x16384", "-o", str(tmp_path / "x.png")])
    assert message.startswith("--size: 16384x16384 would need about ") and "memory budget of 1 GiB" in message
    assert not list(tmp_path.iterdir())


def test_the_browser_backends_and_more_backends_are_counted_in_the_estimate(capsys, monkeypatch, no_rendering):
    """Chromium's processes and each browser backend's page cost more than a native backend
    (measured: compare with both browsers took 3.62 GB at 2048x2048, the default three 1.74 GB):
    a size the default backends fit in is refused with the browsers, naming the smaller square."""
    browsers = ["wgpu", "browser-webgpu", "browser-webgl2"]
    default = memory_budget.estimate("compare", (2048, 2048))
    assert memory_budget.estimate("compare", (2048, 2048), backends=browsers) >= 3.62e9 > default
    six = ["wgpu", "moderngl", "wgpu-gl", "fixed-function", *browsers[1:]]
    assert memory_budget.estimate("compare", (512, 512), backends=six) > memory_budget.estimate(
        "compare", (512, 512), backends=browsers
    )
    assert memory_budget.estimate("render", (4096, 4096), backends=["browser-webgl2"]) >= 1.54e9
    monkeypatch.setenv(memory_budget.BUDGET_ENV, "3G")
    assert memory_budget.estimate("compare", (2048, 2048)) < 3 << 30  # fits without the browsers
    message = refused(capsys, ["compare", "default", "--size", "2048x2048", "--backends", ",".join(browsers)])
    side = memory_budget.largest_square("compare", 3 << 30, backends=browsers)
    assert 1024 < side < 2048 and message.endswith(f"the largest square that fits is {side}x{side}"), message


def test_a_budget_that_is_not_a_size_is_named(capsys, monkeypatch, no_rendering):
    monkeypatch.setenv(memory_budget.BUDGET_ENV, "lots")
    message = refused(capsys, ["compare", "default"])
    assert message == f"{memory_budget.BUDGET_ENV}: 'lots' is not a size such as 2G, 1500M or a number of bytes"


def test_the_default_budget_is_the_memory_available_now():
    limit, source = memory_budget.budget()
    assert limit > 0 and ("MemAvailable" in source or "cgroup" in source or "physical" in source)


# --- A browser that never answers ----------------------------------------------------------------

FAKE_CHROMIUM = """\
#!/bin/sh
# a "browser" that never answers: it records its pid and its parent's (Playwright's driver)
echo "$$ $PPID" > "{pids}"
exec sleep 600
"""


def _fake_chromium(tmp_path: Path) -> tuple[Path, Path]:
    pids = tmp_path / "pids"
    program = tmp_path / "chromium"
    program.write_text(FAKE_CHROMIUM.format(pids=pids))
    program.chmod(0o755)
    return program, pids


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat", "rb") as file:
            return file.read().rsplit(b")", 1)[1].split()[0] != b"Z"  # a zombie has ended
    except OSError:
        return False


def _wait_gone(pids: list[int], seconds: float = 15.0) -> list[int]:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and any(map(_alive, pids)):
        time.sleep(0.1)
    return [pid for pid in pids if _alive(pid)]


@pytest.mark.slow
def test_a_browser_that_never_answers_times_out_naming_the_program_and_the_limit(tmp_path):
    program, pids = _fake_chromium(tmp_path)
    env = {"WGPU_LIGHTING_CHROMIUM": str(program), "WGPU_LIGHTING_BROWSER_START_TIMEOUT": "3"}
    result = run_cli(["render", "default", "--backend", "browser-webgpu", "-o", str(tmp_path / "x.png")], env)
    message = one_error_line(result)
    assert f"cannot start Chromium ({program}): it did not start within 3 s" in message
    assert "WGPU_LIGHTING_BROWSER_START_TIMEOUT" in message
    browser, driver = map(int, pids.read_text().split())
    assert _wait_gone([browser, driver]) == [], "the fake browser or Playwright's driver was left running"
    assert not (tmp_path / "x.png").exists()


def test_sigterm_ends_playwrights_driver_and_the_browser(tmp_path):
    program, pids = _fake_chromium(tmp_path)
    env = {**os.environ, "WGPU_LIGHTING_CHROMIUM": str(program)}
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "wgpu_lighting.apps.cli",
            "render",
            "default",
            "--backend",
            "browser-webgpu",
            "-o",
            str(tmp_path / "x.png"),
        ],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 60
        while not pids.exists() or len(pids.read_text().split()) < 2:
            assert time.monotonic() < deadline and process.poll() is None, "the fake browser never started"
            time.sleep(0.1)
        browser, driver = map(int, pids.read_text().split())
        process.send_signal(signal.SIGTERM)
        assert process.wait(timeout=30) == -signal.SIGTERM  # it still ends as SIGTERM ends a process
        assert _wait_gone([browser, driver]) == [], "the fake browser or Playwright's driver was left running"
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()


# --- Output names: "", /dev/null, missing folders, symbolic links ---------------------------------


def test_scene_o_empty_is_refused(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert refused(capsys, ["scene", "default", "-o", ""]) == "'' is not a file name"
    assert not list(tmp_path.iterdir())


def test_compare_out_and_json_empty_are_refused_before_rendering(tmp_path, capsys, monkeypatch, no_rendering):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr("wgpu_lighting.verify.crosscheck.crosscheck", lambda *a, **k: pytest.fail("compared"))
    assert refused(capsys, ["compare", "default", "--json", ""]) == "'' is not a file name"
    assert refused(capsys, ["compare", "default", "--out", ""]).startswith("'' is not a folder name")
    assert not list(tmp_path.iterdir())


def test_hardcases_json_dev_null_is_refused_before_any_case_runs(capsys, monkeypatch):
    from wgpu_lighting.verify import hardcases

    monkeypatch.setattr(hardcases, "run_all", lambda *a, **k: pytest.fail("ran the cases before refusing --json"))
    message = refused(capsys, ["hardcases", "--json", os.devnull])
    assert message == f"{os.devnull}: is a character device, not a regular file; refusing to replace it"


@pytest.mark.parametrize(
    "argv",
    [
        ["render", "default", "-o", "{missing}/x.png"],
        ["render", "default", "-o", "{tmp}/x.png", "--float", "{missing}/x.npy"],
        ["scene", "default", "-o", "{missing}/s.toml"],
        ["compare", "default", "--json", "{missing}/r.json"],
        ["hardcases", "--json", "{missing}/r.json"],
        ["bench-lights", "--json", "{missing}/r.json"],
    ],
)
def test_a_file_in_a_missing_folder_is_refused_naming_the_folder(tmp_path, capsys, monkeypatch, no_rendering, argv):
    from wgpu_lighting.verify import hardcases

    monkeypatch.setattr(hardcases, "run_all", lambda *a, **k: pytest.fail("ran the cases"))
    missing = tmp_path / "no" / "such"
    argv = [a.format(missing=missing, tmp=tmp_path) for a in argv]
    message = refused(capsys, argv)
    assert f"its folder '{missing}' does not exist; create the folder first" in message
    assert not (tmp_path / "no").exists()


def test_gallery_out_through_a_link_writes_into_the_target_and_leaves_no_temporary(tmp_path, capsys):
    target = tmp_path / "real"
    target.mkdir()
    link = tmp_path / "link"
    link.symlink_to(target)
    for _ in range(2):  # the second run replaces the first, through the link again
        assert cli.main(["gallery", "--out", str(link), "--figure", "components", "--size", "16", "--no-progress"]) in (
            0,
            1,
        )
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert (target / "index.html").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "real"], "a temporary was left behind"


def test_gallery_out_that_is_a_link_loop_is_refused(tmp_path, capsys):
    loop = tmp_path / "loop"
    loop.symlink_to(loop)
    message = refused(capsys, ["gallery", "--out", str(loop), "--figure", "components", "--size", "16"])
    assert message == f"{loop}: is a symbolic link loop"


def test_live_out_through_a_link_writes_into_the_target(tmp_path, capsys):
    target = tmp_path / "real"
    target.mkdir()
    link = tmp_path / "link"
    link.symlink_to(target)
    assert cli.main(["live", "default", "--no-figures", "--out", str(link)]) == 0
    assert link.is_symlink() and (target / "index.html").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "real"]


def test_the_live_page_names_mesh_files_without_their_folders(tmp_path, capsys):
    folder = tmp_path / "private-folder-name"
    folder.mkdir()
    (folder / "tri.obj").write_text(TRIANGLE_OBJ)
    scene = folder / "s.toml"
    scene.write_text('[[objects]]\nmesh = { path = "tri.obj" }\nnormals = "face"\nup_axis = "y"\n')
    out = tmp_path / "page"
    assert cli.main(["live", str(scene), "--no-figures", "--out", str(out)]) == 0
    page = (out / "index.html").read_text(encoding="utf-8")
    assert "private-folder-name" not in page and str(tmp_path) not in page
    assert '"tri.obj"' in page


# --- compare's verdict when a backend cannot start -----------------------------------------------


def test_compare_does_not_say_pass_when_a_named_backend_cannot_start(tmp_path, capsys, monkeypatch):
    from wgpu_lighting import backends

    real = backends.get_renderer

    def get_renderer(name, *args, **kwargs):
        if name == "wgpu-gl":
            raise backends.BackendUnavailable("wgpu-gl made unavailable by the test")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(backends, "get_renderer", get_renderer)
    monkeypatch.setattr("wgpu_lighting.verify.crosscheck.get_renderer", get_renderer)
    status = cli.main(["compare", "default", "--backends", "wgpu,moderngl,wgpu-gl", "--size", "16x16"])
    captured = capsys.readouterr()
    assert status == 2
    assert "overall: PASS" not in captured.out and "overall: NOT MADE" in captured.out
    assert "wgpu-gl unavailable: wgpu-gl made unavailable by the test" in captured.err


# --- Messages that said nothing ------------------------------------------------------------------


def test_an_os_error_without_a_reason_names_its_kind():
    assert cli._message(FileNotFoundError("x.bin")) == "FileNotFoundError: x.bin"
    assert cli._message(ValueError()) == "ValueError (with no message)"


def test_a_ply_trimesh_cannot_read_says_more_than_a_key(tmp_path, capsys, no_rendering):
    (tmp_path / "e.ply").write_text("ply\nformat ascii 1.0\nelement vertex 1\nend_header\n")
    message = refused(capsys, ["render", str(_scene_of(tmp_path, "e.ply")), "-o", str(tmp_path / "x.png")])
    assert not message.endswith(": 'x'") and "(KeyError)" in message
