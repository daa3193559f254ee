"""The frame: what every backend is asked to draw, and what it gives back.

A :class:`~wgpu_lighting.frame.plan.FramePlan` is made once per (scene, size, sample count,
outputs) by :func:`~wgpu_lighting.frame.plan.plan_frame`: the shader variants, the packed uniform
bytes, per object the vertex and index arrays with its cull decision and normal matrix, the draw
order and the clear colours. A backend consumes it and re-derives none of it; its answer is a
:class:`~wgpu_lighting.frame.result.Frame` (the images, the G-buffer, the timing spans).

This layer sits below the backends and above the shaders: it knows which variant a scene runs
and which bytes it reads, not which API draws them.
"""

from __future__ import annotations

from .plan import FLOAT_FORMATS, GBUFFER_FORMATS, OUTPUTS, SAMPLE_COUNTS, FramePlan, PlannedObject, plan_frame
from .result import Frame, GBuffer, Timing

__all__ = [
    "FLOAT_FORMATS",
    "GBUFFER_FORMATS",
    "OUTPUTS",
    "SAMPLE_COUNTS",
    "Frame",
    "FramePlan",
    "GBuffer",
    "PlannedObject",
    "Timing",
    "plan_frame",
]
