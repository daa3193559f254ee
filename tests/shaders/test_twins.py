"""The GLSL port says what the WGSL says, function by function, token by token.

For every WGSL file with a GLSL twin (the same stem in glsl/), every function's signature
and body are brought to one common form and compared token for token. The normalisation removes
only syntax: comments, declarations (``let x =`` / ``var x =`` / ``float x =`` all become
``decl x =``), the type spellings (``vec3<f32>`` is ``vec3``), WGSL's ``select(f, t, c)`` (GLSL's
``c ? t : f``: the operands swap places), ``switch`` brackets, and the stage interface of the entry
points (WGSL passes inputs as parameters and returns outputs; GLSL reads and writes globals). What
differs on purpose beyond that is listed below, each entry with its reason; any other drift fails.
test_gl_backend.py checks that the twins define the same functions; this checks what they do.
"""

from __future__ import annotations

import re

import pytest

from wgpu_lighting.shaders import shader_stems, shader_text

pytestmark = pytest.mark.gpu

TWINS = tuple(stem for stem in shader_stems("wgsl") if stem in set(shader_stems("glsl")))

# --- the known differences -----------------------------------------------------------------------

WGSL_TYPES = {"f32": "float", "u32": "uint", "i32": "int"}
WGSL_RENAMES = {"object": "object_"}
"""Names the GLSL spells differently: the per-object block's instance (layout: ``object_``)."""

STAGE_INPUTS = {
    "PixelVarying": "pixel_in",
    "ColouredPixelVarying": "pixel_in",
    "VertexValue": "vertex_in",
    "VertexValues": "vertex_in",
    "TriangleVarying": "triangle_in",
}
"""An entry point's ``in`` parameter -> the GLSL interface block instance it reads."""
BUILTIN_INPUTS = {"front_facing": "gl_FrontFacing", "vertex_index": "uint(gl_VertexID)"}
"""A ``@builtin`` parameter -> the GLSL built-in variable (gl_VertexID is an int; WGSL's index a u32)."""
VERTEX_INPUTS = ("VertexInput", "ColouredVertexInput")
"""The vertex buffers: a struct parameter in WGSL (``v.p_local``), globals in GLSL (``p_local``);
a colour material's adds the colour array (``v.colour``, GLSL's ``colour``)."""
STAGE_OUTPUTS = {
    "PixelVarying": ("gl_Position", "pixel_out.p_view", "pixel_out.n_view"),
    "ColouredPixelVarying": ("gl_Position", "pixel_out.p_view", "pixel_out.n_view", "pixel_out.colour"),
    "VertexValue": ("gl_Position", "vertex_out.value"),
    "VertexValues": ("gl_Position", "vertex_out.front", "vertex_out.back"),
    "GBuffer": ("position_object", "normal_facing"),
    "TriangleVarying": ("gl_Position", "triangle_out.triangle"),
    "@location(0) vec4": ("fragment_colour",),
}
"""What an entry point returns -> the GLSL variables its members are written to, in order."""

GLSL_ONLY_STATEMENTS = {
    # gl_PrimitiveID: WGSL has no primitive index without an extension; the per-vertex
    # reference needs the triangle (backends/gl.py: GBuffer.triangle from triangles_from_primitive_id).
    ("gbuffer", "fs_gbuffer"): "triangle_index = vec4(float(gl_PrimitiveID + 1), 0.0, 0.0, 1.0);",
}

GLSL_KEYWORDS = {
    "return",
    "if",
    "else",
    "for",
    "while",
    "do",
    "switch",
    "case",
    "default",
    "break",
    "continue",
    "discard",
    "const",
}

# --- reading functions ---------------------------------------------------------------------------

TOKEN = re.compile(r"0x[0-9a-fA-F]+u?|\d+\.\d*(?:e[-+]?\d+)?|\d+(?:e[-+]?\d+)?u?|\w+|&&|\|\||[=!<>]=|->|\S")


def tokens(text: str) -> list[str]:
    return TOKEN.findall(re.sub(r"//[^\n]*", "", text))


def _closing(text: str, start: int, pair: str) -> int:
    """The index of the bracket closing the one at ``start``."""
    depth = 0
    for i in range(start, len(text)):
        depth += {pair[0]: 1, pair[1]: -1}.get(text[i], 0)
        if depth == 0:
            return i
    raise ValueError(f"unbalanced {pair} from {text[start : start + 40]!r}")


def wgsl_functions(text: str) -> dict[str, tuple[str, str, str]]:
    """name -> (parameters, return type, body) of every ``fn`` in a WGSL file."""
    text = re.sub(r"//[^\n]*", "", text)
    found = {}
    for match in re.finditer(r"\bfn\s+(\w+)\s*\(", text):
        close = _closing(text, match.end() - 1, "()")
        brace = text.index("{", close)
        returns = text[close + 1 : brace].strip().removeprefix("->").strip()
        found[match.group(1)] = (text[match.end() : close], returns, text[brace + 1 : _closing(text, brace, "{}")])
    return found


def glsl_functions(text: str) -> dict[str, tuple[str, str, str]]:
    """name -> (parameters, return type, body) of every function with a body (not the
    prototypes GLSL needs before a call) in a GLSL file."""
    text = re.sub(r"//[^\n]*", "", text)
    found = {}
    for match in re.finditer(r"^(\w+)\s+(\w+)\s*\(([^;{)]*)\)\s*\{", text, re.M):
        brace = match.end() - 1
        found[match.group(2)] = (match.group(3), match.group(1), text[brace + 1 : _closing(text, brace, "{}")])
    return found


# --- the common form -----------------------------------------------------------------------------


def wgsl_type(text: str) -> str:
    text = re.sub(r"\bvec([234])<f32>", r"vec\1", text)
    text = re.sub(r"\bvec([234])<u32>", r"uvec\1", text)
    text = re.sub(r"\bvec([234])<i32>", r"ivec\1", text)
    text = re.sub(r"\bmat([234])x\1<f32>", r"mat\1", text)
    return re.sub(r"\b(f32|u32|i32)\b", lambda m: WGSL_TYPES[m.group(1)], text)


def _arguments(toks: list[str], open_index: int) -> tuple[list[list[str]], int]:
    """The comma-separated arguments of the call whose ``(`` is at ``open_index``, and the index
    of its ``)``; a trailing comma adds no argument."""
    arguments, current, depth = [], [], 0
    for i in range(open_index + 1, len(toks)):
        t = toks[i]
        if t in "([{":
            depth += 1
        elif t in ")]}":
            if depth == 0:
                if current:
                    arguments.append(current)
                return arguments, i
            depth -= 1
        if t == "," and depth == 0:
            arguments.append(current)
            current = []
        else:
            current.append(t)
    raise ValueError("unclosed call")


def _select_to_conditional(toks: list[str]) -> list[str]:
    # select(f, t, c) -> c ? t : f, without brackets: every select here is a whole argument,
    # return value or initialiser, as the GLSL's conditionals are.
    out, i = [], 0
    while i < len(toks):
        if toks[i] == "select" and i + 1 < len(toks) and toks[i + 1] == "(":
            (if_false, if_true, condition), close = _arguments(toks, i + 1)
            out += (
                _select_to_conditional(condition)
                + ["?"]
                + _select_to_conditional(if_true)
                + [":"]
                + _select_to_conditional(if_false)
            )
            i = close + 1
        else:
            out.append(toks[i])
            i += 1
    return out


def _wgsl_switch(toks: list[str]) -> list[str]:
    # switch x { case A: { ... } } -> switch (x) { case A: ... }
    out, i, drop = [], 0, []
    while i < len(toks):
        t = toks[i]
        if t == "switch" and toks[i + 1] != "(":
            brace = toks.index("{", i)
            out += ["switch", "("] + toks[i + 1 : brace] + [")"]
            i = brace
            continue
        if (
            t == ":"
            and i + 1 < len(toks)
            and toks[i + 1] == "{"
            and out
            and ("case" in out[-3:] or out[-1] == "default")
        ):
            depth, j = 0, i + 1
            while True:
                depth += {"{": 1, "}": -1}.get(toks[j], 0)
                if depth == 0:
                    break
                j += 1
            drop += [i + 1, j]
        if i not in drop:
            out.append(t)
        i += 1
    return out


def _wgsl_declarations(toks: list[str]) -> list[str]:
    # let x = / var x = / var x: T = -> decl x =
    out, i = [], 0
    while i < len(toks):
        if toks[i] in ("let", "var"):
            out += ["decl", toks[i + 1]]
            i += 2
            if toks[i] == ":":
                while toks[i] not in ("=", ";"):
                    i += 1
            continue
        out.append(toks[i])
        i += 1
    return out


def _glsl_declarations(toks: list[str]) -> list[str]:
    # float x = / Light light = / uint i = (at a statement's start) -> decl x =
    out, i = [], 0
    while i < len(toks):
        starts = not out or out[-1] in ("{", "}", ";", "(")
        if (
            starts
            and i + 2 < len(toks)
            and re.fullmatch(r"\w+", toks[i])
            and re.fullmatch(r"\w+", toks[i + 1])
            and toks[i] not in GLSL_KEYWORDS
            and toks[i + 2] in ("=", ";")
        ):
            out += ["decl", toks[i + 1]]
            i += 2
            continue
        out.append(toks[i])
        i += 1
    return out


def _without_trailing_return(toks: list[str]) -> list[str]:
    return toks[:-2] if toks[-2:] == ["return", ";"] else toks


def _stage_interface(toks: list[str], parameters: str, returns: str) -> list[str]:
    """An entry point's body as GLSL writes it: inputs read from globals, outputs written to them."""
    renames, dropped = {}, set()
    for parameter in parameters.split(","):
        if not parameter.strip():
            continue
        declared, type_ = (part.strip() for part in parameter.rsplit(":", 1))
        name = declared.split()[-1]
        if type_ in VERTEX_INPUTS:
            dropped.add(name)
        elif type_ in STAGE_INPUTS:
            renames[name] = STAGE_INPUTS[type_]
        else:
            builtin = re.match(r"@builtin\((\w+)\)", declared)
            renames[name] = BUILTIN_INPUTS[builtin.group(1)]
    read, i = [], 0
    while i < len(toks):
        if toks[i] in dropped and toks[i + 1] == ".":
            i += 2
        else:
            read += tokens(renames.get(toks[i], toks[i]))
            i += 1
    toks, out, i = read, [], 0
    while i < len(toks):
        t = toks[i]
        if t == "return" and toks[i + 1] != ";":
            outputs = STAGE_OUTPUTS[wgsl_type(returns)]
            if len(outputs) == 1:  # a fragment's colour
                end = toks.index(";", i)
                values = [toks[i + 1 : end]]
            else:
                assert toks[i + 1] == returns and toks[i + 2] == "(", toks[i : i + 3]
                values, close = _arguments(toks, i + 2)
                end = close + 1
            assert len(values) == len(outputs), (returns, values)
            for target, value in zip(outputs, values, strict=True):
                out += tokens(target) + ["="] + value + [";"]
            out += ["return", ";"]
            i = end + 1
            continue
        out.append(t)
        i += 1
    return out


def _is_entry_point(name: str) -> bool:
    return name.startswith(("vs_", "fs_", "cs_"))


def normal_wgsl(name: str, function: tuple[str, str, str]) -> list[str]:
    parameters, returns, body = function
    toks = [WGSL_RENAMES.get(t, t) for t in tokens(wgsl_type(body))]
    toks = _wgsl_declarations(_wgsl_switch(_select_to_conditional(toks)))
    if _is_entry_point(name):
        return _without_trailing_return(_stage_interface(toks, parameters, returns))
    signature = [wgsl_type(returns) or "void", name, "("]
    for n, parameter in enumerate(p for p in parameters.split(",") if p.strip()):
        parameter_name, type_ = (part.strip() for part in parameter.split(":", 1))
        signature += ([","] if n else []) + tokens(wgsl_type(type_)) + [parameter_name]
    return signature + [")", "{"] + _without_trailing_return(toks) + ["}"]


def normal_glsl(stem: str, name: str, function: tuple[str, str, str]) -> list[str]:
    parameters, returns, body = function
    toks = _glsl_declarations(tokens(body))
    only = GLSL_ONLY_STATEMENTS.get((stem, name))
    if only is not None:
        toks = _remove(toks, _glsl_declarations(tokens(only)), f"glsl/{stem}.glsl {name}")
    if _is_entry_point(name):
        return _without_trailing_return(toks)
    return [returns, name, "("] + tokens(parameters) + [")", "{"] + _without_trailing_return(toks) + ["}"]


def _remove(toks: list[str], part: list[str], where: str) -> list[str]:
    for i in range(len(toks) - len(part) + 1):
        if toks[i : i + len(part)] == part:
            return toks[:i] + toks[i + len(part) :]
    raise AssertionError(f"{where} no longer holds its listed GLSL-only statement {' '.join(part)!r}: update the list")


# --- the tests -----------------------------------------------------------------------------------


def _pairs() -> list[tuple[str, str]]:
    return [(stem, name) for stem in TWINS for name in wgsl_functions(shader_text("wgsl", stem))]


def test_every_twin_function_is_compared():
    assert len(TWINS) >= 20 and len(_pairs()) >= 40
    for stem in TWINS:
        assert set(glsl_functions(shader_text("glsl", stem))) == set(wgsl_functions(shader_text("wgsl", stem))), stem


@pytest.mark.parametrize("stem, name", _pairs(), ids=[f"{s}.{n}" for s, n in _pairs()])
def test_the_twins_say_the_same(stem, name):
    wgsl = normal_wgsl(name, wgsl_functions(shader_text("wgsl", stem))[name])
    glsl = normal_glsl(stem, name, glsl_functions(shader_text("glsl", stem))[name])
    assert " ".join(glsl) == " ".join(wgsl), f"glsl/{stem}.glsl and wgsl/{stem}.wgsl differ in {name}"


def _compare_mutated(stem: str, name: str, old: str, new: str) -> bool:
    text = shader_text("glsl", stem)
    assert text.count(old) == 1, old
    glsl = normal_glsl(stem, name, glsl_functions(text.replace(old, new))[name])
    return glsl == normal_wgsl(name, wgsl_functions(shader_text("wgsl", stem))[name])


def test_one_changed_operator_or_swapped_select_is_a_difference():
    assert not _compare_mutated("attenuation", "attenuation", "k.y * distance", "k.y / distance")
    assert not _compare_mutated(
        "light_spot",
        "spot_effect",
        "safe_pow(cos_angle, light.spot_exponent) : 0.0",
        "0.0 : safe_pow(cos_angle, light.spot_exponent)",
    )  # WGSL's operand order, kept
    assert not _compare_mutated("blinn_phong", "half_vector", "normalize_per_light(l + v)", "normalize_or_zero(l + v)")
    assert not _compare_mutated("per_pixel", "fs_per_pixel", "object_.front", "object_.back")


# --- the GLSL ES 3.00 text (shaders/glsl_es.py) says the same -------------------------------------

ES_ONLY_REMOVED = {("gbuffer", "fs_gbuffer"): GLSL_ONLY_STATEMENTS[("gbuffer", "fs_gbuffer")]}
"""What the ES rewrite drops (glsl_es.DROPPED_OUTPUTS): gl_PrimitiveID's statement, which ES 3.00 cannot run."""


def normal_glsl_es(stem: str, name: str) -> list[str]:
    """An ES function brought back to the GLSL 330 spelling: each stage variable
    ``Block_member`` read or written as the 330 block's ``instance.member`` (vertex entry points
    write the ``out`` instance, the others read the ``in`` one)."""
    from wgpu_lighting.shaders.glsl_es import glsl_es, interface_renames

    desktop = shader_text("glsl", stem)
    es = glsl_es(desktop)
    if (stem, name) in ES_ONLY_REMOVED:
        assert "gl_PrimitiveID" not in tokens(es) and "triangle_index" not in glsl_functions(es)[name][2]
    toks = tokens(glsl_functions(es)[name][2])
    back = {}
    for (instance, member), variable in interface_renames(desktop).items():
        writes = instance.endswith("_out")
        if writes == name.startswith("vs_"):
            back[variable] = [instance, ".", member]
    body = " ".join(" ".join(back.get(t, [t])) for t in toks)
    parameters, returns, _ = glsl_functions(es)[name]
    # GLSL_ONLY_STATEMENTS is not looked up: the ES text no longer holds them (checked above)
    return normal_glsl(f"{stem} (ES)", name, (parameters, returns, body))


@pytest.mark.parametrize("stem, name", _pairs(), ids=[f"{s}.{n}" for s, n in _pairs()])
def test_the_es_twins_say_the_same(stem, name):
    wgsl = normal_wgsl(name, wgsl_functions(shader_text("wgsl", stem))[name])
    assert " ".join(normal_glsl_es(stem, name)) == " ".join(wgsl), f"GLSL ES of glsl/{stem}.glsl differs in {name}"


def test_the_es_text_has_only_mechanical_differences():
    from wgpu_lighting.shaders.glsl_es import ES_HEADER, glsl_es

    for stem in shader_stems("glsl"):
        es = glsl_es(shader_text("glsl", stem))
        assert "#version 330" not in es and not re.search(r"^(in|out)\s+\w+\s*\{", es, re.M), stem
        assert set(glsl_functions(es)) == set(glsl_functions(shader_text("glsl", stem))), stem
    assert glsl_es("#version 330 core\n#define X\n").startswith(ES_HEADER)
