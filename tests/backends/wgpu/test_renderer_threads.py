"""One Renderer shared by two threads (issue 12, item 12): its lock runs their calls one at a
time, where before wgpu-native aborted the process ("Buffer ... is still mapped", SIGABRT).
The threads run in a child process, so an abort fails this test instead of killing pytest."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import threading

import pytest

from wgpu_lighting.errors import RenderError
from wgpu_lighting.scene.library import get_scene

pytestmark = pytest.mark.gpu

RENDERS_PER_THREAD = 80

CHILD = textwrap.dedent(
    """
    import json, sys, threading
    import numpy as np
    from wgpu_lighting.backends.wgpu.light_paths import LightPaths
    from wgpu_lighting.backends.wgpu.renderer import Renderer
    from wgpu_lighting.scene.library import get_scene

    renderer = Renderer()
    paths = LightPaths(renderer)
    size = (48, 40)
    default, two_sided, many = get_scene("default"), get_scene("two_sided"), get_scene("multi_object")
    work = [
        lambda: renderer.render(default, size),
        lambda: renderer.render(two_sided, size, msaa=4),
        lambda: renderer.render_float(many, size),
        lambda: renderer.render_gbuffer(many, size).position,
        lambda: renderer.vertex_values(default)[0],
        lambda: paths.render(many, size, path="deferred"),
    ]
    expected = [call() for call in work]  # one thread first: what both threads must get
    count = int(sys.argv[1])
    done, wrong, errors = [0, 0], [], []

    def run(thread):
        try:
            for n in range(count):
                i = (n + 3 * thread) % len(work)
                if not np.array_equal(work[i](), expected[i], equal_nan=True):
                    wrong.append((thread, n, i))
                done[thread] += 1
        except Exception as error:
            errors.append(f"{type(error).__name__}: {error}")

    threads = [threading.Thread(target=run, args=(t,)) for t in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    print(json.dumps({"done": done, "wrong": wrong, "errors": errors}))
    """
)


def test_two_threads_on_one_renderer_agree_with_one_thread():
    env = dict(os.environ, PYTHONFAULTHANDLER="1")
    child = subprocess.run(
        [sys.executable, "-c", CHILD, str(RENDERS_PER_THREAD)], capture_output=True, text=True, timeout=300, env=env
    )
    assert child.returncode == 0, f"exit {child.returncode}\n{child.stderr[-3000:]}"
    result = json.loads(child.stdout.strip().splitlines()[-1])
    assert result["errors"] == [] and result["wrong"] == [], result
    assert result["done"] == [RENDERS_PER_THREAD, RENDERS_PER_THREAD]


def test_a_gl_renderer_refuses_another_thread_instead_of_drawing_garbage():
    from wgpu_lighting.backends.gl import GLRenderer

    scene = get_scene("default")
    with GLRenderer() as gl:
        expected = gl.render(scene, (16, 16))
        raised = []

        def other():
            try:
                gl.render(scene, (16, 16))
            except RenderError as error:
                raised.append(str(error))

        thread = threading.Thread(target=other)
        thread.start()
        thread.join()
        assert raised and "thread that made it" in raised[0]
        assert (gl.render(scene, (16, 16)) == expected).all()


@pytest.mark.parametrize("kind", ["wgpu", "moderngl"])
def test_the_lock_is_reentrant_for_a_sequence_of_calls(kind):
    from wgpu_lighting.backends import make_renderer

    with make_renderer(kind) as renderer, renderer.lock:
        renderer.render(get_scene("default"), (16, 16))  # the methods take the lock again
