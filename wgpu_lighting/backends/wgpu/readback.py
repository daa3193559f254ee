"""Texture readback geometry: WebGPU copies rows whose byte length is a multiple of 256.

Pure arithmetic and numpy, no GPU, so it can be tested alone: :func:`padded_row_bytes` gives
the row pitch of the copy, :func:`strip_rows` turns the mapped bytes back into an image, top
row first (WebGPU's framebuffer origin is the top left, docs/spec.md section 6).
"""

from __future__ import annotations

import numpy as np

COPY_BYTES_PER_ROW_ALIGNMENT = 256

TEXEL = {
    # format: (bytes a texel, numpy dtype of one channel)
    "rgba8unorm": (4, np.uint8),
    "rgba16float": (8, np.float16),
    "rgba32float": (16, np.float32),
}


def padded_row_bytes(width: int, texel_bytes: int) -> int:
    row = width * texel_bytes
    return (row + COPY_BYTES_PER_ROW_ALIGNMENT - 1) // COPY_BYTES_PER_ROW_ALIGNMENT * COPY_BYTES_PER_ROW_ALIGNMENT


def image_bytes(width: int, height: int, fmt: str) -> int:
    return padded_row_bytes(width, TEXEL[fmt][0]) * height


def strip_rows(data, width: int, height: int, fmt: str, offset: int = 0) -> np.ndarray:
    """(H, W, 4) image from padded rows at ``offset`` of ``data``; a new array (float16 becomes
    float32), independent of ``data``, which may be a mapped range about to be unmapped."""
    texel, channel = TEXEL[fmt]
    pitch = padded_row_bytes(width, texel)
    rows = np.frombuffer(data, dtype=np.uint8, count=pitch * height, offset=offset).reshape(height, pitch)
    pixels = rows[:, : width * texel]
    image = pixels.copy().view(channel).reshape(height, width, 4)  # copy: data may be unmapped next
    return image.astype(np.float32) if channel is np.float16 else image
