"""Reading the files a user names, or that a file names: regular files only, of bounded size.

``open()`` of a FIFO blocks until some other process opens it for writing, and a character
device such as /dev/zero or /dev/urandom never ends, so reading "a file" whole can hang or eat
all memory. Every input is therefore opened without blocking (``O_NONBLOCK``: opening a FIFO for
reading returns at once), checked with ``fstat`` on the descriptor itself (no race between the
check and the read) to be a regular file, and read up to a stated limit. What is refused is said
in the file's terms: a FIFO, a folder, a character device, a symbolic link loop, a link to
nothing, a size over the limit.
"""

from __future__ import annotations

import errno
import os
import stat

from .errors import SceneError

_KINDS = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISSOCK, "a socket"),
)

_OPEN_FLAGS = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)


def kind_of(mode: int) -> str:
    """What a file of this ``st_mode`` is, as a message says it (``a FIFO``)."""
    if stat.S_ISREG(mode):
        return "a regular file"
    return next((name for is_kind, name in _KINDS if is_kind(mode)), "a special file")


def format_bytes(count: int) -> str:
    """``3.0 GB``, ``16 MiB``-style sizes for messages: binary units, one decimal above KiB."""
    for unit, size in (("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if count >= size:
            value = count / size
            return f"{value:.0f} {unit}" if value.is_integer() else f"{value:.1f} {unit}"
    return f"{count} bytes"


def _missing(path: str, error: OSError) -> str:
    """Why ``os.stat(path)`` failed, told apart: a link loop, a link to nothing, nothing."""
    if error.errno == errno.ELOOP:
        return "is a symbolic link loop (following its links never reaches a file)"
    if error.errno == errno.ENOENT:
        try:
            target = os.readlink(path)
        except OSError:
            return "does not exist"
        return f"is a symbolic link to {target!r}, which does not exist"
    return f"cannot be read: {error.strerror or error}"


def refusal(path: str | os.PathLike) -> str | None:
    """Why ``path`` cannot be read as a regular file, without opening it (``is a FIFO, not a
    regular file``), or None when it is one."""
    text = os.fspath(path)
    try:
        mode = os.stat(text).st_mode
    except OSError as error:
        return _missing(os.fsdecode(text), error)
    except ValueError:  # a NUL in the name
        return "holds a NUL character, which no file name can"
    if stat.S_ISREG(mode):
        return None
    return f"is {kind_of(mode)}, not a regular file"


def read_regular(path: str | os.PathLike, limit: int, limit_name: str) -> bytes:
    """The bytes of the regular file ``path``, at most ``limit`` of them; a SceneError (path "")
    saying what the file is instead, or how big it is against ``limit`` (``limit_name`` names the
    constant in the message). Never blocks on a FIFO and never reads a device."""
    text = os.fspath(path)
    try:
        fd = os.open(text, _OPEN_FLAGS)
    except OSError as error:
        why = _missing(os.fsdecode(text), error)
        if why == "does not exist":  # plainly missing: the FileNotFoundError callers know, naming the file
            raise
        raise SceneError("", why) from None
    except ValueError:
        raise SceneError("", "holds a NUL character, which no file name can") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise SceneError("", f"is {kind_of(info.st_mode)}, not a regular file")
        if info.st_size > limit:
            raise SceneError("", _too_big(info.st_size, limit, limit_name))
        os.set_blocking(fd, True)
        with os.fdopen(fd, "rb", closefd=False) as file:
            data = file.read(limit + 1)  # the file may have grown since fstat
    finally:
        os.close(fd)
    if len(data) > limit:
        raise SceneError("", _too_big(len(data), limit, limit_name))
    return data


def _too_big(size: int, limit: int, limit_name: str) -> str:
    return f"is {format_bytes(size)}, more than the {format_bytes(limit)} {limit_name} allows"
