"""The backends: the same frame plan through different graphics APIs, each judged on its own pixels.

Every backend meets one contract (:mod:`.contract`: the :class:`~.contract.Backend` Protocol and
its :class:`~.contract.Capabilities`) and is found through one registry: the
``wgpu_lighting.backends`` entry points. Ours are registered there the same way a third party's
would be (pyproject.toml), and each is imported only when its name is asked for:

- ``wgpu`` (WebGPU through wgpu-py, lavapipe by default) and ``wgpu-gl`` (wgpu-py on its OpenGL
  adapter): :mod:`.wgpu`;
- ``moderngl`` (OpenGL 3.3 core, the GLSL twin): :mod:`.gl`;
- ``fixed-function`` (OpenGL's own glLight and glMaterial, no shader of ours): :mod:`.fixed_function`;
- ``browser-webgpu`` and ``browser-webgl2`` (headless Chromium: our WGSL through Dawn and Tint,
  the GLSL twin as GLSL ES 3.00 through ANGLE): :mod:`.browser`.

A user's backend joins with one line in its own package's metadata::

    [project.entry-points."wgpu_lighting.backends"]
    my-renderer = "my_package.module:MyRenderer"

where ``MyRenderer(**options)`` makes a :class:`~.contract.Backend`; ``wgpu-lighting backends``
then lists it, ``compare --backends my-renderer`` judges it, and the conformance suite
(tests/backends/test_conformance.py) runs it.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..errors import BackendUnavailable, LightingError

if TYPE_CHECKING:
    from importlib.metadata import EntryPoint

    from .contract import Backend

ENTRY_POINT_GROUP = "wgpu_lighting.backends"
BUILTIN = ("wgpu", "moderngl", "wgpu-gl", "fixed-function", "browser-webgpu", "browser-webgl2")
"""Our own backends, in the order reports list them (a third party's come after, by name)."""
BACKENDS = BUILTIN  # the name the command line and the gallery have always used
DEFAULT_COMPARE = ("wgpu", "moderngl", "wgpu-gl")
"""What ``compare`` runs unless told: the backends that draw every scene (``fixed-function``
draws the per-vertex Blinn-Phong and Lambert ones only; ask for it by name)."""
DEFAULT_HARD_CASES = ("wgpu", "moderngl")
"""What ``hardcases`` runs unless told: WebGPU and OpenGL, each with a float output and a
G-buffer of its own to judge the cases on."""
INSTALL = {
    "moderngl": "pip install 'wgpu-lighting[gl]'; apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri",
    "fixed-function": "pip install 'wgpu-lighting[fixed-function]'; "
    "apt-get install libopengl0 libegl1 libegl-mesa0 libgl1-mesa-dri",
    "browser-webgpu": "pip install 'wgpu-lighting[browser]'; apt-get install chromium",
    "browser-webgl2": "pip install 'wgpu-lighting[browser]'; apt-get install chromium",
    "wgpu": "pip install wgpu; apt-get install mesa-vulkan-drivers",
    "wgpu-gl": "pip install wgpu; apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri",
}
"""What makes each of our backends start, for ``wgpu-lighting backends``."""

_registry: dict[str, EntryPoint] | None = None
_registry_lock = threading.Lock()
_RENDERERS: dict[str, Any] = {}


def registry() -> dict[str, EntryPoint]:
    """Every registered backend's entry point by name, ours first (in BUILTIN order); read once.
    Ours missing means the package's metadata is not installed (``pip install -e .``)."""
    global _registry
    with _registry_lock:
        if _registry is None:
            # importlib.metadata costs ~15 ms to import: paid by the first lookup by name, not by
            # every program that imports a backend module (a Renderer made directly needs none)
            from importlib.metadata import entry_points

            found = {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}
            missing = [name for name in BUILTIN if name not in found]
            if missing:
                raise BackendUnavailable(
                    f"the {ENTRY_POINT_GROUP} entry points lack {', '.join(missing)}: wgpu-lighting's metadata "
                    "is not installed (pip install -e . in a checkout)"
                )
            ordered = [name for name in BUILTIN] + sorted(name for name in found if name not in BUILTIN)
            _registry = {name: found[name] for name in ordered}
        return dict(_registry)


def backend_names() -> tuple[str, ...]:
    """Every registered backend's name, ours first."""
    return tuple(registry())


def unknown_backend(name: str) -> ValueError:
    return ValueError(f"unknown backend {name!r}; choose from {', '.join(backend_names())}")


def make_renderer(name: str, **options: Any) -> Backend:
    """A new backend by registered name; BackendUnavailable (with what to install) if it cannot
    start. ``options`` go to its factory, those left at None or False dropped (``adapter`` and
    ``gpu_normals`` are the wgpu backends'; ``overrides`` replaces shader modules, for tests)."""
    entries = registry()
    if name not in entries:
        raise unknown_backend(name)
    given = {key: value for key, value in options.items() if value is not None and value is not False}
    try:
        factory = entries[name].load()
    except ImportError as error:
        hint = INSTALL.get(name, f"install the package that registers {name!r}")
        raise BackendUnavailable(f"{name}: cannot import its module ({error}); {hint}") from None
    try:
        return factory(**given)
    except TypeError as error:
        if given and "unexpected keyword" in str(error):
            raise ValueError(f"backend {name!r} takes none of {', '.join(sorted(given))}: {error}") from None
        raise


def get_renderer(name: str) -> Backend:
    """A process-wide backend per name (start-up is the costly part); made on first use."""
    renderer = _RENDERERS.get(name)
    if renderer is None:
        renderer = _RENDERERS[name] = make_renderer(name)
    return renderer


def forget_renderer(name: str) -> None:
    """Drop the shared backend of a name (after it failed), so the next use makes a new one."""
    _RENDERERS.pop(name, None)


@dataclass(frozen=True)
class Availability:
    """Whether a registered backend starts here: its info and capabilities, or why not."""

    name: str
    available: bool
    adapter: str = ""
    why: str = ""
    install: str = ""
    capabilities: Any = None
    info: Any = None


def availability(name: str) -> Availability:
    """Start ``name`` (the shared instance), and say whether it could and, if not, what to install."""
    try:
        backend = get_renderer(name)
        info = backend.info()
    except LightingError as error:
        return Availability(name, False, why=str(error), install=INSTALL.get(name, ""))
    return Availability(name, True, adapter=info.adapter, capabilities=backend.capabilities, info=info)


if TYPE_CHECKING:  # mypy checks that each of our backends meets the contract; nothing runs here
    from .browser.renderer import WebGL2Renderer, WebGPURenderer
    from .fixed_function import FixedFunctionRenderer
    from .gl import GLRenderer
    from .wgpu.renderer import Renderer

    _MEET_THE_CONTRACT: tuple[type[Backend], ...] = (
        Renderer,
        GLRenderer,
        FixedFunctionRenderer,
        WebGPURenderer,
        WebGL2Renderer,
    )
