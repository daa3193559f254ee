"""Start-up: wgpu-native's C declarations compiled once per machine, not parsed every process.

wgpu-py binds wgpu-native with cffi in in-line ABI mode: importing its backend runs
``FFI().cdef(header)``, which parses the 108 kB header with pycparser (120-170 ms here), and every
C type string it meets later is parsed again against all of the header's typedefs (10-15 ms each,
about 70 on a first frame). cffi's documented cure is its out-of-line ABI mode: the same cdef run
once, written out by ``FFI.emit_python_code`` as a module of compiled type tables whose type
strings are parsed in C.

:func:`install` gives wgpu-py those tables: it builds the module (the cost of one ordinary import,
once per header and cffi version) under the user's cache folder, then imports wgpu-py's native
backend with ``cffi.FFI`` standing for a factory of :class:`PrecompiledFFI`, the compiled FFI plus a
``cdef`` that only checks the header is the one compiled. wgpu-py's own code then runs unchanged
on the same library; only where the types come from differs.

It is opt-in, since it swaps ``cffi.FFI`` while wgpu-py imports and reads a file from the user's
cache: on in the command line (where start-up matters most), off for a program that imports the
library unless it sets ``WGPU_LIGHTING_PRECOMPILED_FFI=1`` (``0`` turns it off in the command line
too). The cache holds no code: :func:`build` reads the module cffi emits as literals (never running
it) and keeps its tables as JSON, with the SHA-256 of the file's bytes written beside it; a start
reads the tables only once their bytes match that digest, and makes the FFI from them as data. A
file that fails either check (planted, corrupt, a stale digest) is rebuilt once; if the rebuilt one
fails too, or anything else goes wrong, wgpu-py's own import follows. Temporary files a killed
build left behind are removed.
"""

from __future__ import annotations

import ast
import contextlib
import hashlib
import importlib
import io
import json
import os
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from ... import inputs
from ...errors import SceneError

SWITCH = "WGPU_LIGHTING_PRECOMPILED_FFI"
"""``1``: use the compiled declarations; ``0``: never; unset: the program's default (the command
line's is on, :func:`install`'s ``default`` argument)."""
BACKEND = "wgpu.backends.wgpu_native"
_MODULE_PREFIX = "wgpu_lighting_wgpu_native_ffi_"
_DIGEST_SUFFIX = ".sha256"
_TEMPORARY_SUFFIX = ".tmp"
MAX_CACHE_BYTES = 8 << 20
"""The largest cache file read (wgpu-native 0.32's tables are 166 kB)."""
STALE_TEMPORARY_SECONDS = 600.0
"""A temporary file older than this is a killed build's (a build takes well under a second)."""
_FFI_KEYWORDS = frozenset({"_version", "_types", "_globals", "_struct_unions", "_enums", "_typenames", "_includes"})
"""What cffi's emit_python_code passes to ``_cffi_backend.FFI`` (``_includes``: other FFIs, which
ours has none of: refused as any other name is)."""
_INSTALLING = threading.Lock()  # two threads swapping cffi.FFI at once could leave it swapped


class InvalidCache(Exception):
    """A cache file that is not the one this module wrote (or no longer its digest)."""


def cache_folder() -> Path:
    """Where the compiled declarations live: $XDG_CACHE_HOME (or ~/.cache) / wgpu-lighting."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "wgpu-lighting"


def enabled(default: bool = False) -> bool:
    """Whether to use the compiled declarations: the switch when it is set, else ``default``."""
    value = os.environ.get(SWITCH, "").strip()
    if value in ("1", "0"):
        return value == "1"
    return default


def header_digest(header: str) -> str:
    """The compiled module's name part: the header and the cffi version that compiled it."""
    import cffi

    return hashlib.sha256(f"cffi {cffi.__version__}\n{header}".encode()).hexdigest()[:20]


def _wgpu_header() -> str:
    # the file wgpu-py's _ffi.get_wgpu_header reads, found by the same helper
    from wgpu._coreutils import get_header_filename

    return Path(get_header_filename("combined_header.h")).read_text()


def module_path(header: str) -> Path:
    """Where the compiled declarations of ``header`` are kept (built or not)."""
    return cache_folder() / f"{_MODULE_PREFIX}{header_digest(header)}.json"


def digest_path(path: Path) -> Path:
    """The file beside ``path`` holding the SHA-256 of its bytes, written after it."""
    return path.with_name(path.name + _DIGEST_SUFFIX)


def _temporary(folder: Path, name: str) -> str:
    """A new empty file in ``folder`` that :func:`remove_stale_temporaries` recognises."""
    handle, temporary = tempfile.mkstemp(dir=folder, prefix=f".{name}.", suffix=_TEMPORARY_SUFFIX)
    os.close(handle)
    return temporary


def _write_atomically(path: Path, data: bytes) -> None:
    """``data`` into a temporary file renamed onto ``path``; the temporary never outlives a
    failure of this process (a killed one's is removed by :func:`remove_stale_temporaries`)."""
    temporary = _temporary(path.parent, path.name)
    try:
        Path(temporary).write_bytes(data)
        os.replace(temporary, path)
    finally:
        if os.path.exists(temporary):
            os.unlink(temporary)


def _encoded(value: Any) -> Any:
    """cffi's tables as JSON: bytes as {"b": latin-1 text}, tuples as lists, ints as they are."""
    if isinstance(value, bytes):
        return {"b": value.decode("latin-1")}
    if isinstance(value, tuple):
        return [_encoded(item) for item in value]
    if isinstance(value, int):
        return value
    raise TypeError(f"cffi wrote a {type(value).__name__} into its tables")


def _decoded(value: Any, path: Path) -> Any:
    if isinstance(value, list):
        return tuple(_decoded(item, path) for item in value)
    if isinstance(value, dict) and set(value) == {"b"} and isinstance(value["b"], str):
        try:
            return value["b"].encode("latin-1")
        except UnicodeEncodeError:
            raise InvalidCache(f"{path}: a byte string holds characters above 255") from None
    if isinstance(value, int) and not isinstance(value, bool):
        return value
    raise InvalidCache(f"{path}: holds a {type(value).__name__} where cffi's tables hold bytes, tuples and ints")


def _tables_of_emitted(source: bytes, name: str) -> dict[str, Any]:
    """The keyword arguments of the ``_cffi_backend.FFI(name, ...)`` call in the module cffi just
    emitted (read as literals, never run); ValueError if it is not of that form."""
    tree = ast.parse(source)
    match tree.body:
        case [
            ast.Import(names=[ast.alias(name="_cffi_backend", asname=None)]),
            ast.Assign(
                targets=[ast.Name(id="ffi")],
                value=ast.Call(
                    func=ast.Attribute(value=ast.Name(id="_cffi_backend"), attr="FFI"),
                    args=[ast.Constant(value=emitted_name)],
                    keywords=keywords,
                ),
            ),
        ] if emitted_name == name:
            if any(keyword.arg is None for keyword in keywords):
                raise ValueError("cffi's emit_python_code passed **arguments")
            arguments = {str(keyword.arg): ast.literal_eval(keyword.value) for keyword in keywords}
        case _:
            raise ValueError("cffi's emit_python_code wrote another form than the one read here")
    if not set(arguments) <= _FFI_KEYWORDS:
        raise ValueError(f"cffi's FFI takes other arguments here: {sorted(map(str, arguments))}")
    return arguments


def build(header: str) -> Path:
    """Compile ``header`` and write its tables (JSON) and then their digest (a process killed
    between the two leaves tables without a digest: rebuilt by the next)."""
    import cffi

    path = module_path(header)
    path.parent.mkdir(parents=True, exist_ok=True)
    builder = cffi.FFI()
    builder.cdef(header)
    builder.set_source(path.stem, None)  # None: ABI mode, nothing to compile with a C compiler
    emitted = _temporary(path.parent, path.name)
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # cffi prints "generating <file>"
            builder.emit_python_code(emitted)
        arguments = _tables_of_emitted(Path(emitted).read_bytes(), path.stem)
    finally:
        os.unlink(emitted)
    data = json.dumps({"name": path.stem, "arguments": {k: _encoded(v) for k, v in arguments.items()}}).encode()
    _write_atomically(path, data)
    _write_atomically(digest_path(path), hashlib.sha256(data).hexdigest().encode() + b"\n")
    return path


def remove_stale_temporaries(folder: Path, older_than: float = STALE_TEMPORARY_SECONDS) -> list[Path]:
    """Remove the temporary files of builds killed before their rename (older than
    ``older_than`` seconds, so that a build running now keeps its own); the removed ones."""
    removed = []
    now = time.time()
    for temporary in folder.glob(f".{_MODULE_PREFIX}*{_TEMPORARY_SUFFIX}"):
        with contextlib.suppress(OSError):
            if now - temporary.lstat().st_mtime > older_than:
                temporary.unlink()
                removed.append(temporary)
    return removed


def read_compiled(path: Path) -> tuple[str, dict[str, Any]]:
    """The name and the tables of the compiled declarations at ``path``, read as JSON data after
    its bytes matched the digest beside it: InvalidCache for a file without its digest or with
    another, or holding anything but the tables :func:`build` writes."""
    try:  # regular files of bounded size: a planted FIFO, device or link to one never blocks a start
        data = inputs.read_regular(path, MAX_CACHE_BYTES, "MAX_CACHE_BYTES")
        recorded = inputs.read_regular(digest_path(path), 128, "a digest's 128").decode("ascii", "replace").strip()
    except (OSError, SceneError) as error:
        raise InvalidCache(f"{path}: {getattr(error, 'strerror', None) or error}") from None
    if hashlib.sha256(data).hexdigest() != recorded:
        raise InvalidCache(f"{path}: its bytes do not match the digest written beside it")
    try:
        document = json.loads(data)
    except (ValueError, RecursionError) as error:
        raise InvalidCache(f"{path}: not JSON ({error})") from None
    if not isinstance(document, dict) or set(document) != {"name", "arguments"}:
        raise InvalidCache(f"{path}: not the tables build() writes")
    name, arguments = document["name"], document["arguments"]
    if name != path.stem or not isinstance(arguments, dict) or not set(arguments) <= _FFI_KEYWORDS - {"_includes"}:
        raise InvalidCache(f"{path}: not this header's tables")
    return name, {key: _decoded(value, path) for key, value in arguments.items()}


def load_compiled(path: Path) -> Any:
    """The compiled FFI made from the tables at ``path`` (data only: nothing of the file runs)."""
    import _cffi_backend

    name, arguments = read_compiled(path)
    try:
        return _cffi_backend.FFI(name, **arguments)
    except Exception as error:  # tables cffi cannot read: a file cffi did not write so
        raise InvalidCache(f"{path}: cffi refuses its tables ({error})") from None


def compiled_ffi(header: str) -> Any:
    """The compiled FFI of ``header``: the cached one when it verifies, else built and verified
    once more (a planted, corrupt or stale file is replaced); InvalidCache if that fails too."""
    path = module_path(header)
    if path.parent.is_dir():
        remove_stale_temporaries(path.parent)
    if path.exists():
        try:
            return load_compiled(path)
        except InvalidCache:
            pass  # rebuilt below, once
    return load_compiled(build(header))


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


def install(default: bool = False) -> bool:
    """Import wgpu-py's native backend on the compiled declarations when :func:`enabled` (given
    the program's ``default``); True when it now runs on them. A no-op (False) when switched off
    or the backend is imported already; on any failure the backend is imported as wgpu-py does it."""
    if not enabled(default):
        return False
    with _INSTALLING:
        return _install()


def _install() -> bool:
    if BACKEND in sys.modules:
        return False
    import cffi

    try:
        header = _wgpu_header()
        compiled = compiled_ffi(header)
        digest = header_digest(header)
    except Exception:  # no cache folder, a changed cffi, a cache that will not verify: wgpu-py's own import follows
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
