"""The ``wgpu-lighting`` command: argument parsing and printing only; the work lives in the modules.

Each subcommand is one ``add_<command>(subparsers)`` function that makes its parser and sets
``run`` to the function doing the command (``run(args) -> exit status``); :data:`COMMANDS` lists
them in help order. To add a command, write ``add_render`` and its ``run_render`` and put
``add_render`` in COMMANDS. :func:`add_scene_argument` and :func:`scene_from_argument` give every
command the same way to name a scene (a built-in name or a TOML file).

The scene, the shader variants and the backend names are imported here; the backends, the
verification and the apps (wgpu, moderngl, matplotlib) are imported by the command that runs
them, so that ``wgpu-lighting scenes`` starts without a GPU and in a fraction of a second.

Exit status, the same rule for every command (:func:`exit_status_epilog` prints it under each
command's --help): 0 success or pass, 1 a comparison or check failed, 2 bad input or a missing
component (a file, the browser, OpenGL, a Python module). A command that checks something says
what fails it with ``parser.set_defaults(fails_when="...")`` and returns :func:`exit_status`
of its verdict; everything else it returns 0. Errors the package raises on purpose
(:class:`~wgpu_lighting.errors.LightingError`, which includes BackendUnavailable and
MissingDependency), file errors, a missing module and any other ValueError (a bad value that got
past the checks) print ``wgpu-lighting: error: <message>`` on stderr and exit with status 2, as
argparse does for usage errors; no traceback. Output files are checked before any rendering (a
name that cannot be written, an image extension we do not write), and the meshes of a scene are
built before it is drawn, so that a mesh error names the object and the scene file whichever
backend draws it.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
import textwrap
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .. import __version__, atomic
from ..backends import BUILTIN, DEFAULT_COMPARE, backend_names, make_renderer
from ..checks import format_number
from ..errors import InvertedWindingWarning, LightingError, RenderError, SceneError
from ..frame.plan import SAMPLE_COUNTS
from ..scene.files import SceneFileError, dumps_scene, load_scene, save_scene
from ..scene.framing import fit_camera
from ..scene.library import MAX_MANY_LIGHTS, SCENES, LightScene, get_scene, many_lights
from ..scene.mesh_scene import kind_of_path, mesh_scene
from ..scene.meshes import resolve_mesh
from ..scene.model import FREQUENCIES, REFLECTION_MODELS, Scene
from ..shaders.variants import ShaderKey
from . import memory_budget

PROG = "wgpu-lighting"
PASSED, FAILED, BROKEN = 0, 1, 2
"""The exit statuses: success or pass; a comparison or check failed; bad input or a missing component."""
ERROR_STATUS = BROKEN

EXIT_STATUS_TITLE = "exit status:"
BROKEN_MEANS = (
    "bad input (a missing or invalid scene, mesh or option) or a missing component (a file, the "
    "browser, OpenGL, a GPU adapter, a Python module)"
)


def exit_status(passed: bool) -> int:
    """The status of a command that checks something: PASSED (0) or FAILED (1). Bad input and
    missing components never get here: they raise, and :func:`main` exits BROKEN (2)."""
    return PASSED if passed else FAILED


def exit_status_epilog(
    fails_when: str | None = None, broken: str = BROKEN_MEANS, passed: str = "every check passed"
) -> str:
    """The exit-status table under a command's --help: what fails it (``fails_when``; None for a
    command that checks nothing), what breaks it, and what 0 means for a command that checks."""
    failed = fails_when or "not used: this command checks nothing"
    return "\n".join(
        (
            EXIT_STATUS_TITLE,
            f"  0  {passed}" if fails_when else "  0  success",
            *textwrap.wrap(f"1  {failed}", 96, initial_indent="  ", subsequent_indent="     "),
            *textwrap.wrap(f"2  {broken}", 96, initial_indent="  ", subsequent_indent="     "),
        )
    )


class HelpFormatter(argparse.HelpFormatter):
    """argparse's formatter, which rewraps descriptions, except that the exit-status table keeps its lines."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        if text.startswith(EXIT_STATUS_TITLE):
            return "".join(indent + line for line in text.splitlines(keepends=True))
        return super()._fill_text(text, width, indent)


PRECOMPILED_FFI_SWITCH = "WGPU_LIGHTING_PRECOMPILED_FFI"
"""backends/wgpu/precompiled_ffi.py's switch (named here, so that the command line does not import
the wgpu backend to start): on in the command line unless the user set it, off in the library."""


@contextlib.contextmanager
def precompiled_ffi_on():
    """The command's run with the precompiled cffi declarations on (unless the user's environment
    says otherwise); the environment as it was afterwards, for a program that calls main()."""
    if PRECOMPILED_FFI_SWITCH in os.environ:
        yield
        return
    os.environ[PRECOMPILED_FFI_SWITCH] = "1"
    try:
        yield
    finally:
        os.environ.pop(PRECOMPILED_FFI_SWITCH, None)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        with warnings.catch_warnings(), precompiled_ffi_on():
            # scene_to_draw prints these, one line an object; each backend reading the mesh again
            # would repeat them as Python warnings
            warnings.simplefilter("ignore", InvertedWindingWarning)
            return args.run(args) or 0
    except (LightingError, OSError, ValueError, ImportError) as error:
        if isinstance(error, BrokenPipeError):  # `wgpu-lighting scenes | head`: stop quietly
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 1
        print(f"{PROG}: error: {_message(error)}", file=sys.stderr)
        return BROKEN
    except KeyboardInterrupt:
        return 130


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="The classic OpenGL lighting pipeline on WebGPU, cross-checked against OpenGL "
        "and a float64 reference.",
        epilog=exit_status_epilog(
            "a comparison or check failed (compare, gallery, hardcases, ...)", passed="success, or every check passed"
        ),
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    subparsers = parser.add_subparsers(title="commands", dest="command", metavar="COMMAND", required=True)
    for add in COMMANDS:
        add(subparsers)
    for command in subparsers.choices.values():
        # every command, also one added later, states the rule; fails_when says what fails it
        if command.epilog is None:
            command.epilog = exit_status_epilog(command.get_default("fails_when"))
            if command.formatter_class is argparse.HelpFormatter:
                command.formatter_class = HelpFormatter
    return parser


def _message(error: BaseException) -> str:
    if isinstance(error, ImportError) and not isinstance(error, LightingError):
        return f"the Python module {error.name!r} is not installed here" if error.name else str(error)
    if isinstance(error, OSError) and error.strerror:
        return f"{error.filename}: {error.strerror}" if error.filename else error.strerror
    text = str(error)
    if isinstance(error, OSError) or not text.strip():  # FileNotFoundError('x') says only "x"; some say nothing
        return f"{type(error).__name__}: {text}" if text.strip() else f"{type(error).__name__} (with no message)"
    return text


def print_json(data: Any) -> None:
    print(json.dumps(data, indent=2))


# ---------------------------------------------------------------------------------------------
# Shared arguments


def add_scene_argument(parser: argparse.ArgumentParser, dest: str = "scene") -> None:
    parser.add_argument(
        dest,
        metavar="SCENE",
        help="a built-in scene name (see `wgpu-lighting scenes`), a scene .toml file, or a mesh file "
        "(.obj, .ply, .stl, .off, .gltf, .glb: drawn framed, with a default lamp)",
    )


def scene_from_argument(text: str) -> Scene:
    """A built-in scene by name, else the scene file or the mesh file at that path (by its
    suffix: scene.mesh_scene)."""
    if text in SCENES:
        return get_scene(text)
    try:
        kind = kind_of_path(text)
    except SceneError as error:
        raise SceneFileError(text, "", error.rule) from None
    if kind == "mesh":
        try:
            return mesh_scene(text)
        except SceneError as error:  # the mesh file's own message: 'bunny.obj: mesh.path: ...'
            raise SceneFileError(text, error.path, error.rule) from None
    if text.endswith(".toml") or os.path.lexists(text):  # lexists: a link loop is reported as one, not as a name
        return load_scene(text)
    return get_scene(text)  # raises: unknown name, with the close matches


def scene_to_draw(text: str) -> Scene:
    """:func:`scene_from_argument` with every object's mesh built (built-in meshes and mesh
    files are cached, so the renderer reuses what this reads), so that a mesh error reads
    ``s.toml: objects[0].mesh.segments: ...`` like the scene file's other errors, and a mesh
    that will look dark for its winding is a one-line warning (``objects[0]: ...``)."""
    scene = scene_from_argument(text)
    base_dir = _scene_dir(text)
    for i, obj in enumerate(scene.objects):
        try:
            _resolve_saying_winding(obj, base_dir, f"objects[{i}]", quiet=scene.lighting.two_sided)
        except SceneError as error:
            located = error.under(f"objects[{i}]")
            if base_dir is None:
                raise located from None
            # the file's keys: mesh = { builtin = "uv_sphere", segments = 2 } has no name or params
            key = located.path.replace(".mesh.params.", ".mesh.", 1).replace(".mesh.name", ".mesh.builtin", 1)
            raise SceneFileError(text, key, located.rule) from None
    return scene


def _resolve_saying_winding(obj: Any, base_dir: str | None, where: str, quiet: bool) -> None:
    """resolve_mesh, with its InvertedWindingWarning printed as one line on stderr (none when
    ``quiet``: two-sided lighting lights the outer back faces of an inward mesh)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", InvertedWindingWarning)
        resolve_mesh(obj, base_dir, where=where)
    for warning in caught:
        if not issubclass(warning.category, InvertedWindingWarning):
            warnings.warn_explicit(warning.message, warning.category, warning.filename, warning.lineno)
        elif not quiet:
            print(f"{PROG}: warning: {warning.message}", file=sys.stderr)


def _scene_dir(text: str) -> str | None:
    """The folder relative mesh paths of the scene argument ``text`` start from, if it is a file."""
    return os.path.dirname(os.path.abspath(text)) if os.path.exists(text) else None


BACKEND_CHOICES = ", ".join(BUILTIN) + " or another backend `wgpu-lighting backends` lists"
"""The backend names in --help: ours, and a pointer to the registry, where a third party's join."""


def _backends(text: str) -> tuple[str, ...]:
    """``--backends``: comma-separated registered backend names (ours and any third party's), at
    least one. Checked when the command runs, not when the parser is built: reading the
    registry is the command's work, and ``wgpu-lighting scenes`` needs none of it."""
    backends = tuple(b.strip() for b in text.split(",") if b.strip())
    known = backend_names()
    unknown = [b for b in backends if b not in known]
    if unknown or not backends:
        raise SceneError("--backends", f"{', '.join(unknown) or 'nothing'} is not one of {', '.join(known)}")
    return backends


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
    if args.json:
        print_json(report)
    else:
        print(info.format_report(report))
    return 0


# ---------------------------------------------------------------------------------------------
# backends


def add_backends(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "backends",
        help="list the registered backends: which start here, on what, and what each draws",
        description="List every backend registered under the wgpu_lighting.backends entry points (ours, then "
        "any other package's, by name): start each and print its adapter and driver and what it can draw, or "
        "why it cannot start here and what to install. A backend that cannot start is listed, not an error.",
        epilog=exit_status_epilog(
            broken="bad input (an unknown option) or a registry that cannot be read (wgpu-lighting's metadata "
            "is not installed: pip install -e .); a backend that cannot start is listed, with status 0"
        ),
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--json", action="store_true", help="print the list as JSON, one object a backend")
    parser.set_defaults(run=run_backends)


def run_backends(args: argparse.Namespace) -> int:
    from .. import backends

    listed = [_backend_entry(name, entry) for name, entry in backends.registry().items()]
    if args.json:
        print_json(listed)
    else:
        print(format_backends(listed))
    return 0


def _backend_entry(name: str, entry: Any) -> dict[str, Any]:
    """One backend as ``backends`` lists it: whether it starts here (its shared instance, as
    compare would use it), its info and capabilities, or why not and the install command."""
    from .. import backends
    from ..backends.contract import BackendInfo, Capabilities

    try:
        found = backends.availability(name)
        problem = None
        if found.available and not isinstance(found.capabilities, Capabilities):
            problem = f"its capabilities are a {type(found.capabilities).__name__}, not a Capabilities"
        elif found.available and not isinstance(found.info, BackendInfo):
            problem = f"its info() is a {type(found.info).__name__}, not a BackendInfo"
    except Exception as error:  # a third party's factory may fail any way: list it as unavailable, go on
        found, problem = backends.Availability(name, False), f"{type(error).__name__}: {error}"
    available = found.available and problem is None
    install = found.install or backends.INSTALL.get(name) or _third_party_install(entry)
    return {
        "name": name,
        "builtin": name in backends.BUILTIN,
        "entry_point": entry.value,
        "available": available,
        "info": found.info.to_dict() if available else None,
        "capabilities": found.capabilities.to_dict() if available else None,
        "why": None if available else (problem or found.why or "it did not say why"),
        "install": None if available else install,
    }


def _third_party_install(entry: Any) -> str:
    """What to install for a backend another package registers: that package, by its
    distribution's name where the metadata says, and the module the entry point loads."""
    dist = getattr(entry, "dist", None)
    package = f"{dist.name} {dist.version}, " if dist is not None else ""
    return f"install the package that provides it ({package}module {entry.module})"


def capability_lines(capabilities: dict[str, Any]) -> tuple[str, str]:
    """A backend's capabilities (Capabilities.to_dict()) in two short lines: what it produces
    (outputs, sample counts, its rasterizer's sub-pixel grid, the language ``overrides`` takes),
    and the lighting it draws."""
    outputs = []
    for output in capabilities["outputs"]:
        if output == "gbuffer" and "rgba32float" not in capabilities["gbuffer_formats"]:
            output = "gbuffer (surfaces only)"  # rgba16float: which surface, not enough to judge lighting
        elif output == "gbuffer" and capabilities["triangles"]:
            output = "gbuffer (with triangles)"
        outputs.append(output)
    shaders = capabilities["shader_language"]
    produces = "; ".join(
        (
            "outputs " + ", ".join(outputs),
            "msaa " + ", ".join(map(str, capabilities["sample_counts"])),
            f"{capabilities['subpixel_bits']} sub-pixel bits",
            f"{shaders} shaders" if shaders else "no shaders of ours",
        )
    )
    models = [m for m in REFLECTION_MODELS if m in capabilities["models"]]
    frequencies = [f for f in FREQUENCIES if f in capabilities["frequencies"]]
    return produces, f"draws {', '.join(models)}; {', '.join(frequencies)}"


def format_backends(listed: list[dict[str, Any]]) -> str:
    """The text form of ``backends``: per backend its name and whether it starts, then indented
    its adapter and driver and capabilities, or why not and what to install; a count last."""
    width = max((len(b["name"]) for b in listed), default=0)
    indent = " " * (width + 2)
    lines = []
    for backend in listed:
        if backend["available"]:
            info = backend["info"]
            driver = f" (driver: {info['driver']})" if info["driver"] and info["driver"] not in info["adapter"] else ""
            lines.append(f"{backend['name']:<{width}}  starts: {info['adapter']}{driver}")
            lines += [indent + line for line in capability_lines(backend["capabilities"])]
        else:
            lines.append(f"{backend['name']:<{width}}  cannot start: {backend['why']}")
            lines.append(f"{indent}install: {backend['install']}")
    starting = sum(b["available"] for b in listed)
    lines.append(f"{len(listed)} backends registered, {starting} start here")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# scenes, scene


def add_scenes(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "scenes", help="list the built-in scenes", description="List the built-in scenes, one a line."
    )
    parser.add_argument("--json", action="store_true", help="print name, description and tags as JSON")
    parser.set_defaults(run=run_scenes)


def run_scenes(args: argparse.Namespace) -> int:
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
    parser.add_argument(
        "-o", "--output", metavar="FILE", help="write the TOML to FILE (mesh paths relative to its folder)"
    )
    parser.set_defaults(run=run_scene)


def run_scene(args: argparse.Namespace) -> int:
    if args.output is not None:  # -o "" is a name, and an empty one: refused, not stdout
        atomic.check_output_file(args.output)
    scene = scene_from_argument(args.scene)
    if args.output is not None:
        save_scene(scene, args.output)
        print(f"wrote {args.output}")
    else:
        sys.stdout.write(dumps_scene(scene))
    return 0


# ---------------------------------------------------------------------------------------------
# render


def _size(text: str) -> tuple[int, int]:
    """``WxH`` as two positive integers, or an argparse error that says so."""
    width, sep, height = text.lower().partition("x")
    if not sep or not width.strip().isdigit() or not height.strip().isdigit():
        raise argparse.ArgumentTypeError(f"{text!r} is not WIDTHxHEIGHT, e.g. 512x512")
    size = int(width), int(height)
    if min(size) < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: width and height must be at least 1")
    return size


def add_render(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "render",
        help="render a scene to an image (PNG, JPEG or WebP) with the WebGPU renderer",
        description="Render a scene with wgpu (lavapipe unless --adapter or WGPU_LIGHTING_ADAPTER says "
        "otherwise) and write the image -o names; the options override the scene's own.",
    )
    add_scene_argument(parser)
    parser.add_argument(
        "-o",
        "--output",
        metavar="OUT.png",
        required=True,
        help="the image to write (atomically), in the format its extension names: .png (RGBA; also with no "
        "extension), .jpg or .jpeg (JPEG has no alpha: the alpha channel is dropped and the colours written as "
        "rendered), .webp (lossless, RGBA)",
    )
    parser.add_argument("--size", type=_size, default=(512, 512), metavar="WxH", help="image size (default 512x512)")
    parser.add_argument("--model", choices=REFLECTION_MODELS, help="reflection model")
    parser.add_argument("--frequency", choices=FREQUENCIES, help="per_vertex or per_pixel")
    parser.add_argument(
        "--fit",
        action="store_true",
        help="place the camera so the meshes fill the image, looking along the scene camera's direction (as "
        "camera.fit = true in the scene file; a scene that asks is fitted to --size either way)",
    )
    parser.add_argument(
        "--msaa",
        type=int,
        choices=SAMPLE_COUNTS,
        default=1,
        help=f"samples per pixel ({' or '.join(map(str, SAMPLE_COUNTS))})",
    )
    parser.add_argument(
        "--float",
        metavar="OUT.npy",
        dest="float_output",
        help="also write the unclamped rgba32float image as a .npy (H x W x 4, top row first)",
    )
    parser.add_argument("--adapter", metavar="A", help="vulkan, gl, or part of an adapter's description")
    parser.add_argument(
        "--backend",
        default="wgpu",
        metavar="B",
        help="wgpu (default), moderngl (the OpenGL cross-check renderer), wgpu-gl (wgpu on its "
        "OpenGL adapter), fixed-function (OpenGL's glLight/glMaterial lighting; per-vertex Blinn-Phong or "
        "Lambert: add --frequency per_vertex to a per-pixel scene), browser-webgpu, browser-webgl2, or another "
        "backend `wgpu-lighting backends` lists; --adapter and --gpu-normals are for wgpu only",
    )
    parser.add_argument(
        "--gpu-normals",
        action="store_true",
        help="compute averaged vertex normals in a compute shader (wgpu) for meshes without normals",
    )
    parser.add_argument(
        "--path",
        choices=("forward", "forward_list", "deferred", "tiled", "auto"),
        default="auto",
        help="forward (lights in a uniform up to 8, more from a storage list; not toon), forward_list "
        "(always the storage list), deferred (G-buffer + compute), tiled "
        "(deferred with per-tile light lists), auto (default: forward up to 8 lights, forward_list up to 31 "
        "(per_vertex: any count), then deferred, tiled from 64 lights; see docs/many-lights.md). "
        f"SCENE may be many_lights:COUNT[:SEED], COUNT at most {MAX_MANY_LIGHTS}",
    )
    parser.add_argument(
        "--epsilon",
        type=float,
        default=1 / 255,
        help="tiled: cull a light where it adds at most this to a channel (default 1/255; 0: exact)",
    )
    parser.add_argument(
        "--error-budget",
        type=float,
        metavar="E",
        help="tiled: instead of --epsilon, keep the whole image within E of the exact result "
        "(epsilon = E / number of lights)",
    )
    parser.set_defaults(run=run_render)


def run_render(args: argparse.Namespace) -> int:
    backend = args.backend.strip()
    if backend not in backend_names():
        raise SceneError("--backend", f"{backend or 'nothing'} is not one of {', '.join(backend_names())}")
    atomic.image_format(args.output)
    for output in (args.output, args.float_output):
        if output is not None:
            atomic.check_output_file(output)
    memory_budget.check("render", args.size, args.msaa, backends=(backend,))  # before a byte of it is allocated
    lit = _many_lights_argument(args.scene)
    scene = lit.scene if lit else scene_to_draw(args.scene)
    changes = {k: v for k, v in (("model", args.model), ("frequency", args.frequency)) if v}
    if changes:
        scene = scene.with_lighting(**changes)
    base_dir = _scene_dir(args.scene)
    if args.fit or scene.camera.fit:  # a file's fit was for a square frame; this one is --size
        scene = fit_camera(scene, aspect=args.size[0] / args.size[1], base_dir=base_dir)
    lights = lit.lights if lit else scene.lights
    epsilon = args.epsilon
    if args.error_budget is not None:
        from ..backends.wgpu.light_paths import epsilon_for_budget

        epsilon = epsilon_for_budget(args.error_budget, len(lights))
    # A backend that takes neither option says so (make_renderer: ValueError, exit 2).
    renderer = make_renderer(backend, adapter=args.adapter, gpu_normals=args.gpu_normals)
    paths = _light_paths(renderer) if args.msaa == 1 else None
    if paths is not None:
        # LightPaths chooses the path (auto) and draws the forward one with the renderer itself.

        def draw(float_output: bool = False) -> Any:
            return paths.render(
                scene,
                args.size,
                path=args.path,
                lights=lights,
                epsilon=epsilon,
                base_dir=base_dir,
                float_output=float_output,
            )

        timing = lambda: paths.last_timing  # noqa: E731
    else:
        if args.path not in ("auto", "forward"):
            raise RenderError(f"the {args.path} path is wgpu only and draws msaa 1 (its G-buffer is single-sampled)")
        forward = LightScene(scene, tuple(lights)).forward_scene()
        # the float image's format, asked of the backend before anything is drawn or written
        float_format = _float_format(renderer, args.msaa) if args.float_output else "rgba32float"
        frames: list[Any] = []

        def draw(float_output: bool = False) -> Any:
            # Through the contract (a plan in, a Frame out), so that any registered backend renders.
            outputs = {"outputs": ("float",), "float_format": float_format} if float_output else {}
            plan = _plan(renderer, forward, args.size, samples=args.msaa, base_dir=base_dir, **outputs)
            frame = renderer.render(plan)
            frames.append(frame)
            return frame.float_image if float_output else frame.image

        timing = lambda: frames[0].timing  # noqa: E731
    image = draw()
    how = ""
    if paths is not None:
        how = f"{paths.last_path} path, {len(lights)} light{'' if len(lights) == 1 else 's'}, "
    atomic.write_image(args.output, image)
    last = timing()
    assert last is not None, "a frame has its timing"
    # our backends describe themselves in a line ("fixed function on llvmpipe ..."); any other by its adapter
    drawn_by = getattr(renderer, "description", "") or f"{renderer.name} on {renderer.info().adapter}"
    print(f"wrote {args.output} ({args.size[0]}x{args.size[1]}, {how}{drawn_by}, {last.wall_ms:.1f} ms)")
    if args.float_output:
        atomic.write_npy(args.float_output, draw(float_output=True))
        print(f"wrote {args.float_output}")
    return 0


def _light_paths(renderer: Any) -> Any:
    """:class:`~wgpu_lighting.backends.wgpu.light_paths.LightPaths` on ``renderer`` if it is a
    wgpu Renderer (ours or a subclass: the deferred and tiled paths are compute passes on its
    device), else None: every other backend draws the forward path through the contract."""
    try:
        from ..backends.wgpu.light_paths import LightPaths
        from ..backends.wgpu.renderer import Renderer
    except ImportError:  # no wgpu here, so the backend is none of its
        return None
    return LightPaths(renderer) if isinstance(renderer, Renderer) else None


def _float_format(renderer: Any, samples: int) -> str:
    """The format of ``--float``'s image: rgba32float where the backend draws it at ``samples``
    per pixel, else rgba16float (wgpu multisamples no rgba32float); a RenderError naming what it
    lacks where it draws neither (a browser's float image is single-sampled)."""
    capabilities = renderer.capabilities
    usable = [
        fmt
        for fmt in capabilities.float_formats
        if "float" in capabilities.outputs and (samples == 1 or fmt in capabilities.multisampled_formats)
    ]
    for fmt in ("rgba32float", "rgba16float"):
        if fmt in usable:
            return fmt
    if "float" not in capabilities.outputs:
        raise RenderError(f"--float: {renderer.name} draws no float image")
    formats = " or ".join(capabilities.float_formats)
    raise RenderError(f"--float: {renderer.name} multisamples no float image ({formats}); use --msaa 1")


def _plan(renderer: Any, scene: Scene, size: tuple[int, int], **options: Any) -> Any:
    """The frame plan of ``scene`` for ``renderer``: its own :meth:`plan` where it has one (our
    PlanRenderers, which plan with their averaged normals and culling), else plan_frame's."""
    plan = getattr(renderer, "plan", None)
    if callable(plan):
        return plan(scene, size, **options)
    from ..frame.plan import plan_frame

    return plan_frame(scene, size, **options)


def _many_lights_argument(text: str) -> Any:
    """``many_lights:COUNT[:SEED]`` as a scene.library.LightScene, else None; COUNT at most
    MAX_MANY_LIGHTS, refused before any light is made."""
    if not text.startswith("many_lights:"):
        return None
    usage = f"{text!r} is not many_lights:COUNT[:SEED] with whole numbers, COUNT >= 1"
    try:
        numbers = [int(v) for v in text.split(":")[1:]]
    except ValueError:
        raise LightingError(usage) from None
    if not numbers or numbers[0] < 1:
        raise LightingError(usage)
    if numbers[0] > MAX_MANY_LIGHTS:
        count = format_number(numbers[0])
        raise SceneError("many_lights:COUNT", f"{count} is more than MAX_MANY_LIGHTS ({MAX_MANY_LIGHTS})")
    try:
        return many_lights(*numbers[:2])
    except ValueError:  # a negative seed
        raise LightingError(usage) from None


# ---------------------------------------------------------------------------------------------
# shader


def add_shader(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "shader",
        help="print the shader a scene runs: its variant's files joined, each under its header",
        description="Print the WGSL (or with --glsl the GLSL 330 of both stages) that the renderer compiles for a "
        "scene: the variant's files in their fixed order, each under a `// ---- file` header, and the generated "
        "dispatch block. The options override the scene's own, as for render.",
    )
    add_scene_argument(parser)
    parser.add_argument("--glsl", action="store_true", help="the GLSL 330 twin (moderngl) instead of the WGSL")
    parser.add_argument(
        "--glsl-es", action="store_true", help="the GLSL ES 3.00 generated from the GLSL twin (browser-webgl2)"
    )
    parser.add_argument("--model", choices=REFLECTION_MODELS, help="reflection model")
    parser.add_argument("--frequency", choices=FREQUENCIES, help="per_vertex or per_pixel")
    parser.set_defaults(run=run_shader)


def run_shader(args: argparse.Namespace) -> int:
    scene = scene_from_argument(args.scene)
    changes = {k: v for k, v in (("model", args.model), ("frequency", args.frequency)) if v}
    if changes:
        scene = scene.with_lighting(**changes)
    key = ShaderKey.for_scene(scene)
    if not (args.glsl or args.glsl_es):
        sys.stdout.write(f"// {key.label}: {', '.join(key.modules)}\n\n" + key.source())
        return 0
    from ..shaders.glsl_es import glsl_es
    from ..shaders.glsl_stage import stage_source

    for stage in ("vertex", "fragment"):
        text = glsl_es(stage_source(key, stage)) if args.glsl_es else stage_source(key, stage)
        sys.stdout.write(f"// ==== {stage} stage of {key.label}\n" + text + "\n")
    return 0


# ---------------------------------------------------------------------------------------------
# compare


DEFAULT_COMPARE_BACKENDS = ",".join(DEFAULT_COMPARE)
COMPARE_EXIT_STATUS = exit_status_epilog(
    "the APIs disagree: a comparison failed its tolerance",
    f"the test is broken: {BROKEN_MEANS}, a backend named in --backends that cannot start, a render that "
    "failed, or nothing to compare",
    passed="every comparison passed",
)


def add_compare(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "compare",
        help="render a scene with several backends and compare them and the float64 reference",
        description="Render a scene with wgpu (Vulkan), moderngl (OpenGL) and wgpu on its OpenGL adapter;\n"
        "compare every pair on the pixels both cover, and each against the float64 reference on its own\n"
        "G-buffer. Prints a table. Without --backends, a backend that cannot start is reported and left out.",
        epilog=COMPARE_EXIT_STATUS,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_scene_argument(parser)
    parser.add_argument(
        "--backends",
        default=None,
        metavar="B,B",
        help=f"comma-separated, from {BACKEND_CHOICES} (default: {DEFAULT_COMPARE_BACKENDS}; "
        "fixed-function draws per-vertex Blinn-Phong and Lambert only: name it, with --per-vertex for a "
        "per-pixel scene)",
    )
    parser.add_argument(
        "--per-vertex",
        action="store_true",
        help="compare the scene's per-vertex form (lighting.frequency = per_vertex) in every backend, the "
        "form the fixed function draws",
    )
    parser.add_argument("--size", type=_size, default=(256, 256), metavar="WxH", help="image size (default 256x256)")
    parser.add_argument(
        "--msaa",
        type=int,
        choices=SAMPLE_COUNTS,
        default=1,
        help="samples per pixel every backend renders with (default 1). At 4 the pixels within 1 pixel of an "
        "edge (coverage, object, triangle, facet) are compared between backends apart, within their own "
        "tolerance, and not against the reference, which lights one surface per pixel",
    )
    parser.add_argument(
        "--out",
        metavar="DIR",
        help="write each image, the references, magnified diffs and an HTML page of the verdict (what each rule "
        "excused, the worst pixels left) to DIR (black: equal; dim blue: at most "
        "1/255, rounding; red to white: above 1/255, white from 8/255; cyan: covered by one image only)",
    )
    parser.add_argument("--json", metavar="FILE", dest="json_output", help="write the report as JSON to FILE")
    parser.add_argument(
        "--rules",
        action=_PrintRules,
        help="print the judge's rules (what each excuses and why, its bounds and their measurements) and exit",
    )
    parser.add_argument(
        "--without",
        action="append",
        default=[],
        type=_rule_name,
        metavar="RULE",
        help="switch one rule of the judge off (repeat for more; see --rules): the pixels it excused are judged",
    )
    parser.add_argument(
        "--strict", action="store_true", help="switch every rule of the judge off: every covered pixel is judged"
    )
    parser.set_defaults(run=run_compare, fails_when="a comparison failed its tolerance")


class _PrintRules(argparse.Action):
    """compare --rules: the table of rules, without a scene to draw."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        from ..verify import rules

        print(rules.rules_text())
        parser.exit(0)


def _rule_name(text: str) -> str:
    from ..verify import rules

    if text not in rules.RULE_NAMES:
        raise argparse.ArgumentTypeError(f"unknown rule {text!r}; the rules are {', '.join(rules.RULE_NAMES)}")
    return text


def run_compare(args: argparse.Namespace) -> int:
    from ..verify import crosscheck, metrics, rules

    backends = _backends(args.backends or DEFAULT_COMPARE_BACKENDS)
    if args.json_output is not None:  # --json "" names no file: refused, as --out ""
        atomic.check_output_file(args.json_output)
    if args.out is not None:
        atomic.check_output_folder(args.out)
    memory_budget.check("compare", args.size, args.msaa, backends=backends)  # before a byte of it is allocated
    scene = scene_to_draw(args.scene)
    if args.per_vertex:
        scene = scene.with_lighting(frequency="per_vertex")
    if scene.camera.fit:  # the file's fit was for a square frame; this one is --size
        scene = fit_camera(scene, aspect=args.size[0] / args.size[1], base_dir=_scene_dir(args.scene))
    base_dir = _scene_dir(args.scene)
    _refuse_undrawable(scene, backends, base_dir)
    chosen = rules.chosen_rules(args.without, strict=args.strict)
    report = crosscheck.crosscheck(
        scene, backends=backends, size=args.size, base_dir=base_dir, msaa=args.msaa, rules=chosen
    )
    broken = compare_broken(report, required=backends if args.backends else ())
    table = report.table()
    if broken:  # the verdict line would say PASS of a comparison that could not be made (exit 2)
        head, _, verdict = table.rpartition("\n")
        if verdict.startswith("overall:"):
            table = f"{head}\noverall: NOT MADE (see the error below)"
    print(table)
    if args.out is not None:
        # A scene file's own stem names the files; a built-in scene's name is safe as it is.
        stem = Path(args.scene).stem if os.path.exists(args.scene) else None
        written = crosscheck.write_report(report, args.out, json_path=args.json_output, stem=stem)
        print(f"wrote {len(written)} files to {args.out}")
        print(f"diff images (*-{metrics.heatmap_scale()}.png): " + metrics.HEATMAP_LEGEND.format(floor=1, levels=8))
    elif args.json_output is not None:
        atomic.write_text(args.json_output, json.dumps(report.to_dict(), indent=2) + "\n")
    if args.json_output is not None:
        print(f"wrote {args.json_output}")
    if broken:
        print(f"{PROG}: error: the comparison could not be made: {broken}", file=sys.stderr)
        return BROKEN
    return exit_status(report.passed)


def _refuse_undrawable(scene: Scene, names: tuple[str, ...], base_dir: str | None) -> None:
    """Before anything is drawn: a named backend that refuses the scene (its Backend.refusal, the
    fixed function's per-pixel or Phong, say) is bad input naming the backend and the field to
    change. A backend that cannot start is left to the cross-check, which reports it."""
    from ..backends import get_renderer

    for name in names:
        try:
            backend = get_renderer(name)
        except LightingError:
            continue
        refused = backend.refusal(scene, base_dir)
        if refused is not None:
            raise SceneError(f"{name}: {refused.path}", refused.rule)


def compare_broken(report: Any, required: tuple[str, ...] = ()) -> str:
    """Why ``report`` (a CrossCheckReport) says nothing about the APIs agreeing, or "": a backend
    in ``required`` that could not start, a backend whose render failed, or nothing compared.
    These are exit status 2, so that 1 always means the images disagree."""
    reasons = [f"{n} unavailable: {r.error}" for n, r in report.runs.items() if not r.available and n in required]
    reasons += [f"{n}: {r.error}" for n, r in report.runs.items() if r.available and r.error]
    if not reasons and not report.comparisons:
        reasons.append("fewer than two backends ran and none had a reference")
    return "; ".join(reasons)


# ---------------------------------------------------------------------------------------------
# bench


def add_bench(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "bench",
        help="measure what each lighting choice costs and how wrong it is",
        description="Sweep evaluation frequency x tessellation on an analytic sphere and torus and on the teapot, "
        "and every other axis (lights, reflection model, resolution, MSAA, shader variant) one at a time; time "
        "each point on the GPU and judge it against a truth no tessellation made. Writes results.csv, "
        "results.json, results.md and error-against-time plots into --out (see docs/benchmark.md).",
    )
    parser.add_argument("--quick", action="store_true", help="a tiny subset that finishes in well under a minute")
    parser.add_argument(
        "--out", metavar="DIR", default="bench-results", help="the folder to write into (default: bench-results)"
    )
    parser.add_argument(
        "--doc", metavar="FILE", help="also rewrite the generated section of this Markdown file (docs/benchmark.md)"
    )
    parser.add_argument(
        "--no-side-by-side", dest="side_by_side", action="store_false", help="skip the wgpu against moderngl timing"
    )
    parser.add_argument(
        "--no-progress",
        dest="progress",
        action="store_false",
        default=None,
        help="no progress bar (it is shown on a terminal by default)",
    )
    parser.set_defaults(run=run_bench)


def run_bench(args: argparse.Namespace) -> int:
    from .bench import speed_error as bench

    atomic.check_output_folder(args.out)
    if args.doc is not None:
        atomic.check_output_file(args.doc)
    command = " ".join(
        [PROG, "bench"]
        + (["--quick"] if args.quick else [])
        + ["--out", args.out]
        + (["--doc", args.doc] if args.doc else [])
        + ([] if args.side_by_side else ["--no-side-by-side"])
    )
    report = bench.run(
        args.out, quick=args.quick, progress=args.progress, side=args.side_by_side, doc=args.doc, command=command
    )
    for line in bench.summary_lines(report):
        print(line)
    print(
        f"wrote {', '.join(bench.RESULT_FILES)} and {len(report['pareto'])} plots to {args.out}"
        + (f"; updated {args.doc}" if args.doc else "")
    )
    return 0


# ---------------------------------------------------------------------------------------------
# gallery


def add_gallery(subparsers: argparse._SubParsersAction) -> None:
    from .gallery.figures import BACKENDS as GALLERY_BACKENDS
    from .gallery.figures import DEFAULT_SIZE, FIGURE_IDS

    parser = subparsers.add_parser(
        "gallery",
        help="render every figure of the lecture with WebGPU and OpenGL side by side",
        description="Render every figure of the lecture through wgpu and moderngl with the cross-check (and the "
        "per-vertex panels the fixed function can draw through glLight too; with --backends, a row for each "
        "backend named, such as the browser's), and write "
        "DIR/index.html (opens from disk), DIR/report.json and the PNGs. Exit status 1 if a figure fails.",
    )
    parser.add_argument("--out", metavar="DIR", default="out/gallery", help="output folder (default: out/gallery)")
    parser.add_argument(
        "--size", metavar="N", type=int, default=DEFAULT_SIZE, help=f"image side in pixels (default: {DEFAULT_SIZE})"
    )
    parser.add_argument(
        "--figure",
        metavar="ID",
        action="append",
        choices=FIGURE_IDS,
        dest="figures",
        help="render only this figure (repeatable); one of: " + ", ".join(FIGURE_IDS),
    )
    parser.add_argument(
        "--backends",
        metavar="B,B",
        help=f"comma-separated, from {BACKEND_CHOICES}; must include {' and '.join(GALLERY_BACKENDS)}, and "
        "each further one is a row of every card: its image and its difference to WebGPU (e.g. "
        "wgpu,moderngl,browser-webgpu,fixed-function; without fixed-function there is no glLight row). Each "
        "must start (exit 2 otherwise, saying what to install). Default: wgpu, moderngl and the fixed function "
        "where it starts, no browser",
    )
    parser.add_argument("--readme-images", metavar="DIR", help="instead, write the README's composite PNGs into DIR")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(run=run_gallery, fails_when="a figure fails its cross-check (or a README image)")


def run_gallery(args: argparse.Namespace) -> int:
    from .gallery import figures as gallery

    if args.size < 16 or args.size > 2048:
        raise SceneError("--size", f"{args.size} is not in [16, 2048] pixels")
    backends = None if args.backends is None else gallery.gallery_backends(_backends(args.backends))
    if args.readme_images is not None:
        atomic.check_output_folder(args.readme_images, "--readme-images")
    else:
        atomic.check_output_folder(args.out)
    if args.readme_images is not None and backends is not None:  # the composites are WebGPU and OpenGL only
        raise SceneError("--backends", "the README images show wgpu and moderngl only; leave out --backends")
    if args.readme_images is not None:
        written, failures = gallery.write_readme_images(args.readme_images, size=min(args.size, 192))
        for path in written:
            print(f"wrote {path}")
        for failure in failures:
            print(f"FAIL {failure}", file=sys.stderr)
        return exit_status(not failures)
    report = gallery.run_gallery(
        args.out, args.size, figures=args.figures, progress=not args.no_progress, backends=backends
    )
    if backends is not None:
        print(f"backends: {', '.join(report['backends'])}")
    width = max(len(f["id"]) for f in report["figures"])
    for fig in report["figures"]:
        worst = max((m["max_abs_255"] for p in fig["panels"] for m in p["metrics"].values()), default=0.0)
        status = "PASS" if fig["passed"] else "FAIL"
        fixed = len(fig["fixed_function"]["drawn"])
        also = f" ({fixed} also by glLight)" if fixed else ""
        print(f"{fig['id']:<{width}}  {len(fig['panels'])} panels{also}  max {worst:.2f}/255  {status}")
        for panel in fig["panels"]:
            for failure in panel["failures"]:
                print(f"  {panel['id']}: {failure}")
    if report["fixed_function"]["note"]:
        print(f"note: {report['fixed_function']['note']}")
    verdict = "PASS" if report["passed"] else "FAIL"
    page = os.path.join(args.out, "index.html")
    print(f"{report['panel_count']} panels in {report['seconds']:.1f} s: {verdict}; wrote {page}")
    return exit_status(report["passed"])


# ---------------------------------------------------------------------------------------------
# hardcases


def add_hardcases(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "hardcases",
        help="run the numerical hard cases on every backend and print what each survives",
        description="Run docs/spec.md section 8's hard cases (degenerate triangles, pow(0, 0), d = 0, V = -L, far from "
        "the origin, NaN inputs, ...) on each backend: no NaN or Inf in the float output, the error against the "
        "float64 reference within each case's bound. Prints a table; exits 1 when a case fails.",
    )
    parser.add_argument(
        "--backends",
        default="wgpu,moderngl",
        metavar="B,B",
        help=f"comma-separated, from {BACKEND_CHOICES} (default: wgpu,moderngl)",
    )
    parser.add_argument("--size", type=_size, default=None, metavar="WxH", help="image size (default 96x96)")
    parser.add_argument("--case", action="append", dest="cases", metavar="NAME", help="run only this case (repeatable)")
    parser.add_argument("--json", metavar="FILE", dest="json_output", help="also write the report as JSON to FILE")
    parser.add_argument(
        "--markdown", metavar="FILE", help="also write the table as Markdown to FILE (docs/hard-cases.md)"
    )
    parser.set_defaults(run=run_hardcases, fails_when="a case fails: NaN or Inf, or an error beyond its bound")


def run_hardcases(args: argparse.Namespace) -> int:
    from ..verify import hardcases

    backends = _backends(args.backends)
    for output in (args.json_output, args.markdown):  # before the cases run, not after
        if output is not None:
            atomic.check_output_file(output)
    size = args.size or hardcases.SIZE
    report = hardcases.run_all(backends, size, cases=args.cases)
    print(hardcases.table(report))
    if args.json_output is not None:
        atomic.write_text(args.json_output, json.dumps(report.to_dict(), indent=2) + "\n")
        print(f"wrote {args.json_output}")
    if args.markdown is not None:
        command = " ".join(
            [PROG, "hardcases", "--backends", ",".join(backends)]
            + (["--size", f"{size[0]}x{size[1]}"] if args.size else [])
            + [f"--case {c}" for c in args.cases or []]
            + ["--markdown", args.markdown]
        )
        atomic.write_text(args.markdown, hardcases.markdown(report, command))
        print(f"wrote {args.markdown}")
    if report.unavailable:  # a missing backend says nothing about the guards: exit status 2, not 1
        missing = "; ".join(f"{name} unavailable: {why}" for name, why in report.unavailable.items())
        print(f"{PROG}: error: the cases could not be run: {missing}", file=sys.stderr)
        return BROKEN
    return exit_status(report.passed)


# ---------------------------------------------------------------------------------------------
# bench-lights


def _numbers(kind):
    def parse(text: str):
        try:
            return tuple(kind(v) for v in text.split(",") if v.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of numbers") from None

    return parse


def add_bench_lights(subparsers: argparse._SubParsersAction) -> None:
    from .bench import light_count as lights_bench

    parser = subparsers.add_parser(
        "bench-lights",
        help="time forward, deferred and tiled lighting against the light count, with tiled's error",
        description="Draw many_lights(COUNT, SEED) for each count with the forward (<= 8 lights), forward_list "
        "(the forward pass with the storage light list, any count), deferred "
        "(every light at every pixel: the exact result) and tiled paths (at each epsilon), alternating rounds; "
        "print median GPU and wall times and tiled's error against deferred. See docs/many-lights.md.",
    )
    parser.add_argument(
        "--counts",
        type=_numbers(int),
        default=lights_bench.COUNTS,
        metavar="N,N,...",
        help=f"light counts, each at most {MAX_MANY_LIGHTS} (default {','.join(map(str, lights_bench.COUNTS))})",
    )
    parser.add_argument(
        "--epsilons",
        type=_numbers(float),
        metavar="E,E,...",
        default=tuple(e * 255 for e in lights_bench.EPSILONS),
        help="tiled epsilons in 1/255 steps (default 0,1,4,16)",
    )
    parser.add_argument(
        "--paths",
        type=lambda t: tuple(t.split(",")),
        default=("forward", "forward_list", "deferred", "tiled"),
        metavar="P,P,...",
        help="which of forward,forward_list,deferred,tiled to time (forward: the uniform, <= 8 lights; "
        "forward_list: the storage list, any count; deferred is always drawn: it is the exact reference)",
    )
    parser.add_argument("--size", type=_size, default=(256, 256), metavar="WxH", help="image size (default 256x256)")
    parser.add_argument("--rounds", type=int, default=3, help="alternating rounds (default 3); medians are reported")
    parser.add_argument("--seed", type=int, default=0, help="many_lights seed (default 0)")
    parser.add_argument("--json", metavar="OUT.json", help="also write the rows as JSON")
    parser.add_argument(
        "--plot",
        metavar="OUT.png",
        help="also plot time and error against count (needs matplotlib; .png, .jpg, .jpeg or .webp)",
    )
    parser.set_defaults(run=run_bench_lights)


def run_bench_lights(args: argparse.Namespace) -> int:
    from .bench import light_count as lights_bench

    known = ("forward", "forward_list", "deferred", "tiled")
    unknown = [p for p in args.paths if p not in known]
    if unknown:
        raise SceneError("--paths", f"{', '.join(unknown)} is not one of {', '.join(known)}")
    if args.rounds < 1:
        raise SceneError("--rounds", f"{args.rounds} must be >= 1")
    if not args.counts or min(args.counts) < 1:
        raise SceneError("--counts", "needs at least one count, each >= 1")
    if max(args.counts) > MAX_MANY_LIGHTS:
        raise SceneError(
            "--counts", f"{format_number(max(args.counts))} is more than MAX_MANY_LIGHTS ({MAX_MANY_LIGHTS})"
        )
    for output in (args.json, args.plot):
        if output is not None:
            atomic.check_output_file(output)
    if args.plot:
        atomic.image_format(args.plot)
        from ..extras import require

        require("matplotlib", "gallery", "--plot")  # asked before the benchmark runs, not after
    if min(args.epsilons, default=0) < 0:
        raise SceneError("--epsilons", f"{min(args.epsilons):g} is negative; each must be >= 0")
    rows = lights_bench.run(
        args.counts,
        tuple(e / 255 for e in args.epsilons),
        size=args.size,
        rounds=args.rounds,
        paths=args.paths,
        seed=args.seed,
        progress=lambda r: print(f"  {r.count} {r.path} {r.epsilon} ...", file=sys.stderr),
    )
    print(lights_bench.report(rows, args.size, args.rounds))
    if args.json:
        atomic.write_text(args.json, json.dumps(lights_bench.rows_as_dicts(rows), indent=1))
        print(f"wrote {args.json}")
    if args.plot:
        if lights_bench.plot(rows, args.plot, title=lights_bench.machine()):
            print(f"wrote {args.plot}")
        else:
            print("matplotlib is not installed: no plot (the table above has the figures)", file=sys.stderr)
    return 0


def add_bench_peers(subparsers: argparse._SubParsersAction) -> None:
    from .bench import peers  # its parser and run live beside the benchmark (issue 13)

    peers.add_command(subparsers)


def add_conformance(subparsers: argparse._SubParsersAction) -> None:
    from .conformance import command  # its parsers and runs live beside the run (issue 26)

    command.add_command(subparsers)


def add_live(subparsers: argparse._SubParsersAction) -> None:
    from .live import command  # its parser and run live beside the page (issue 16)

    command.add_command(subparsers, scene_to_draw)


COMMANDS: list[Callable[[argparse._SubParsersAction], None]] = [
    add_info,
    add_backends,
    add_scenes,
    add_scene,
    add_render,
    add_shader,
    add_compare,
    add_bench,
    add_gallery,
    add_hardcases,
    add_bench_lights,
    add_bench_peers,
    add_conformance,
    add_live,
]
"""The subcommands in help order; each adds its parser and sets ``run``."""


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
