"""GLSL ES 3.00 (WebGL2) from the GLSL 330 twin: generated, because every difference is mechanical.

The browser's OpenGL is WebGL2, whose shading language is GLSL ES 3.00 (compiled by ANGLE).
Rather than a third copy of every shader file, :func:`glsl_es` rewrites GLSL 330 text, a file or
a joined stage, with the few rules below; everything else is the 330 text as it is, so the twin
tests (tests/shaders/test_twins.py) hold for the ES text too.

1. The version line: ``#version 330 core`` -> ``#version 300 es``, followed by default
   precisions (ES has no default float precision in the fragment stage; ``highp`` is the
   desktop's 32-bit float, which the comparison with the reference needs).
2. Stage interface blocks: ES 3.00 has no ``in``/``out`` blocks (that is ES 3.20), so
   ``out PixelVarying { vec3 p_view; } pixel_out;`` becomes ``out vec3 PixelVarying_p_view;``
   and ``pixel_out.p_view`` becomes ``PixelVarying_p_view`` (the block name, shared by both
   stages, so the two stages link by name as the blocks did).
3. Outputs ES cannot write: ``triangle_index`` (gl_PrimitiveID, which ES 3.00 lacks) is dropped,
   with the statement that writes it. The browser backends' per-vertex references take the
   triangle from the moderngl G-buffer, as wgpu's do.

Uniform blocks are unchanged: ``layout(std140) uniform FrameBlock`` is ES 3.00, and the binding
points are set from the host (``uniformBlockBinding``), as backends/gl.py does for GLSL 330.
"""

from __future__ import annotations

import re

DESKTOP_VERSION = "#version 330 core"
ES_HEADER = "#version 300 es\nprecision highp float;\nprecision highp int;"
DROPPED_OUTPUTS = ("triangle_index",)
"""Fragment outputs of the GLSL 330 twin that GLSL ES 3.00 cannot compute (gl_PrimitiveID)."""

_BLOCK = re.compile(r"^(in|out)\s+(\w+)\s*\{([^}]*)\}\s*(\w+)\s*;[^\n]*\n", re.M)
_MEMBER = re.compile(r"^\s*(?:flat\s+)?(\w+)\s+(\w+)\s*;", re.M)


def interface_renames(text: str) -> dict[tuple[str, str], str]:
    """(block instance, member) -> the ES variable of every stage interface block in ``text``:
    ``("pixel_out", "p_view") -> "PixelVarying_p_view"`` (the twin tests undo it)."""
    renames = {}
    for block in _BLOCK.finditer(text):
        for member in _MEMBER.finditer(re.sub(r"//[^\n]*", "", block.group(3))):
            renames[(block.group(4), member.group(2))] = f"{block.group(2)}_{member.group(2)}"
    return renames


def _flatten_block(block: re.Match) -> str:
    direction, name, members, _ = block.groups()
    lines = []
    for member in _MEMBER.finditer(re.sub(r"//[^\n]*", "", members)):
        type_, field = member.groups()
        # integer varyings must be flat in ES as in 330 (triangle_index.glsl's triangle)
        flat = "flat " if type_.startswith(("uint", "int", "uvec", "ivec")) else ""
        lines.append(f"{flat}{direction} {type_} {name}_{field};\n")
    return "".join(lines)


def _drop_outputs(text: str) -> str:
    for output in DROPPED_OUTPUTS:
        declaration = re.compile(r"^layout\(location = \d+\) out \w+ " + output + r";[^\n]*\n", re.M)
        statement = re.compile(r"^\s*" + output + r" = [^;]*;\n", re.M)
        text = statement.sub("", declaration.sub("", text))
    return text


def glsl_es(text: str) -> str:
    """GLSL ES 3.00 text from GLSL 330 text (a whole stage, or one file of ``glsl/``)."""
    renames = interface_renames(text)
    text = text.replace(DESKTOP_VERSION, ES_HEADER)
    text = _BLOCK.sub(_flatten_block, text)
    for (instance, member), variable in renames.items():
        text = re.sub(rf"\b{instance}\.{member}\b", variable, text)
    return _drop_outputs(text)
