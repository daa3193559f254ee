"""The WebGPU renderer: it owns the device and every object of the forward draw.

:mod:`~wgpu_lighting.backends.wgpu.light_paths` (deferred, tiled, forward_list) and
:mod:`~wgpu_lighting.backends.wgpu.gpu_normals` add their passes on the same device.

What the light paths build on is the Renderer's public surface: :meth:`Renderer.draw` (one
frame through its targets, readback and timing, with hooks for more bind groups and for passes
after the render pass), :meth:`Renderer.create_pipeline_layout` and
:meth:`Renderer.set_bind_groups` (its frame and object groups 0 and 1, shared by every pipeline
on the device), :meth:`Renderer.set_render_pipeline_layout` (render pipelines that bind more
groups) and :meth:`Renderer.guarded` (wgpu failures as RenderError).

A :class:`Renderer` lasts: it opens (or shares) one device and keeps everything it creates -
shader modules (keyed by :class:`~wgpu_lighting.shaders.variants.ShaderKey`) and pipelines (keyed
by the ShaderKey, target format, sample count, cull mode - the plan's per object - and
the light layout, the per-kind light counts its light loops are compiled for: see
:meth:`Renderer.pipeline`), the uniform buffers,
the meshes' vertex and index buffers (keyed by the mesh source, so a scene rebuilt with the
same meshes re-uploads nothing), render targets and the readback buffer (keyed by size,
formats and sample count). A steady frame creates only its command encoder; uniforms are
re-written only when their bytes change.

It meets the backend contract (backends/contract.py): ``render(plan)`` draws a
:class:`~wgpu_lighting.frame.plan.FramePlan` (variants, uniform bytes, meshes and cull
decisions, all from the plan) into a :class:`~wgpu_lighting.frame.result.Frame`; the
convenience methods of :class:`~wgpu_lighting.backends.contract.PlanRenderer` (``render(scene,
size)``, ``render_float``, ``render_gbuffer``) make the plan. Images come back as numpy arrays,
top row first (WebGPU's framebuffer origin, docs/spec.md section 6). :meth:`Renderer.vertex_values`
runs the per-vertex lighting over a mesh's vertices in a compute pass and returns what the
vertex stage interpolates.

Device loss: wgpu-py 0.32 does not implement ``device.lost`` (NotImplementedError) and only
logs the loss from its callback, so a loss shows up as an exception from the next wgpu call
(submit, map, create). Every such call here is wrapped, and the exception comes back as a
:class:`~wgpu_lighting.errors.RenderError`; mapping never waits on a lost device because
wgpu-native fails the map instead. After a loss the Renderer is closed; make a new one.
"""

from __future__ import annotations

import contextlib
import functools
import threading
import time
from collections import OrderedDict
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Concatenate, ParamSpec, TypeVar

import numpy as np
import wgpu

from ...errors import LightingError, RenderError
from ...frame.plan import COLOUR_FORMAT, FLOAT_FORMATS, SAMPLE_COUNTS, FramePlan, PlannedObject
from ...frame.result import Frame, GBuffer, Timing
from ...geometry.mesh import Mesh
from ...scene.model import Scene
from ...shaders.variants import ShaderKey, all_keys, overridden_source, triangle_indices
from ...shading import layout
from ..contract import CACHED_TARGET_PIXELS, MESA_SUBPIXEL_BITS, BackendInfo, Capabilities, PlanRenderer
from . import readback
from .device import Gpu, open_gpu
from .gpu_normals import with_gpu_normals

GBUFFER_FORMAT = "rgba32float"
DEPTH_FORMAT = "depth32float"
MULTISAMPLED_FORMATS = frozenset({COLOUR_FORMAT, "rgba16float"})
"""rgba32float cannot be multisampled in WebGPU (it is not blendable without an extension)."""
LIGHT_PATH_PASSES = ("deferred", "tiled")
"""The compute passes over the G-buffer: LightPaths' pipelines, not the Renderer's."""
VERTEX_STRIDE = 24  # p_local (3 f32) + n_local (3 f32)
MESH_CACHE_SIZE = 64
TARGET_CACHE_SIZE = 8
_SHADER_STAGES = wgpu.ShaderStage.VERTEX | wgpu.ShaderStage.FRAGMENT | wgpu.ShaderStage.COMPUTE


@dataclass
class CacheStats:
    """What the renderer created, cumulatively: the tests read it to prove reuse."""

    shader_modules: int = 0
    pipelines: int = 0
    mesh_uploads: int = 0
    targets: int = 0
    uniform_writes: int = 0
    frames: int = 0


COLOUR_BUFFER = [
    {
        "array_stride": 12,
        "step_mode": wgpu.VertexStepMode.vertex,
        "attributes": [{"format": wgpu.VertexFormat.float32x3, "offset": 0, "shader_location": 2}],
    }
]
"""Vertex buffer 1 of a colour material's variants: the colour array (color_material.wgsl's
ColouredVertexInput.colour), RGB float32 a vertex (FramePlan's PlannedObject.colours)."""


@dataclass
class _GpuMesh:
    mesh: Mesh
    vertices: Any
    indices: Any
    index_count: int
    planned: PlannedObject  # the arrays it was made from (the unindexed copy is made from them)
    unindexed: Any = None  # the vertices three a triangle, in index order: the triangles pass's
    colours: Any = None  # the colour array of a colour material (made on first use)


@dataclass
class RenderTargets:
    """One frame's render targets and readback buffer, cached by size, formats and sample count
    (what :meth:`Renderer.draw` hands its ``then`` hook)."""

    size: tuple[int, int]
    formats: tuple[str, ...]
    msaa: int
    colour: list  # what the pass renders into (multisampled when msaa > 1)
    resolved: list  # what is copied out (= colour when msaa == 1)
    depth: Any
    views: list = field(default_factory=list)
    resolve_views: list = field(default_factory=list)
    depth_view: Any = None
    readback: Any = None  # one MAP_READ buffer: every target's padded rows, then the timestamps
    offsets: tuple[int, ...] = ()
    timestamp_offset: int = 0


_Args = ParamSpec("_Args")
_Result = TypeVar("_Result")


def serialised(method: Callable[Concatenate[Any, _Args], _Result]) -> Callable[Concatenate[Any, _Args], _Result]:
    """Run a method holding ``self.lock`` (a Renderer's, or a LightPaths' on its Renderer): a
    renderer's queue, mapped buffers and caches are shared state, and wgpu-native aborts the
    process when two threads map one buffer."""

    @functools.wraps(method)
    def locked(self: Any, *args: _Args.args, **kwargs: _Args.kwargs) -> _Result:
        with self.lock:
            return method(self, *args, **kwargs)

    return locked


_CLOSED_BY_CALLER = "close() was called"


class Renderer(PlanRenderer):
    """Draws frame plans with the WGSL variants of wgpu_lighting.shaders.variants on one wgpu device.

    ``adapter`` is a preference for :func:`~wgpu_lighting.backends.wgpu.device.open_gpu` (None:
    the WGPU_LIGHTING_ADAPTER variable, else lavapipe); ``gpu`` an already open Gpu to use
    instead (tests that break a device pass their own). ``gpu_normals`` computes averaged vertex
    normals in a compute shader (:mod:`~wgpu_lighting.backends.wgpu.gpu_normals`) instead of
    numpy, for meshes that come without normals and objects that ask for ``uniform``, ``area``
    or ``angle`` normals. ``name`` is its registry name (``wgpu``, or ``wgpu-gl`` on the OpenGL
    adapter); ``overrides`` maps a WGSL module name (a file stem, or ``<dispatch>``) to
    replacement text: tests plant a known bug with it, production code passes none.

    One Renderer may be shared by threads: its public drawing methods take :attr:`lock` (an
    RLock; hold it yourself around a sequence of calls that must not interleave), so they run
    one at a time. ``with Renderer() as r:`` closes it at the end (:meth:`close`)."""

    def __init__(
        self,
        adapter: str | None = None,
        *,
        gpu: Gpu | None = None,
        gpu_normals: bool = False,
        name: str = "wgpu",
        overrides: Mapping[str, str] | None = None,
    ):
        self.name = name
        self.overrides = dict(overrides or {})
        self.gpu = gpu if gpu is not None else open_gpu(adapter)
        self.gpu_normals = gpu_normals
        # One callable for the renderer's life: resolve_mesh caches built-in meshes by it, and
        # the plan cache keys on it.
        self._gpu_averaged_normals = functools.partial(with_gpu_normals, gpu=self.gpu)
        self.device = self.gpu.device
        self.max_texture_dimension = int(self.device.limits["max-texture-dimension-2d"])
        self.stats = CacheStats()
        self.last_timing: Timing | None = None
        self._closed: str | None = None
        self._modules: dict[ShaderKey, Any] = {}
        self._pipelines: dict[tuple, Any] = {}
        self._meshes: OrderedDict[tuple, _GpuMesh] = OrderedDict()
        self._targets: OrderedDict[tuple, RenderTargets] = OrderedDict()
        self._uploaded: dict[str, bytes] = {}
        self._last_upload: FramePlan | None = None
        # Pipeline layouts of render passes that bind more groups than frame and object, by
        # ShaderKey.lights (set_render_pipeline_layout; LightPaths sets "list"'s).
        self._render_layouts: dict[str, Any] = {}
        self.lock = threading.RLock()
        self._renderable: dict[str, bool] = {}
        self.guarded(self._create_fixed_objects)
        self.capabilities = self.guarded(self._capabilities)

    def _capabilities(self) -> Capabilities:
        floats = tuple(f for f in FLOAT_FORMATS if self.can_render(f))
        return Capabilities(
            outputs=frozenset({"colour", "float", *(("gbuffer",) if floats else ())}),
            float_formats=floats,
            gbuffer_formats=floats,
            triangles="rgba32float" in floats,  # the triangles pass needs its 24 bits
            sample_counts=SAMPLE_COUNTS,
            multisampled_formats=MULTISAMPLED_FORMATS,
            subpixel_bits=MESA_SUBPIXEL_BITS,  # lavapipe reports subPixelPrecisionBits 8; llvmpipe snaps alike
            shader_language="wgsl",
            max_size=self.max_texture_dimension,
            color_material=True,  # glColorMaterial: the plan's colours (PlannedObject.colours)
        )

    @property
    def averaged_normals(self):
        """How plans of this renderer average vertex normals: in a compute shader with
        ``gpu_normals``, else None (numpy, in resolve_mesh)."""
        return self._gpu_averaged_normals if self.gpu_normals else None

    @property
    def cull_hidden_faces(self) -> bool:
        """cull = "auto" culls faces only where it cannot change the image (the plan decides);
        False makes "auto" draw every face, as OpenGL does by default (the benchmark's "before")."""
        return self.auto_cull

    @cull_hidden_faces.setter
    def cull_hidden_faces(self, value: bool) -> None:
        self.auto_cull = bool(value)

    def info(self) -> BackendInfo:
        """The adapter (device, type, API) and its driver as wgpu names them, and wgpu's versions."""
        from wgpu.backends import wgpu_native

        return BackendInfo(
            self.name,
            adapter=self.description,
            driver=str(self.gpu.adapter.info.get("description", "")),
            versions={"wgpu": wgpu.__version__, "wgpu-native": str(wgpu_native.__version__)},
        )

    # --- set-up -------------------------------------------------------------------------------

    def _create_fixed_objects(self) -> None:
        d = self.device

        # The bind group layouts, as layout.BINDINGS declares them (bindings.wgsl is generated
        # from the same table): explicit, because "auto" would drop the bindings a variant does not read.
        def entries(group: int) -> list[dict[str, Any]]:
            return [
                {
                    "binding": b.binding,
                    "visibility": _SHADER_STAGES,
                    "buffer": {
                        "type": wgpu.BufferBindingType.uniform,
                        "has_dynamic_offset": b.dynamic_offset,
                        "min_binding_size": b.struct.size,
                    },
                }
                for b in layout.BINDINGS
                if b.group == group
            ]

        self._frame_layout = d.create_bind_group_layout(label="frame bindings", entries=entries(0))
        self._object_layout = d.create_bind_group_layout(label="object bindings", entries=entries(layout.OBJECT_GROUP))
        self._vertex_check_layout = d.create_bind_group_layout(
            label="vertex check bindings",
            entries=[
                {
                    "binding": 0,
                    "visibility": wgpu.ShaderStage.COMPUTE,
                    "buffer": {"type": wgpu.BufferBindingType.read_only_storage},
                },
                {
                    "binding": 1,
                    "visibility": wgpu.ShaderStage.COMPUTE,
                    "buffer": {"type": wgpu.BufferBindingType.storage},
                },
            ],
        )
        self._render_layout = self.create_pipeline_layout("render pipeline layout")
        self._compute_layout = self.create_pipeline_layout("vertex check pipeline layout", [self._vertex_check_layout])
        usage = wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST
        self._uniforms = {
            "frame": d.create_buffer(label="Frame uniform", size=layout.FRAME.size, usage=usage),
            "lights": d.create_buffer(label="Lights uniform", size=layout.LIGHTS.size, usage=usage),
            "toon": d.create_buffer(label="Toon uniform", size=layout.TOON.size, usage=usage),
        }
        self._frame_group = d.create_bind_group(
            label="frame bind group",
            layout=self._frame_layout,
            entries=[
                {
                    "binding": b.binding,
                    "resource": {"buffer": self._uniforms[b.name], "offset": 0, "size": self._uniforms[b.name].size},
                }
                for b in layout.BINDINGS
                if b.group == 0
            ],
        )
        self._object_capacity = 0
        self._ensure_object_capacity(4)
        self._timestamps = None
        if self.gpu.has_timestamps:
            self._timestamps = d.create_query_set(label="pass timestamps", type=wgpu.QueryType.timestamp, count=2)
            self._timestamp_resolve = d.create_buffer(
                label="timestamp resolve", size=16, usage=wgpu.BufferUsage.QUERY_RESOLVE | wgpu.BufferUsage.COPY_SRC
            )

    def _ensure_object_capacity(self, count: int) -> None:
        if count <= self._object_capacity:
            return
        capacity = max(count, 2 * self._object_capacity)
        self._objects_buffer = self.device.create_buffer(
            label="Object uniforms",
            size=capacity * layout.OBJECT_STRIDE,
            usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST,
        )
        self._object_group = self.device.create_bind_group(
            label="object bind group",
            layout=self._object_layout,
            entries=[
                {"binding": 0, "resource": {"buffer": self._objects_buffer, "offset": 0, "size": layout.OBJECT.size}}
            ],
        )
        self._object_capacity = capacity
        self._uploaded.pop("objects", None)

    # --- what passes on this device build on ---------------------------------------------------

    def create_pipeline_layout(self, label: str, more_groups: Sequence[Any] = ()):
        """A pipeline layout whose groups 0 and 1 are this renderer's frame and object groups
        (the uniforms every variant reads), then ``more_groups`` (bind group layouts) from 2 on."""
        return self.device.create_pipeline_layout(
            label=label, bind_group_layouts=[self._frame_layout, self._object_layout, *more_groups]
        )

    def set_render_pipeline_layout(self, lights: str, pipeline_layout) -> None:
        """Render pipelines of the variants whose ``ShaderKey.lights`` is ``lights`` use
        ``pipeline_layout`` (from :meth:`create_pipeline_layout`) instead of groups 0 and 1 alone;
        :meth:`draw`'s ``groups`` then binds the extra groups."""
        self._render_layouts[lights] = pipeline_layout

    def set_bind_groups(self, pass_encoder, object_index: int = 0) -> None:
        """Bind group 0 (the frame's uniforms) and group 1 at scene.objects[object_index]'s
        Object, on a render or compute pass encoder; the uniforms are those of the last scene drawn."""
        pass_encoder.set_bind_group(0, self._frame_group)
        pass_encoder.set_bind_group(1, self._object_group, [object_index * layout.OBJECT_STRIDE])

    def guarded(self, action, *args, **kwargs):
        """Run a wgpu action; turn any wgpu failure (validation, out of memory, a lost device)
        into a RenderError, and refuse to go on after one."""
        if self._closed:
            if self._closed == _CLOSED_BY_CALLER:
                raise RenderError("this Renderer is closed")
            raise RenderError(f"this Renderer failed earlier and is closed ({self._closed}); make a new one")
        try:
            return action(*args, **kwargs)
        except LightingError:  # ours on purpose (a SceneError from a mesh): the device is fine
            raise
        except Exception as error:  # wgpu raises GPUError subclasses, RuntimeError or ValueError
            # the package "wgpu" itself: "wgpu_lighting" also starts with "wgpu"
            if isinstance(error, (wgpu.GPUError, RuntimeError)) or type(error).__module__.split(".")[0] == "wgpu":
                self._closed = f"{type(error).__name__}: {error}"
                raise RenderError(f"wgpu failed: {type(error).__name__}: {error}") from error
            raise

    def can_render(self, fmt: str) -> bool:
        """Whether this device renders into ``fmt`` (core WebGPU renders rgba32float; wgpu's
        OpenGL adapter does not, a downlevel limit), asked once per format with a 1x1 texture so
        that the answer is a bool, not a failed pipeline that closes the renderer."""
        known = self._renderable.get(fmt)
        if known is None:
            try:
                probe = self.device.create_texture(
                    label=f"can it render {fmt}?", size=(1, 1, 1), format=fmt, usage=wgpu.TextureUsage.RENDER_ATTACHMENT
                )
                probe.destroy()
                known = True
            except wgpu.GPUValidationError:
                known = False
            self._renderable[fmt] = known
        return known

    # --- life cycle ---------------------------------------------------------------------------

    @serialised
    def close(self) -> None:
        """Free what this renderer made (buffers, textures, pipelines), not the device, which
        open_gpu shares between renderers; later calls raise RenderError. Closing twice is fine."""
        if self._closed == _CLOSED_BY_CALLER:
            return
        self._closed = _CLOSED_BY_CALLER
        buffers = [*getattr(self, "_uniforms", {}).values(), getattr(self, "_objects_buffer", None)]
        for gpu_mesh in self._meshes.values():
            buffers += [gpu_mesh.vertices, gpu_mesh.indices]
        for targets in self._targets.values():
            buffers += [*targets.colour, *targets.resolved, targets.depth, targets.readback]
        for resource in {id(r): r for r in buffers if r is not None}.values():
            with contextlib.suppress(Exception):  # a lost device may refuse; the objects go anyway
                resource.destroy()
        self._meshes.clear()
        self._targets.clear()
        self._pipelines.clear()
        self._modules.clear()

    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- caches ---------------------------------------------------------------------------

    def shader_module(self, key: ShaderKey):
        module = self._modules.get(key)
        if module is None:
            code = overridden_source(key, self.overrides) if self.overrides else key.source()
            module = self.device.create_shader_module(label=key.label, code=code)
            self._modules[key] = module
            self.stats.shader_modules += 1
        return module

    def pipeline(
        self,
        key: ShaderKey,
        formats: tuple[str, ...] = (COLOUR_FORMAT,),
        msaa: int = 1,
        cull: str = "none",
        light_ends: tuple[int, int, int] | None = None,
    ):
        """The pipeline of a variant for these targets, cull mode and light layout, compiled once.
        ``light_ends`` (``layout.light_ends(scene)``) sets a specialised variant's light-loop
        bounds (``ShaderKey.pipeline_constants``; None: one light of each kind it holds): a new
        light layout builds a pipeline of the same shader module."""
        constants = key.pipeline_constants(light_ends)
        cache_key = (key, formats, msaa, cull, tuple(constants.values()))
        pipeline = self._pipelines.get(cache_key)
        if pipeline is not None:
            return pipeline
        module = self.shader_module(key)
        ends = f" lights {'/'.join(map(str, constants.values()))}" if constants else ""
        if key.pass_name == "vertices":
            pipeline = self.device.create_compute_pipeline(
                label=key.label + ends,
                layout=self._compute_layout,
                compute={"module": module, "entry_point": key.entry_points[0], "constants": constants},
            )
        else:
            vs, fs = key.entry_points
            pipeline = self.device.create_render_pipeline(
                label=f"{key.label} {'+'.join(formats)} x{msaa} cull {cull}{ends}",
                layout=self._render_layouts.get(key.lights, self._render_layout),
                vertex={
                    "module": module,
                    "entry_point": vs,
                    "constants": constants,
                    "buffers": [
                        {
                            "array_stride": VERTEX_STRIDE,
                            "step_mode": wgpu.VertexStepMode.vertex,
                            "attributes": [
                                {"format": wgpu.VertexFormat.float32x3, "offset": 0, "shader_location": 0},
                                {"format": wgpu.VertexFormat.float32x3, "offset": 12, "shader_location": 1},
                            ],
                        }
                    ]
                    + (COLOUR_BUFFER if key.coloured else []),
                },
                # cull "none" is OpenGL's default; the plan gives each object its SceneObject.cull
                primitive={
                    "topology": wgpu.PrimitiveTopology.triangle_list,
                    "front_face": wgpu.FrontFace.ccw,
                    "cull_mode": cull,
                },
                depth_stencil={
                    "format": DEPTH_FORMAT,
                    "depth_write_enabled": True,
                    "depth_compare": wgpu.CompareFunction.less,
                },
                multisample={"count": msaa},
                fragment={
                    "module": module,
                    "entry_point": fs,
                    "constants": constants,
                    "targets": [{"format": f} for f in formats],
                },
            )
        self._pipelines[cache_key] = pipeline
        self.stats.pipelines += 1
        return pipeline

    def _gpu_mesh(self, planned: PlannedObject) -> _GpuMesh:
        """The vertex and index buffers of a planned object's mesh, uploaded once per mesh."""
        cache_key = planned.mesh_key
        entry = self._meshes.get(cache_key)
        if entry is not None and entry.mesh is planned.mesh:
            self._meshes.move_to_end(cache_key)
            return entry
        for other in self._meshes.values():  # the same resolved Mesh under another source
            if other.mesh is planned.mesh:
                self._meshes[cache_key] = other
                return other
        mesh = planned.mesh
        usage = wgpu.BufferUsage.VERTEX | wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_DST
        vertices = self.device.create_buffer_with_data(
            label=f"{mesh.name} vertices", data=planned.vertices, usage=usage
        )
        index_buffer = self.device.create_buffer_with_data(
            label=f"{mesh.name} indices", data=planned.indices, usage=wgpu.BufferUsage.INDEX | wgpu.BufferUsage.COPY_DST
        )
        entry = _GpuMesh(mesh, vertices, index_buffer, planned.index_count, planned)
        self._meshes[cache_key] = entry
        self.stats.mesh_uploads += 1
        while len(self._meshes) > MESH_CACHE_SIZE:
            self._meshes.popitem(last=False)
        return entry

    def _colours(self, gpu_mesh: _GpuMesh) -> Any:
        """The mesh's colour array (vertex buffer 1 of a colour material's variant), made on first use."""
        if gpu_mesh.colours is None:
            gpu_mesh.colours = self.device.create_buffer_with_data(
                label=f"{gpu_mesh.mesh.name} colours", data=gpu_mesh.planned.colours, usage=wgpu.BufferUsage.VERTEX
            )
        return gpu_mesh.colours

    def _unindexed(self, gpu_mesh: _GpuMesh) -> Any:
        """The mesh's vertex buffer expanded to three vertices a triangle (made on first use)."""
        if gpu_mesh.unindexed is None:
            gpu_mesh.unindexed = self.device.create_buffer_with_data(
                label=f"{gpu_mesh.mesh.name} vertices, unindexed",
                data=gpu_mesh.planned.unindexed_vertices,
                usage=wgpu.BufferUsage.VERTEX,
            )
        return gpu_mesh.unindexed

    def _targets_for(self, size: tuple[int, int], formats: tuple[str, ...], msaa: int) -> RenderTargets:
        cache_key = (size, formats, msaa)
        targets = self._targets.get(cache_key)
        if targets is not None:
            self._targets.move_to_end(cache_key)
            return targets
        d = self.device
        width, height = size
        extent = (width, height, 1)
        # TEXTURE_BINDING: the deferred and tiled paths (light_paths.py) read the G-buffer in compute
        copy_src = wgpu.TextureUsage.RENDER_ATTACHMENT | wgpu.TextureUsage.COPY_SRC | wgpu.TextureUsage.TEXTURE_BINDING
        resolved = [
            d.create_texture(label=f"{f} target {width}x{height}", size=extent, format=f, usage=copy_src)
            for f in formats
        ]
        if msaa > 1:
            colour = [
                d.create_texture(
                    label=f"{f} x{msaa} target {width}x{height}",
                    size=extent,
                    format=f,
                    usage=wgpu.TextureUsage.RENDER_ATTACHMENT,
                    sample_count=msaa,
                )
                for f in formats
            ]
        else:
            colour = resolved
        depth = d.create_texture(
            label=f"depth x{msaa} {width}x{height}",
            size=extent,
            format=DEPTH_FORMAT,
            usage=wgpu.TextureUsage.RENDER_ATTACHMENT,
            sample_count=msaa,
        )
        offsets, total = [], 0
        for f in formats:
            offsets.append(total)
            total += readback.image_bytes(width, height, f)
        timestamp_offset = total
        total += 16
        buffer = d.create_buffer(
            label=f"readback {width}x{height} {'+'.join(formats)}",
            size=total,
            usage=wgpu.BufferUsage.MAP_READ | wgpu.BufferUsage.COPY_DST,
        )
        targets = RenderTargets(
            size,
            formats,
            msaa,
            colour,
            resolved,
            depth,
            views=[t.create_view() for t in colour],
            resolve_views=[t.create_view() for t in resolved] if msaa > 1 else [],
            depth_view=depth.create_view(),
            readback=buffer,
            offsets=tuple(offsets),
            timestamp_offset=timestamp_offset,
        )
        self._targets[cache_key] = targets
        self.stats.targets += 1
        while len(self._targets) > TARGET_CACHE_SIZE:
            self._targets.popitem(last=False)
        return targets

    # --- uniforms -------------------------------------------------------------------------

    def _write(self, name: str, buffer, data: bytes) -> None:
        if self._uploaded.get(name) != data:
            self.device.queue.write_buffer(buffer, 0, data)
            self._uploaded[name] = data
            self.stats.uniform_writes += 1

    def _upload(self, plan: FramePlan) -> None:
        """The plan's uniform bytes into the uniform buffers; a plan drawn again writes nothing,
        and a buffer whose bytes did not change is not written (a steady frame writes none)."""
        if self._last_upload is plan:
            return
        self._ensure_object_capacity(len(plan.objects))
        self._write("frame", self._uniforms["frame"], plan.frame_bytes("zero_to_one"))
        self._write("lights", self._uniforms["lights"], plan.lights)
        self._write("toon", self._uniforms["toon"], plan.toon)
        self._write("objects", self._objects_buffer, plan.objects_bytes)
        self._last_upload = plan

    # --- drawing ----------------------------------------------------------------------------

    @serialised
    def draw(
        self,
        plan: FramePlan,
        key: ShaderKey,
        formats: tuple[str, ...],
        msaa: int,
        clear: Sequence[tuple[float, float, float, float]],
        then=None,
        groups: Sequence[tuple[int, Any]] = (),
    ) -> list[np.ndarray]:
        """One render pass of a plan's frame: ``key``'s variant over the plan's objects (their
        meshes, cull modes and uniforms) into one target per format (cleared to ``clear``, one
        colour each), read back as arrays, top row first; ``last_timing`` and ``stats`` count it.
        :meth:`draw_plan` is this once per pass the plan's outputs need; the light paths
        (light_paths.py) pass their own variants and the hooks.

        ``groups`` are more ``(index, bind group)`` pairs for the render pass (the forward_list
        variant's count and light list), bound beside groups 0 and 1; the variant's pipeline
        layout must hold them (:meth:`set_render_pipeline_layout`).

        ``then(encoder, targets, end_timestamp)`` (the deferred and tiled paths) encodes passes
        after the render pass, writes the end timestamp with ``end_timestamp`` (a
        ``timestamp_writes`` dict, or None) and returns what to read back instead of the
        targets: ``[(texture, format, offset in targets.readback)]``; ``targets`` is the frame's
        :class:`RenderTargets`."""
        start = time.perf_counter()
        if msaa > 1 and "rgba32float" in formats:
            raise RenderError("rgba32float cannot be multisampled in WebGPU; use rgba16float or msaa=1")
        width, height = plan.size
        if max(width, height) > self.max_texture_dimension:
            raise RenderError(
                f"size {width}x{height} exceeds this adapter's max-texture-dimension-2d ({self.max_texture_dimension})"
            )
        for fmt in formats:
            if not self.guarded(self.can_render, fmt):
                hint = "; use rgba16float" if fmt == "rgba32float" else ""
                raise RenderError(f"this adapter ({self.description}) cannot render into {fmt}{hint}")
        images = self.guarded(self._draw_checked, plan, key, formats, msaa, clear, then, groups)
        self.stats.frames += 1
        self.last_timing = Timing((time.perf_counter() - start) * 1e3, self._gpu_ms)
        return images

    def _draw_checked(self, plan: FramePlan, key, formats, msaa, clear, then=None, groups=()) -> list[np.ndarray]:
        meshes = [self._gpu_mesh(planned) for planned in plan.objects]
        modes = [planned.cull for planned in plan.objects]
        ends = plan.light_ends if key.takes_light_layout else None
        pipelines = {mode: self.pipeline(key, formats, msaa, mode, ends) for mode in set(modes)}
        size = plan.size
        targets = self._targets_for(size, formats, msaa)
        self._upload(plan)
        encoder = self.device.create_command_encoder(label="frame")
        attachments = []
        for i, view in enumerate(targets.views):
            r, g, b, a = clear[i]
            attachment = {
                "view": view,
                "clear_value": (r, g, b, a),
                "load_op": wgpu.LoadOp.clear,
                "store_op": wgpu.StoreOp.store,
            }
            if msaa > 1:
                attachment["resolve_target"] = targets.resolve_views[i]
                attachment["store_op"] = wgpu.StoreOp.discard
            attachments.append(attachment)
        pass_args: dict[str, Any] = {}
        if self._timestamps is not None:
            pass_args["timestamp_writes"] = {"query_set": self._timestamps, "beginning_of_pass_write_index": 0}
            if then is None:
                pass_args["timestamp_writes"]["end_of_pass_write_index"] = 1
        render_pass = encoder.begin_render_pass(
            label="lighting pass",
            color_attachments=attachments,
            depth_stencil_attachment={
                "view": targets.depth_view,
                "depth_clear_value": 1.0,
                "depth_load_op": wgpu.LoadOp.clear,
                "depth_store_op": wgpu.StoreOp.discard,
            },
            **pass_args,
        )
        render_pass.set_bind_group(0, self._frame_group)
        for index, group in groups:
            render_pass.set_bind_group(index, group)
        bound = None
        for i in plan.draw_order:
            gpu_mesh, mode = meshes[i], modes[i]
            if mode != bound:
                render_pass.set_pipeline(pipelines[mode])
                bound = mode
            render_pass.set_bind_group(1, self._object_group, [i * layout.OBJECT_STRIDE])
            if key.pass_name == "triangles":  # the vertex index names the triangle
                render_pass.set_vertex_buffer(0, self._unindexed(gpu_mesh))
                render_pass.draw(gpu_mesh.index_count)
            else:
                render_pass.set_vertex_buffer(0, gpu_mesh.vertices)
                if key.coloured:
                    render_pass.set_vertex_buffer(1, self._colours(gpu_mesh))
                render_pass.set_index_buffer(gpu_mesh.indices, wgpu.IndexFormat.uint32)
                render_pass.draw_indexed(gpu_mesh.index_count)
        render_pass.end()
        width, height = size
        copies = list(zip(targets.resolved, formats, targets.offsets, strict=True))
        if then is not None:
            end = {"query_set": self._timestamps, "end_of_pass_write_index": 1} if self._timestamps else None
            copies = then(encoder, targets, end)
        for texture, fmt, offset in copies:
            pitch = readback.padded_row_bytes(width, readback.TEXEL[fmt][0])
            encoder.copy_texture_to_buffer(
                {"texture": texture, "mip_level": 0, "origin": (0, 0, 0)},
                {"buffer": targets.readback, "offset": offset, "bytes_per_row": pitch, "rows_per_image": height},
                (width, height, 1),
            )
        if self._timestamps is not None:
            encoder.resolve_query_set(self._timestamps, 0, 2, self._timestamp_resolve, 0)
            encoder.copy_buffer_to_buffer(self._timestamp_resolve, 0, targets.readback, targets.timestamp_offset, 16)
        self.device.queue.submit([encoder.finish()])
        # Mapping waits for the GPU (on_submitted_work_done_sync is broken in 0.32, docs/spec.md section 7).
        targets.readback.map_sync(wgpu.MapMode.READ)
        try:
            data = targets.readback.read_mapped(copy=False)
            images = [readback.strip_rows(data, width, height, fmt, offset) for _, fmt, offset in copies]
            self._gpu_ms = None
            if self._timestamps is not None:
                begin, end = np.frombuffer(data, dtype=np.uint64, count=2, offset=targets.timestamp_offset)
                # wgpu reports timestamps in nanoseconds on Vulkan (lavapipe's period is 1 ns).
                self._gpu_ms = float(int(end) - int(begin)) / 1e6 if end >= begin else None
            del data
        finally:
            targets.readback.unmap()
        if width * height > CACHED_TARGET_PIXELS:
            self._release_targets((size, formats, msaa))
        return images

    @serialised
    def release_targets(self) -> None:
        """Free every frame's cached render targets and readback buffers; the next frame of a size
        makes its own again (CACHED_TARGET_PIXELS)."""
        for cache_key in list(self._targets):
            self._release_targets(cache_key)
        # wgpu-native frees destroyed textures when the device is next polled; without a poll they
        # stay until this renderer draws again, which in compare is after every other backend drew
        poll = getattr(self.device, "_poll", None)
        if callable(poll):
            poll(True)

    def _release_targets(self, cache_key: tuple) -> None:
        """Destroy one frame's targets and forget them (CACHED_TARGET_PIXELS)."""
        targets = self._targets.pop(cache_key, None)
        if targets is None:
            return
        resources = [*targets.colour, *targets.resolved, targets.depth, targets.readback]
        for resource in {id(r): r for r in resources}.values():
            with contextlib.suppress(Exception):  # a lost device may refuse; the objects go anyway
                resource.destroy()

    _gpu_ms: float | None = None

    # --- public API ---------------------------------------------------------------------------

    @serialised
    def draw_plan(self, plan: FramePlan) -> Frame:
        """Every output of a checked plan: one render pass each (colour, float), the G-buffer's
        two (its two targets, then the triangles pass when it is rgba32float). The GPU time is
        the passes' sum where the adapter has timestamps."""
        key = plan.keys.get("colour")
        if key is not None and key.approximation == "f16" and "shader-f16" not in self.device.features:
            raise RenderError("the f16 approximation needs the shader-f16 feature, which this device lacks")
        gpu_times: list[float | None] = []
        outputs: dict[str, Any] = {}

        def one_pass(pass_key: ShaderKey, formats: tuple[str, ...], msaa: int, clear) -> list[np.ndarray]:
            images = self.draw(plan, pass_key, formats, msaa, clear)
            gpu_times.append(self._gpu_ms)
            return images

        if plan.wants("colour"):
            (outputs["image"],) = one_pass(plan.keys["colour"], (COLOUR_FORMAT,), plan.samples, [plan.clear["colour"]])
        if plan.wants("float"):
            (outputs["float_image"],) = one_pass(
                plan.keys["colour"], (plan.float_format,), plan.samples, [plan.clear["float"]]
            )
        if plan.wants("gbuffer"):
            fmt, zero = plan.gbuffer_format, plan.clear["gbuffer"]
            position_object, normal_facing = one_pass(plan.keys["gbuffer"], (fmt, fmt), 1, [zero, zero])
            gbuffer = GBuffer.from_targets(position_object, normal_facing)
            if "triangles" in plan.keys:
                (recorded,) = one_pass(plan.keys["triangles"], (fmt,), 1, [zero])
                gbuffer = replace(gbuffer, triangle=triangle_indices(recorded, gbuffer.object_index))
            outputs["gbuffer"] = gbuffer
        gpu_ms = None if None in gpu_times else float(sum(t for t in gpu_times if t is not None))
        return Frame(plan, Timing(0.0, gpu_ms), **outputs)

    @serialised
    def vertex_values(
        self, scene: Scene, object_index: int = 0, *, base_dir: str | Path | None = None, all_features: bool = False
    ) -> tuple[np.ndarray, np.ndarray]:
        """What the per-vertex stage computes at each vertex of one object: (front, back), each
        (N, 4) float32, in the order of the resolved mesh's vertices. For lit models a clamped
        RGBA colour (compare with reference.shade_vertices); for toon (intensity, 0, 0, alpha).
        Back = front for one-sided lighting. Runs cs_vertex_values, the vertex stage's lighting
        as a compute pass, with the scene's own uniforms."""
        key = ShaderKey.for_scene(scene, "vertices", all_features=all_features)
        plan = self.plan(scene, (1, 1), base_dir=base_dir)  # no projection is read: any aspect will do
        return self.guarded(self._vertex_values, plan, object_index, key)

    def _vertex_values(self, plan: FramePlan, object_index: int, key: ShaderKey):
        gpu_mesh = self._gpu_mesh(plan.objects[object_index])
        pipeline = self.pipeline(key, light_ends=plan.light_ends if key.takes_light_layout else None)
        self._upload(plan)
        count = gpu_mesh.mesh.vertex_count
        size = count * 2 * 16
        d = self.device
        output = d.create_buffer(
            label="vertex values", size=size, usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC
        )
        download = d.create_buffer(
            label="vertex values readback", size=size, usage=wgpu.BufferUsage.MAP_READ | wgpu.BufferUsage.COPY_DST
        )
        group = d.create_bind_group(
            label="vertex check bind group",
            layout=self._vertex_check_layout,
            entries=[
                {"binding": 0, "resource": {"buffer": gpu_mesh.vertices, "offset": 0, "size": gpu_mesh.vertices.size}},
                {"binding": 1, "resource": {"buffer": output, "offset": 0, "size": size}},
            ],
        )
        encoder = d.create_command_encoder(label="vertex check")
        compute = encoder.begin_compute_pass(label="vertex check pass")
        compute.set_pipeline(pipeline)
        self.set_bind_groups(compute, object_index)
        compute.set_bind_group(2, group)
        compute.dispatch_workgroups(-(-count // layout.VERTEX_CHECK_WORKGROUP_SIZE))
        compute.end()
        encoder.copy_buffer_to_buffer(output, 0, download, 0, size)
        d.queue.submit([encoder.finish()])
        download.map_sync(wgpu.MapMode.READ)
        values = np.frombuffer(download.read_mapped(), dtype=np.float32).reshape(count, 2, 4).copy()
        download.unmap()
        output.destroy()
        download.destroy()
        return values[:, 0], values[:, 1]

    @serialised
    def compile_all(self, keys: Sequence[ShaderKey] | None = None) -> int:
        """Build the render and vertex-check pipelines of ``keys`` (default: every variant of
        variants.all_keys() this renderer draws alone, the Lights uniform's and the G-buffer's);
        returns how many. The light-list variants need a LightPaths on this renderer:
        ``LightPaths.compile_all`` builds every variant, these and its own."""
        if keys is None:
            keys = [key for key in all_keys() if key.lights != "list" and key.pass_name not in LIGHT_PATH_PASSES]
        for key in keys:
            if key.pass_name in LIGHT_PATH_PASSES:
                raise RenderError(f"{key.label} is a compute pass of the light paths: use LightPaths.compile_all")
            formats = {"gbuffer": (GBUFFER_FORMAT, GBUFFER_FORMAT), "triangles": (GBUFFER_FORMAT,)}.get(
                key.pass_name, (COLOUR_FORMAT,)
            )
            self.guarded(self.pipeline, key, formats)
        return len(keys)

    @property
    def description(self) -> str:
        return self.gpu.description
