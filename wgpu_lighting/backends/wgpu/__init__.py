"""The WebGPU backend: wgpu-py on lavapipe by default (:class:`Renderer`), its many-light paths
(:mod:`.light_paths`), vertex normals in a compute shader (:mod:`.gpu_normals`), and the device
and read-back plumbing they share (:mod:`.device`, :mod:`.readback`).

Two registry entries: ``wgpu`` is :class:`Renderer` (its adapter chosen by ``adapter`` or
WGPU_LIGHTING_ADAPTER, lavapipe by default) and ``wgpu-gl`` is :func:`wgpu_gl`, the same
renderer on wgpu's OpenGL adapter.
"""

from __future__ import annotations

from typing import Any

from ...frame.result import GBuffer, Timing
from .renderer import Renderer


def wgpu_gl(**options: Any) -> Renderer:
    """The ``wgpu-gl`` backend: the wgpu Renderer on wgpu's OpenGL adapter (EGL on llvmpipe)."""
    options.pop("adapter", None)
    return Renderer("gl", name="wgpu-gl", **options)


__all__ = ["GBuffer", "Renderer", "Timing", "wgpu_gl"]
