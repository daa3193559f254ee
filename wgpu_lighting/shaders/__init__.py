"""The shaders: WGSL in the repository's top-level ``wgsl/`` and its GLSL 330 twin in ``glsl/``
beside it (same stems, same function names), and :mod:`.variants`, which joins the files a scene
needs with a generated dispatch.

The two folders are data-only packages, ``wgpu_lighting.wgsl`` and ``wgpu_lighting.glsl``
(pyproject maps them from the top of the repository into the wheel), and this module is the one
way the package reads them, so an installed wheel, an editable install and the gallery all find
them the same way: through importlib.resources.
"""

from __future__ import annotations

from functools import cache
from importlib.resources import files
from importlib.resources.abc import Traversable
from pathlib import Path

LANGUAGES = ("wgsl", "glsl")
"""The shader languages, each a folder (``wgsl/``, ``glsl/``) whose files end in ``.<language>``."""


def _check(language: str) -> None:
    if language not in LANGUAGES:
        raise ValueError(f"language {language!r} is not one of {LANGUAGES}")


@cache
def shader_text(language: str, stem: str) -> str:
    """The text of ``<language>/<stem>.<language>``."""
    return _folder(language).joinpath(f"{stem}.{language}").read_text(encoding="utf-8")


def _folder(language: str) -> Traversable:
    _check(language)
    return files(f"wgpu_lighting.{language}")


def shader_stems(language: str) -> tuple[str, ...]:
    """The stems of every file of one language, sorted."""
    suffix = f".{language}"
    folder = _folder(language)
    return tuple(sorted(p.name[: -len(suffix)] for p in folder.iterdir() if p.name.endswith(suffix)))


def shown_path(language: str, stem: str) -> str:
    """How docs, headers and the gallery name a shader file: its path in the repository."""
    _check(language)
    return f"{language}/{stem}.{language}"


def source_folder(language: str) -> Path:
    """The folder of one language in the source tree, for the scripts that regenerate the
    generated files (types.wgsl, types.glsl, bindings.glsl) after a layout change."""
    _check(language)
    return Path(__file__).resolve().parents[2] / language
