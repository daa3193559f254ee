"""Writing output files atomically: a reader sees the old file or the new one, never half of
one, and a failure leaves nothing behind.

The data goes to a temporary file in the target's folder (same filesystem, so ``os.replace``
is atomic), is flushed to disk, takes the mode a plain ``open()`` would give (or the mode of the
file it replaces), and is renamed over the target.
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

import numpy as np


def _mode_for(path: Path) -> int:
    try:
        return os.stat(path).st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def write_with(path: str | os.PathLike, write: Callable[[BinaryIO], object]) -> Path:
    """Call ``write(file)`` on a temporary file, then move it onto ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temp = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")
    fd = os.open(temp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    try:
        with os.fdopen(fd, "wb") as file:
            write(file)
            file.flush()
            os.fsync(file.fileno())
        os.chmod(temp, _mode_for(path))
        os.replace(temp, path)
    except BaseException:
        temp.unlink(missing_ok=True)
        raise
    return path


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    return write_with(path, lambda file: file.write(data))


def write_text(path: str | os.PathLike, text: str) -> Path:
    return write_bytes(path, text.encode("utf-8"))


def write_png(path: str | os.PathLike, pixels: np.ndarray) -> Path:
    """An HxWx4 (RGBA), HxWx3 (RGB) or HxW (grey) uint8 image, top row first."""
    from PIL import Image

    pixels = np.ascontiguousarray(pixels)
    if pixels.dtype != np.uint8:
        raise TypeError(f"write_png needs uint8 pixels, got {pixels.dtype}")
    channels = 1 if pixels.ndim == 2 else (pixels.shape[2] if pixels.ndim == 3 else 0)
    mode = {1: "L", 3: "RGB", 4: "RGBA"}.get(channels)
    if mode is None or pixels.ndim == 3 and channels == 1:
        raise ValueError(f"write_png needs an HxW, HxWx3 or HxWx4 image, got shape {pixels.shape}")
    return write_with(path, lambda file: Image.fromarray(pixels, mode).save(file, format="PNG"))


def write_npy(path: str | os.PathLike, array: np.ndarray) -> Path:
    return write_with(path, lambda file: np.save(file, array))
