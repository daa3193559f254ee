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
