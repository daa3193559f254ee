"""Choosing a wgpu adapter and opening a device on it.

The default is Mesa's lavapipe (software Vulkan), the GPU every machine of this project has,
so images are reproducible. ``WGPU_LIGHTING_ADAPTER`` or the ``adapter`` argument choose
another: ``vulkan`` (the default), ``gl`` / ``opengl`` (wgpu's OpenGL backend on the same Mesa),
or any substring of an adapter's description (``llvmpipe``, ``NVIDIA``...).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import lru_cache

# Mesa's device-select layer prints "XDG_RUNTIME_DIR is invalid" on headless machines unless
# told to stay out of the way; it must be set before the first adapter request (SPEC.md s. 7).
os.environ.setdefault("NODEVICE_SELECT", "1")

import wgpu  # noqa: E402

from .errors import BackendUnavailable  # noqa: E402

ADAPTER_ENV = "WGPU_LIGHTING_ADAPTER"
OPTIONAL_FEATURES = ("timestamp-query", "shader-f16", "float32-filterable")
_BACKEND_ALIASES = {"vulkan": "Vulkan", "gl": "OpenGL", "opengl": "OpenGL", "metal": "Metal", "d3d12": "D3D12"}


@dataclass(frozen=True)
class Gpu:
    """An open device and what it is: the adapter's description and the optional features it has."""

    adapter: "wgpu.GPUAdapter"
    device: "wgpu.GPUDevice"
    description: str
    backend: str
    features: frozenset[str]

    @property
    def has_timestamps(self) -> bool:
        return "timestamp-query" in self.features


def describe(adapter: "wgpu.GPUAdapter") -> str:
    info = adapter.info
    return f"{info['device']} ({info['adapter_type']}) via {info['backend_type']}"


def choose_adapter(preference: str | None = None) -> "wgpu.GPUAdapter":
    """The adapter ``preference`` names (see the module docstring); Vulkan when it names none."""
    wanted = (preference or os.environ.get(ADAPTER_ENV) or "vulkan").strip()
    adapters = wgpu.gpu.enumerate_adapters_sync()
    backend = _BACKEND_ALIASES.get(wanted.lower())
    if backend is not None:
        matches = [a for a in adapters if a.info["backend_type"] == backend]
    else:
        matches = [a for a in adapters if wanted.lower() in describe(a).lower()]
    if matches:
        return matches[0]
    found = ", ".join(describe(a) for a in adapters) or "none"
    if backend == "Vulkan":
        hint = "install Mesa's lavapipe software Vulkan driver: apt-get install mesa-vulkan-drivers"
    elif backend == "OpenGL":
        hint = "install Mesa's EGL and GL drivers: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri"
    else:
        hint = f"set {ADAPTER_ENV} to vulkan, gl or a part of one of the adapters found"
    raise BackendUnavailable(f"no wgpu adapter matches {wanted!r} (found: {found}); {hint}")


@lru_cache(maxsize=None)
def open_gpu(preference: str | None = None) -> Gpu:
    """One device per adapter preference for the whole process: devices are costly to open
    (most of wgpu's start-up) and every Renderer on the same adapter can share one."""
    adapter = choose_adapter(preference)
    features = [f for f in OPTIONAL_FEATURES if f in adapter.features]
    device = adapter.request_device_sync(required_features=features, label="wgpu-lighting device")
    info = adapter.info
    return Gpu(adapter, device, describe(adapter), info["backend_type"], frozenset(features))
