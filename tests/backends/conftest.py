"""The conformance suite's options (test_conformance.py): which backends it runs, and whether a
slow backend sweeps every built-in scene.

``--backend NAME`` (repeatable) runs the suite on those registered backends only, in the order
given; without it the suite runs on the whole registry (``backends.backend_names()``), ours and
any installed third party's. ``--full-sweep`` sweeps every built-in scene on every backend, the
slow ones too (see test_conformance.SWEEP_BUDGET_S). Both are declared in tests/conftest.py, so
that they are known wherever pytest starts (``pytest tests --backend NAME``).
"""

from __future__ import annotations

import pytest

NOTHING_TO_CHECK = "nothing_to_check"
"""The marker of a test whose parameter list came out empty for the backends asked (no backend
of a shader language: no shader bug to plant). Such a test is deselected, not skipped: the suite
counts a skip as a defect, and a check with nothing to check is neither passed nor failed."""


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", f"{NOTHING_TO_CHECK}: a conformance test with no parameters here (deselected)")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    empty = [item for item in items if item.get_closest_marker(NOTHING_TO_CHECK) is not None]
    if empty:
        config.hook.pytest_deselected(items=empty)
        items[:] = [item for item in items if item.get_closest_marker(NOTHING_TO_CHECK) is None]
