"""The optional parts of the package and the pip command that brings each one.

The core install draws scenes (built-in, built in code, or TOML files with OBJ, PLY, STL and glTF
meshes) with the wgpu backend and nothing more; everything else comes with an extra named in
pyproject.toml. A feature whose module is missing raises :class:`~.errors.MissingDependency`
through :func:`require`, naming the module, the feature and the command (``pip install
'wgpu-lighting[gl]'``), which the command line prints as an error with exit status 2.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from .errors import MissingDependency

EXTRAS = {
    "gl": "the moderngl backend (OpenGL 3.3 core)",
    "fixed-function": "the fixed-function backend (PyOpenGL)",
    "browser": "the browser backends (Playwright driving Chromium)",
    "gallery": "the gallery, the live page and the benchmarks' plots (Pygments, matplotlib, tqdm; and gl)",
    "flip": "the FLIP metric of every comparison (flip-evaluator)",
    "notebook": "the live page inline in a notebook and the example notebook's kernel",
    "dask": "the conformance run on a Dask cluster",
}
"""Each extra of pyproject.toml (but ``test`` and ``all``) and what it brings."""


def pip_command(extra: str) -> str:
    """The command that installs ``extra``: ``pip install 'wgpu-lighting[gl]'``."""
    return f"pip install 'wgpu-lighting[{extra}]'"


def require(module: str, extra: str, feature: str) -> ModuleType:
    """``module`` imported, or a MissingDependency naming it, ``feature`` and the pip command of
    ``extra``. Only a missing module is turned into the message: an error raised while a present
    module imports is its own and propagates as it is."""
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as error:
        top = module.split(".")[0]
        if error.name is not None and error.name.split(".")[0] != top:
            raise  # the module is there but one of its own imports is not: not ours to rename
        raise MissingDependency(f"{feature} needs {top}, which is not installed: {pip_command(extra)}") from None
