"""The generated parts of the shader files are what the layout declares today, and the
generator rewrites exactly those parts (the hand-written text around them is kept)."""

from __future__ import annotations

import pytest

from wgpu_lighting.shaders import generated, shader_text
from wgpu_lighting.shading import layout


def test_every_generated_shader_file_is_up_to_date():
    assert generated.stale_files() == [], "stale: run python -m wgpu_lighting.shaders.generated"


@pytest.mark.parametrize(("language", "stem"), list(generated.generated_files()), ids="/".join)
def test_the_generator_keeps_the_hand_written_text(language, stem):
    text = shader_text(language, stem)
    make = generated.generated_files()[(language, stem)]
    if (language, stem) in generated.WHOLE_FILES:  # the whole file is generated: a planted line is removed
        assert make(text.replace("\n", "\n// a stale line\n", 3)) == text
        return
    marker = generated.BLOCK_BEGIN if stem == "normals" else generated.TAIL_MARK
    head, _, _ = text.partition(marker)
    assert make(text) == text and make(text).startswith(head + marker)
    stale = text.replace(marker, marker + "// a stale generated line\n", 1)
    assert make(stale) == text, "the generator rewrites the generated part only"


def test_the_generated_text_follows_the_declaration():
    assert layout.wgsl_types() in shader_text("wgsl", "types")
    assert layout.glsl_types() in shader_text("glsl", "types")
    assert layout.glsl_bindings() in shader_text("glsl", "bindings")
    for b in layout.BINDINGS:
        line = f"@group({b.group}) @binding({b.binding}) var<uniform> {b.name}: {b.struct.name};"
        assert line in shader_text("wgsl", "bindings")
    for name, code in layout.SHADER_CODES.items():
        assert f"const {name}: u32 = {code}u;" in shader_text("wgsl", "types")
        assert f"#define {name} {code}u" in shader_text("glsl", "types")
