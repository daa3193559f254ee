"""The browser as two more implementations: Chromium's WebGPU (Dawn, Tint) running our WGSL and
its WebGL2 (ANGLE) running the GLSL twin as GLSL ES 3.00, driven headless through Playwright.

:mod:`.session` launches the one Chromium; :mod:`.renderer` holds ``browser-webgpu`` and
``browser-webgl2``; ``js/`` is the JavaScript the page runs (``js/README.md``: its API, which
the live page reuses). Everything is imported lazily by :func:`wgpu_lighting.backends.make_renderer`.
"""

from __future__ import annotations

from .renderer import BrowserRenderer, WebGL2Renderer, WebGPURenderer, page_layout

__all__ = ["BrowserRenderer", "WebGL2Renderer", "WebGPURenderer", "page_layout"]
