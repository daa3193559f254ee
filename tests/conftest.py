"""Fixtures shared by the test modules: one Renderer (one wgpu device) for the whole session,
because opening a device and compiling pipelines is most of wgpu's cost."""

from __future__ import annotations

import os

import pytest
from hypothesis import settings

# CI judges a submission once, so there the property tests draw the same examples every run
# (derandomize): a new counterexample is found by developers' runs, which stay random, not by
# the gate. Locally the example database remembers what failed.
settings.register_profile("ci", derandomize=True, database=None)
if os.environ.get("CI"):
    settings.load_profile("ci")

# Under pytest-xdist each worker is a process whose lavapipe and llvmpipe start a rasterizer
# thread per core: workers times threads at most the cores, or they fight over them. Set before
# any device is made (Mesa reads it then); ci/test.sh sets it already, a plain `pytest -n N` here.
_WORKERS = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
if _WORKERS > 1 and "LP_NUM_THREADS" not in os.environ:
    os.environ["LP_NUM_THREADS"] = str(max(1, (os.cpu_count() or 1) // _WORKERS))


def pytest_addoption(parser: pytest.Parser) -> None:
    """The conformance suite's options (tests/backends/conftest.py says what they do)."""
    group = parser.getgroup("wgpu-lighting conformance")
    group.addoption(
        "--backend",
        action="append",
        default=[],
        metavar="NAME",
        help="run the conformance suite on this registered backend (repeatable; default: every registered one)",
    )
    group.addoption(
        "--full-sweep",
        action="store_true",
        default=False,
        help="sweep every built-in scene on every backend, also those whose frames are too slow for it",
    )


@pytest.fixture(scope="session")
def renderer():
    from wgpu_lighting.backends.wgpu.renderer import Renderer

    return Renderer()


@pytest.fixture(scope="session")
def chromium():
    """The worker's one Chromium, the browser backends' own (backends/browser/session.py), for a
    test's own pages (session_browser.py): opening the live page or the gallery costs no second
    launch. CI has Chromium and Playwright (ci/setup.sh), so a missing one FAILS, never skips."""
    from wgpu_lighting.backends.browser.session import browser_session
    from wgpu_lighting.errors import BackendUnavailable

    try:
        from session_browser import session_browser

        return session_browser(browser_session())
    except (ImportError, BackendUnavailable) as error:
        pytest.fail(f"Chromium cannot start here (CI installs Chromium and Playwright: ci/setup.sh): {error}")


BROWSER_BACKENDS = ("browser-webgpu", "browser-webgl2")
BROWSER_FIXTURES = frozenset({"webgpu", "webgl2", "chromium"})
"""tests/backends/browser/conftest.py's renderers and the worker's Chromium: a test asking for one drives Chromium."""
GPU_FIXTURES = frozenset({"renderer", "webgpu", "webgl2", "chromium"})
"""The session's wgpu renderer (lavapipe) and the browsers' (SwiftShader through Chromium)."""


@pytest.hookimpl(tryfirst=True)  # before `-m` selects by them
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """The markers a test earns by what it asks for, beside those its module states
    (``pytestmark``): a browser renderer or a browser backend among its parameters makes it a
    ``browser`` test, and every browser test and every test given a renderer is a ``gpu`` one, so
    ``-m "not gpu"`` leaves exactly what runs with no Vulkan or GL driver."""
    for item in items:
        fixtures = set(getattr(item, "fixturenames", ()))
        if item.get_closest_marker("browser") is None and (
            fixtures & BROWSER_FIXTURES or any(name in item.nodeid for name in BROWSER_BACKENDS)
        ):
            item.add_marker(pytest.mark.browser)
        if item.get_closest_marker("gpu") is None and (
            fixtures & GPU_FIXTURES or item.get_closest_marker("browser") is not None
        ):
            item.add_marker(pytest.mark.gpu)
