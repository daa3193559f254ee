"""Deferred and tiled lighting: compute passes over the G-buffer, for any number of lights.

Three paths draw the same per-pixel image (docs/spec.md section 2, evaluated where the per-pixel
vertex stage rasterizes):

- ``forward``: :meth:`Renderer.render`, lights in a uniform, at most MAX_LIGHTS; beyond that
  (lit models) ``forward_list``: the same render pass and entry points, summing the storage
  list below (``wgsl/forward_list.wgsl``), any number of lights; per_vertex scenes sum it in
  the vertex stage (Gouraud);
- ``deferred``: the G-buffer pass (``fs_gbuffer``), then ``cs_deferred`` lights every pixel with
  every light of a storage list (``wgsl/deferred.wgsl``, ``wgsl/light_list.wgsl``);
- ``tiled``: the G-buffer pass, ``cs_tile_cull`` lists for each 16x16 tile the lights whose
  reach meets the tile's part of the view volume, ``cs_tiled`` visits only those
  (``wgsl/tiled.wgsl``).

The compute passes call the forward path's WGSL (``make_surface``, ``shade_surface``,
``<kind>_light``, ``light_contribution``): they are variants of :class:`ShaderKey` with output
``deferred`` or ``tiled``, joined by :mod:`wgpu_lighting.shaders.variants` like every other variant.

A light's *reach* is where it can add more than ``epsilon`` to a colour channel: its
contribution is at most att(d) * C, with C = max over channels of |a_m a_l| + |d_m d_l| +
|s_m s_l| for the scene's largest material components (diffuse and specular factors and the
spot effect are at most 1), so it exceeds epsilon only where k0 + k1 d + k2 d^2 < C / epsilon
(:func:`light_reach`). Epsilon 0, or k1 = k2 = 0, give an unbounded reach. Spots are bounded by
the sphere around their cone's sector (:func:`light_bounds`). Each culled light then adds at
most epsilon per channel, so the tiled image is within (culled lights) * epsilon of the
all-lights one; the benchmark (:mod:`wgpu_lighting.apps.bench.light_count`) measures what it really is.

Per_vertex scenes are forward (or forward_list) only: their lighting happens at the vertices,
before any G-buffer exists. Toon takes its intensity from the scene's first light, so it has no list to
tile; deferred toon uses the scene's uniform lights.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import wgpu

from ...errors import RenderError
from ...frame.plan import COLOUR_FORMAT
from ...frame.result import Timing
from ...scene.library import LightScene
from ...scene.model import MAX_LIGHTS, Camera, Light, Scene
from ...shaders.variants import ShaderKey, all_keys
from ...shading import layout
from ...shading.transforms import ViewLight, view_from_world, view_light
from .renderer import GBUFFER_FORMAT, LIGHT_PATH_PASSES, Renderer, serialised

PATHS = ("forward", "forward_list", "deferred", "tiled", "auto")
TILE_SIZE = layout.TILE_SIZE
"""Pixels per tile side: the compute passes' workgroup side (layout.TILE_SIZE, WGSL TILE_SIZE)."""
AUTO_DEFERRED_FROM = 32
"""``auto`` draws forward up to MAX_LIGHTS lights (the Lights uniform: the fastest path wherever
it can draw), then forward_list (the same pass summing the storage list) below this many lights,
then deferred: forward_list saves the G-buffer pass (1-3 ms at 256x256) but shades the floor
behind the spheres too, so from about 32 lights the two tie and from 128 deferred is 2-9 %
faster (docs/many-lights.md). Per_pixel lit models only; toon goes to deferred."""
AUTO_TILED_FROM = 64
"""... and tiled from this many lights when epsilon > 0: the crossover measured at epsilon
1/255, 256x256, in docs/many-lights.md (with epsilon 0 tiled lists every light and is never
faster than deferred or forward_list)."""
REACH_MARGIN = 1e-4
"""Relative widening of every reach: the GPU evaluates attenuation in float32."""
_COMPUTE = wgpu.ShaderStage.COMPUTE
_FRAGMENT = wgpu.ShaderStage.FRAGMENT
_VERTEX = wgpu.ShaderStage.VERTEX


# --- reach and bounds (float64, CPU) ---------------------------------------------------------


def sorted_view_lights(lights: Sequence[Light], camera: Camera) -> list[ViewLight]:
    """View-space lights, stably sorted by kind as layout.sorted_lights sorts the uniform."""
    view = view_from_world(camera)
    moved = [view_light(light, view) for light in lights]
    return sorted(moved, key=lambda light: layout.LIGHT_KINDS.index(light.kind))


def material_bound(scene: Scene) -> np.ndarray:
    """(3, 3): per channel (columns) the largest |ambient|, |diffuse|, |specular| (rows) of
    every material of the scene, both sides."""
    materials = [m for obj in scene.objects for m in (obj.material, obj.back)]
    return np.array(
        [
            [max(abs(getattr(m, term)[c]) for m in materials) for c in range(3)]
            for term in ("ambient", "diffuse", "specular")
        ]
    )


def colour_bound(light: ViewLight, bound: np.ndarray) -> float:
    """C: the largest any channel of att * spot * (a_m a_l + diff d_m d_l + spec s_m s_l) can
    be per unit attenuation, with diff, spec and spot in [0, 1]."""
    terms = np.abs(np.array([light.ambient, light.diffuse, light.specular])) * bound
    return float(terms.sum(axis=0).max())


def light_reach(k: Sequence[float] | np.ndarray, colour: float, epsilon: float) -> float:
    """The distance beyond which a light of colour bound C = ``colour`` adds at most
    ``epsilon``: the root of k0 + k1 d + k2 d^2 = C / epsilon (inf when unbounded, 0 when the
    light never adds more than epsilon)."""
    k0, k1, k2 = (float(v) for v in k)
    if colour == 0.0:
        return 0.0
    if epsilon <= 0.0:
        return math.inf
    excess = colour / epsilon - k0
    if excess <= 0.0:
        return 0.0
    if k2 > 0.0:  # the stable root 2c / (b + sqrt(b^2 + 4ac)) of k2 d^2 + k1 d - excess
        return 2.0 * excess / (k1 + math.sqrt(k1 * k1 + 4.0 * k2 * excess))
    if k1 > 0.0:
        return excess / k1
    return math.inf


def epsilon_for_budget(budget: float, light_count: int) -> float:
    """The per-light ``epsilon`` that keeps the whole tiled image within ``budget`` of the exact
    all-lights result in every channel: each culled light adds at most epsilon there, and at
    most every light is culled, so budget / light_count bounds their sum. Conservative: a
    pixel rarely loses every light, so the measured error is usually far below the budget."""
    if not (budget >= 0.0 and math.isfinite(budget)):
        raise RenderError(f"error budget {budget!r} must be finite and >= 0")
    return budget / max(1, int(light_count))


def light_bounds(lights: Sequence[ViewLight], scene: Scene, epsilon: float) -> np.ndarray:
    """(N, 4) float32 view-space spheres around each light's reach: xyz centre, w radius
    (-1: unbounded, directional lights and epsilon 0). A spot's sphere bounds its cone's
    sector (the cone of half-angle theta cut at the reach r): for theta <= 45 degrees the sphere
    of radius r / (2 cos theta) on the axis, else radius r sin theta around apex + r cos theta
    axis - each contains the apex and the sector's rim."""
    bound = material_bound(scene)
    out = np.zeros((max(1, len(lights)), 4), dtype=np.float64)
    for i, light in enumerate(lights):
        apex = np.asarray(light.position[:3], dtype=np.float64)
        if light.kind == "directional":
            out[i] = (*apex, -1.0)
            continue
        reach = light_reach(light.attenuation, colour_bound(light, bound), epsilon)
        if math.isinf(reach):
            out[i] = (*apex, -1.0)
            continue
        reach = reach * (1.0 + REACH_MARGIN) + 1e-6 * (1.0 + float(np.abs(apex).max()))
        centre, radius = apex, reach
        if light.kind == "spot":
            cos_t = max(float(light.cos_cutoff), 0.0)
            axis = np.asarray(light.spot_direction, dtype=np.float64)
            if cos_t >= math.sqrt(0.5):
                radius = reach / (2.0 * cos_t)
                centre = apex + radius * axis
            else:
                radius = reach * math.sqrt(1.0 - cos_t * cos_t)
                centre = apex + reach * cos_t * axis
            radius = radius * (1.0 + REACH_MARGIN)
        out[i] = (*centre, radius)
    return out.astype(np.float32)


# --- the GPU paths -----------------------------------------------------------------------------


@dataclass
class _Prepared:
    """What one (scene, lights, epsilon) uploads: cached, so a steady frame packs nothing."""

    lights: bytes
    bounds: bytes
    materials: bytes
    count: int


class LightPaths:
    """The deferred, tiled and forward_list paths on a :class:`Renderer`'s device, reusing its
    G-buffer pass (forward_list: its colour pass), shader module cache, targets, readback buffer
    and timing.

    ``render(scene, size, path=..., lights=..., epsilon=..., float_output=...)`` returns
    (H, W, 4) uint8 (or float32 with ``float_output``), like Renderer.render/render_float.
    ``last_timing`` is the renderer's (GPU time from the G-buffer pass's start to the last
    compute pass's end); ``tile_counts()`` gives the last tiled frame's lights per tile;
    ``compile_all()`` builds the pipeline of every variant, the renderer's and these."""

    def __init__(self, renderer: Renderer | None = None):
        self.renderer = renderer if renderer is not None else Renderer()
        self.device = self.renderer.device
        self.last_path: str | None = None
        """The path the last render drew with (``auto`` resolved)."""
        self._pipelines: dict[tuple, Any] = {}
        self._prepared: tuple | None = None
        self._buffers: dict[str, Any] = {}
        self._uploaded: dict[str, bytes] = {}
        self._outputs: dict[tuple, Any] = {}
        self._groups: dict[tuple, Any] = {}
        self._last_tiles: tuple | None = None
        self.renderer.guarded(self._create_layouts)

    @property
    def lock(self):
        """The renderer's lock: a frame here is several calls on the renderer's device."""
        return self.renderer.lock

    @property
    def last_timing(self) -> Timing | None:
        return self.renderer.last_timing

    def _create_layouts(self) -> None:
        d = self.device
        textures = [
            {
                "binding": i,
                "visibility": _COMPUTE,
                "texture": {
                    "sample_type": wgpu.TextureSampleType.unfilterable_float,
                    "view_dimension": wgpu.TextureViewDimension.d2,
                },
            }
            for i in (0, 1)
        ]
        common = textures + [
            {"binding": 2, "visibility": _COMPUTE, "buffer": {"type": wgpu.BufferBindingType.read_only_storage}},
            {"binding": 3, "visibility": _COMPUTE, "buffer": {"type": wgpu.BufferBindingType.uniform}},
        ]

        def output(binding: int, fmt: str) -> dict:
            return {
                "binding": binding,
                "visibility": _COMPUTE,
                "storage_texture": {
                    "access": wgpu.StorageTextureAccess.write_only,
                    "format": fmt,
                    "view_dimension": wgpu.TextureViewDimension.d2,
                },
            }

        self._gbuffer_layouts = {
            "rgba8unorm": d.create_bind_group_layout(
                label="deferred bindings (rgba8)", entries=common + [output(4, "rgba8unorm")]
            ),
            "rgba32float": d.create_bind_group_layout(
                label="deferred bindings (float)", entries=common + [output(5, "rgba32float")]
            ),
        }
        read_only = {"type": wgpu.BufferBindingType.read_only_storage}
        writable = {"type": wgpu.BufferBindingType.storage}
        # the compute passes' list: light_list.wgsl's read-only list and bounds, tile_list.wgsl's
        # read_write tile lists
        self._list_layout = d.create_bind_group_layout(
            label="light list bindings",
            entries=[
                {"binding": i, "visibility": _COMPUTE, "buffer": t}
                for i, t in enumerate((read_only, read_only, writable, writable))
            ],
        )
        self._pipeline_layouts = {
            fmt: self.renderer.create_pipeline_layout(f"deferred pipeline layout ({fmt})", [group, self._list_layout])
            for fmt, group in self._gbuffer_layouts.items()
        }
        self._buffers["deferred"] = d.create_buffer(
            label="Deferred uniform",
            size=layout.DEFERRED.size,
            usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST,
        )
        # forward_list: group 2 is the light count (forward_list.wgsl), group 3 light_list.wgsl's
        # two read-only buffers only (no tile lists), visible to vertex stages too: per_vertex
        # variants sum the list there (read-only storage is allowed in vertex stages)
        self._count_layout = d.create_bind_group_layout(
            label="forward list count",
            entries=[
                {"binding": 0, "visibility": _VERTEX | _FRAGMENT, "buffer": {"type": wgpu.BufferBindingType.uniform}}
            ],
        )
        self._forward_list_layout = d.create_bind_group_layout(
            label="forward light list bindings",
            entries=[{"binding": i, "visibility": _VERTEX | _FRAGMENT, "buffer": read_only} for i in (0, 1)],
        )
        forward_list = self.renderer.create_pipeline_layout(
            "forward list pipeline layout", [self._count_layout, self._forward_list_layout]
        )
        self.renderer.set_render_pipeline_layout("list", forward_list)
        self._buffers["forward_count"] = d.create_buffer(
            label="forward list count uniform", size=16, usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST
        )

    # --- caches -------------------------------------------------------------------------------

    def _pipeline(self, key: ShaderKey, entry: str, fmt: str):
        cache_key = (key, entry, fmt)
        pipeline = self._pipelines.get(cache_key)
        if pipeline is None:
            pipeline = self.device.create_compute_pipeline(
                label=f"{key.label} {entry}",
                layout=self._pipeline_layouts[fmt],
                compute={"module": self.renderer.shader_module(key), "entry_point": entry},
            )
            self._pipelines[cache_key] = pipeline
            self.renderer.stats.pipelines += 1
        return pipeline

    def compile(self, key: ShaderKey) -> None:
        """Build every compute pipeline of a deferred or tiled variant, for both outputs (a
        forward_list variant: its render pipeline for rgba8)."""
        if key.pass_name == "colour":
            self.renderer.guarded(self.renderer.pipeline, key, (COLOUR_FORMAT,))
            return
        for fmt in self._pipeline_layouts:
            suffix = "" if fmt == "rgba8unorm" else "_float"
            for entry in key.entry_points:
                if entry == "cs_tile_cull" or entry.endswith("_float") == bool(suffix):
                    self.renderer.guarded(self._pipeline, key, entry, fmt)

    @serialised
    def compile_all(self, keys: Sequence[ShaderKey] | None = None) -> int:
        """Build the pipelines of every variant (default: variants.all_keys()): the compute
        passes here, the render passes (forward_list's too) by the renderer; returns how many."""
        keys = all_keys() if keys is None else keys
        for key in keys:
            if key.pass_name in LIGHT_PATH_PASSES:
                self.compile(key)
            else:
                self.renderer.compile_all([key])
        return len(keys)

    def _buffer(self, name: str, size: int, usage: int):
        """A storage buffer of at least ``size`` bytes, grown (doubled) when too small."""
        buffer = self._buffers.get(name)
        if buffer is None or buffer.size < size:
            grown = max(size, 2 * buffer.size if buffer is not None else 256)
            buffer = self.device.create_buffer(label=f"{name} storage", size=grown, usage=usage)
            self._buffers[name] = buffer
            self._uploaded.pop(name, None)
            self._groups.clear()
        return buffer

    def _write(self, name: str, data: bytes) -> None:
        usage = wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_DST
        uniform = name in ("deferred", "forward_count")
        buffer = self._buffers[name] if uniform else self._buffer(name, len(data), usage)
        if self._uploaded.get(name) != data:
            self.device.queue.write_buffer(buffer, 0, data)
            self._uploaded[name] = data
            self.renderer.stats.uniform_writes += 1

    def _output(self, size: tuple[int, int], fmt: str):
        texture = self._outputs.get((size, fmt))
        if texture is None:
            texture = self.device.create_texture(
                label=f"deferred output {fmt} {size[0]}x{size[1]}",
                size=(size[0], size[1], 1),
                format=fmt,
                usage=wgpu.TextureUsage.STORAGE_BINDING | wgpu.TextureUsage.COPY_SRC,
            )
            if len(self._outputs) >= 8:
                self._outputs.clear()
                self._groups.clear()
            self._outputs[(size, fmt)] = texture
            self.renderer.stats.targets += 1
        return texture

    def _prepare(self, scene: Scene, lights: tuple[Light, ...], epsilon: float) -> _Prepared:
        marker = (scene, lights, epsilon)
        cached = self._prepared
        if cached is not None and cached[0][0] is scene and cached[0][1] is lights and cached[0][2] == epsilon:
            return cached[1]
        eye = sorted_view_lights(lights, scene.camera)
        prepared = _Prepared(
            layout.pack_light_list(eye),
            light_bounds(eye, scene, epsilon).tobytes(),
            layout.pack_materials(scene),
            len(eye),
        )
        self._prepared = (marker, prepared)
        return prepared

    # --- drawing --------------------------------------------------------------------------------

    @serialised
    def render(
        self,
        scene: Scene | LightScene,
        size: Sequence[int] = (256, 256),
        *,
        path: str = "auto",
        lights: Sequence[Light] | None = None,
        epsilon: float = 0.0,
        float_output: bool = False,
        base_dir=None,
    ) -> np.ndarray:
        """The scene drawn by ``path`` (forward, forward_list, deferred, tiled or auto:
        :func:`choose_path`). ``lights`` (default: the LightScene's or the scene's) may be any
        number. ``forward`` draws up to MAX_LIGHTS from the Lights uniform (Renderer.render) and
        more with ``forward_list``: the same render pass with the lights from the storage list
        (lit models; per_vertex ones read it in the vertex stage). ``epsilon`` is tiled
        culling's threshold (0: exact)."""
        if isinstance(scene, LightScene):
            lights = scene.lights if lights is None else lights
            scene = scene.scene
        if not isinstance(scene, Scene):
            raise RenderError(f"{type(scene).__name__} is not a Scene")
        lights = tuple(scene.lights if lights is None else lights)
        if path not in PATHS:
            raise RenderError(f"path {path!r} is not one of {PATHS}")
        if not (epsilon >= 0.0 and math.isfinite(epsilon)):
            raise RenderError(f"epsilon {epsilon!r} must be finite and >= 0")
        if path == "auto":
            path = choose_path(scene, len(lights), epsilon)
        if path == "forward" and len(lights) > MAX_LIGHTS and scene.lighting.model != "toon":
            path = "forward_list"
        self.last_path = path  # what auto chose, for reports
        if path == "forward_list":
            return self._render_forward_list(scene, lights, size, float(epsilon), float_output, base_dir)
        if path == "forward":
            forward = LightScene(scene, lights).forward_scene()
            if float_output:
                return self.renderer.render_float(forward, size, base_dir=base_dir)
            return self.renderer.render(forward, size, base_dir=base_dir)
        if scene.lighting.frequency != "per_pixel":
            raise RenderError(
                f"the {path} path lights pixels; per_vertex lighting is forward only "
                "(use path forward, or frequency per_pixel)"
            )
        if scene.lighting.model == "toon":
            if path == "tiled":
                raise RenderError("toon takes its intensity from one light: there is nothing to tile; use deferred")
            if len(lights) > MAX_LIGHTS or lights != scene.lights:
                scene = LightScene(scene, lights).forward_scene()
        key = ShaderKey.for_scene(scene, path)
        fmt = "rgba32float" if float_output else "rgba8unorm"
        prepared = self._prepare(scene, lights, float(epsilon))
        zero = (0.0, 0.0, 0.0, 0.0)

        def then(encoder, targets, end_timestamp):
            return self._encode(encoder, targets, end_timestamp, scene, key, fmt, prepared)

        plan = self.renderer.plan(scene, size, base_dir=base_dir)  # the G-buffer pass draws the plan's objects
        (image,) = self.renderer.draw(
            plan, ShaderKey.gbuffer(), (GBUFFER_FORMAT, GBUFFER_FORMAT), 1, [zero, zero], then=then
        )
        return image

    def _render_forward_list(
        self, scene: Scene, lights: tuple[Light, ...], size, epsilon: float, float_output: bool, base_dir
    ) -> np.ndarray:
        """The forward render pass (vs_per_pixel, fs_per_pixel[_two_sided]; per_vertex scenes:
        vs_per_vertex[_two_sided], the vertex stage summing the list) over the storage list: the
        forward_list variant; the renderer's draw, readback and timing."""
        try:
            key = ShaderKey.for_scene(scene, lights="list")
        except ValueError as error:
            raise RenderError(f"the forward_list path: {error}") from None
        stage_limit = int(self.device.limits["max-storage-buffers-per-shader-stage"])
        if stage_limit < 2:  # light_list.wgsl's list and bounds, in the vertex or fragment stage
            raise RenderError(
                f"the forward_list path binds 2 storage buffers in one stage; this device allows "
                f"{stage_limit} (max-storage-buffers-per-shader-stage)"
            )
        prepared = self._prepare(scene, lights, epsilon)
        groups = self.renderer.guarded(self._forward_groups, prepared)
        fmt = "rgba32float" if float_output else COLOUR_FORMAT
        plan = self.renderer.plan(scene, size, base_dir=base_dir)
        (image,) = self.renderer.draw(plan, key, (fmt,), 1, [scene.background], groups=[(2, groups[0]), (3, groups[1])])
        return image

    def _forward_groups(self, prepared: _Prepared) -> tuple:
        self._write("forward_count", np.array([prepared.count, 0, 0, 0], dtype=np.uint32).tobytes())
        self._write("lights", prepared.lights)
        self._write("bounds", prepared.bounds)
        groups = self._groups.get(("forward",))
        if groups is None:
            count = self._buffers["forward_count"]
            count_group = self.device.create_bind_group(
                label="forward list count bind group",
                layout=self._count_layout,
                entries=[{"binding": 0, "resource": _whole(count)}],
            )
            list_group = self.device.create_bind_group(
                label="forward light list bind group",
                layout=self._forward_list_layout,
                entries=[
                    {"binding": i, "resource": _whole(self._buffers[name])}
                    for i, name in enumerate(("lights", "bounds"))
                ],
            )
            groups = (count_group, list_group)
            self._groups[("forward",)] = groups
        return groups

    def _light_list_group(self):
        return self.device.create_bind_group(
            label="light list bind group",
            layout=self._list_layout,
            entries=[
                {"binding": i, "resource": _whole(self._buffers[name])}
                for i, name in enumerate(("lights", "bounds", "tile_lights", "tile_counts"))
            ],
        )

    def _encode(
        self, encoder, targets, end_timestamp, scene: Scene, key: ShaderKey, fmt: str, prepared: _Prepared
    ) -> list:
        width, height = targets.size
        tiles = (-(-width // TILE_SIZE), -(-height // TILE_SIZE))
        tiled = key.pass_name == "tiled"
        capacity = prepared.count if tiled else 0
        record = layout.DEFERRED.zeros()
        record["background"] = scene.background
        record["width"], record["height"] = width, height
        record["light_count"] = prepared.count
        record["tiles_x"] = tiles[0]
        record["tile_capacity"] = capacity
        self._write("deferred", record.tobytes())
        self._write("lights", prepared.lights)
        self._write("bounds", prepared.bounds)
        self._write("materials", prepared.materials)
        storage = wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC
        self._buffer("tile_lights", 4 * max(1, tiles[0] * tiles[1] * capacity), storage)  # bound by _light_list_group
        tile_counts = self._buffer("tile_counts", 4 * tiles[0] * tiles[1], storage)
        output = self._output((width, height), fmt)
        group_key = (id(targets), fmt, id(output))
        groups = self._groups.get(group_key)
        if groups is None:
            buffers = self._buffers
            views = [t.create_view() for t in targets.resolved]
            gbuffer_group = self.device.create_bind_group(
                label="deferred bind group",
                layout=self._gbuffer_layouts[fmt],
                entries=[
                    {"binding": 0, "resource": views[0]},
                    {"binding": 1, "resource": views[1]},
                    {"binding": 2, "resource": _whole(buffers["materials"])},
                    {"binding": 3, "resource": _whole(buffers["deferred"])},
                    {"binding": 4 if fmt == "rgba8unorm" else 5, "resource": output.create_view()},
                ],
            )
            list_group = self._light_list_group()
            groups = (gbuffer_group, list_group, targets)  # targets kept: its id must not be reused
            self._groups[group_key] = groups
        suffix = "" if fmt == "rgba8unorm" else "_float"
        entries = ["cs_tile_cull", "cs_tiled" + suffix] if tiled else ["cs_deferred" + suffix]
        for n, entry in enumerate(entries):
            last = n == len(entries) - 1
            args = {"timestamp_writes": end_timestamp} if (last and end_timestamp) else {}
            compute = encoder.begin_compute_pass(label=entry, **args)
            compute.set_pipeline(self._pipeline(key, entry, fmt))
            self.renderer.set_bind_groups(compute)
            compute.set_bind_group(2, groups[0])
            compute.set_bind_group(3, groups[1])
            compute.dispatch_workgroups(tiles[0], tiles[1])
            compute.end()
        self._last_tiles = (tiles, tile_counts) if tiled else None
        return [(output, fmt, 0)]

    def tile_counts(self) -> np.ndarray:
        """(tiles_y, tiles_x) lights listed per tile in the last tiled frame."""
        if self._last_tiles is None:
            raise RenderError("no tiled frame drawn yet")
        (tx, ty), buffer = self._last_tiles
        data = self.device.queue.read_buffer(buffer, 0, 4 * tx * ty)
        return np.frombuffer(data, dtype=np.uint32).reshape(ty, tx).copy()


def _whole(buffer) -> dict:
    return {"buffer": buffer, "offset": 0, "size": buffer.size}


def choose_path(scene: Scene, light_count: int, epsilon: float = 1 / 255) -> str:
    """``auto``: forward when the Lights uniform holds the scene (at most MAX_LIGHTS lights); for
    lit models forward_list below AUTO_DEFERRED_FROM lights (per_vertex lit models: at any count,
    their lighting is at the vertices, before any G-buffer), tiled from AUTO_TILED_FROM lights
    when epsilon > 0; else deferred (toon, epsilon 0 or in between). Per_vertex toon: forward,
    which holds MAX_LIGHTS."""
    if light_count <= MAX_LIGHTS:
        return "forward"
    if scene.lighting.frequency == "per_vertex":
        return "forward" if scene.lighting.model == "toon" else "forward_list"
    if scene.lighting.model == "toon":
        return "deferred"
    if light_count < AUTO_DEFERRED_FROM:
        return "forward_list"
    if light_count >= AUTO_TILED_FROM and epsilon > 0.0:
        return "tiled"
    return "deferred"
