"""The curated API (issue 24): ``import wgpu_lighting as wl`` is the contract. ``wl.__all__`` is
pinned here, docs/api.md documents every name, the README, the docs and examples/ (scripts and
the notebook) import nothing else of the package, and ``import wgpu_lighting`` stays lazy."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

import wgpu_lighting as wl

ROOT = Path(__file__).resolve().parents[2]

PINNED = (
    "__version__",
    "Scene",
    "SceneObject",
    "BuiltinMesh",
    "MeshFile",
    "Mesh",
    "Material",
    "Camera",
    "Lighting",
    "DirectionalLight",
    "PointLight",
    "SpotLight",
    "SCENES",
    "get_scene",
    "load_scene",
    "save_scene",
    "loads_scene",
    "dumps_scene",
    "many_lights",
    "render",
    "compare",
    "live",
    "Frame",
    "Comparison",
    "LivePage",
    "Renderer",
    "LightPaths",
    "LightingError",
    "SceneError",
    "BackendUnavailable",
    "MissingDependency",
    "RenderError",
)
"""Changing the public API is changing this list, docs/api.md and the version's promise together."""


def test_all_is_the_pinned_api():
    assert tuple(wl.__all__) == PINNED
    assert set(wl._PUBLIC) | {"__version__"} == set(wl.__all__)


@pytest.mark.parametrize("name", PINNED)
def test_every_name_resolves_to_what_its_module_defines(name):
    value = getattr(wl, name)
    assert value is not None
    if name != "__version__":
        module = __import__(f"wgpu_lighting.{wl._PUBLIC[name]}", fromlist=[name])
        assert getattr(module, name) is value


def test_an_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'render_scene'"):
        wl.render_scene  # noqa: B018 - the access is the test


def test_docs_api_documents_every_name():
    text = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
    headed = set(re.findall(r"^#{2,4} `wl\.([A-Za-z_]+)", text, flags=re.M))
    missing = [name for name in PINNED if name not in headed]
    assert not missing, f"docs/api.md has no heading for {missing}"
    assert not headed - set(PINNED), f"docs/api.md documents names outside __all__: {headed - set(PINNED)}"


def _user_facing_code() -> list[tuple[str, str]]:
    """(where, code) of every Python the README, the docs and examples/ show a user."""
    found = []
    for document in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for block in re.findall(r"```python\n(.*?)```", document.read_text(encoding="utf-8"), flags=re.S):
            found.append((str(document.relative_to(ROOT)), block))
    for script in sorted((ROOT / "examples").glob("*.py")):
        found.append((str(script.relative_to(ROOT)), script.read_text(encoding="utf-8")))
    for notebook in sorted((ROOT / "examples").glob("*.ipynb")):
        cells = json.loads(notebook.read_text(encoding="utf-8"))["cells"]
        for cell in cells:
            if cell["cell_type"] == "code":
                found.append((str(notebook.relative_to(ROOT)), "".join(cell["source"])))
    return found


BACKEND_CONTRACT = ("wgpu_lighting.backends.contract", "wgpu_lighting.frame.plan", "wgpu_lighting.frame.result")
"""The second public surface, for a backend's author (docs/api.md, docs/backends.md): the contract
a backend meets, the plan it is given and the frame it gives back."""
INTERNAL_IMPORT = re.compile(
    r"^\s*(?:from\s+(wgpu_lighting\.[\w.]+)\s+import|import\s+(wgpu_lighting\.[\w.]+)|from\s+wgpu_lighting\s+import\s+\()",
    re.M,
)
FROM_IMPORT = re.compile(r"^\s*from\s+wgpu_lighting\s+import\s+([\w, ]+)$", re.M)


def test_the_readme_docs_and_examples_import_only_the_public_api():
    shown = _user_facing_code()
    assert any(where.endswith(".ipynb") for where, _ in shown), "the example notebook is missing"
    for where, code in shown:
        for internal in INTERNAL_IMPORT.finditer(code):
            module = internal[1] or internal[2]
            assert module in BACKEND_CONTRACT, f"{where} imports below the public API: {internal[0].strip()}"
        for names in FROM_IMPORT.findall(code):
            outside = [n.strip() for n in names.split(",") if n.strip() and n.strip() not in PINNED]
            assert not outside, f"{where} imports {outside}, which are not in wl.__all__"


def test_importing_the_package_imports_nothing_else_of_it():
    """Lazy: the version and the name table, no submodule, no numpy and no wgpu."""
    code = (
        "import sys, json; import wgpu_lighting as wl; "
        "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in ('wgpu_lighting', 'numpy', 'wgpu'))))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert json.loads(done.stdout) == ["wgpu_lighting"]


def test_building_a_scene_imports_no_backend():
    code = (
        "import sys; import wgpu_lighting as wl; "
        "wl.Scene(objects=(wl.SceneObject(wl.BuiltinMesh('sphere')),)); "
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('wgpu', 'moderngl') "
        "or m.startswith('wgpu_lighting.backends')))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert done.stdout.strip() == "[]"


def test_the_stub_declares_every_name_from_where_it_lives():
    """__init__.pyi (what checkers and editors read) imports each name from the module _PUBLIC says."""
    stub = (ROOT / "wgpu_lighting" / "__init__.pyi").read_text(encoding="utf-8")
    declared = {name: module for module, name in re.findall(r"^from \.([\w.]+) import (\w+) as \w+$", stub, flags=re.M)}
    assert declared == wl._PUBLIC
