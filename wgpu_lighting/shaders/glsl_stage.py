"""The GLSL 330 of a shader variant: the twin of ShaderKey.source(), joined stage by stage.

GLSL has no entry-point selection, so each stage is its own text: the variant's modules from
``glsl/`` in the WGSL variant's order, the dispatch from the same table, a define naming the
stage, and a ``main`` that calls the WGSL entry point's namesake. The moderngl backend compiles
it; the browser's WebGL2 backend and the live page compile its GLSL ES form (glsl_es.py).
"""

from __future__ import annotations

from collections.abc import Mapping

from ..errors import RenderError
from . import shader_text, shown_path
from .variants import ShaderKey, dispatch_glsl

GLSL_VERSION = "#version 330 core"


def module_text(name: str) -> str:
    """One GLSL file of the shaders' ``glsl/``."""
    return shader_text("glsl", name)


def stage_source(key: ShaderKey, stage: str, overrides: Mapping[str, str] | None = None) -> str:
    """The GLSL of one stage (``vertex`` or ``fragment``) of a variant: the same modules as the
    WGSL variant, in the same order, with the dispatch from the same table
    (:func:`~wgpu_lighting.shaders.variants.dispatch`), then ``main`` calling the WGSL entry
    point's namesake. ``overrides`` maps a module name to replacement text (tests swap a file to
    plant a bug)."""
    if key.pass_name not in ("colour", "gbuffer", "triangles"):
        raise RenderError(f"the '{key.pass_name}' pass is a compute pass; GLSL 330 has no compute shaders")
    if key.lights == "list" or key.approximation != "exact":
        raise RenderError(f"{key.label} is wgpu only: the GLSL port reads the Lights uniform and is exact")
    overrides = overrides or {}
    define = {"vertex": "VERTEX_STAGE", "fragment": "FRAGMENT_STAGE"}[stage]
    entry = key.entry_points[0 if stage == "vertex" else 1]
    parts = [f"{GLSL_VERSION}\n#define {define}\n"]
    for name in key.modules:
        if name == "<dispatch>":
            parts.append(overrides.get(name, dispatch_glsl(key)))
        else:
            parts.append(f"// ---- {shown_path('glsl', name)}\n" + overrides.get(name, module_text(name)))
    parts.append(f"void main() {{\n    {entry}();\n}}\n")
    return "\n".join(parts)
