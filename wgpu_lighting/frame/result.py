"""What a backend gives back for a plan: one :class:`Frame`, whatever the API.

Every image is a numpy array, top row first (WebGPU's framebuffer origin; an OpenGL backend
flips its rows after the read), (H, W) leading. The G-buffer decodes the two rgba32float targets
every G-buffer pass writes (``gbuffer.wgsl`` and its GLSL twin): position and object index + 1,
normal and facing; and a triangle record, which each backend makes its own way (gl_PrimitiveID,
or the unindexed ``triangles`` pass).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .plan import FramePlan


@dataclass(frozen=True)
class Timing:
    """One frame's times in milliseconds: ``wall_ms`` from the call to the returned arrays (CPU
    work, GPU work and readback); ``gpu_ms`` the GPU's own time where the API has timer queries
    (None elsewhere); ``spans`` any further named spans a backend measures (the browser's
    ``page``: the draw and readback inside the page, transfer excluded)."""

    wall_ms: float
    gpu_ms: float | None = None
    spans: Mapping[str, float] = field(default_factory=dict)

    @property
    def page_ms(self) -> float | None:
        """The browser backends' span inside the page (None for the others)."""
        return self.spans.get("page")


@dataclass(frozen=True, eq=False)  # arrays: compare them field by field, not the records
class GBuffer:
    """Per pixel, what the per-pixel pass lit.

    ``position`` and ``normal`` are view space; ``normal`` is the interpolated normal
    re-normalised, before the two-sided flip (reference.shade flips it itself given ``facing``);
    ``facing`` is True on front faces (winding corrected for mirroring); ``covered`` where an
    object was drawn; ``object_index`` its index in scene.objects (-1 where not covered);
    ``triangle`` the index of the triangle each pixel shows in its object's mesh (-1 where not
    covered, or where the triangle record showed another object than the G-buffer pass: a depth
    tie the two passes broke apart), None for a G-buffer that cannot hold it (rgba16float)."""

    position: np.ndarray
    normal: np.ndarray
    facing: np.ndarray
    covered: np.ndarray
    object_index: np.ndarray
    triangle: np.ndarray | None = None

    @classmethod
    def from_targets(
        cls, position_object: np.ndarray, normal_facing: np.ndarray, triangle: np.ndarray | None = None
    ) -> GBuffer:
        """Decode the G-buffer pass's two (H, W, 4) float targets; ``triangle`` is already the
        (H, W) index (``shaders.variants.triangle_indices`` of the triangles pass, or
        :func:`triangles_from_primitive_id`)."""
        covered = position_object[..., 3] > 0.0
        object_index = np.where(covered, position_object[..., 3].astype(np.int64) - 1, -1)
        return cls(
            position=np.ascontiguousarray(position_object[..., :3]),
            normal=np.ascontiguousarray(normal_facing[..., :3]),
            facing=normal_facing[..., 3] > 0.0,
            covered=covered,
            object_index=object_index,
            triangle=triangle,
        )


def triangles_from_primitive_id(recorded: np.ndarray, covered: np.ndarray) -> np.ndarray:
    """The triangle index of each pixel from a G-buffer pass that writes gl_PrimitiveID + 1 into
    a third target's R channel (OpenGL's), -1 where not covered."""
    return np.where(covered, recorded[..., 0].astype(np.int64) - 1, -1)


@dataclass(frozen=True, eq=False)
class Frame:
    """A backend's answer to a :class:`~wgpu_lighting.frame.plan.FramePlan`: each output the
    plan asked for (None for the others) and the frame's timing."""

    plan: FramePlan
    timing: Timing
    image: np.ndarray | None = None
    """(H, W, 4) uint8 RGBA, linear (no sRGB), on scene.background."""
    float_image: np.ndarray | None = None
    """(H, W, 4) float32, unclamped (per-pixel colours may exceed 1; per-vertex colours are
    clamped at the vertex, as the spec says)."""
    gbuffer: GBuffer | None = None

    # --- showing and keeping it (wl.render returns a Frame) -------------------------------------

    def _repr_png_(self) -> bytes | None:
        """The image as PNG, which is how Jupyter shows a Frame (None: a frame without a colour
        image, shown as its repr)."""
        if self.image is None:
            return None
        import io

        from PIL import Image

        buffer = io.BytesIO()
        Image.fromarray(np.ascontiguousarray(self.image)).save(buffer, format="PNG")
        return buffer.getvalue()

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the image to ``path`` (PNG, or another format its extension names), atomically."""
        if self.image is None:
            raise ValueError("this frame has no colour image (its plan asked for none)")
        from .. import atomic

        atomic.write_image(path, self.image)

    def __repr__(self) -> str:
        drawn = [name for name in ("image", "float_image", "gbuffer") if getattr(self, name) is not None]
        width, height = self.plan.size
        return f"<Frame {width}x{height}: {', '.join(drawn) or 'nothing'}; {self.timing.wall_ms:.1f} ms>"
