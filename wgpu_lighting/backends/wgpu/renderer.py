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
by the ShaderKey, target format, sample count, cull mode - see :meth:`Renderer._cull_modes` - and
the light layout, the per-kind light counts its light loops are compiled for: see
:meth:`Renderer.pipeline`), the uniform buffers,
the meshes' vertex and index buffers (keyed by the mesh source, so a scene rebuilt with the
same meshes re-uploads nothing), render targets and the readback buffer (keyed by size,
formats and sample count). A steady frame creates only its command encoder; uniforms are
re-written only when their bytes change.

Images come back as numpy arrays, top row first (WebGPU's framebuffer origin, docs/spec.md
section 6): :meth:`Renderer.render` gives HxWx4 uint8 (rgba8unorm, linear, no sRGB);
:meth:`Renderer.render_float` gives unclamped HxWx4 float32 from an rgba16float or rgba32float
target; :meth:`Renderer.render_gbuffer` gives the view-space position and normal of each pixel
the per-pixel pass shades; :meth:`Renderer.vertex_values` runs the per-vertex lighting over a
mesh's vertices in a compute pass and returns what the vertex stage interpolates.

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
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Concatenate, ParamSpec, TypeVar

import numpy as np
import wgpu

from ...errors import LightingError, RenderError, image_size
from ...geometry.mesh import Mesh
from ...geometry.topology import window_cull
from ...scene.meshes import mesh_key, resolve_mesh
from ...scene.model import Scene, SceneObject
from ...shaders.variants import ShaderKey, all_keys, triangle_indices
from ...shading import layout
from ...shading.transforms import object_matrices
from . import readback
from .device import Gpu, open_gpu
from .gpu_normals import with_gpu_normals

COLOUR_FORMAT = "rgba8unorm"
FLOAT_FORMATS = ("rgba16float", "rgba32float")
GBUFFER_FORMAT = "rgba32float"
GBUFFER_FORMATS = (GBUFFER_FORMAT, "rgba16float")
"""rgba16float: for adapters that cannot render rgba32float (wgpu's OpenGL one); exact for the
object index and facing, about 1e-3 relative for position and normal."""
DEPTH_FORMAT = "depth32float"
SAMPLE_COUNTS = (1, 4)
LIGHT_PATH_PASSES = ("deferred", "tiled")
"""The compute passes over the G-buffer: LightPaths' pipelines, not the Renderer's."""
VERTEX_STRIDE = 24  # p_local (3 f32) + n_local (3 f32)
MESH_CACHE_SIZE = 64
TARGET_CACHE_SIZE = 8
_SHADER_STAGES = wgpu.ShaderStage.VERTEX | wgpu.ShaderStage.FRAGMENT | wgpu.ShaderStage.COMPUTE


@dataclass
class Timing:
    """The last frame's times in milliseconds: ``wall_ms`` from the call to the returned array
    (CPU work, GPU work and readback); ``gpu_ms`` from the render pass's begin timestamp to the
    end of the frame's last pass (the render pass, or the deferred and tiled paths' last compute
    pass; None when the adapter has no timestamp-query)."""

    wall_ms: float
    gpu_ms: float | None


@dataclass
class CacheStats:
    """What the renderer created, cumulatively: the tests read it to prove reuse."""

    shader_modules: int = 0
    pipelines: int = 0
    mesh_uploads: int = 0
    targets: int = 0
    uniform_writes: int = 0
    frames: int = 0


@dataclass(frozen=True)
class GBuffer:
    """Per pixel, what the per-pixel pass lit (top row first, (H, W) leading shape).

    ``position`` and ``normal`` are view space; ``normal`` is the interpolated normal
    re-normalised, before the two-sided flip (pass it with ``facing`` to reference.shade,
    which flips it itself); ``facing`` is True on front faces (winding corrected for
    mirroring); ``covered`` where an object was drawn; ``object_index`` its index in
    scene.objects (-1 where not covered); ``triangle`` the index of the triangle each pixel shows
    in its object's mesh (-1 where not covered, or where the triangle pass showed another object),
    from a second pass drawn unindexed (``ShaderKey.triangles()``: WGSL has no primitive index
    without an extension), None for an rgba16float G-buffer, which cannot hold the indices."""

    position: np.ndarray
    normal: np.ndarray
    facing: np.ndarray
    covered: np.ndarray
    object_index: np.ndarray
    triangle: np.ndarray | None = None


@dataclass
class _GpuMesh:
    mesh: Mesh
    vertices: Any
    indices: Any
    index_count: int
    unindexed: Any = None  # the vertices three a triangle, in index order: the triangles pass's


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


class Renderer:
    """Draws scenes with the WGSL variants of wgpu_lighting.shaders.variants on one wgpu device.

    ``adapter`` is a preference for :func:`~wgpu_lighting.backends.wgpu.device.open_gpu` (None:
    the WGPU_LIGHTING_ADAPTER variable, else lavapipe); ``gpu`` an already open Gpu to use
    instead (tests that break a device pass their own). ``gpu_normals`` computes averaged vertex
    normals in a compute shader (:mod:`~wgpu_lighting.backends.wgpu.gpu_normals`) instead of
    numpy, for meshes that come without normals and objects that ask for ``uniform``, ``area``
    or ``angle`` normals.

    One Renderer may be shared by threads: its public drawing methods take :attr:`lock` (an
    RLock; hold it yourself around a sequence of calls that must not interleave), so they run
    one at a time. ``with Renderer() as r:`` closes it at the end (:meth:`close`)."""

    def __init__(self, adapter: str | None = None, *, gpu: Gpu | None = None, gpu_normals: bool = False):
        self.gpu = gpu if gpu is not None else open_gpu(adapter)
        self.gpu_normals = gpu_normals
        # One callable for the renderer's life: resolve_mesh caches built-in meshes by it.
        self.averaged_normals = functools.partial(with_gpu_normals, gpu=self.gpu)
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
        self._last_scene: tuple | None = None
        self._cull_cache: tuple | None = None
        self._ends_cache: tuple[Scene, tuple[int, int, int]] | None = None
        # Pipeline layouts of render passes that bind more groups than frame and object, by
        # ShaderKey.lights (set_render_pipeline_layout; LightPaths sets "list"'s).
        self._render_layouts: dict[str, Any] = {}
        # cull = "auto" culls faces only where it cannot change the image (see _cull_modes);
        # False makes "auto" draw every face, as OpenGL does by default (the benchmark's "before").
        self.cull_hidden_faces = True
        self.lock = threading.RLock()
        self._renderable: dict[str, bool] = {}
        self.guarded(self._create_fixed_objects)

    # --- set-up -------------------------------------------------------------------------------

    def _create_fixed_objects(self) -> None:
        d = self.device
        uniform = {"type": wgpu.BufferBindingType.uniform}
        self._frame_layout = d.create_bind_group_layout(
            label="frame bindings",
            entries=[{"binding": i, "visibility": _SHADER_STAGES, "buffer": uniform} for i in range(3)],
        )
        self._object_layout = d.create_bind_group_layout(
            label="object bindings",
            entries=[
                {
                    "binding": 0,
                    "visibility": _SHADER_STAGES,
                    "buffer": {
                        "type": wgpu.BufferBindingType.uniform,
                        "has_dynamic_offset": True,
                        "min_binding_size": layout.OBJECT.size,
                    },
                }
            ],
        )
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
                    "binding": i,
                    "resource": {"buffer": self._uniforms[name], "offset": 0, "size": self._uniforms[name].size},
                }
                for i, name in enumerate(("frame", "lights", "toon"))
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
            module = self.device.create_shader_module(label=key.label, code=key.source())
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
                    ],
                },
                # cull "none" is OpenGL's default; _cull_modes gives each object its SceneObject.cull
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

    def _gpu_mesh(self, obj: SceneObject, base_dir: str | None) -> _GpuMesh:
        cache_key = mesh_key(obj, base_dir)
        entry = self._meshes.get(cache_key)
        if entry is not None:
            self._meshes.move_to_end(cache_key)
            return entry
        mesh = resolve_mesh(obj, base_dir, averaged_normals=self.averaged_normals if self.gpu_normals else None)
        for other in self._meshes.values():  # the same resolved Mesh under another source
            if other.mesh is mesh:
                self._meshes[cache_key] = other
                return other
        normals = mesh.normals if mesh.normals is not None else np.zeros_like(mesh.positions)
        interleaved = np.ascontiguousarray(np.hstack([mesh.positions, normals]).astype(np.float32))
        indices = np.ascontiguousarray(mesh.indices.astype(np.uint32))
        usage = wgpu.BufferUsage.VERTEX | wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_DST
        vertices = self.device.create_buffer_with_data(label=f"{mesh.name} vertices", data=interleaved, usage=usage)
        index_buffer = self.device.create_buffer_with_data(
            label=f"{mesh.name} indices", data=indices, usage=wgpu.BufferUsage.INDEX | wgpu.BufferUsage.COPY_DST
        )
        entry = _GpuMesh(mesh, vertices, index_buffer, int(indices.size))
        self._meshes[cache_key] = entry
        self.stats.mesh_uploads += 1
        while len(self._meshes) > MESH_CACHE_SIZE:
            self._meshes.popitem(last=False)
        return entry

    def _unindexed(self, gpu_mesh: _GpuMesh) -> Any:
        """The mesh's vertex buffer expanded to three vertices a triangle (made on first use)."""
        if gpu_mesh.unindexed is None:
            mesh = gpu_mesh.mesh
            normals = mesh.normals if mesh.normals is not None else np.zeros_like(mesh.positions)
            corners = mesh.indices.reshape(-1).astype(np.int64)
            expanded = np.ascontiguousarray(np.hstack([mesh.positions, normals])[corners].astype(np.float32))
            gpu_mesh.unindexed = self.device.create_buffer_with_data(
                label=f"{mesh.name} vertices, unindexed", data=expanded, usage=wgpu.BufferUsage.VERTEX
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

    def _cull_modes(self, scene: Scene, meshes: Sequence[_GpuMesh]) -> list[str]:
        """Each object's pipeline cull mode: its ``cull`` as glCullFace
        (:func:`~wgpu_lighting.geometry.topology.window_cull`: "auto" culls back faces only where
        the depth test would hide them anyway; back and front follow a mirroring model-view).
        Culling the sphere benchmark's hidden back faces halves its fragments (docs/renderer.md).
        Decided once per scene object and mesh; a frame switches pipelines only between objects
        of different modes."""
        marker = (self.cull_hidden_faces, [id(m) for m in meshes])
        cached = self._cull_cache
        if cached is not None and cached[0] is scene and cached[1] == marker:
            return cached[2]
        modes = []
        for obj, gpu_mesh in zip(scene.objects, meshes, strict=True):
            cull = obj.cull if obj.cull != "auto" or self.cull_hidden_faces else "none"
            view_from_local, _, mirrored = object_matrices(scene, obj)
            modes.append(window_cull(cull, gpu_mesh.mesh, view_from_local, mirrored, scene.camera.near))
        self._cull_cache = (scene, marker, modes)
        return modes

    def _light_ends(self, scene: Scene) -> tuple[int, int, int]:
        """The scene's light layout (the specialised pipelines' loop bounds), once per Scene."""
        cached = self._ends_cache
        if cached is None or cached[0] is not scene:
            cached = self._ends_cache = (scene, layout.light_ends(scene))
        return cached[1]

    def _upload_scene(self, scene: Scene, aspect: float) -> None:
        # A frozen Scene passed again at the same aspect packs to the same bytes: skip packing.
        marker = (id(scene), aspect)
        if self._last_scene is not None and self._last_scene[0] == marker and self._last_scene[1] is scene:
            return
        self._ensure_object_capacity(len(scene.objects))
        self._write("frame", self._uniforms["frame"], layout.pack_frame(scene, aspect, "zero_to_one"))
        self._write("lights", self._uniforms["lights"], layout.pack_lights(scene))
        self._write("toon", self._uniforms["toon"], layout.pack_toon(scene.lighting))
        self._write("objects", self._objects_buffer, layout.pack_objects(scene))
        self._last_scene = (marker, scene)

    # --- drawing ----------------------------------------------------------------------------

    @serialised
    def draw(
        self,
        scene: Scene,
        size,
        key: ShaderKey,
        formats: tuple[str, ...],
        msaa: int,
        clear: Sequence[tuple[float, float, float, float]],
        base_dir,
        then=None,
        groups: Sequence[tuple[int, Any]] = (),
    ) -> list[np.ndarray]:
        """One frame: the render pass of ``key`` into one target per format (cleared to
        ``clear``, one colour each), read back as arrays, top row first; ``last_timing`` and
        ``stats`` count it. :meth:`render`, :meth:`render_float` and :meth:`render_gbuffer` are
        this with fixed arguments; the light paths (light_paths.py) pass the hooks.

        ``groups`` are more ``(index, bind group)`` pairs for the render pass (the forward_list
        variant's count and light list), bound beside groups 0 and 1; the variant's pipeline
        layout must hold them (:meth:`set_render_pipeline_layout`).

        ``then(encoder, targets, end_timestamp)`` (the deferred and tiled paths) encodes passes
        after the render pass, writes the end timestamp with ``end_timestamp`` (a
        ``timestamp_writes`` dict, or None) and returns what to read back instead of the
        targets: ``[(texture, format, offset in targets.readback)]``; ``targets`` is the frame's
        :class:`RenderTargets`."""
        start = time.perf_counter()
        if msaa not in SAMPLE_COUNTS:
            raise RenderError(f"msaa {msaa!r} is not supported; use 1 or 4")
        if msaa > 1 and "rgba32float" in formats:
            raise RenderError("rgba32float cannot be multisampled in WebGPU; use rgba16float or msaa=1")
        if not isinstance(scene, Scene):
            raise RenderError(f"{type(scene).__name__} is not a Scene")
        width, height = image_size(size, self.max_texture_dimension, "max-texture-dimension-2d")
        for fmt in formats:
            if not self.guarded(self.can_render, fmt):
                hint = "; use rgba16float" if fmt == "rgba32float" else ""
                raise RenderError(f"this adapter ({self.description}) cannot render into {fmt}{hint}")
        base = str(base_dir) if base_dir is not None else None
        images = self.guarded(self._draw_checked, scene, (width, height), key, formats, msaa, clear, base, then, groups)
        self.stats.frames += 1
        self.last_timing = Timing((time.perf_counter() - start) * 1e3, self._gpu_ms)
        return images

    def _draw_checked(self, scene, size, key, formats, msaa, clear, base_dir, then=None, groups=()) -> list[np.ndarray]:
        meshes = [self._gpu_mesh(obj, base_dir) for obj in scene.objects]
        modes = self._cull_modes(scene, meshes)
        ends = self._light_ends(scene) if key.takes_light_layout else None
        pipelines = {mode: self.pipeline(key, formats, msaa, mode, ends) for mode in modes}
        targets = self._targets_for(size, formats, msaa)
        self._upload_scene(scene, size[0] / size[1])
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
        for i, (gpu_mesh, mode) in enumerate(zip(meshes, modes, strict=True)):
            if mode != bound:
                render_pass.set_pipeline(pipelines[mode])
                bound = mode
            render_pass.set_bind_group(1, self._object_group, [i * layout.OBJECT_STRIDE])
            if key.pass_name == "triangles":  # the vertex index names the triangle
                render_pass.set_vertex_buffer(0, self._unindexed(gpu_mesh))
                render_pass.draw(gpu_mesh.index_count)
            else:
                render_pass.set_vertex_buffer(0, gpu_mesh.vertices)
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
        return images

    _gpu_ms: float | None = None

    # --- public API ---------------------------------------------------------------------------

    def _colour_key(self, scene: Scene, all_features: bool, approximation: str) -> ShaderKey:
        """The colour variant of a scene; approximations are checked here (benchmark only)."""
        if not isinstance(scene, Scene):  # before the key reads scene.lighting
            raise RenderError(f"{type(scene).__name__} is not a Scene")
        if approximation == "exact":
            return ShaderKey.for_scene(scene, all_features=all_features)
        if all_features:
            raise RenderError("approximations are for the specialised variants, not all_features")
        try:
            key = ShaderKey.for_scene(scene, approximation=approximation)
        except ValueError as error:
            raise RenderError(str(error)) from None
        if key.approximation == "f16" and "shader-f16" not in self.device.features:
            raise RenderError("the f16 approximation needs the shader-f16 feature, which this device lacks")
        return key

    @serialised
    def render(
        self,
        scene: Scene,
        size: Sequence[int] = (256, 256),
        *,
        msaa: int = 1,
        base_dir: str | Path | None = None,
        all_features: bool = False,
        approximation: str = "exact",
    ) -> np.ndarray:
        """The scene as (H, W, 4) uint8 RGBA, top row first, on ``scene.background``.
        ``all_features`` draws with the all-features variant (the benchmark's baseline);
        ``approximation`` with one of variants.APPROXIMATIONS (the benchmark's)."""
        key = self._colour_key(scene, all_features, approximation)
        (image,) = self.draw(scene, size, key, (COLOUR_FORMAT,), msaa, [scene.background], base_dir)
        return image

    @serialised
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
        colours are clamped at the vertex, as docs/spec.md section 3 says)."""
        if format not in FLOAT_FORMATS:
            raise RenderError(f"format {format!r} is not one of {FLOAT_FORMATS}")
        key = self._colour_key(scene, all_features, approximation)
        (image,) = self.draw(scene, size, key, (format,), msaa, [scene.background], base_dir)
        return image

    @serialised
    def render_gbuffer(
        self,
        scene: Scene,
        size: Sequence[int] = (256, 256),
        *,
        base_dir: str | Path | None = None,
        format: str = GBUFFER_FORMAT,
    ) -> GBuffer:
        """View-space position and normal of every pixel the per-pixel pass shades (the same
        vertex stage and rasterization as :meth:`render` with per_pixel, msaa 1). ``format``
        rgba16float (GBUFFER_FORMATS) serves where rgba32float cannot be rendered
        (:meth:`can_render`): enough to tell which surface a pixel shows, not to judge lighting."""
        if format not in GBUFFER_FORMATS:
            raise RenderError(f"format {format!r} is not one of {GBUFFER_FORMATS}")
        key = ShaderKey.gbuffer()
        zero = (0.0, 0.0, 0.0, 0.0)
        position_object, normal_facing = self.draw(scene, size, key, (format, format), 1, [zero, zero], base_dir)
        covered = position_object[..., 3] > 0.0
        object_index = np.where(covered, position_object[..., 3].astype(np.int64) - 1, -1)
        triangle = None
        if format == "rgba32float":  # exact below 2^24; rgba16float's 11 bits would not hold them
            (recorded,) = self.draw(scene, size, ShaderKey.triangles(), (format,), 1, [zero], base_dir)
            triangle = triangle_indices(recorded, object_index)
        return GBuffer(
            position=position_object[..., :3],
            normal=normal_facing[..., :3],
            facing=normal_facing[..., 3] > 0.0,
            covered=covered,
            object_index=object_index,
            triangle=triangle,
        )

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
        base = str(base_dir) if base_dir is not None else None
        return self.guarded(self._vertex_values, scene, object_index, key, base)

    def _vertex_values(self, scene, object_index, key, base_dir):
        gpu_mesh = self._gpu_mesh(scene.objects[object_index], base_dir)
        pipeline = self.pipeline(key, light_ends=layout.light_ends(scene) if key.takes_light_layout else None)
        self._upload_scene(scene, 1.0)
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
