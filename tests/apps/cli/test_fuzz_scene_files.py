"""Scene files mutated at random (hypothesis): a value of another type or out of range, a key
removed or added, a value nested deeper, a list or a string grown, the text cut or spliced.
Every outcome must be a loaded scene or one line, ``<file>: <path>: <rule>``, naming where the
value lives (``<file>: invalid TOML: ...`` with its line for a syntax error); never another
exception and never a file written. Half the loaded scenes are also drawn through the CLI at
16x16: an image, or ``wgpu-lighting: error: <one line>`` and no image (issue 12)."""

from __future__ import annotations

import contextlib
import io
import math
import tempfile
from datetime import date, datetime, time
from pathlib import Path
from typing import Any

import tomli_w
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from wgpu_lighting.apps import cli
from wgpu_lighting.errors import SceneError
from wgpu_lighting.scene.files import load_scene, scene_to_dict
from wgpu_lighting.scene.library import get_scene

BASE_TOML = b'[[objects]]\nmesh = { builtin = "uv_sphere" }\n'
BASES = ("default", "lights_all_kinds", "two_sided", "sphere_toon_per_vertex", "coarse_sphere_per_vertex")
"""Valid scenes to mutate: every light kind, both frequencies, toon bands, a back material."""

awkward_numbers = st.sampled_from(
    [0, -1, 1, 2, 3, 0.5, 2.5, -0.0, 1e-300, 1e308, -1e308, math.inf, -math.inf, math.nan, 2**63, -(2**63), 10**400]
)
scalars = st.one_of(
    awkward_numbers,
    st.integers(),
    st.floats(),
    st.booleans(),
    st.text(max_size=12),
    st.sampled_from(["", "\0", "\n", "uv_sphere", "spot", "toon", "per_vertex", "../x", "/tmp/x", "é" * 40]),
    st.sampled_from([datetime(2026, 1, 2, 3, 4, 5), date(2026, 1, 2), time(3, 4, 5)]),
)
keys = st.one_of(
    st.text(min_size=1, max_size=10), st.sampled_from(["a\nb", "tab\tkey", "\0", "", "colour", "segmnts", "spot_cutof"])
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(st.lists(inner, max_size=5), st.dictionaries(keys, inner, max_size=3)),
    max_leaves=8,
)


def _places(doc: Any, path: tuple = ()) -> list[tuple]:
    """Every key path and list index in the document, the root included."""
    out = [path]
    if isinstance(doc, dict):
        for key, value in doc.items():
            out += _places(value, path + (key,))
    elif isinstance(doc, list):
        for i, value in enumerate(doc):
            out += _places(value, path + (i,))
    return out


def _get(doc: Any, path: tuple) -> Any:
    for step in path:
        doc = doc[step]
    return doc


@st.composite
def mutation(draw, doc: dict) -> None:
    """Change ``doc`` in place at one place, in one of the ways the module names."""
    place = draw(st.sampled_from(_places(doc)))
    kind = draw(st.sampled_from(["same type", "same type", "replace", "remove", "add key", "nest", "grow", "wrap"]))
    if not place:  # the root table: only keys can be added
        doc[draw(st.sampled_from(["lights", "objects", "camera", "colour", "Name"]))] = draw(values)
        return
    parent, step = _get(doc, place[:-1]), place[-1]
    current = parent[step]
    if kind == "same type" and isinstance(current, (int, float)) and not isinstance(current, bool):
        parent[step] = draw(
            awkward_numbers if draw(st.booleans()) else st.one_of(st.floats(-4, 4), st.integers(-2, 64))
        )
    elif kind == "same type" and isinstance(current, str):
        parent[step] = draw(st.one_of(st.text(max_size=8), st.sampled_from(["uv_sphere", "toon", "phong", "face"])))
    elif kind == "same type" and isinstance(current, bool):
        parent[step] = not current
    elif kind == "replace":
        parent[step] = draw(values)
    elif kind == "remove":
        del parent[step]
    elif kind == "add key" and isinstance(current, dict):
        current[draw(keys)] = draw(values)
    elif kind == "nest":
        parent[step] = [current]
    elif kind == "wrap":
        parent[step] = {"value": current}
    elif kind == "grow" and isinstance(current, list) and current:
        current.extend(current * draw(st.sampled_from([1, 3, 10])))  # 10 lights is beyond MAX_LIGHTS
    elif kind == "grow" and isinstance(current, str):
        parent[step] = current * 200 + draw(st.text(max_size=4))
    else:
        parent[step] = draw(values)


@st.composite
def mutated_scene_file(draw) -> bytes:
    doc = scene_to_dict(get_scene(draw(st.sampled_from(BASES))))
    for _ in range(draw(st.integers(1, 2))):
        draw(mutation(doc))
    text = tomli_w.dumps(doc).encode("utf-8")
    cut = draw(st.sampled_from(["none"] * 8 + ["truncate", "splice"]))
    if cut != "none" and text:
        at = draw(st.integers(0, len(text) - 1))
        text = text[:at] if cut == "truncate" else text[:at] + draw(st.binary(min_size=1, max_size=3)) + text[at:]
    return text


def _one_line_naming_a_path(error: SceneError, file: Path) -> None:
    message = str(error)
    assert "\n" not in message and "\r" not in message, message
    assert message.startswith(f"{file}: "), message
    assert error.path or error.rule.startswith(("invalid TOML", "is not UTF-8")), message


@settings(
    max_examples=300,
    deadline=None,  # the first render opens a device
    derandomize=True,  # the same examples on every run and machine: CI is stable
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(text=mutated_scene_file(), draw_it=st.booleans())
# the inputs issue 12 reported, always tried: a 2000-deep array, a 400-digit integer, a 5000-digit
# one, a key holding a newline, a mesh parameter only the mesh builder checks
@example(text=BASE_TOML + b"background = " + b"[" * 2000 + b"]" * 2000 + b"\n", draw_it=False)
@example(text=BASE_TOML + b"[objects.material]\nshininess = 1" + b"0" * 399 + b"\n", draw_it=False)
@example(text=b"background = " + b"9" * 5000 + b"\n" + BASE_TOML, draw_it=False)
@example(text=BASE_TOML + b'[objects.material]\n"shini\\nness" = 1\n', draw_it=False)
@example(text=b'[[objects]]\nmesh = { builtin = "uv_sphere", segments = 2.5 }\n', draw_it=True)
def test_a_mutated_scene_file_loads_or_fails_in_one_line(text, draw_it):
    with tempfile.TemporaryDirectory() as folder:
        file = Path(folder) / "mutant.toml"
        file.write_bytes(text)
        try:
            load_scene(file)
        except SceneError as error:
            event(f"refused at {error.path.split('.')[0].split('[')[0] or error.rule.split(' (')[0].split(':')[0]}")
            _one_line_naming_a_path(error, file)
            assert [p.name for p in Path(folder).iterdir()] == ["mutant.toml"]
            return
        event("loaded")
        if not draw_it:
            return
        image = Path(folder) / "out.png"
        stderr = io.StringIO()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(stderr):
            status = cli.main(["render", str(file), "-o", str(image), "--size", "16x16"])
        event(f"drawn: exit {status}")
        if status == 0:
            assert image.stat().st_size > 0
        else:
            lines = stderr.getvalue().splitlines()
            assert status == 2 and len(lines) == 1 and lines[0].startswith("wgpu-lighting: error: "), lines
            assert not image.exists()
        assert sorted(p.name for p in Path(folder).iterdir()) == ["mutant.toml"] + ["out.png"] * (status == 0)
