"""The numerical hard cases (verify/hardcases.py) on both browser backends: no NaN or Inf in the
float output or the G-buffer, within each case's bound of the reference on the backend's own
G-buffer, and each case's own expectation."""

from __future__ import annotations

import pytest

from wgpu_lighting.verify import hardcases

pytestmark = pytest.mark.browser

# Empty since hard_nonuniform_scale's blade left the near plane: SwiftShader's normals there were
# 4.1 degrees off the sphere at the 99th percentile where a third of the vertices lay behind the
# camera, 2.07 now (limit 3; lavapipe 0.22) (docs/api-differences.md).
KNOWN_FAILURES: dict[str, str] = {}


def _cases():
    return [
        pytest.param(name, marks=pytest.mark.xfail(reason=KNOWN_FAILURES[name], strict=True))
        if name in KNOWN_FAILURES
        else name
        for name in hardcases.case_names()
    ]


@pytest.mark.parametrize("name", _cases())
@pytest.mark.parametrize("backend", ["webgpu", "webgl2"])
def test_case_on_the_browser(backend, name, request):
    renderer = request.getfixturevalue(backend)
    result = hardcases.run_case(hardcases.get_case(name), f"browser-{backend}", renderer)
    assert result.measured.get("nonfinite", 0) == 0
    assert result.passed, f"{name}: {'; '.join(result.failures)} ({result.summary()})"
