"""The shaders: WGSL in ``wgsl/`` and its GLSL 330 twin in ``glsl/`` (same stems, same function
names), and :mod:`.variants`, which joins the files a scene needs with a generated dispatch.

This module is the one way the package reads its shader files, so an installed wheel, an
editable install and the gallery all find them the same way.
"""

from __future__ import annotations

from functools import cache
from importlib.resources import files
from pathlib import Path

LANGUAGES = ("wgsl", "glsl")
"""The shader languages, each a folder of this package whose files end in ``.<language>``."""


def _check(language: str) -> None:
    if language not in LANGUAGES:
        raise ValueError(f"language {language!r} is not one of {LANGUAGES}")


@cache
def shader_text(language: str, stem: str) -> str:
    """The text of ``<language>/<stem>.<language>``."""
    _check(language)
    return files(__name__).joinpath(language, f"{stem}.{language}").read_text(encoding="utf-8")


def shader_stems(language: str) -> tuple[str, ...]:
    """The stems of every file of one language, sorted."""
    _check(language)
    suffix = f".{language}"
    folder = files(__name__).joinpath(language)
    return tuple(sorted(p.name[: -len(suffix)] for p in folder.iterdir() if p.name.endswith(suffix)))


def shown_path(language: str, stem: str) -> str:
    """How docs, headers and the gallery name a shader file: its path in the repository."""
    _check(language)
    return f"wgpu_lighting/shaders/{language}/{stem}.{language}"


def source_folder(language: str) -> Path:
    """The folder of one language in the source tree, for the scripts that regenerate the
    generated files (types.wgsl, types.glsl, bindings.glsl) after a layout change."""
    _check(language)
    return Path(__file__).resolve().parent / language
