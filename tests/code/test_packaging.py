"""The wheel's package list (pyproject.toml's [tool.setuptools] packages) is explicit, because the
shaders' folders wgsl/ and glsl/ sit at the top of the repository and are mapped into the package
(package-dir): it must name every package of the tree, and the mapped ones must be there with
their files. tests/wheel/test_core_install.py checks the built wheel itself."""

from __future__ import annotations

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SETUPTOOLS = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def _tree_packages() -> set[str]:
    """Every folder below wgpu_lighting/ with an __init__.py, as a dotted name."""
    return {
        ".".join(init.parent.relative_to(ROOT).parts)
        for init in (ROOT / "wgpu_lighting").rglob("__init__.py")
        if "__pycache__" not in init.parts
    }


def test_the_package_list_names_every_package_of_the_tree_and_the_mapped_ones():
    listed = set(SETUPTOOLS["packages"])
    mapped = set(SETUPTOOLS["package-dir"])
    assert len(listed) == len(SETUPTOOLS["packages"]), "a package is listed twice"
    assert listed - mapped == _tree_packages(), (
        f"missing from the list: {sorted(_tree_packages() - listed)}; listed but not in the tree: "
        f"{sorted(listed - mapped - _tree_packages())}"
    )
    assert mapped <= listed


def test_the_mapped_shader_packages_are_the_top_level_folders_and_hold_their_files():
    assert SETUPTOOLS["package-dir"] == {"wgpu_lighting.wgsl": "wgsl", "wgpu_lighting.glsl": "glsl"}
    for package, folder in SETUPTOOLS["package-dir"].items():
        patterns = SETUPTOOLS["package-data"][package]
        matched = {path for pattern in patterns for path in (ROOT / folder).glob(pattern)}
        shaders = {path for path in (ROOT / folder).iterdir() if path.suffix in (".wgsl", ".glsl")}
        assert shaders and shaders <= matched, f"{folder}/ has shaders its package-data leaves out"
