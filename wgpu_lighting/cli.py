"""The ``wgpu-lighting`` command: argument parsing and printing only; the work lives in the modules.

Each subcommand is one ``add_<command>(subparsers)`` function that makes its parser and sets
``run`` to the function doing the command (``run(args) -> exit status``); :data:`COMMANDS` lists
them in help order. To add a command, write ``add_render`` and its ``run_render`` and put
``add_render`` in COMMANDS. :func:`add_scene_argument` and :func:`scene_from_argument` give every
command the same way to name a scene (a built-in name or a TOML file).

Errors the package raises on purpose (:class:`~wgpu_lighting.errors.LightingError`) and file
errors print ``wgpu-lighting: error: <message>`` on stderr and exit with status 2, as argparse
does for usage errors; no traceback.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any, Callable

from . import __version__
from .errors import LightingError
from .scene import Scene

PROG = "wgpu-lighting"
ERROR_STATUS = 2


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.run(args) or 0
    except (LightingError, OSError) as error:
        if isinstance(error, BrokenPipeError):  # `wgpu-lighting scenes | head`: stop quietly
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 1
        print(f"{PROG}: error: {_message(error)}", file=sys.stderr)
        return ERROR_STATUS
    except KeyboardInterrupt:
        return 130


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="The classic OpenGL lighting pipeline on WebGPU, cross-checked against OpenGL and a float64 reference.",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    subparsers = parser.add_subparsers(title="commands", dest="command", metavar="COMMAND", required=True)
    for add in COMMANDS:
        add(subparsers)
    return parser


def _message(error: BaseException) -> str:
    if isinstance(error, OSError) and error.strerror:
        return f"{error.filename}: {error.strerror}" if error.filename else error.strerror
    return str(error)


def print_json(data: Any) -> None:
    print(json.dumps(data, indent=2))


# ---------------------------------------------------------------------------------------------
# Shared arguments


def add_scene_argument(parser: argparse.ArgumentParser, dest: str = "scene") -> None:
    parser.add_argument(dest, metavar="SCENE", help="a built-in scene name (see `wgpu-lighting scenes`) or a scene .toml file")


def scene_from_argument(text: str) -> Scene:
    """A built-in scene by name, else the scene file at that path."""
    from .scenes import SCENES, get_scene

    if text in SCENES:
        return get_scene(text)
    if text.endswith(".toml") or os.path.exists(text):
        from .sceneio import load_scene

        return load_scene(text)
    return get_scene(text)  # raises: unknown name, with the close matches


# ---------------------------------------------------------------------------------------------
# info


def add_info(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "info",
        help="show Python, package versions, wgpu adapters and the OpenGL context",
        description="Show what this machine offers: Python, package versions, the wgpu adapters and "
        "moderngl's headless OpenGL context, with the install command for anything missing.",
    )
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.set_defaults(run=run_info)


def run_info(args: argparse.Namespace) -> int:
    from . import info

    report = info.gather()
    print_json(report) if args.json else print(info.format_report(report))
    return 0


# ---------------------------------------------------------------------------------------------
# scenes, scene


def add_scenes(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("scenes", help="list the built-in scenes", description="List the built-in scenes, one a line.")
    parser.add_argument("--json", action="store_true", help="print name, description and tags as JSON")
    parser.set_defaults(run=run_scenes)


def run_scenes(args: argparse.Namespace) -> int:
    from .scenes import SCENES

    if args.json:
        print_json([{"name": e.name, "description": e.description, "tags": sorted(e.tags)} for e in SCENES.values()])
    else:
        width = max(map(len, SCENES))
        for entry in SCENES.values():
            print(f"{entry.name:<{width}}  {entry.description}")
    return 0


def add_scene(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "scene",
        help="print a scene as TOML, ready to edit and load",
        description="Print a scene as TOML (every key written; see docs/scene-files.md), or save it with -o.",
    )
    add_scene_argument(parser)
    parser.add_argument("-o", "--output", metavar="FILE", help="write the TOML to FILE (mesh paths relative to its folder)")
    parser.set_defaults(run=run_scene)


def run_scene(args: argparse.Namespace) -> int:
    from .sceneio import dumps_scene, save_scene

    scene = scene_from_argument(args.scene)
    if args.output:
        save_scene(scene, args.output)
        print(f"wrote {args.output}")
    else:
        sys.stdout.write(dumps_scene(scene))
    return 0


COMMANDS: list[Callable[[argparse._SubParsersAction], None]] = [add_info, add_scenes, add_scene]
"""The subcommands in help order; each adds its parser and sets ``run``."""


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
