"""Unit tests run on the CPU alone: the scene model and files, geometry, the float64
reference, the layout's bytes, metrics and the analytic truth. Asking for a renderer here
fails, so a test that needs a GPU goes to tests/gpu/ (or tests/crosscheck/), where it belongs."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def renderer():
    pytest.fail("a unit test asked for a GPU renderer: move it to tests/gpu/")
