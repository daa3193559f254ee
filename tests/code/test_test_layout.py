"""The tests mirror the package: every module of wgpu_lighting has a test folder, found by one
rule, holding tests, so a change to a module has an obvious home for its test; and no folder of
tests is left over from an older layout. The rule (``test_folder``):

- ``wgpu_lighting/<layer>/...`` -> ``tests/<layer>/`` (scene, geometry, shading, shaders, verify,
  frame);
- ``backends/<name>`` (a module or a package) -> ``tests/backends/<name>/``; the registry and the
  contract every backend meets -> ``tests/backends/`` (the conformance suite);
- ``apps/<command>/`` (a package) -> ``tests/apps/<command>/``; the command line's own modules
  (cli, info, memory_budget) -> ``tests/apps/cli/``;
- the top-level modules (api, atomic, checks, errors, extras, inputs) -> ``tests/core/``.
"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "wgpu_lighting"
TESTS = ROOT / "tests"
CROSS_CUTTING = {"code", "golden", "wheel"}
"""Folders that test the repository rather than a module: the code checks, the committed golden
images, the wheel installed into a fresh venv."""


def test_folder(module: Path) -> Path:
    parts = module.relative_to(PACKAGE).with_suffix("").parts
    if len(parts) == 1:
        return TESTS / "core"
    layer, name = parts[0], parts[1]
    if layer == "backends":
        return TESTS / "backends" if name in ("__init__", "contract") else TESTS / "backends" / name
    if layer == "apps":
        if name == "__init__" or len(parts) == 2:
            return TESTS / "apps" / "cli"
        return TESTS / "apps" / name
    return TESTS / layer


test_folder.__test__ = False  # type: ignore[attr-defined]  # a helper named by what it returns, not a test


def _has_tests(folder: Path) -> bool:
    return any(folder.glob("test_*.py"))


def test_every_module_has_a_test_folder_with_tests():
    modules = sorted(PACKAGE.rglob("*.py"))
    assert len(modules) > 50
    missing = sorted(
        {
            f"{m.relative_to(ROOT)} -> {test_folder(m).relative_to(ROOT)}/"
            for m in modules
            if not _has_tests(test_folder(m))
        }
    )
    assert not missing, "modules whose test folder is missing or holds no test_*.py:\n" + "\n".join(missing)


def test_every_test_folder_mirrors_a_module():
    # the other direction: a folder of tests named after nothing in the package is an old layout
    allowed = set()
    for folder in {test_folder(m) for m in PACKAGE.rglob("*.py")}:
        allowed |= {folder, *(p for p in folder.parents if p.is_relative_to(TESTS))}
    holders = {path.parent for path in TESTS.rglob("test_*.py")}
    stray = sorted(
        str(folder.relative_to(ROOT))
        for folder in holders
        if folder != TESTS and folder not in allowed and folder.relative_to(TESTS).parts[0] not in CROSS_CUTTING
    )
    assert not stray, f"test folders that mirror no module: {stray}"


def test_the_rule_sends_modules_where_the_layout_says():
    assert test_folder(PACKAGE / "scene" / "files.py") == TESTS / "scene"
    assert test_folder(PACKAGE / "backends" / "wgpu" / "renderer.py") == TESTS / "backends" / "wgpu"
    assert test_folder(PACKAGE / "backends" / "gl.py") == TESTS / "backends" / "gl"
    assert test_folder(PACKAGE / "backends" / "contract.py") == TESTS / "backends"
    assert test_folder(PACKAGE / "apps" / "live" / "bundle.py") == TESTS / "apps" / "live"
    assert test_folder(PACKAGE / "apps" / "cli.py") == TESTS / "apps" / "cli"
    assert test_folder(PACKAGE / "atomic.py") == TESTS / "core"
