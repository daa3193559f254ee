"""A new backend is one module and one entry-point line: two plugin distributions
(tests/backends/plugins/), found by importlib.metadata once their folders are on the path, are
listed by `wgpu-lighting backends` and run through the conformance suite without a line of test
code of their own. The suite must catch the planted bug (``planted-bug``: wgpu with the specular
gate removed) and pass the honest one (``delegating-wgpu``: the Protocol alone, no PlanRenderer).

Each runs in a subprocess: the registry is read once a process, and this one's has no plugins."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from wgpu_lighting import backends

pytestmark = [pytest.mark.slow, pytest.mark.gpu]

REPO = Path(__file__).resolve().parents[2]
PLUGINS = Path(__file__).resolve().parent / "plugins"
PLANTED, HONEST = "planted-bug", "delegating-wgpu"


def with_plugins() -> dict[str, str]:
    """The environment with both plugin folders (each holds its module and its .dist-info) on the path."""
    folders = [str(PLUGINS / "planted_bug_backend"), str(PLUGINS / "delegating_backend")]
    existing = os.environ.get("PYTHONPATH")
    return {**os.environ, "PYTHONPATH": os.pathsep.join(folders + ([existing] if existing else []))}


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, *args], cwd=REPO, env=with_plugins(), capture_output=True, text=True, timeout=600
    )


def test_the_suite_catches_the_planted_bug_and_passes_the_honest_plugin():
    done = run(
        *("-m", "pytest", "tests/backends/test_conformance.py", "--backend", PLANTED, "--backend", HONEST),
        *("-q", "-p", "no:cacheprovider", "-rA"),
    )
    outcomes: dict[str, list[str]] = {}
    for outcome, test in re.findall(r"^(PASSED|FAILED|ERROR|SKIPPED|XFAIL|XPASS) (\S+)", done.stdout, re.M):
        outcomes.setdefault(outcome, []).append(test.removeprefix("tests/backends/test_conformance.py::"))
    assert set(outcomes) == {"PASSED", "FAILED"}, done.stdout[-3000:]
    assert done.returncode == 1, done.stdout[-3000:]
    failed = outcomes["FAILED"]
    assert all(f"[{PLANTED}-" in test for test in failed), failed  # every failure is the planted backend's
    # ... and they are the reference's verdicts on the scene where the missing gate shows
    assert "test_a_scene_it_draws_passes_against_the_reference[planted-bug-hard_light_behind-own]" in failed
    assert {test.partition("[")[0] for test in failed} <= {
        "test_a_scene_it_draws_passes_against_the_reference",
        "test_a_planted_shader_bug_is_caught_and_blamed",  # its control: the unmutated backend has the bug
    }
    passed = outcomes["PASSED"]
    honest = [test for test in passed if f"[{HONEST}" in test]
    planted = [test for test in passed + failed if f"[{PLANTED}" in test]
    assert len(honest) == len(planted) > 100  # the same suite for both, every test of the honest one passed
    assert f"test_the_contract_shape[{PLANTED}]" in passed and f"test_the_contract_shape[{HONEST}]" in passed


def test_the_backends_command_lists_both_plugins():
    done = run("-c", "import sys; from wgpu_lighting.apps.cli import main; sys.exit(main(['backends', '--json']))")
    assert done.returncode == 0, done.stderr
    listed = {entry["name"]: entry for entry in json.loads(done.stdout)}
    # ours first, in their order, then the third parties' by name
    assert list(listed) == [*backends.BUILTIN, HONEST, PLANTED]
    for name, value in ((HONEST, "delegating_backend:DelegatingWgpu"), (PLANTED, "planted_bug_backend:PlantedBug")):
        entry = listed[name]
        assert not entry["builtin"] and entry["entry_point"] == value
        assert entry["available"], entry["why"]
        assert entry["info"]["name"] == name and entry["info"]["adapter"]
        assert entry["capabilities"]["shader_language"] == "wgsl"
    assert listed[HONEST]["info"]["versions"]["delegating-backend"] == "0.1"
