"""What the app tests share: a renderer made wrong on purpose."""

from __future__ import annotations

import numpy as np
import pytest


class Brightened:
    """A renderer whose images are 8/255 too bright, its G-buffer as it is: a cross-check of it
    against any honest backend must fail, and a difference taken to it shows."""

    def __init__(self, inner):
        self.inner = inner
        self.description = "brightened " + str(getattr(inner, "description", ""))

    def render(self, scene, size, **kwargs):
        image = self.inner.render(scene, size, **kwargs).astype(np.int16)
        return np.clip(image + np.array([8, 8, 8, 0]), 0, 255).astype(np.uint8)

    def render_gbuffer(self, scene, size, **kwargs):
        return self.inner.render_gbuffer(scene, size, **kwargs)


@pytest.fixture
def brightened():
    """Brightened, the class: ``brightened(renderer)`` wraps one."""
    return Brightened
