"""The WebGPU backend: wgpu-py on lavapipe by default (:class:`Renderer`), its many-light paths
(:mod:`.light_paths`), vertex normals in a compute shader (:mod:`.gpu_normals`), and the device
and read-back plumbing they share (:mod:`.device`, :mod:`.readback`)."""

from __future__ import annotations

from .renderer import GBuffer, Renderer, Timing

__all__ = ["GBuffer", "Renderer", "Timing"]
