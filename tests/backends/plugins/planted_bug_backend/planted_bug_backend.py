"""A third party's backend with a known bug: ``planted-bug`` is wgpu's Renderer with the
specular gate of ``specular.wgsl`` removed, so that a light behind the surface still puts a
highlight on it (docs/spec.md: the specular term is gated by N.L > 0).

It exists to prove that the conformance suite (tests/backends/test_conformance.py) catches a
wrong backend it has never heard of: one module, plus the entry-point line beside it
(planted_bug_backend-0.1.dist-info/entry_points.txt) that registers it. The bug is planted through
the Renderer's ``overrides`` (WGSL module name -> replacement text), never in the shipped files.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from wgpu_lighting.backends.wgpu import Renderer
from wgpu_lighting.shaders import shader_text

GATE = "return select(0.0, 1.0, n_dot_l > 0.0);"
"""The body of specular_gate as specular.wgsl writes it."""


def without_the_gate() -> str:
    """specular.wgsl with specular_gate returning 1 whatever N.L is."""
    text = shader_text("wgsl", "specular")
    if GATE not in text:  # the shipped shader changed: the bug would silently not be planted
        raise RuntimeError(f"specular.wgsl no longer says {GATE!r}; plant the bug again")
    return text.replace(GATE, "return 1.0;  // planted: no gate")


class PlantedBug(Renderer):
    """wgpu's Renderer, registered as ``planted-bug``, with the gate removed; further
    ``overrides`` (the conformance suite's own planted bugs) are applied on top."""

    def __init__(self, *, overrides: Mapping[str, str] | None = None, **options: Any):
        super().__init__(name="planted-bug", overrides={"specular": without_the_gate(), **(overrides or {})}, **options)
