"""``wgpu-lighting live [SCENE ...] --out DIR``: the parser and the run of the live page's command,
kept beside the page (apps/cli.py adds it with :func:`add_command`). Bad input, an unknown scene
or a folder that cannot be written, raises an error naming it before anything is built, which the
CLI prints and exits 2 on.
"""

from __future__ import annotations

import argparse
import errno
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ... import atomic
from ...errors import SceneError

DEFAULT_OUT = "out/live"


def add_command(subparsers: argparse._SubParsersAction, scene_from_argument: Callable[[str], Any]) -> None:
    """The ``live`` subcommand; ``scene_from_argument`` turns a SCENE argument into a Scene (the
    CLI's: a built-in name or a TOML file, its meshes checked)."""
    parser = subparsers.add_parser(
        "live",
        help="write the live lecture page: WebGPU and WebGL2 side by side under controls (opens from disk)",
        description="Write DIR/index.html: the lecture's figures (and any SCENEs, first) as presets, rendered live "
        "in the browser by WebGPU and by WebGL2 from our WGSL and GLSL ES, with controls for every lecture "
        "parameter, the running shader variant's code and an export to TOML (docs/live-page.md).",
    )
    parser.add_argument("scenes", nargs="*", metavar="SCENE", help="built-in scene names or scene .toml files")
    parser.add_argument("--out", metavar="DIR", default=DEFAULT_OUT, help=f"output folder (default: {DEFAULT_OUT})")
    parser.add_argument("--no-figures", action="store_true", help="only the SCENEs, not the gallery's figures")
    parser.set_defaults(run=lambda args: run_live(args, scene_from_argument))


def check_out(out: str) -> None:
    """--out must be a folder, or a new name in a folder this process may write in."""
    atomic.check_output_folder(out)  # "" and a link loop, said as every command says them
    path = Path(os.path.abspath(out))
    if path.exists() and not path.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, "is not a folder (--out names the page's folder)", out)
    parent = next((p for p in (path, *path.parents) if p.exists()), None)
    if parent is None or not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        where = os.fspath(parent) if parent is not None else "/"
        raise PermissionError(errno.EACCES, f"cannot be written: no permission to write in {where!r}", out)


def run_live(args: argparse.Namespace, scene_from_argument: Callable[[str], Any]) -> int:
    from . import page

    if args.no_figures and not args.scenes:
        raise SceneError("--no-figures", "leaves no presets; name at least one SCENE")
    check_out(args.out)
    scenes = [(scene_from_argument(text), None) for text in args.scenes]
    index = page.write_live_page(args.out, scenes, figures=not args.no_figures)
    size = index.stat().st_size / 1e6
    print(f"wrote {index} ({size:.1f} MB; open it in a browser with WebGPU or WebGL2, no server needed)")
    return 0
