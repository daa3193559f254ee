"""The browser backends' fixtures: one Chromium for the session (backends/browser/session.py), one
renderer per API. CI has Chromium and Playwright (ci/setup.sh), so a missing one FAILS here: a
skip would pass a suite that never ran these tests."""

from __future__ import annotations

import pytest

from wgpu_lighting.backends import get_renderer
from wgpu_lighting.errors import BackendUnavailable


def _renderer(name: str):
    try:
        return get_renderer(name)
    except BackendUnavailable as error:
        pytest.fail(f"{name} cannot start here (CI installs Chromium and Playwright): {error}")


@pytest.fixture(scope="session")
def webgpu():
    return _renderer("browser-webgpu")


@pytest.fixture(scope="session")
def webgl2():
    return _renderer("browser-webgl2")
