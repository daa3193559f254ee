"""The browser backends: ``browser-webgpu`` (our WGSL through Chromium's WebGPU: Dawn and Tint)
and ``browser-webgl2`` (the GLSL twin, as GLSL ES 3.00, through WebGL2: ANGLE).

Each renderer has the methods of :class:`wgpu_lighting.backends.gl.GLRenderer` (``render``,
``render_float``, ``render_gbuffer``) and draws from the same inputs as the Python renderers:

- the shader text Python makes: ``ShaderKey.source()`` with the override constants the wgpu
  renderer sets (``pipeline_constants(light_ends)``), or the GLSL 330 stages of backends/gl.py
  rewritten by :func:`wgpu_lighting.shaders.glsl_es.glsl_es`;
- the uniform bytes of :mod:`wgpu_lighting.shading.layout` (the Frame with WebGPU's clip depth
  or OpenGL's, as the page's API says);
- the meshes of :func:`wgpu_lighting.scene.meshes.resolve_mesh`, each object's
  ``window_cull``.

The JavaScript (``js/``, README.md there is its API) copies the bytes into buffers, draws and
reads back. Images come back top row first, as every backend's. Both have a float G-buffer:
WebGL2 renders into RGBA32F through EXT_color_buffer_float. Neither API has a primitive index
(WGSL without the ``primitive-index`` feature, which SwiftShader lacks; GLSL ES 3.00 has no
gl_PrimitiveID), so the G-buffer's ``triangle`` comes from a second pass that draws each mesh
unindexed and names the triangle by its vertex index (``ShaderKey.triangles()``): the per-vertex
reference of each browser is then judged on its own rasterizer's triangles, as moderngl's is.
"""

from __future__ import annotations

import base64
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import RenderError, image_size
from ...geometry.mesh import Mesh
from ...geometry.topology import window_cull
from ...scene.meshes import mesh_key, resolve_mesh
from ...scene.model import Scene, require_scene
from ...shaders import shader_text, shown_path
from ...shaders.glsl_es import glsl_es
from ...shaders.glsl_stage import stage_source
from ...shaders.variants import ShaderKey, dispatch_wgsl, triangle_indices
from ...shading import layout
from ...shading.transforms import DepthRange, object_matrices
from .session import BrowserSession, browser_session

MESH_CACHE_SIZE = 64
FLOAT_FORMATS = ("rgba32float",)
SAMPLE_COUNTS = (1, 4)
"""Samples per pixel of the colour image, as the wgpu renderer's: 4 is every WebGPU device's and
every WebGL2 context's (MAX_SAMPLES >= 4), resolved by averaging; float targets draw one."""


def js_sizes() -> dict[str, int]:
    """The struct sizes ``create(canvas, sizes)`` takes (js/README.md), from the layout."""
    return {
        "frame": layout.FRAME.size,
        "lights": layout.LIGHTS.size,
        "toon": layout.TOON.size,
        "object": layout.OBJECT.size,
        "objectStride": layout.OBJECT_STRIDE,
    }


@dataclass
class Timing:
    """The last frame: ``wall_ms`` from the Python call to the returned array (transfer
    included), ``page_ms`` the draw and readback inside the page; no GPU timer."""

    wall_ms: float
    page_ms: float
    gpu_ms: float | None = None


@dataclass(frozen=True)
class BrowserGBuffer:
    """The fields of :class:`wgpu_lighting.backends.wgpu.renderer.GBuffer` (same meaning, top row
    first), ``triangle`` included: the index of the triangle each pixel shows in its object's
    mesh, -1 where nothing is, or where the triangle pass showed another object than the G-buffer
    pass (a depth tie the two passes broke apart); None from a page that reads no triangles,
    whose per-vertex references then borrow another G-buffer's."""

    position: np.ndarray
    normal: np.ndarray
    facing: np.ndarray
    covered: np.ndarray
    object_index: np.ndarray
    triangle: np.ndarray | None = None


def gbuffer_from_bytes(
    size: tuple[int, int], position_object: bytes, normal_facing: bytes, triangle_object: bytes | None = None
) -> BrowserGBuffer:
    """A BrowserGBuffer from what the page reads back (js/README.md: readGBuffer's two targets
    and readTriangles', each width x height x 4 float32, top row first)."""
    width, height = size
    position, normal = (
        np.frombuffer(b, dtype=np.float32).reshape(height, width, 4) for b in (position_object, normal_facing)
    )
    covered = position[..., 3] > 0.0
    object_index = np.where(covered, position[..., 3].astype(np.int64) - 1, -1)
    triangle = None
    if triangle_object is not None:
        recorded = np.frombuffer(triangle_object, dtype=np.float32).reshape(height, width, 4)
        triangle = triangle_indices(recorded, object_index)
    return BrowserGBuffer(
        position=position[..., :3].copy(),
        normal=normal[..., :3].copy(),
        facing=normal[..., 3] > 0.0,
        covered=covered,
        object_index=object_index,
        triangle=triangle,
    )


def _b64(array: np.ndarray, dtype: Any) -> str:
    return base64.b64encode(np.ascontiguousarray(array, dtype=dtype).tobytes()).decode("ascii")


class BrowserRenderer:
    """Draws scenes through one API of the shared headless Chromium (see the module doc).

    ``overrides`` maps a shader module name (a file stem, or ``<dispatch>``) to replacement text
    in the language the API runs (WGSL for WebGPU; GLSL 330, before the ES rewrite, for WebGL2):
    tests plant a known bug with it. Production code passes none."""

    api = ""
    name = ""

    def __init__(self, *, overrides: Mapping[str, str] | None = None, session: BrowserSession | None = None):
        self.session = session if session is not None else browser_session()
        self.overrides = dict(overrides or {})
        made = self.session.call("create", self.api, js_sizes())
        self._id = made["id"]
        self.depth_range: DepthRange = made["depthRange"]
        self.max_texture_size = int(made["maxTextureSize"])
        self.description = f"{made['description']}, Chromium {self.session.version}"
        self._meshes: dict[tuple, tuple[str, Mesh]] = {}
        self._mesh_count = 0
        self._shader: tuple | None = None  # what the page compiled last
        self.last_timing: Timing | None = None
        self.closed = False

    # --- life cycle ---------------------------------------------------------------------------

    def close(self) -> None:
        """Free this renderer's device or context in the page (the browser stays for the others)."""
        if not self.closed:
            self.closed = True
            if self.session.alive:
                self.session.call("destroy", self._id)

    def __enter__(self) -> BrowserRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- what the page is sent -----------------------------------------------------------------

    def shader(self, key: ShaderKey, light_ends: tuple[int, int, int]) -> dict[str, Any]:
        raise NotImplementedError

    def _meshes_for(self, scene: Scene, base_dir: str | None) -> tuple[list[tuple[str, Mesh]], dict, list[str]]:
        """The page's mesh name of every object, the meshes the page lacks, and those to forget."""
        named, upload, forget = [], {}, []
        for obj in scene.objects:
            cache_key = mesh_key(obj, base_dir)
            entry = self._meshes.get(cache_key)
            if entry is None:
                mesh = resolve_mesh(obj, base_dir)
                normals = mesh.normals if mesh.normals is not None else np.zeros_like(mesh.positions)
                self._mesh_count += 1
                entry = (f"mesh {self._mesh_count}", mesh)
                upload[entry[0]] = {
                    "positions": _b64(mesh.positions, np.float32),
                    "normals": _b64(normals, np.float32),
                    "indices": _b64(mesh.indices, np.uint32),
                }
                if len(self._meshes) >= MESH_CACHE_SIZE:
                    forget.append(self._meshes.pop(next(iter(self._meshes)))[0])
                self._meshes[cache_key] = entry
            named.append(entry)
        return named, upload, forget

    def _frame(self, scene: Scene, size, key: ShaderKey, target: str, clear, base_dir, samples: int = 1) -> list[bytes]:
        if self.closed:
            raise RenderError(f"this {self.name} renderer is closed")
        start = time.perf_counter()
        width, height = image_size(size, self.max_texture_size, "maxTextureDimension2D")
        base = str(base_dir) if base_dir is not None else None
        named, upload, forget = self._meshes_for(scene, base)
        objects = []
        for obj, (mesh_name, mesh) in zip(scene.objects, named, strict=True):
            view_from_local, _, mirrored = object_matrices(scene, obj)
            cull = window_cull(obj.cull, mesh, view_from_local, mirrored, scene.camera.near)
            objects.append({"mesh": mesh_name, "cull": cull})
        ends = layout.light_ends(scene)
        shader_id = (key, ends if key.takes_light_layout else None)
        request: dict[str, Any] = {
            "meshes": upload,
            "forget": forget,
            "uniforms": {
                "frame": base64.b64encode(layout.pack_frame(scene, width / height, self.depth_range)).decode(),
                "lights": base64.b64encode(layout.pack_lights(scene)).decode(),
                "toon": base64.b64encode(layout.pack_toon(scene.lighting)).decode(),
                "objects": base64.b64encode(layout.pack_objects(scene)).decode(),
            },
            "draw": {
                "width": width,
                "height": height,
                "target": target,
                "clear": list(clear),
                "objects": objects,
                "samples": samples,
            },
            "read": {"rgba8unorm": "pixels", "rgba32float": "float", "gbuffer": "gbuffer", "triangles": "triangles"}[
                target
            ],
        }
        if shader_id != self._shader:
            request["shader"] = self.shader(key, ends)
        try:
            reply = self.session.call("frame", self._id, request)
        except RenderError as error:
            self._shader = None
            if upload:  # the page may hold only some of them: send them all again next time
                for cache_key in [k for k, (n, _) in self._meshes.items() if n in upload]:
                    del self._meshes[cache_key]
            raise RenderError(f"{self.name}: {key.label}: {error}") from None
        self._shader = shader_id
        self.last_timing = Timing((time.perf_counter() - start) * 1e3, float(reply["drawMs"]))
        return [base64.b64decode(image) for image in reply["images"]]

    # --- drawing ------------------------------------------------------------------------------

    @staticmethod
    def _check_options(msaa: int, float_target: bool = False) -> None:
        if msaa not in SAMPLE_COUNTS:
            raise RenderError(f"msaa {msaa!r} is not supported; use 1 or 4")
        if float_target and msaa != 1:
            raise RenderError("rgba32float cannot be multisampled in WebGPU; the browser backends draw float at msaa=1")

    def render(
        self,
        scene: Scene,
        size: Sequence[int] = (256, 256),
        *,
        msaa: int = 1,
        base_dir: str | Path | None = None,
        all_features: bool = False,
    ) -> np.ndarray:
        """The scene as (H, W, 4) uint8 RGBA, top row first, on ``scene.background``."""
        require_scene(scene)
        self._check_options(msaa)
        key = ShaderKey.for_scene(scene, all_features=all_features)
        (data,) = self._frame(scene, size, key, "rgba8unorm", scene.background, base_dir, msaa)
        width, height = (int(v) for v in size)
        return np.frombuffer(data, dtype=np.uint8).reshape(height, width, 4).copy()

    def render_float(
        self,
        scene: Scene,
        size: Sequence[int] = (256, 256),
        *,
        format: str = "rgba32float",
        msaa: int = 1,
        base_dir: str | Path | None = None,
        all_features: bool = False,
    ) -> np.ndarray:
        """The scene as (H, W, 4) float32 from an rgba32float target, unclamped like the wgpu one."""
        require_scene(scene)
        self._check_options(msaa, float_target=True)
        if format not in FLOAT_FORMATS:
            raise RenderError(f"format {format!r} is not one of {FLOAT_FORMATS} (the browser backends)")
        key = ShaderKey.for_scene(scene, all_features=all_features)
        (data,) = self._frame(scene, size, key, "rgba32float", scene.background, base_dir)
        width, height = (int(v) for v in size)
        return np.frombuffer(data, dtype=np.float32).reshape(height, width, 4).copy()

    def render_gbuffer(
        self, scene: Scene, size: Sequence[int] = (256, 256), *, base_dir: str | Path | None = None
    ) -> BrowserGBuffer:
        """View-space position and normal of every pixel the per-pixel pass shades, and the
        triangle under it (a second, unindexed pass: see the module doc)."""
        require_scene(scene)
        position_bytes, normal_bytes = self._frame(scene, size, ShaderKey.gbuffer(), "gbuffer", (0, 0, 0, 0), base_dir)
        (triangle_bytes,) = self._frame(scene, size, ShaderKey.triangles(), "triangles", (0, 0, 0, 0), base_dir)
        width, height = (int(v) for v in size)
        return gbuffer_from_bytes((width, height), position_bytes, normal_bytes, triangle_bytes)


class WebGPURenderer(BrowserRenderer):
    """``browser-webgpu``: the variant's WGSL, as the wgpu renderer joins it, compiled by Tint."""

    api = "webgpu"
    name = "browser-webgpu"

    def wgsl(self, key: ShaderKey) -> str:
        """The variant's WGSL (``ShaderKey.source()``), with any test overrides swapped in."""
        if not self.overrides:
            return key.source()
        parts = []
        for name in key.modules:
            if name == "<dispatch>":
                parts.append(self.overrides.get(name, dispatch_wgsl(key)))
            else:
                parts.append(
                    f"// ---- {shown_path('wgsl', name)}\n" + self.overrides.get(name, shader_text("wgsl", name))
                )
        return "\n".join(parts)

    def shader(self, key: ShaderKey, light_ends: tuple[int, int, int]) -> dict[str, Any]:
        if key.approximation != "exact":
            raise RenderError(f"{key.label}: approximations are the wgpu backend's benchmark only")
        vertex_entry, fragment_entry = key.entry_points
        return {
            "wgsl": self.wgsl(key),
            "vertexEntry": vertex_entry,
            "fragmentEntry": fragment_entry,
            "constants": key.pipeline_constants(light_ends),
            "label": key.label,
        }


class WebGL2Renderer(BrowserRenderer):
    """``browser-webgl2``: the GLSL 330 twin rewritten as GLSL ES 3.00, compiled by ANGLE."""

    api = "webgl2"
    name = "browser-webgl2"

    def shader(self, key: ShaderKey, light_ends: tuple[int, int, int]) -> dict[str, Any]:
        return {
            "vertex": glsl_es(stage_source(key, "vertex", self.overrides)),
            "fragment": glsl_es(stage_source(key, "fragment", self.overrides)),
        }
