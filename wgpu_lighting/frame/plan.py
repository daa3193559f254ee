"""The frame plan: everything about one frame that does not depend on the API that draws it.

Four renderers used to plan their own frames (pick the variant, pack the uniforms, resolve and
cull the meshes); now :func:`plan_frame` does it once and every backend reads the plan:

- ``keys``: the shader variant of each pass the outputs need (:class:`ShaderKey`), with the
  light layout its loops are specialised for (``light_ends``, ``pipeline_constants``);
- the uniform bytes of :mod:`~wgpu_lighting.shading.layout`: ``lights``, ``toon``, ``objects``
  (one OBJECT_STRIDE slot an object) and the Frame per clip-depth convention
  (:meth:`FramePlan.frame_bytes`: WebGPU's [0, 1], OpenGL's [-1, 1]);
- ``objects``: per scene object its resolved mesh, the interleaved float32 vertices (local
  position, local normal: 24 bytes a vertex), the vertex colours (12 bytes a vertex, drawn
  only by a colour material's variant: ``keys["colour"].coloured``) and uint32 indices, view_from_local and the normal
  matrix, whether the model-view mirrors, and the cull decision, both in window space (what a
  pipeline's cull mode takes) and in the lighting's sense (what glCullFace takes under a
  glFrontFace that follows the mirroring);
- ``draw_order`` (scene order: with depth test LESS the first of two coincident faces wins) and
  the clear colours of each output.

A plan is a frozen value. Plans are cached by scene identity (a Scene is frozen, a Mesh
compares by identity), so a scene drawn frame after frame is planned once, and the judge hands
one plan to every backend it compares.
"""

from __future__ import annotations

import threading
import weakref
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import RenderError, image_size
from ..geometry.mesh import Mesh
from ..geometry.topology import window_cull
from ..scene.meshes import AveragedNormals, mesh_key, resolve_mesh
from ..scene.model import Scene, SceneObject, require_scene
from ..shaders.variants import APPROXIMATIONS, ShaderKey
from ..shading import layout
from ..shading.transforms import DepthRange, object_matrices

SAMPLE_COUNTS = (1, 4)
"""Samples per pixel a frame may ask for (4 is every WebGPU device's and OpenGL 3.3 context's
guaranteed count); each backend's Capabilities says which of them it draws."""
OUTPUTS = ("colour", "float", "gbuffer")
"""What a frame can produce: the 8-bit image (rgba8unorm, linear), the unclamped float image,
and the G-buffer (view-space position and normal, facing, object and triangle index)."""
FLOAT_FORMATS = ("rgba32float", "rgba16float")
GBUFFER_FORMATS = ("rgba32float", "rgba16float")
"""rgba16float: for adapters that cannot render rgba32float (wgpu's OpenGL one): it tells which
surface a pixel shows (object, facing, position to about 1e-3), cannot hold triangle indices and
is no ground to judge lighting on."""
COLOUR_FORMAT = "rgba8unorm"
GBUFFER_CLEAR = (0.0, 0.0, 0.0, 0.0)
"""The G-buffer's clear: object slot 0 means "not covered" (objects are stored as index + 1)."""
PLAN_CACHE_SIZE = 32


@dataclass(frozen=True, eq=False)
class PlannedObject:
    """One scene object as every backend draws it."""

    index: int
    source: SceneObject
    mesh: Mesh
    mesh_key: tuple
    """What a backend's GPU-mesh cache keys this mesh by (scene.meshes.mesh_key)."""
    view_from_local: np.ndarray
    normal_matrix: np.ndarray
    """The 3x3 matrix that moves normals to view space (the cofactor of view_from_local)."""
    mirrored: bool
    cull: str
    """The pipeline's cull mode in window space ("none", "back", "front"; counter-clockwise front)."""
    lighting_cull: str
    """The same decision in the lighting's sense: which faces the lighting calls front are
    culled (glCullFace under glFrontFace(GL_CW) for a mirroring model-view)."""

    @property
    def vertices(self) -> np.ndarray:
        """(N, 6) float32, C order: local position then local normal (zeros for a mesh without)."""
        return _mesh_arrays(self.mesh)[0]

    @property
    def colours(self) -> np.ndarray:
        """(N, 3) float32, C order: the vertex colours a colour material reads (the colour
        variants whose key is ``coloured``), a vertex buffer of their own so that a scene
        without a colour material uploads none; white where the mesh has none (GL's current
        colour when no colour array is enabled)."""
        return _mesh_colours(self.mesh)

    @property
    def indices(self) -> np.ndarray:
        """(3T,) uint32: the triangles, counter-clockwise front."""
        return _mesh_arrays(self.mesh)[1]

    @property
    def unindexed_vertices(self) -> np.ndarray:
        """(3T, 6) float32: the vertices three a triangle in index order, for the pass that names
        each pixel's triangle by its vertex index (ShaderKey.triangles())."""
        return _mesh_arrays(self.mesh, unindexed=True)[2]

    @property
    def index_count(self) -> int:
        return int(self.mesh.indices.size)


@dataclass(frozen=True, eq=False)
class FramePlan:
    """One frame of one scene, ready for any backend (see the module doc)."""

    scene: Scene
    size: tuple[int, int]
    samples: int
    """Samples per pixel of the colour and float images; the G-buffer is always single-sampled
    (the reference lights one surface per pixel centre)."""
    outputs: tuple[str, ...]
    float_format: str
    gbuffer_format: str
    base_dir: str | None
    keys: dict[str, ShaderKey]
    """The variant of each pass: ``colour`` (colour and float outputs), ``gbuffer`` and
    ``triangles`` (the gbuffer output's two passes)."""
    light_ends: tuple[int, int, int]
    lights: bytes
    toon: bytes
    objects_bytes: bytes
    objects: tuple[PlannedObject, ...]
    draw_order: tuple[int, ...]
    clear: dict[str, tuple[float, float, float, float]]
    _frames: dict[str, bytes] = field(default_factory=dict, repr=False)

    @property
    def width(self) -> int:
        return self.size[0]

    @property
    def height(self) -> int:
        return self.size[1]

    @property
    def aspect(self) -> float:
        return self.size[0] / self.size[1]

    def frame_bytes(self, depth: DepthRange = "zero_to_one") -> bytes:
        """The Frame uniform with the projection for a clip-depth convention (WebGPU's
        ``zero_to_one``, OpenGL's ``negative_one_to_one``), packed on first use."""
        packed = self._frames.get(depth)
        if packed is None:
            packed = self._frames[depth] = layout.pack_frame(self.scene, self.aspect, depth)
        return packed

    def pipeline_constants(self, pass_name: str = "colour") -> dict[str, int]:
        """The override constants of a pass's variant (its light loops' bounds), as WGSL takes them."""
        key = self.keys[pass_name]
        return key.pipeline_constants(self.light_ends if key.takes_light_layout else None)

    def wants(self, output: str) -> bool:
        return output in self.outputs


_plans: OrderedDict[tuple, tuple[Scene, FramePlan]] = OrderedDict()
_plans_lock = threading.Lock()


def plan_frame(
    scene: Scene,
    size: Sequence[int] = (256, 256),
    *,
    samples: int = 1,
    outputs: Sequence[str] = ("colour",),
    float_format: str = "rgba32float",
    gbuffer_format: str = "rgba32float",
    base_dir: str | Path | None = None,
    all_features: bool = False,
    approximation: str = "exact",
    auto_cull: bool = True,
    averaged_normals: AveragedNormals | None = None,
) -> FramePlan:
    """The plan of one frame (cached: the same scene object with the same arguments is planned
    once). Bad arguments raise RenderError (a SceneError from the scene's meshes) before any
    backend is touched.

    ``all_features`` and ``approximation`` pick the colour variant (the benchmark's baseline and
    approximations); ``auto_cull`` False draws every face of a ``cull = "auto"`` object, as OpenGL
    does by default (the benchmark's "before"); ``averaged_normals`` computes averaged vertex
    normals another way (the wgpu backend's compute shader)."""
    require_scene(scene)
    width, height = image_size(size)
    if samples not in SAMPLE_COUNTS:
        raise RenderError(f"msaa {samples!r} is not supported; use {' or '.join(map(str, SAMPLE_COUNTS))}")
    outputs = tuple(dict.fromkeys(outputs))
    unknown = [o for o in outputs if o not in OUTPUTS]
    if unknown or not outputs:
        raise RenderError(f"outputs {outputs!r}: each must be one of {', '.join(OUTPUTS)}")
    if float_format not in FLOAT_FORMATS:
        raise RenderError(f"format {float_format!r} is not one of {FLOAT_FORMATS}")
    if gbuffer_format not in GBUFFER_FORMATS:
        raise RenderError(f"format {gbuffer_format!r} is not one of {GBUFFER_FORMATS}")
    if approximation not in APPROXIMATIONS:
        raise RenderError(f"approximation {approximation!r} is not one of {APPROXIMATIONS}")
    base = str(base_dir) if base_dir is not None else None
    options = (samples, outputs, float_format, gbuffer_format, base, all_features, approximation, auto_cull)
    cache_key = (id(scene), (width, height), options, id(averaged_normals) if averaged_normals is not None else None)
    with _plans_lock:
        cached = _plans.get(cache_key)
        if cached is not None and cached[0] is scene:
            _plans.move_to_end(cache_key)
            return cached[1]
    plan = _make_plan(scene, (width, height), *options, averaged_normals)
    with _plans_lock:
        _plans[cache_key] = (scene, plan)
        while len(_plans) > PLAN_CACHE_SIZE:
            _plans.popitem(last=False)
    return plan


def colour_key(scene: Scene, all_features: bool = False, approximation: str = "exact") -> ShaderKey:
    """The colour variant of a scene; an approximation that does not apply is a RenderError."""
    if approximation == "exact":
        return ShaderKey.for_scene(scene, all_features=all_features)
    if all_features:
        raise RenderError("approximations are for the specialised variants, not all_features")
    try:
        return ShaderKey.for_scene(scene, approximation=approximation)
    except ValueError as error:
        raise RenderError(str(error)) from None


def _make_plan(
    scene: Scene,
    size: tuple[int, int],
    samples: int,
    outputs: tuple[str, ...],
    float_format: str,
    gbuffer_format: str,
    base_dir: str | None,
    all_features: bool,
    approximation: str,
    auto_cull: bool,
    averaged_normals: AveragedNormals | None,
) -> FramePlan:
    keys: dict[str, ShaderKey] = {}
    if "colour" in outputs or "float" in outputs:
        keys["colour"] = colour_key(scene, all_features, approximation)
    if "gbuffer" in outputs:
        keys["gbuffer"] = ShaderKey.gbuffer()
        if gbuffer_format == "rgba32float":  # exact below 2^24; rgba16float's 11 bits would not hold them
            keys["triangles"] = ShaderKey.triangles()
    objects = tuple(
        _plan_object(scene, i, obj, base_dir, auto_cull, averaged_normals) for i, obj in enumerate(scene.objects)
    )
    clear = {output: GBUFFER_CLEAR if output == "gbuffer" else scene.background for output in outputs}
    return FramePlan(
        scene=scene,
        size=size,
        samples=samples,
        outputs=outputs,
        float_format=float_format,
        gbuffer_format=gbuffer_format,
        base_dir=base_dir,
        keys=keys,
        light_ends=layout.light_ends(scene),
        lights=layout.pack_lights(scene),
        toon=layout.pack_toon(scene.lighting),
        objects_bytes=layout.pack_objects(scene),
        objects=objects,
        draw_order=tuple(range(len(objects))),
        clear=clear,
    )


_SWAP = {"back": "front", "front": "back", "none": "none"}


def _plan_object(
    scene: Scene,
    index: int,
    obj: SceneObject,
    base_dir: str | None,
    auto_cull: bool,
    averaged_normals: AveragedNormals | None,
) -> PlannedObject:
    mesh = resolve_mesh(obj, base_dir, averaged_normals=averaged_normals)
    view_from_local, normal_matrix, mirrored = object_matrices(scene, obj)
    cull = obj.cull if obj.cull != "auto" or auto_cull else "none"
    window = window_cull(cull, mesh, view_from_local, mirrored, scene.camera.near)
    return PlannedObject(
        index=index,
        source=obj,
        mesh=mesh,
        mesh_key=mesh_key(obj, base_dir),
        view_from_local=view_from_local,
        normal_matrix=normal_matrix,
        mirrored=mirrored,
        cull=window,
        lighting_cull=_SWAP[window] if mirrored else window,
    )


_colours: weakref.WeakKeyDictionary[Mesh, np.ndarray] = weakref.WeakKeyDictionary()


def _mesh_colours(mesh: Mesh) -> np.ndarray:
    with _arrays_lock:
        colours = _colours.get(mesh)
        if colours is None:
            rgb = mesh.colours if mesh.colours is not None else np.ones_like(mesh.positions)
            colours = _colours[mesh] = np.ascontiguousarray(rgb, dtype=np.float32)
            colours.flags.writeable = False
        return colours


# One set of CPU arrays per resolved Mesh (a Mesh is immutable and compares by identity): the
# interleaved vertices, the indices, and (made on first use) the unindexed copy.
_arrays: weakref.WeakKeyDictionary[Mesh, list[Any]] = weakref.WeakKeyDictionary()
_arrays_lock = threading.Lock()


def _mesh_arrays(mesh: Mesh, unindexed: bool = False) -> list[Any]:
    with _arrays_lock:
        entry = _arrays.get(mesh)
        if entry is None:
            normals = mesh.normals if mesh.normals is not None else np.zeros_like(mesh.positions)
            interleaved = np.ascontiguousarray(np.hstack([mesh.positions, normals]).astype(np.float32))
            interleaved.flags.writeable = False
            indices = np.ascontiguousarray(mesh.indices, dtype=np.uint32).reshape(-1)
            indices.flags.writeable = False
            entry = _arrays[mesh] = [interleaved, indices, None]
        if unindexed and entry[2] is None:
            expanded = np.ascontiguousarray(entry[0][entry[1].astype(np.int64)])
            expanded.flags.writeable = False
            entry[2] = expanded
        return entry
