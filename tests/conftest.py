"""Fixtures shared by the test modules: one Renderer (one wgpu device) for the whole session,
because opening a device and compiling pipelines is most of wgpu's cost."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def renderer():
    from wgpu_lighting.backends.wgpu.renderer import Renderer

    return Renderer()
