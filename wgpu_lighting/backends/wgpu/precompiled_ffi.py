"""Start-up: wgpu-native's C declarations compiled once per machine, not parsed every process.

wgpu-py binds wgpu-native with cffi in in-line ABI mode: importing its backend runs
``FFI().cdef(header)``, which parses the 108 kB header with pycparser (120-170 ms here), and every
C type string it meets later is parsed again against all of the header's typedefs (10-15 ms each,
about 70 on a first frame). cffi's documented cure is its out-of-line ABI mode: the same cdef run
once, written out by ``FFI.emit_python_code`` as a Python module of compiled type tables that
loads in a few milliseconds and whose type strings are parsed in C.

:func:`install` gives wgpu-py that module: it builds it (the cost of one ordinary import, once per
header and cffi version) under the user's cache folder, then imports wgpu-py's native backend
with ``cffi.FFI`` standing for a factory of :class:`PrecompiledFFI`, the compiled FFI plus a
``cdef`` that only checks the header is the one compiled. wgpu-py's own code then runs unchanged
on the same library; only where the types come from differs. Any failure, a backend imported
already, or WGPU_LIGHTING_NO_PRECOMPILED_FFI=1 leaves wgpu-py's own import as it is.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import importlib.util
import io
import os
import sys
import tempfile
import threading
from pathlib import Path
from typing import Any

OPT_OUT = "WGPU_LIGHTING_NO_PRECOMPILED_FFI"
BACKEND = "wgpu.backends.wgpu_native"
_MODULE_PREFIX = "wgpu_lighting_wgpu_native_ffi_"
_INSTALLING = threading.Lock()  # two threads swapping cffi.FFI at once could leave it swapped


def cache_folder() -> Path:
    """Where the compiled declarations live: $XDG_CACHE_HOME (or ~/.cache) / wgpu-lighting."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "wgpu-lighting"


def header_digest(header: str) -> str:
    """The compiled module's name part: the header and the cffi version that compiled it."""
    import cffi

    return hashlib.sha256(f"cffi {cffi.__version__}\n{header}".encode()).hexdigest()[:20]


def _wgpu_header() -> str:
    # the file wgpu-py's _ffi.get_wgpu_header reads, found by the same helper
    from wgpu._coreutils import get_header_filename

    return Path(get_header_filename("combined_header.h")).read_text()


def compiled_module_path(header: str) -> Path:
    """The compiled declarations of ``header``, built on first use (atomically: a process that
    reads it sees the whole file or builds its own)."""
    digest = header_digest(header)
    path = cache_folder() / f"{_MODULE_PREFIX}{digest}.py"
    if not path.exists():
        import cffi

        path.parent.mkdir(parents=True, exist_ok=True)
        builder = cffi.FFI()
        builder.cdef(header)
        builder.set_source(path.stem, None)  # None: ABI mode, nothing to compile with a C compiler
        handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=".tmp")
        os.close(handle)
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # cffi prints "generating <file>"
                builder.emit_python_code(temporary)
            os.replace(temporary, path)
        finally:
            if os.path.exists(temporary):
                os.unlink(temporary)
    return path


def load_compiled(path: Path) -> Any:
    """The compiled FFI object in the module at ``path``."""
    spec = importlib.util.spec_from_file_location(path.stem, path)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot load {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.ffi


class PrecompiledFFI:
    """What wgpu-py's ``FFI()`` becomes: the compiled FFI's methods (copied onto the instance, so a
    call costs what it costs on the compiled FFI), its other attributes by delegation, a ``cdef``
    that refuses a header other than the compiled one and a ``set_source`` that has nothing to do."""

    def __init__(self, compiled: Any, digest: str):
        self._compiled = compiled
        self._digest = digest
        for name in dir(compiled):
            value = getattr(compiled, name, None)
            if not name.startswith("__") and callable(value):
                setattr(self, name, value)

    def __getattr__(self, name: str) -> Any:  # errno and other live values: ask each time
        return getattr(self._compiled, name)

    def cdef(self, source: str, *args: Any, **kwargs: Any) -> None:
        if header_digest(source) != self._digest:
            raise ImportError("wgpu-py's header is not the one compiled")

    def set_source(self, *args: Any, **kwargs: Any) -> None:
        pass


def install() -> bool:
    """Import wgpu-py's native backend on the compiled declarations; True when it now runs on
    them. A no-op (False) when the backend is imported already or the opt-out is set; on any
    failure the backend is imported as wgpu-py does it."""
    with _INSTALLING:
        return _install()


def _install() -> bool:
    if BACKEND in sys.modules or os.environ.get(OPT_OUT):
        return False
    import cffi

    try:
        header = _wgpu_header()
        compiled = load_compiled(compiled_module_path(header))
        digest = header_digest(header)
    except Exception:  # no cache folder, a changed cffi: wgpu-py's own import follows
        return False
    ordinary = cffi.FFI
    cffi.FFI = lambda *args, **kwargs: PrecompiledFFI(compiled, digest)
    try:
        importlib.import_module(BACKEND)
        return True
    except Exception:
        for name in [n for n in sys.modules if n == BACKEND or n.startswith(BACKEND + ".")]:
            del sys.modules[name]
        return False
    finally:
        cffi.FFI = ordinary
