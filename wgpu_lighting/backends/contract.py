"""The contract every backend meets: :class:`Backend` (a Protocol) and :class:`Capabilities`.

A backend is anything that takes a :class:`~wgpu_lighting.frame.plan.FramePlan` and returns a
:class:`~wgpu_lighting.frame.result.Frame`, says what it can draw (:attr:`Backend.capabilities`,
:meth:`Backend.refusal`) and where it runs (:meth:`Backend.info`). The judge
(verify/crosscheck.py) asks these, never a backend's name: which outputs it has, on which
sub-pixel grid its rasterizer snaps vertices, which sample counts it draws.

:class:`PlanRenderer` is what our own backends share on top of the contract: the checks of a
plan against the capabilities before anything is drawn, the timing of the call, and the
convenience methods a Python user calls (``render(scene, size)`` for the image,
``render_float``, ``render_gbuffer``), each one plan and one :meth:`PlanRenderer.draw_plan`.
A third-party backend need not use it: the Protocol is the contract.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol, overload, runtime_checkable

import numpy as np

from ..errors import RenderError, SceneError
from ..frame.plan import FramePlan, plan_frame
from ..frame.result import Frame, GBuffer
from ..scene.model import Scene

ALL_MODELS = frozenset({"lambert", "phong", "blinn_phong", "toon"})
ALL_FREQUENCIES = frozenset({"per_vertex", "per_pixel"})
MESA_SUBPIXEL_BITS = 8
CACHED_TARGET_PIXELS = 1 << 20
"""Frames of at most this many pixels (1024x1024) keep their render targets for the next frame of
that size (animations, benchmarks and the gallery draw one size again and again). A larger
frame's targets are freed once each pass is read back: colour, float, G-buffer and their
readback buffers are about 150 bytes a pixel, 2.5 GB at 4096x4096, which a renderer kept for
another scene would hold, and compare holds three renderers. (Freed per pass, Mesa returns the
memory before the next pass; freed after the frame, llvmpipe kept it. Making them again costs a
2048x2048 frame on lavapipe up to about 30 ms of wall time, none of GPU time.) A caller holding several
renderers' frames at once (compare) frees the smaller ones itself with ``release_targets()``."""
"""lavapipe and llvmpipe snap vertices to 1/256 pixel (llvmpipe's FIXED_ORDER; lavapipe reports
subPixelPrecisionBits 8): the grid of every backend on Mesa's rasterizers."""


@dataclass(frozen=True)
class Capabilities:
    """What a backend can produce and draw, asked by the judge and the conformance suite.

    ``outputs``: of ``colour`` (rgba8unorm), ``float`` (an unclamped float image in one of
    ``float_formats``) and ``gbuffer`` (in one of ``gbuffer_formats``; ``triangles`` says whether
    an rgba32float one names each pixel's triangle, which the per-vertex reference needs).
    ``sample_counts`` are those of the colour and float images; ``multisampled_formats`` the
    target formats it can draw at more than one sample. ``subpixel_bits`` is the precision its
    rasterizer snaps vertices to (Mesa's 8, SwiftShader's 4): two backends on different grids
    may put a pixel centre on either side of an edge. ``models`` and ``frequencies`` are the
    lighting it draws (finer refusals: :meth:`Backend.refusal`). ``shader_language`` is the
    language whose modules ``overrides`` replaces (``wgsl`` or ``glsl``; None: no shader of ours,
    so the shader mutations do not apply). ``max_size`` is its largest image side.
    ``color_material``: whether it draws a colour material (``lighting.color_material``: the
    plan's vertex colours, ``PlannedObject.colours``, replacing material terms); a backend that
    does not say so refuses such a scene by name rather than drawing it without its colours."""

    outputs: frozenset[str]
    float_formats: tuple[str, ...] = ()
    gbuffer_formats: tuple[str, ...] = ()
    triangles: bool = False
    sample_counts: tuple[int, ...] = (1,)
    multisampled_formats: frozenset[str] = frozenset({"rgba8unorm"})
    subpixel_bits: int = MESA_SUBPIXEL_BITS
    models: frozenset[str] = ALL_MODELS
    frequencies: frozenset[str] = ALL_FREQUENCIES
    shader_language: str | None = None
    max_size: int = 8192
    color_material: bool = False

    @property
    def judged_gbuffer(self) -> bool:
        """Whether its own G-buffer can judge its lighting (rgba32float; rgba16float only tells
        which surface a pixel shows)."""
        return "gbuffer" in self.outputs and "rgba32float" in self.gbuffer_formats

    def to_dict(self) -> dict[str, Any]:
        return {
            "outputs": sorted(self.outputs),
            "float_formats": list(self.float_formats),
            "gbuffer_formats": list(self.gbuffer_formats),
            "triangles": self.triangles,
            "sample_counts": list(self.sample_counts),
            "multisampled_formats": sorted(self.multisampled_formats),
            "subpixel_bits": self.subpixel_bits,
            "models": sorted(self.models),
            "frequencies": sorted(self.frequencies),
            "shader_language": self.shader_language,
            "max_size": self.max_size,
            "color_material": self.color_material,
        }


@dataclass(frozen=True)
class BackendInfo:
    """Where a backend runs: its adapter (device and driver as the API names them) and the
    versions of what it runs on, for reports that say which machine gave which verdict."""

    name: str
    adapter: str
    driver: str = ""
    versions: Mapping[str, str] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "adapter": self.adapter, "driver": self.driver, "versions": dict(self.versions)}


@runtime_checkable
class Backend(Protocol):
    """One implementation of the pipeline. Made by its registry entry (``wgpu_lighting.backends``
    entry points); closed by :meth:`close` or a ``with`` block."""

    name: str
    capabilities: Capabilities

    def refusal(self, scene: Scene, base_dir: str | Path | None = None) -> SceneError | None:
        """Why it cannot draw ``scene`` (a SceneError naming the field), or None."""
        ...

    def info(self) -> BackendInfo: ...

    def render(self, plan: FramePlan, /) -> Frame:
        """Draw the plan: every output it asks for, or a LightingError (RenderError, SceneError)."""
        ...

    def close(self) -> None: ...

    def __enter__(self) -> Any: ...

    def __exit__(self, *exc: object) -> None: ...


def plan_problem(capabilities: Capabilities, plan: FramePlan) -> str | None:
    """Why a backend of these capabilities cannot draw the plan as asked, or None."""
    missing = [output for output in plan.outputs if output not in capabilities.outputs]
    if missing:
        return f"it cannot produce {', '.join(missing)} (it produces {', '.join(sorted(capabilities.outputs))})"
    if plan.samples not in capabilities.sample_counts:
        counts = " or ".join(map(str, capabilities.sample_counts))
        return f"msaa {plan.samples} is not supported; use {counts}"
    if plan.wants("float") and plan.float_format not in capabilities.float_formats:
        return f"format {plan.float_format!r} is not one of {capabilities.float_formats}"
    if plan.wants("gbuffer") and plan.gbuffer_format not in capabilities.gbuffer_formats:
        hint = "; use rgba16float" if "rgba16float" in capabilities.gbuffer_formats else ""
        return f"it cannot render a G-buffer into {plan.gbuffer_format}{hint}"
    if plan.samples > 1:
        for output, fmt in (("colour", "rgba8unorm"), ("float", plan.float_format)):
            if plan.wants(output) and fmt not in capabilities.multisampled_formats:
                return f"{fmt} cannot be multisampled here; use msaa=1" + (
                    " or rgba16float" if "rgba16float" in capabilities.multisampled_formats else ""
                )
    width, height = plan.size
    if width > capabilities.max_size or height > capabilities.max_size:
        return f"size {width}x{height} exceeds this adapter's largest image side ({capabilities.max_size})"
    return None


def lighting_refusal(capabilities: Capabilities, scene: Scene) -> SceneError | None:
    """The refusal the capabilities alone give: a lighting model or frequency it does not draw."""
    lighting = scene.lighting
    if lighting.frequency not in capabilities.frequencies:
        return SceneError("lighting.frequency", f"{lighting.frequency}: this backend does not light so")
    if lighting.model not in capabilities.models:
        return SceneError("lighting.model", f"{lighting.model}: this backend does not draw it")
    if lighting.color_material != "off" and not capabilities.color_material:
        return SceneError(
            "lighting.color_material",
            f'"{lighting.color_material}": this backend draws no colour material (its capabilities say so)',
        )
    return None


class PlanRenderer:
    """What our backends share over the contract (see the module doc). A subclass sets
    :attr:`name` and :attr:`capabilities`, implements :meth:`draw_plan` and, if it refuses more
    than its capabilities say, :meth:`refusal`; :meth:`render` checks a plan, times the call and
    keeps :attr:`last_timing`."""

    name: str = ""
    capabilities: Capabilities
    last_timing: Any = None
    averaged_normals: Any = None  # a backend computing averaged normals its own way sets it
    auto_cull: bool = True
    _checked: FramePlan | None = None

    # --- the contract --------------------------------------------------------------------------

    def refusal(self, scene: Scene, base_dir: str | Path | None = None) -> SceneError | None:
        return lighting_refusal(self.capabilities, scene)

    def info(self) -> Any:
        return BackendInfo(self.name, str(getattr(self, "description", "")))

    @overload
    def render(self, plan: FramePlan, /) -> Frame: ...

    @overload
    def render(
        self,
        scene: Scene,
        /,
        size: Sequence[int] = ...,
        *,
        msaa: int = ...,
        base_dir: str | Path | None = ...,
        all_features: bool = ...,
        approximation: str = ...,
    ) -> np.ndarray: ...

    def render(
        self,
        what: FramePlan | Scene,
        /,
        size: Sequence[int] = (256, 256),
        *,
        msaa: int = 1,
        base_dir: str | Path | None = None,
        all_features: bool = False,
        approximation: str = "exact",
    ) -> Frame | np.ndarray:
        """Given a FramePlan: draw it (the contract), a Frame. Given a Scene: its (H, W, 4)
        uint8 RGBA image, top row first, on scene.background (one plan with the colour output;
        ``all_features`` and ``approximation`` pick the benchmark's variants)."""
        if isinstance(what, FramePlan):
            return self.render_plan(what)
        plan = self.plan(
            what, size, samples=msaa, base_dir=base_dir, all_features=all_features, approximation=approximation
        )
        image = self.render_plan(plan).image
        assert image is not None, "a colour plan's frame has its image"
        return image

    def render_float(
        self,
        scene: Scene,
        size: Sequence[int] = (256, 256),
        *,
        format: str = "rgba32float",
        msaa: int = 1,
        base_dir: str | Path | None = None,
        all_features: bool = False,
        approximation: str = "exact",
    ) -> np.ndarray:
        """The scene as (H, W, 4) float32, unclamped (per-pixel colours may exceed 1; per-vertex
        colours are clamped at the vertex)."""
        plan = self.plan(
            scene,
            size,
            samples=msaa,
            outputs=("float",),
            float_format=format,
            base_dir=base_dir,
            all_features=all_features,
            approximation=approximation,
        )
        image = self.render_plan(plan).float_image
        assert image is not None, "a float plan's frame has its float image"
        return image

    def render_gbuffer(
        self,
        scene: Scene,
        size: Sequence[int] = (256, 256),
        *,
        base_dir: str | Path | None = None,
        format: str = "rgba32float",
    ) -> GBuffer:
        """View-space position and normal of every pixel the per-pixel pass shades (the same
        vertex stage and rasterization as the colour pass, one sample), with facing, object and,
        in rgba32float, the triangle index. ``format`` rgba16float serves where rgba32float
        cannot be rendered: enough to tell which surface a pixel shows, not to judge lighting."""
        plan = self.plan(scene, size, outputs=("gbuffer",), gbuffer_format=format, base_dir=base_dir)
        gbuffer = self.render_plan(plan).gbuffer
        assert gbuffer is not None, "a G-buffer plan's frame has its G-buffer"
        return gbuffer

    def plan(self, scene: Scene, size: Sequence[int] = (256, 256), **options: Any) -> FramePlan:
        """The plan of a frame of this backend (its averaged normals and culling), from the cache."""
        if not isinstance(scene, Scene):
            raise RenderError(f"{type(scene).__name__} is not a Scene")
        return plan_frame(scene, size, auto_cull=self.auto_cull, averaged_normals=self.averaged_normals, **options)

    def render_plan(self, plan: FramePlan) -> Frame:
        """Check the plan against the capabilities and the refusals, draw it, time it."""
        if not isinstance(plan, FramePlan):
            raise RenderError(f"{type(plan).__name__} is not a FramePlan")
        if plan is not self._checked:  # a plan drawn frame after frame is checked once
            problem = plan_problem(self.capabilities, plan)
            if problem is not None:
                raise RenderError(f"{self.name}: {problem}")
            refused = self.refusal(plan.scene, plan.base_dir)
            if refused is not None:
                raise refused
            self._checked = plan
        start = time.perf_counter()
        frame = self.draw_plan(plan)
        wall_ms = (time.perf_counter() - start) * 1e3
        frame = replace(frame, timing=replace(frame.timing, wall_ms=wall_ms))
        self.last_timing = frame.timing
        return frame

    def draw_plan(self, plan: FramePlan) -> Frame:
        """Draw every output of a checked plan (timing.wall_ms is set by render_plan)."""
        raise NotImplementedError

    # --- life cycle ------------------------------------------------------------------------------

    def close(self) -> None:
        """Free what the backend holds; closing twice is fine."""

    def __enter__(self) -> Any:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
