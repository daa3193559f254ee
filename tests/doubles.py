"""Test doubles that meet the backend contract: a backend wrapped to change its frames.

Tests plant known faults this way (an image made brighter, a G-buffer stripped of its triangles)
and prove that the judge catches them, without touching the shipped backends. Each double
delegates everything to the backend it wraps and changes only what its ``change`` says.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np


class WrappedBackend:
    """A backend (backends/contract.py's Protocol) that draws with ``inner`` and passes each
    frame through :meth:`change`; ``capabilities`` may be narrowed with ``without``."""

    def __init__(self, inner, *, name: str | None = None, description: str | None = None, **capability_changes):
        self.inner = inner
        self.name = name or inner.name
        self.description = description if description is not None else str(getattr(inner, "description", ""))
        self.capabilities = replace(inner.capabilities, **capability_changes)

    def refusal(self, scene, base_dir=None):
        return self.inner.refusal(scene, base_dir)

    def info(self):
        return replace(self.inner.info(), name=self.name)

    def render(self, plan):
        return self.change(self.inner.render(plan))

    def change(self, frame):
        return frame

    def close(self) -> None:
        pass  # the inner backend is shared: its owner closes it

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class Brightened(WrappedBackend):
    """Images 8/255 too bright, the G-buffer as it is: a cross-check of it against any honest
    backend must fail, and a difference taken to it shows."""

    def __init__(self, inner, **kwargs):
        kwargs.setdefault("description", "brightened " + str(getattr(inner, "description", "")))
        super().__init__(inner, **kwargs)

    def change(self, frame):
        if frame.image is None:
            return frame
        image = np.clip(frame.image.astype(np.int16) + np.array([8, 8, 8, 0]), 0, 255).astype(np.uint8)
        return replace(frame, image=image)


class WithoutTriangles(WrappedBackend):
    """A G-buffer without triangle indices (as an rgba16float one cannot hold them)."""

    def change(self, frame):
        if frame.gbuffer is None:
            return frame
        return replace(frame, gbuffer=replace(frame.gbuffer, triangle=None))
