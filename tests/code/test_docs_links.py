"""The README and docs are self-contained (issue 17): a clone or a wheel has only this repository,
so no link or path in them may point outside it, and every relative link must resolve."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"\]\(([^)\s]+)\)|<img [^>]*src=\"([^\"]+)\"")
OUTSIDE = re.compile(r"(?<![\w.])\.\./shared\b|/work/shared")


@pytest.mark.parametrize("document", DOCUMENTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_link_or_path_points_outside_the_repository(document):
    text = document.read_text(encoding="utf-8")
    assert not OUTSIDE.search(text), f"{document.name} points outside the repository: {OUTSIDE.search(text)[0]}"
    for match in LINK.finditer(text):
        target = (match[1] or match[2]).split("#")[0]
        if not target or re.match(r"[a-z][a-z0-9+.-]*:", target):  # an anchor, or http:, mailto:, ...
            continue
        resolved = (document.parent / target).resolve()
        assert resolved.is_relative_to(ROOT), f"{document.name}: {target} resolves outside the repository"
        assert resolved.exists(), f"{document.name}: {target} does not exist"


def test_the_spec_the_code_cites_has_its_sections():
    spec = (ROOT / "docs" / "spec.md").read_text(encoding="utf-8")
    sections = set(map(int, re.findall(r"^## (\d+)\. ", spec, flags=re.M)))
    cited = set()
    for path in (ROOT / "wgpu_lighting").rglob("*"):
        if path.suffix in {".py", ".wgsl", ".glsl", ".md"}:
            cited |= {int(n) for n in re.findall(r"docs/spec\.md(?:,)? sections? (\d+)", path.read_text("utf-8"))}
    assert cited and cited <= sections, f"cited sections missing from docs/spec.md: {sorted(cited - sections)}"


def test_the_licence_is_there():
    assert "MIT License" in (ROOT / "LICENSE").read_text(encoding="utf-8")
