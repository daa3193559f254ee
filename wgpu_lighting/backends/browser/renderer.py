"""The browser backends: ``browser-webgpu`` (our WGSL through Chromium's WebGPU: Dawn and Tint)
and ``browser-webgl2`` (the GLSL twin, as GLSL ES 3.00, through WebGL2: ANGLE).

Both meet the backend contract (:class:`~wgpu_lighting.backends.contract.PlanRenderer`): they
draw a :class:`~wgpu_lighting.frame.plan.FramePlan` and send the page nothing but the plan:

- the shader text of each pass's variant (``plan.keys``): ``ShaderKey.source()`` with the
  plan's override constants (``plan.pipeline_constants``), or the GLSL 330 stages of
  backends/gl.py rewritten by :func:`wgpu_lighting.shaders.glsl_es.glsl_es`;
- the plan's uniform bytes (the Frame with WebGPU's clip depth or OpenGL's, as the page's API
  says), keyed by the binding names of :data:`wgpu_lighting.shading.layout.BINDINGS`;
- each planned object's mesh (its vertices and indices) and window-space cull mode.

The JavaScript (``js/``, README.md there is its API) is given the layout as data
(:func:`page_layout`: the bindings table and the sample counts), copies the bytes into buffers,
draws and reads back. Images come back top row first, as every backend's. Both have a float
G-buffer: WebGL2 renders into RGBA32F through EXT_color_buffer_float. Neither API has a
primitive index (WGSL without the ``primitive-index`` feature, which SwiftShader lacks; GLSL ES
3.00 has no gl_PrimitiveID), so the G-buffer's ``triangle`` comes from a second pass that draws
each mesh unindexed and names the triangle by its vertex index (``ShaderKey.triangles()``): the
per-vertex reference of each browser is then judged on its own rasterizer's triangles, as
moderngl's is.
"""

from __future__ import annotations

import base64
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import replace
from importlib.metadata import PackageNotFoundError, version
from typing import Any

import numpy as np

from ...errors import RenderError
from ...frame.plan import SAMPLE_COUNTS, FramePlan, PlannedObject
from ...frame.result import Frame, GBuffer, Timing
from ...shaders.glsl_es import glsl_es
from ...shaders.glsl_stage import stage_source
from ...shaders.variants import ShaderKey, overridden_source, triangle_indices
from ...shading import layout
from ...shading.transforms import DepthRange
from ..contract import BackendInfo, Capabilities, PlanRenderer
from .session import BrowserSession, browser_session

MESH_CACHE_SIZE = 64
"""Meshes a page keeps (least recently drawn forgotten first)."""
REPLY_BYTES = 16 << 20
"""The most read-back bytes one call to the page returns: a frame's images up to this come back
with the frame (every plan up to about 512x512 in one round trip), a larger frame's in slices of
this size (js/bridge.js read). Each reply is held as base64 by Chromium, Playwright's driver and
Python at once: a 2048x2048 G-buffer plan's 218 MB in one reply took about 0.9 GB more at its peak."""
SWIFTSHADER_SUBPIXEL_BITS = 4
"""SwiftShader, the rasterizer under both browser APIs here (Dawn's Vulkan and ANGLE's), snaps
vertices to 1/16 pixel (SUBPIXEL_PRECISION_BITS = 4 in its VkConfig.hpp), where Mesa snaps to
1/256: the judge allows for two grids by this, not by the backend's name."""
_READS = {"rgba8unorm": "pixels", "rgba32float": "float", "gbuffer": "gbuffer", "triangles": "triangles"}
"""The page's read-back of each draw target (js/bridge.js)."""


def page_layout() -> dict[str, Any]:
    """What ``create(canvas, layout)`` takes (js/README.md), from layout.py and the frame plan:
    every uniform binding of layout.BINDINGS in its order (the order is WebGL2's binding points)
    with its struct's name and size, its GLSL block (``<Struct>Block``, Struct.glsl_block) and,
    for a binding chosen by a dynamic offset, the bytes between its slots; and the sample counts
    a draw may ask for. The live page hands its renderers the same data (bundle.layout_json)."""
    return {
        "bindings": [
            {
                "group": b.group,
                "binding": b.binding,
                "struct": b.struct.name,
                "name": b.name,
                "block": f"{b.struct.name}Block",
                "size": b.struct.size,
                "dynamicOffset": b.dynamic_offset,
                "stride": layout.OBJECT_STRIDE if b.dynamic_offset else None,
            }
            for b in layout.BINDINGS
        ],
        "sampleCounts": list(SAMPLE_COUNTS),
    }


def gbuffer_from_bytes(
    size: tuple[int, int],
    position_object: bytes | bytearray,
    normal_facing: bytes | bytearray,
    triangle_object: bytes | bytearray,
) -> GBuffer:
    """The G-buffer from what a page reads back (js/README.md: readGBuffer's two targets and
    readTriangles', each width x height x 4 float32, top row first)."""
    width, height = size
    position, normal, recorded = (
        np.frombuffer(b, dtype=np.float32).reshape(height, width, 4)
        for b in (position_object, normal_facing, triangle_object)
    )
    gbuffer = GBuffer.from_targets(position, normal)
    return replace(gbuffer, triangle=triangle_indices(recorded, gbuffer.object_index))


def _b64(data: bytes | np.ndarray) -> str:
    return base64.b64encode(data if isinstance(data, bytes) else np.ascontiguousarray(data).tobytes()).decode("ascii")


def _mesh_upload(planned: PlannedObject) -> dict[str, str]:
    """A mesh as the page's setMesh takes it: positions and normals apart (two vertex buffers
    there), from the plan's interleaved vertices, and its colours when it has them (the page
    draws a mesh without them white under a colour material, GL's current colour)."""
    vertices = planned.vertices
    upload = {"positions": _b64(vertices[:, :3]), "normals": _b64(vertices[:, 3:]), "indices": _b64(planned.indices)}
    if planned.mesh.colours is not None:
        upload["colours"] = _b64(planned.colours)
    return upload


class BrowserRenderer(PlanRenderer):
    """Draws frame plans through one API of the shared headless Chromium (see the module doc).

    ``overrides`` maps a shader module name (a file stem, or ``<dispatch>``) to replacement text
    in the language the API runs (WGSL for WebGPU; GLSL 330, before the ES rewrite, for WebGL2):
    tests plant a known bug with it. Production code passes none."""

    api = ""
    shader_language = ""

    def __init__(self, *, overrides: Mapping[str, str] | None = None, session: BrowserSession | None = None):
        self.session = session if session is not None else browser_session()
        self.overrides = dict(overrides or {})
        made = self.session.call("create", self.api, page_layout())
        self._id = made["id"]
        self.depth_range: DepthRange = made["depthRange"]
        self.adapter = str(made["description"])
        self.description = f"{self.adapter}, Chromium {self.session.version}"
        self.capabilities = Capabilities(
            outputs=frozenset({"colour", "float", "gbuffer"}),
            float_formats=("rgba32float",),
            gbuffer_formats=("rgba32float",),
            triangles=True,
            sample_counts=SAMPLE_COUNTS,
            multisampled_formats=frozenset({"rgba8unorm"}),  # float targets draw one sample (WebGPU's rule)
            subpixel_bits=SWIFTSHADER_SUBPIXEL_BITS,
            shader_language=self.shader_language,
            max_size=int(made["maxTextureSize"]),
            color_material=True,  # glColorMaterial: the plan's colours (PlannedObject.colours)
        )
        self._meshes: OrderedDict[tuple, str] = OrderedDict()  # mesh_key -> the page's name
        self._mesh_count = 0
        self._shader: tuple | None = None  # what the page compiled last
        self._uniforms: FramePlan | None = None  # whose bytes the page holds
        self.closed = False

    # --- the contract -------------------------------------------------------------------------

    def info(self) -> BackendInfo:
        try:
            playwright = version("playwright")
        except PackageNotFoundError:  # a session runs, so Playwright imports: only its metadata is missing
            playwright = "unknown"
        return BackendInfo(
            self.name,
            self.adapter,
            driver=f"Chromium {self.session.version}",
            versions={"chromium": self.session.version, "playwright": playwright},
        )

    def draw_plan(self, plan: FramePlan) -> Frame:
        """One round trip for the whole plan: its draw targets (rgba8unorm, rgba32float, the
        G-buffer's two passes) drawn and read back in one call to the page; a frame of more than
        REPLY_BYTES of images comes back in slices of that size after it."""
        if self.closed:
            raise RenderError(f"this {self.name} renderer is closed")
        width, height = plan.size
        draws: list[tuple[str, str, Any, int]] = []  # pass, target, clear colour, samples
        if plan.wants("colour"):
            draws.append(("colour", "rgba8unorm", plan.clear["colour"], plan.samples))
        if plan.wants("float"):
            draws.append(("colour", "rgba32float", plan.clear["float"], plan.samples))
        if plan.wants("gbuffer"):
            clear = plan.clear["gbuffer"]
            draws += [("gbuffer", "gbuffer", clear, 1), ("triangles", "triangles", clear, 1)]
        read, page_ms = self._draw(plan, draws)
        image = float_image = gbuffer = None
        if "rgba8unorm" in read:
            image = np.frombuffer(read["rgba8unorm"][0], dtype=np.uint8).reshape(height, width, 4).copy()
        if "rgba32float" in read:
            float_image = np.frombuffer(read["rgba32float"][0], dtype=np.float32).reshape(height, width, 4).copy()
        if "gbuffer" in read:
            gbuffer = gbuffer_from_bytes(plan.size, *read["gbuffer"], *read["triangles"])
        timing = Timing(wall_ms=0.0, spans={"page": page_ms})
        return Frame(plan, timing, image=image, float_image=float_image, gbuffer=gbuffer)

    # --- life cycle ---------------------------------------------------------------------------

    def close(self) -> None:
        """Free this renderer's device or context in the page (the browser stays for the others)."""
        if not self.closed:
            self.closed = True
            if self.session.alive:
                self.session.call("destroy", self._id)

    # --- what the page is sent -----------------------------------------------------------------

    def shader(self, key: ShaderKey, constants: dict[str, int]) -> dict[str, Any]:
        """The variant as the page's setShader takes it."""
        raise NotImplementedError

    def _meshes_for(self, plan: FramePlan) -> tuple[list[str], dict[str, dict[str, str]], list[str]]:
        """The page's mesh name of every planned object, the meshes the page lacks, and those to
        forget (the least recently drawn beyond MESH_CACHE_SIZE, never one this frame draws)."""
        named: list[str] = []
        upload: dict[str, dict[str, str]] = {}
        for planned in plan.objects:
            name = self._meshes.get(planned.mesh_key)
            if name is None:
                self._mesh_count += 1
                name = self._meshes[planned.mesh_key] = f"mesh {self._mesh_count}"
                upload[name] = _mesh_upload(planned)
            else:
                self._meshes.move_to_end(planned.mesh_key)
            named.append(name)
        forget = []
        while len(self._meshes) > MESH_CACHE_SIZE and next(iter(self._meshes.values())) not in named:
            forget.append(self._meshes.popitem(last=False)[1])
        return named, upload, forget

    def _uniform_bytes(self, plan: FramePlan) -> dict[str, str]:
        """The plan's bytes by binding name (layout.BINDINGS), base64."""
        by_struct = {
            layout.FRAME: plan.frame_bytes(self.depth_range),
            layout.LIGHTS: plan.lights,
            layout.TOON: plan.toon,
            layout.OBJECT: plan.objects_bytes,
        }
        return {b.name: _b64(by_struct[b.struct]) for b in layout.BINDINGS}

    def _draw(
        self, plan: FramePlan, draws: list[tuple[str, str, Any, int]]
    ) -> tuple[dict[str, list[bytes | bytearray]], float]:
        """Each draw (pass, target, clear colour, samples) of a plan and its read-back, in one call
        to the page (and a frame past REPLY_BYTES taken in slices after it): the images read back
        by target, and the page's time drawing and reading."""
        named, upload, forget = self._meshes_for(plan)
        # in the plan's draw order, each with its uniform slot (its index in the scene)
        objects = [{"mesh": named[i], "cull": plan.objects[i].cull, "slot": i} for i in plan.draw_order]
        requested, shown = [], self._shader
        for pass_name, target, clear, samples in draws:
            key = plan.keys[pass_name]
            constants = plan.pipeline_constants(pass_name)
            shader_id = (key, tuple(sorted(constants.items())))
            size = {"width": plan.width, "height": plan.height}
            draw: dict[str, Any] = {
                "draw": {**size, "target": target, "clear": list(clear), "objects": objects, "samples": samples},
                "read": _READS[target],
            }
            if shader_id != shown:  # the page draws with the shader it was given last
                draw["shader"] = self.shader(key, constants)
                shown = shader_id
            requested.append(draw)
        request: dict[str, Any] = {"meshes": upload, "forget": forget, "draws": requested, "replyBytes": REPLY_BYTES}
        if plan is not self._uniforms:  # a plan drawn frame after frame sends its bytes once
            request["uniforms"] = self._uniform_bytes(plan)
        try:
            reply = self.session.call("frame", self._id, request)
            images = self._images(reply)
        except RenderError as error:
            # what the page holds is unknown now: send the shader, the bytes and these meshes again
            self._shader = self._uniforms = None
            for cache_key in [k for k, name in self._meshes.items() if name in upload]:
                del self._meshes[cache_key]
            labels = ", ".join(dict.fromkeys(plan.keys[pass_name].label for pass_name, *_ in draws))
            raise RenderError(f"{self.name}: {labels}: {error}") from None
        self._shader, self._uniforms = shown, plan
        read = {target: found for (_, target, *_), found in zip(draws, images, strict=True)}
        return read, float(reply["drawMs"])

    def _images(self, reply: dict[str, Any]) -> list[list[bytes | bytearray]]:
        """Each draw's read-back images: from the reply, or taken from the page a slice at a time
        when the frame held them back (more than REPLY_BYTES together)."""
        if "images" in reply:
            return [[base64.b64decode(image) for image in draw] for draw in reply["images"]]
        images: list[list[bytes | bytearray]] = []
        index = 0  # the page numbers the held images draw after draw
        for sizes in reply["sizes"]:
            images.append([])
            for size in sizes:
                image = bytearray(size)
                for offset in range(0, size, REPLY_BYTES):
                    piece = base64.b64decode(self.session.call("read", self._id, index, offset, REPLY_BYTES))
                    image[offset : offset + len(piece)] = piece
                images[-1].append(image)
                index += 1
        self.session.call("release", self._id)  # the page's copies: no longer needed
        return images


class WebGPURenderer(BrowserRenderer):
    """``browser-webgpu``: the variant's WGSL, as the wgpu renderer joins it, compiled by Tint."""

    api = "webgpu"
    name = "browser-webgpu"
    shader_language = "wgsl"

    def wgsl(self, key: ShaderKey) -> str:
        """The variant's WGSL (``ShaderKey.source()``), with any test overrides swapped in."""
        return overridden_source(key, self.overrides) if self.overrides else key.source()

    def shader(self, key: ShaderKey, constants: dict[str, int]) -> dict[str, Any]:
        if key.approximation != "exact":
            raise RenderError(f"{key.label}: approximations are the wgpu backend's benchmark only")
        vertex_entry, fragment_entry = key.entry_points
        return {
            "wgsl": self.wgsl(key),
            "vertexEntry": vertex_entry,
            "fragmentEntry": fragment_entry,
            "constants": constants,
            "label": key.label,
            "colours": key.coloured,
        }


class WebGL2Renderer(BrowserRenderer):
    """``browser-webgl2``: the GLSL 330 twin rewritten as GLSL ES 3.00, compiled by ANGLE."""

    api = "webgl2"
    name = "browser-webgl2"
    shader_language = "glsl"

    def shader(self, key: ShaderKey, constants: dict[str, int]) -> dict[str, Any]:
        return {
            "vertex": glsl_es(stage_source(key, "vertex", self.overrides)),
            "fragment": glsl_es(stage_source(key, "fragment", self.overrides)),
        }
