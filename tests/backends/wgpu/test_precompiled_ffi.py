"""Start-up: wgpu-py on wgpu-native's declarations compiled once (backends/wgpu/precompiled_ffi.py)
draws what wgpu-py's own parse of the header draws, is opt-in for the library, never runs its cache
file, and rebuilds or falls back to wgpu-py's own import on any doubt (issues 13, 24 and 25)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from wgpu_lighting.backends.wgpu import precompiled_ffi

pytestmark = pytest.mark.gpu

_DRAW = """
import json, sys
import numpy as np
from wgpu_lighting.apps.bench.peers import peers_scene, user_uv_sphere
from wgpu_lighting.backends.wgpu.renderer import Renderer
image = Renderer().render(peers_scene(user_uv_sphere(16, 32)), (64, 48))
np.save(sys.argv[1], image)
from wgpu.backends.wgpu_native._ffi import ffi  # after: the renderer imports wgpu's backend itself
print(json.dumps({"ffi": type(ffi).__name__}))
"""


def _draw_in_fresh_process(tmp_path, name: str, **env: str) -> tuple[str, np.ndarray]:
    out = tmp_path / f"{name}.npy"
    done = subprocess.run(
        [sys.executable, "-c", _DRAW, str(out)],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache"), **env},
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1])["ffi"], np.load(out)


def test_the_precompiled_declarations_draw_what_wgpu_py_draws(tmp_path):
    switched_on = {precompiled_ffi.SWITCH: "1"}
    built, first = _draw_in_fresh_process(tmp_path, "builds", **switched_on)  # builds the cache
    modules = list((tmp_path / "cache" / "wgpu-lighting").glob("*.json"))
    assert len(modules) == 1 and precompiled_ffi.digest_path(modules[0]).is_file()
    assert not list((tmp_path / "cache" / "wgpu-lighting").glob("*.py"))  # the cache holds no code
    reused, second = _draw_in_fresh_process(tmp_path, "reuses", **switched_on)
    # a library user who did not switch it on gets wgpu-py's own import, cache or not
    ordinary, third = _draw_in_fresh_process(tmp_path, "ordinary", **{precompiled_ffi.SWITCH: ""})
    off, fourth = _draw_in_fresh_process(tmp_path, "off", **{precompiled_ffi.SWITCH: "0"})
    assert built == reused == "PrecompiledFFI" and ordinary == off == "FFI"
    assert np.array_equal(first, third) and np.array_equal(second, third) and np.array_equal(fourth, third)


def test_another_header_is_refused():
    compiled = object()
    stand_in = precompiled_ffi.PrecompiledFFI(compiled, precompiled_ffi.header_digest("int f(void);"))
    stand_in.cdef("int f(void);")  # the compiled one: nothing to do
    with pytest.raises(ImportError):
        stand_in.cdef("int g(void);")


def test_install_leaves_an_imported_backend_alone(monkeypatch):
    import wgpu.backends.wgpu_native  # noqa: F401 - imported by this process's renderer already

    monkeypatch.setenv(precompiled_ffi.SWITCH, "1")
    assert precompiled_ffi.install() is False


def test_the_switch_is_off_in_the_library_and_on_in_the_command_line(monkeypatch):
    from wgpu_lighting.apps import cli

    assert cli.PRECOMPILED_FFI_SWITCH == precompiled_ffi.SWITCH
    monkeypatch.delenv(precompiled_ffi.SWITCH, raising=False)
    assert not precompiled_ffi.enabled() and precompiled_ffi.enabled(default=True)
    with cli.precompiled_ffi_on():
        assert precompiled_ffi.enabled()
    assert precompiled_ffi.SWITCH not in os.environ  # main() leaves a calling program's environment as it was
    monkeypatch.setenv(precompiled_ffi.SWITCH, "0")
    with cli.precompiled_ffi_on():
        assert not precompiled_ffi.enabled()
    monkeypatch.setenv(precompiled_ffi.SWITCH, "1")
    assert precompiled_ffi.enabled()


# --- the cache file: planted, corrupt, stale, half-written ------------------------------------------

MARKER_CODE = "import pathlib\nprint('planted code ran')\npathlib.Path({marker!r}).write_text('ran')\nffi = None\n"


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """An empty cache folder of this test's own, and the path the header's module takes in it."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    header = precompiled_ffi._wgpu_header()
    path = precompiled_ffi.module_path(header)
    path.parent.mkdir(parents=True)
    return header, path


def _with_digest(path, data: bytes) -> None:
    import hashlib

    path.write_bytes(data)
    precompiled_ffi.digest_path(path).write_text(hashlib.sha256(data).hexdigest())


def _is_the_compiled_ffi(ffi) -> bool:
    # a type of wgpu-native's header, resolved from the compiled tables
    return ffi.sizeof("WGPUChainedStruct") > 0


def _planted(kind: str, path, marker) -> None:
    code = MARKER_CODE.format(marker=str(marker)).encode()
    if kind == "marker code without a digest":
        path.write_bytes(code)
    elif kind == "marker code with its own digest":  # a digest is no licence to run: nothing is executed
        _with_digest(path, code)
    elif kind == "SystemExit with its own digest":
        _with_digest(path, b"raise SystemExit(0)\n")
    elif kind == "JSON of another shape with its own digest":
        _with_digest(path, json.dumps({"name": path.stem, "arguments": {"_types": {"b": "x", "run": "code"}}}).encode())
    elif kind == "the module cffi writes, with its own digest":  # what the cache held before issue 24
        _with_digest(path, b"import _cffi_backend\nffi = _cffi_backend.FFI(" + repr(path.stem).encode() + b")\n" + code)
    elif kind == "corrupt bytes":
        precompiled_ffi.build(precompiled_ffi._wgpu_header())
        data = bytearray(path.read_bytes())
        data[len(data) // 2] ^= 0x55  # the digest beside it is the good file's
        path.write_bytes(bytes(data))
    elif kind == "stale digest":
        precompiled_ffi.build(precompiled_ffi._wgpu_header())
        precompiled_ffi.digest_path(path).write_text("0" * 64)
    elif kind == "a FIFO":  # read without care, it would block every start
        os.mkfifo(path)
    elif kind == "a link to an endless device":
        path.symlink_to("/dev/zero")
        precompiled_ffi.digest_path(path).write_text("0" * 64)
    elif kind == "a module whose digest was never written":  # a build killed between the two renames
        precompiled_ffi.build(precompiled_ffi._wgpu_header())
        precompiled_ffi.digest_path(path).unlink()
    else:
        raise AssertionError(kind)


PLANTED = (
    "marker code without a digest",
    "marker code with its own digest",
    "SystemExit with its own digest",
    "JSON of another shape with its own digest",
    "the module cffi writes, with its own digest",
    "corrupt bytes",
    "stale digest",
    "a module whose digest was never written",
    "a FIFO",
    "a link to an endless device",
)


@pytest.mark.parametrize("kind", PLANTED)
def test_a_bad_cache_file_is_refused_unrun_and_rebuilt_once(cache, tmp_path, kind, capsys):
    header, path = cache
    marker = tmp_path / "marker"
    _planted(kind, path, marker)
    with pytest.raises(precompiled_ffi.InvalidCache):
        precompiled_ffi.read_compiled(path)
    ffi = precompiled_ffi.compiled_ffi(header)
    assert _is_the_compiled_ffi(ffi)
    assert not marker.exists() and "planted code ran" not in capsys.readouterr().out
    precompiled_ffi.read_compiled(path)  # the rebuilt file verifies: the next start reads it
    assert sorted(p.name for p in path.parent.iterdir()) == sorted([path.name, precompiled_ffi.digest_path(path).name])


def test_a_cache_that_fails_after_its_rebuild_falls_back_to_wgpu_pys_import(cache, monkeypatch):
    header, path = cache
    path.write_bytes(b"garbage")
    built = []

    def build_garbage(header: str):
        built.append(header)
        _with_digest(path, b"print('still not cffi')\n")
        return path

    monkeypatch.setattr(precompiled_ffi, "build", build_garbage)
    with pytest.raises(precompiled_ffi.InvalidCache):
        precompiled_ffi.compiled_ffi(header)
    assert len(built) == 1  # once, not at every attempt


def test_a_killed_builds_temporaries_are_removed_and_a_running_ones_kept(cache):
    header, path = cache
    killed = [path.parent / f".{path.name}.abc123.tmp", path.parent / f".{path.name}.sha256.def456.tmp"]
    for leftover in killed:
        leftover.write_text("half")
        os.utime(leftover, (1_000_000_000, 1_000_000_000))
    running = path.parent / f".{path.name}.ghi789.tmp"
    running.write_text("being written now")
    assert _is_the_compiled_ffi(precompiled_ffi.compiled_ffi(header))
    assert not any(leftover.exists() for leftover in killed) and running.exists()


@pytest.mark.parametrize("kind", ["marker code with its own digest", "SystemExit with its own digest"])
def test_a_planted_cache_file_cannot_change_what_render_does(cache, tmp_path, kind, monkeypatch):
    """The command line (the switch on): the planted file neither runs nor decides the exit status;
    the image is drawn and the file is replaced by a verified one."""
    header, path = cache
    monkeypatch.delenv(precompiled_ffi.SWITCH, raising=False)
    env = dict(os.environ)
    marker = tmp_path / "marker"
    _planted(kind, path, marker)
    out = tmp_path / "drawn.png"
    done = subprocess.run(
        [sys.executable, "-m", "wgpu_lighting", "render", "light_point", "--size", "48x48", "-o", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert out.is_file() and out.stat().st_size > 0 and not marker.exists()
    assert "planted code ran" not in done.stdout + done.stderr
    precompiled_ffi.read_compiled(path)
