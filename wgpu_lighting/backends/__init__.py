"""The backends: the same scene through different graphics APIs, each judged on its own pixels.

``wgpu`` (WebGPU through wgpu-py, lavapipe by default), ``wgpu-gl`` (wgpu-py on its OpenGL
adapter), ``moderngl`` (OpenGL 3.3 core, GLSL) and ``fixed-function`` (OpenGL's own glLight and
glMaterial lighting, no shader of ours; per vertex only), ``browser-webgpu`` and ``browser-webgl2``
(headless Chromium: our WGSL through Dawn and Tint, the GLSL twin as GLSL ES 3.00 through ANGLE;
backends/browser). Each name maps to one renderer class
with the same methods (``render``, ``render_float``, ``render_gbuffer``; the fixed function has
no G-buffer); this module is the one place that maps names to classes, and the renderers are
imported only when a name asks for them.
"""

from __future__ import annotations

from typing import Any

BACKENDS = ("wgpu", "moderngl", "wgpu-gl", "fixed-function", "browser-webgpu", "browser-webgl2")
"""Every backend name, in the order reports list them."""

_RENDERERS: dict[str, Any] = {}


WGPU_BACKENDS = ("wgpu", "wgpu-gl")
"""The backends that are the wgpu Renderer (with its light paths and GPU normals)."""


def make_renderer(name: str, *, adapter: str | None = None, gpu_normals: bool = False) -> Any:
    """A new renderer for a backend name; BackendUnavailable (with what to install) if it cannot
    start. ``adapter`` picks wgpu's adapter (``wgpu`` only: ``wgpu-gl`` is the ``gl`` one) and
    ``gpu_normals`` computes averaged vertex normals in a compute shader (the wgpu backends)."""
    if name not in BACKENDS:
        raise ValueError(f"unknown backend {name!r}; choose from {', '.join(BACKENDS)}")
    if name == "moderngl":
        from .gl import GLRenderer

        return GLRenderer()
    if name in ("browser-webgpu", "browser-webgl2"):
        from .browser.renderer import WebGL2Renderer, WebGPURenderer

        return WebGPURenderer() if name == "browser-webgpu" else WebGL2Renderer()
    if name == "fixed-function":
        from .fixed_function import FixedFunctionRenderer

        return FixedFunctionRenderer()
    from .wgpu.renderer import Renderer

    return Renderer("gl" if name == "wgpu-gl" else adapter, gpu_normals=gpu_normals)


def get_renderer(name: str):
    """A process-wide renderer per backend (start-up is the costly part); made on first use."""
    renderer = _RENDERERS.get(name)
    if renderer is None:
        renderer = _RENDERERS[name] = make_renderer(name)
    return renderer


def forget_renderer(name: str) -> None:
    """Drop the shared renderer of a backend (after it failed), so the next use makes a new one."""
    _RENDERERS.pop(name, None)
