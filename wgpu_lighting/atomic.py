"""Writing output files atomically: a reader sees the old file or the new one, never half of
one, and a failure or a kill leaves nothing behind.

Before anything is written the target is checked (:func:`check_target`): it must be new, or a
regular file, or a link to one. A folder, a device node, a FIFO or a socket is refused by name, so
``-o /dev/sda`` run as root cannot replace a device with a PNG.

On Linux the data goes to an unnamed file in the target's folder (``O_TMPFILE``: if the process
dies, the kernel frees it), is flushed to disk, takes the mode a plain ``open()`` would give (or
the mode of the file it replaces), and is then linked into place through /proc/self/fd. A new
target is linked in one step; an existing one is replaced by linking under a temporary name and
``os.replace`` (same folder, so atomic). Where unnamed files are not available, a named temporary
file is written instead. Temporaries are named ``.<target name>.<12 hex digits>.tmp`` and their
writer holds an ``flock`` on them, so a kill can leave one behind only in that rename step (or,
for a named temporary, during the write), and the next write to the same target removes the
ones whose writer is gone.

Errors name the target, never a temporary. :func:`replace_folder` does for a whole folder (the
gallery) what :func:`write_with` does for a file: it is built beside the old one and swapped in.
"""

from __future__ import annotations

import ctypes
import errno
import os
import re
import secrets
import shutil
import stat
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import BinaryIO, TypeVar

import numpy as np

from .errors import SceneError

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: no flock, but an open file cannot be removed there
    fcntl = None  # type: ignore[assignment]

T = TypeVar("T")

IMAGE_FORMATS = {".png": "PNG", ".jpg": "JPEG", ".jpeg": "JPEG", ".webp": "WEBP"}
"""The image formats :func:`write_image` writes, by file extension (case ignored); no extension is PNG."""

JPEG_QUALITY = 95

_UNNAMED_FILES = sys.platform.startswith("linux") and hasattr(os, "O_TMPFILE") and os.path.isdir("/proc/self/fd")
"""O_TMPFILE, and /proc/self/fd to link the file into place: Linux only."""

_SPECIAL_KINDS = (
    (stat.S_ISCHR, "character device"),
    (stat.S_ISBLK, "block device"),
    (stat.S_ISFIFO, "FIFO"),
    (stat.S_ISSOCK, "socket"),
)


# --- The target -------------------------------------------------------------------------------


def check_target(path: str | os.PathLike) -> Path:
    """``path`` as a Path if a file may be written there, else an OSError naming it: the name
    must be non-empty with no NUL, and an existing target a regular file or a link to one."""
    text = os.fsdecode(os.fspath(path))
    if not text:
        raise FileNotFoundError(errno.ENOENT, "'' is not a file name")
    if "\0" in text:
        raise OSError(errno.EINVAL, f"{text!r} holds a NUL character, which no file name can")
    try:
        mode = os.stat(text).st_mode
    except FileNotFoundError:
        return Path(text)  # new, or a dangling link, which is replaced like a file
    except OSError as error:
        if error.errno == errno.ELOOP:
            raise OSError(errno.ELOOP, "is a symbolic link loop", text) from None
        raise
    if stat.S_ISREG(mode):
        return Path(text)
    if stat.S_ISDIR(mode):
        raise IsADirectoryError(errno.EISDIR, "is a folder; give a file name", text)
    kind = next((name for is_kind, name in _SPECIAL_KINDS if is_kind(mode)), "special file")
    raise FileExistsError(errno.EEXIST, f"is a {kind}, not a regular file; refusing to replace it", text)


def check_output_file(path: str | os.PathLike) -> Path:
    """:func:`check_target` for a file the user names (``-o``, ``--json``): also its folder must
    exist and be a folder. The commands create the output folders they are given (``--out DIR``)
    but never a file's folder: a mistyped folder is reported, naming it, not made."""
    target = check_target(path)
    folder = os.path.dirname(os.path.abspath(target))
    try:
        mode = os.stat(folder).st_mode
    except OSError as error:
        why = "is a symbolic link loop" if error.errno == errno.ELOOP else "does not exist"
        raise FileNotFoundError(
            errno.ENOENT, f"its folder {folder!r} {why}; create the folder first", os.fspath(path)
        ) from None
    if not stat.S_ISDIR(mode):
        raise NotADirectoryError(errno.ENOTDIR, f"{folder!r} is not a folder", os.fspath(path))
    return target


def check_output_folder(folder: str | os.PathLike, option: str = "--out") -> Path:
    """An output folder the command creates or replaces: a non-empty name, not a file, not a
    symbolic link loop; an OSError naming it otherwise."""
    text = os.fsdecode(os.fspath(folder))
    if not text:
        raise FileNotFoundError(errno.ENOENT, f"'' is not a folder name ({option} names the folder to write)")
    if "\0" in text:
        raise OSError(errno.EINVAL, f"{text!r} holds a NUL character, which no file name can")
    try:
        mode = os.stat(text).st_mode
    except FileNotFoundError:
        if os.path.islink(text):  # made where the link points, a folder would appear wherever that is
            raise FileNotFoundError(
                errno.ENOENT, f"is a symbolic link to {os.readlink(text)!r}, which does not exist", text
            ) from None
        return Path(text)
    except OSError as error:
        if error.errno == errno.ELOOP:
            raise OSError(errno.ELOOP, "is a symbolic link loop", text) from None
        raise
    if not stat.S_ISDIR(mode):
        raise NotADirectoryError(errno.ENOTDIR, f"is not a folder ({option} names the folder to write)", text)
    return Path(text)


def _temporary_name(path: Path) -> Path:
    return path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")


def _is_temporary_of(path: Path, name: str) -> bool:
    return re.fullmatch(rf"\.{re.escape(path.name)}\.[0-9a-f]{{12}}\.tmp", name) is not None


def _lock(fd: int) -> None:
    """Mark a temporary as in use: :func:`_remove_abandoned` leaves a locked one alone."""
    if fcntl is not None:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:  # a filesystem without locks: there no cleaner can lock, so none removes anything
            pass


def _remove_abandoned(path: Path) -> None:
    """Remove the temporaries of ``path`` (files or folders) that no live writer holds."""
    try:
        names = os.listdir(path.parent)
    except OSError:
        return
    for name in names:
        if not _is_temporary_of(path, name):
            continue
        temp = path.with_name(name)
        try:  # never follow a link, never block on a FIFO someone named like a temporary
            fd = os.open(temp, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0))
        except OSError:
            continue
        try:
            mode = os.fstat(fd).st_mode
            if fcntl is not None:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            if stat.S_ISDIR(mode):
                shutil.rmtree(temp, ignore_errors=True)
            elif stat.S_ISREG(mode):
                temp.unlink(missing_ok=True)
        except OSError:
            pass  # locked: its writer is alive
        finally:
            os.close(fd)


def _naming(error: OSError, path: Path) -> OSError:
    """The same error about ``path``, whatever file (a temporary, the folder) the system call
    was given; an error without an errno (raised by a writer, not the system) is kept."""
    if error.errno is None or error.strerror is None:
        return error
    return OSError(error.errno, error.strerror, os.fspath(path))


# --- Files ------------------------------------------------------------------------------------


def _mode_for(path: Path) -> int:
    try:
        return os.stat(path).st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def _open_temporary(path: Path) -> tuple[int, Path | None]:
    """A locked file descriptor to write to and its temporary name (None: an unnamed file)."""
    if _UNNAMED_FILES:
        try:
            fd = os.open(path.parent, os.O_TMPFILE | os.O_WRONLY, 0o600)
        except OSError as error:
            if error.errno not in (errno.EOPNOTSUPP, errno.EISDIR, errno.EINVAL):
                raise
        else:  # this filesystem has unnamed files
            _lock(fd)
            return fd, None
    temp = _temporary_name(path)
    fd = os.open(temp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    _lock(fd)
    return fd, temp


def _put_in_place(fd: int, temp: Path | None, path: Path) -> None:
    """Give the written file the target's name: a new target in one link, else by renaming."""
    if temp is None:
        folder = os.open(path.parent, os.O_RDONLY | os.O_DIRECTORY)
        try:
            os.link(f"/proc/self/fd/{fd}", path.name, dst_dir_fd=folder, follow_symlinks=True)
            return
        except FileExistsError:
            temp = _temporary_name(path)
            os.link(f"/proc/self/fd/{fd}", temp.name, dst_dir_fd=folder, follow_symlinks=True)
        finally:
            os.close(folder)
    try:
        check_target(path)  # again: something may have taken the name since the first check
        os.replace(temp, path)
    except BaseException:
        temp.unlink(missing_ok=True)
        raise


def write_with(path: str | os.PathLike, write: Callable[[BinaryIO], object]) -> Path:
    """Call ``write(file)`` on a temporary file, then move it onto ``path`` (see the module)."""
    path = check_target(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        _remove_abandoned(path)
        fd, temp = _open_temporary(path)
        with os.fdopen(fd, "wb") as file:
            try:
                write(file)
                file.flush()
                os.fsync(fd)
                os.chmod(fd, _mode_for(path))
                _put_in_place(fd, temp, path)
            except BaseException:
                if temp is not None:
                    temp.unlink(missing_ok=True)
                raise
    except OSError as error:
        named = _naming(error, path)
        if named is error:
            raise
        raise named from error
    return path


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    return write_with(path, lambda file: file.write(data))


def write_text(path: str | os.PathLike, text: str) -> Path:
    return write_bytes(path, text.encode("utf-8"))


def _image_mode(pixels: np.ndarray, writer: str) -> str:
    if pixels.dtype != np.uint8:
        raise TypeError(f"{writer} needs uint8 pixels, got {pixels.dtype}")
    channels = 1 if pixels.ndim == 2 else (pixels.shape[2] if pixels.ndim == 3 else 0)
    mode = {1: "L", 3: "RGB", 4: "RGBA"}.get(channels)
    if mode is None or pixels.ndim == 3 and channels == 1:
        raise ValueError(f"{writer} needs an HxW, HxWx3 or HxWx4 image, got shape {pixels.shape}")
    return mode


def image_format(path: str | os.PathLike) -> str:
    """The Pillow format :func:`write_image` writes to ``path``, from its extension, or a
    SceneError naming the file when the extension is not one of IMAGE_FORMATS."""
    suffix = Path(os.fspath(path)).suffix
    if not suffix:
        return "PNG"
    if suffix.lower() not in IMAGE_FORMATS:
        known = ", ".join(IMAGE_FORMATS)
        raise SceneError("", f"{os.fspath(path)!r}: {suffix!r} is not an image format this writes; use {known}")
    return IMAGE_FORMATS[suffix.lower()]


def write_image(path: str | os.PathLike, pixels: np.ndarray) -> Path:
    """An HxWx4 (RGBA), HxWx3 (RGB) or HxW (grey) uint8 image, top row first, in the format
    its extension names: PNG, JPEG (which has no alpha: the alpha channel is dropped and the
    colours written as they are) or lossless WebP."""
    from PIL import Image

    pixels = np.ascontiguousarray(pixels)
    image_kind = image_format(path)
    mode = _image_mode(pixels, "write_image")

    def save(file: BinaryIO) -> None:
        image = Image.fromarray(pixels, mode)
        if image_kind == "JPEG":
            image.convert("L" if mode == "L" else "RGB").save(file, format="JPEG", quality=JPEG_QUALITY)
        elif image_kind == "WEBP":
            image.save(file, format="WEBP", lossless=True)
        else:
            image.save(file, format="PNG")

    return write_with(path, save)


def write_png(path: str | os.PathLike, pixels: np.ndarray) -> Path:
    """An HxWx4 (RGBA), HxWx3 (RGB) or HxW (grey) uint8 image as PNG, whatever the extension."""
    from PIL import Image

    pixels = np.ascontiguousarray(pixels)
    mode = _image_mode(pixels, "write_png")
    return write_with(path, lambda file: Image.fromarray(pixels, mode).save(file, format="PNG"))


def write_npy(path: str | os.PathLike, array: np.ndarray) -> Path:
    return write_with(path, lambda file: np.save(file, array))


# --- Folders ----------------------------------------------------------------------------------


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths in one step (Linux renameat2 with RENAME_EXCHANGE); False where the
    system cannot."""
    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except (AttributeError, OSError, TypeError):
        return False
    renameat2.argtypes = (ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint)
    at_fdcwd, rename_exchange = -100, 2
    if renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.ENOSYS, errno.EINVAL, errno.EOPNOTSUPP):
        return False
    raise OSError(code, os.strerror(code), os.fspath(b))


@contextmanager
def _locked_folder(folder: Path) -> Iterator[None]:
    fd = os.open(folder, os.O_RDONLY)
    try:
        _lock(fd)
        yield
    finally:
        os.close(fd)


def refuse_foreign_folder(folder: str | os.PathLike, owned: frozenset[str], owner: str, label: str = "") -> None:
    """Refuse a ``folder`` that :func:`replace_folder` would swap out while it holds files other
    than ``owned`` (``--out .``, say): a SceneError naming up to three of them, never an emptied
    folder. ``owner`` names what writes the folder ("a gallery"); ``label`` prefixes the path."""
    if not os.path.isdir(folder):
        return
    foreign = sorted(set(os.listdir(folder)) - owned)
    if foreign:
        shown = ", ".join(map(repr, foreign[:3])) + (f" and {len(foreign) - 3} more" if len(foreign) > 3 else "")
        raise SceneError(
            "",
            f"{label}{os.fspath(folder)!r} holds {shown}, which {owner} does not write; {owner} replaces its whole "
            f"folder, so give a new or empty folder or an earlier {owner.split(' ', 1)[1]}'s",
        )


def replace_folder(folder: str | os.PathLike, build: Callable[[Path], T]) -> T:
    """Call ``build(temporary)`` on a new folder beside ``folder``, then swap it in for
    ``folder`` whole and remove the old one, so that ``folder`` always holds one build's output.
    A failure leaves the old folder as it was and no temporary folder. Returns what ``build``
    returns."""
    shown = os.fsdecode(os.fspath(folder))
    check_output_folder(shown)
    # A link to a folder is followed: the target's contents are replaced and the link stays a link
    # (swapping the link itself for a folder would leave the target stale). realpath also gives "."
    # a name to put a temporary beside.
    folder = Path(os.path.realpath(shown))
    if folder == Path.cwd() or folder in Path.cwd().parents:  # swapped away, it would leave us in a deleted folder
        raise OSError(errno.EBUSY, "is the working folder or holds it; give another folder", shown)
    folder.parent.mkdir(parents=True, exist_ok=True)
    _remove_abandoned(folder)
    temp = _temporary_name(folder)
    temp.mkdir()
    if folder.is_dir():
        os.chmod(temp, stat.S_IMODE(os.stat(folder).st_mode))  # the mode a reader of the old folder relied on
    try:
        with _locked_folder(temp):
            result = build(temp)
            if not folder.exists():
                os.rename(temp, folder)
            elif not _exchange(temp, folder):
                aside = _temporary_name(folder)
                os.rename(folder, aside)
                os.rename(temp, folder)
                temp = aside
    finally:
        shutil.rmtree(temp, ignore_errors=True)  # the old folder after a swap, else the unfinished one
    return result
