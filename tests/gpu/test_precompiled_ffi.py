"""Start-up: wgpu-py on wgpu-native's declarations compiled once (backends/wgpu/precompiled_ffi.py)
draws what wgpu-py's own parse of the header draws, and falls back to it on any doubt."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from wgpu_lighting.backends.wgpu import precompiled_ffi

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
    built, first = _draw_in_fresh_process(tmp_path, "builds")  # builds the cache
    assert list((tmp_path / "cache" / "wgpu-lighting").glob("*.py"))
    reused, second = _draw_in_fresh_process(tmp_path, "reuses")
    ordinary, third = _draw_in_fresh_process(tmp_path, "ordinary", **{precompiled_ffi.OPT_OUT: "1"})
    assert built == reused == "PrecompiledFFI" and ordinary == "FFI"
    assert np.array_equal(first, third) and np.array_equal(second, third)


def test_another_header_is_refused():
    compiled = object()
    stand_in = precompiled_ffi.PrecompiledFFI(compiled, precompiled_ffi.header_digest("int f(void);"))
    stand_in.cdef("int f(void);")  # the compiled one: nothing to do
    with pytest.raises(ImportError):
        stand_in.cdef("int g(void);")


def test_install_leaves_an_imported_backend_alone():
    import wgpu.backends.wgpu_native  # noqa: F401 - imported by this process's renderer already

    assert precompiled_ffi.install() is False
