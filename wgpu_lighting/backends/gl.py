"""The OpenGL cross-check renderer: the same frame plan through moderngl on a headless EGL context.

It draws what :class:`wgpu_lighting.backends.wgpu.renderer.Renderer` draws, from the same
:class:`~wgpu_lighting.frame.plan.FramePlan`, so that a difference between the two images is a
difference between the APIs (or a bug in one port):

- the same meshes and the same interleaved float32 vertex buffer (local position, local normal:
  ``PlannedObject.vertices``);
- the same uniform bytes (:mod:`wgpu_lighting.shading.layout`, packed by the plan): the std140
  blocks in ``glsl/bindings.glsl`` are generated from the declaration that generates
  ``wgsl/types.wgsl``; only the Frame's projection differs, built for OpenGL's clip depth
  [-1, 1] (``plan.frame_bytes("negative_one_to_one")``);
- the same shader structure: ``glsl/`` mirrors ``wgsl/`` file by file (same stems, same
  function names, the same bodies up to syntax: tests/shaders/test_twins.py), joined per
  :class:`~wgpu_lighting.shaders.variants.ShaderKey` (the plan's ``keys``) in
  ``variants.FILE_ORDER`` with the dispatch that the WGSL's comes from (``variants.dispatch``);
- the same pipeline state: depth test LESS, each object's cull decision (``PlannedObject.cull``,
  window space), counter-clockwise front faces, linear RGBA8 (no sRGB), the first vertex as the
  provoking vertex (WebGPU's; OpenGL's default is the last).

Images come back top row first, like the wgpu renderer's: OpenGL reads the bottom row first,
so rows are flipped after the read. See docs/api-differences.md for every difference found.

moderngl and EGL are loaded lazily; without them :class:`GLRenderer` raises
:class:`~wgpu_lighting.errors.BackendUnavailable` saying what to install.
"""

from __future__ import annotations

import threading
import weakref
from collections.abc import Mapping
from contextlib import contextmanager, nullcontext
from dataclasses import replace
from typing import Any

import numpy as np

from ..errors import BackendUnavailable, RenderError
from ..frame.plan import SAMPLE_COUNTS, FramePlan, PlannedObject
from ..frame.result import Frame, GBuffer, Timing, triangles_from_primitive_id
from ..shaders.glsl_stage import stage_source
from ..shaders.variants import ShaderKey
from ..shading import layout
from ..shading.transforms import DepthRange
from .contract import CACHED_TARGET_PIXELS, MESA_SUBPIXEL_BITS, BackendInfo, Capabilities, PlanRenderer

INSTALL_EGL = "apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri"
INSTALL_MODERNGL = "pip install 'wgpu-lighting[gl]'"
BLOCK_BINDINGS = {f"{struct.name}Block": point for point, (_, _, struct, _) in enumerate(layout.BINDINGS)}
"""Uniform block -> binding point, in layout.BINDINGS order (GLSL 330 cannot say it in the shader)."""
MESH_CACHE_SIZE = 64
FLOAT_DTYPES = {"rgba32float": "f4", "rgba16float": "f2"}
"""The float formats a plan may ask for and the moderngl texture dtypes that match them."""
GBUFFER_TARGETS = ("f4", "f4", "f4")
"""The G-buffer pass's targets: position and object, normal and facing, gl_PrimitiveID + 1
(rgba32float: exact below 2^24, as the triangle index needs)."""


def _import_moderngl():
    try:
        import moderngl
    except ImportError as error:
        raise BackendUnavailable(f"moderngl is not installed ({error}); {INSTALL_MODERNGL}") from None
    return moderngl


def _release_context(ctx) -> None:
    """Free an OpenGL context and every object made in it (buffers, programs, framebuffers)."""
    ctx.__enter__()  # release this context's objects, not those of whichever is current
    ctx.release()


class GLRenderer(PlanRenderer):
    """Draws frame plans with the GLSL ports on one headless OpenGL context (EGL, core 3.3+).

    ``overrides`` maps a GLSL module name (a file stem, or ``<dispatch>``) to replacement text:
    tests use it to plant a known bug and prove the cross-check catches it. Production code
    passes none.

    The context is freed by :meth:`close` (``with GLRenderer() as r:``) or, failing that, when
    the renderer is collected. It stays current on the thread that made it (see ``_current``),
    so a GLRenderer draws on that thread only: another thread gets a RenderError, not the
    garbage EGL would give it; drawing also takes :attr:`lock`."""

    name = "moderngl"
    DEPTH_RANGE: DepthRange = "negative_one_to_one"  # OpenGL's clip depth; a test subclass feeds WebGPU's to show why

    def __init__(self, *, overrides: Mapping[str, str] | None = None):
        moderngl = _import_moderngl()
        self._mgl = moderngl
        try:
            self.ctx = moderngl.create_standalone_context(backend="egl", require=330)
        except Exception as error:  # moderngl raises plain Exceptions for EGL failures
            raise BackendUnavailable(
                f"cannot create a headless OpenGL 3.3 context through EGL ({error}); "
                f"install Mesa's EGL and GL drivers: {INSTALL_EGL}"
            ) from None
        # A context holds about 5 MB of driver memory that Python's collector does not see.
        self._release = weakref.finalize(self, _release_context, self.ctx)
        self._release.atexit = False  # at exit the process frees it; EGL may be gone by then
        self.lock = threading.RLock()
        self._thread = threading.get_ident()
        self.overrides = dict(overrides or {})
        adapter, driver = self.ctx.info["GL_RENDERER"], self.ctx.info["GL_VERSION"]
        self.description = f"{adapter} ({driver})"
        self._info = BackendInfo(self.name, adapter, driver, {"moderngl": moderngl.__version__})
        self.capabilities = Capabilities(
            outputs=frozenset({"colour", "float", "gbuffer"}),
            float_formats=tuple(FLOAT_DTYPES),
            gbuffer_formats=("rgba32float",),
            triangles=True,  # gl_PrimitiveID, from the G-buffer pass itself
            sample_counts=tuple(n for n in SAMPLE_COUNTS if n <= int(self.ctx.max_samples)),
            multisampled_formats=frozenset({"rgba8unorm", *FLOAT_DTYPES}),
            subpixel_bits=MESA_SUBPIXEL_BITS,  # llvmpipe
            shader_language="glsl",
            max_size=int(self.ctx.info["GL_MAX_TEXTURE_SIZE"]),
            color_material=True,  # glColorMaterial: the plan's colours (PlannedObject.colours)
        )
        # WebGPU takes flat-interpolated values from a triangle's first vertex; OpenGL's default
        # is the last. No variant interpolates flat today; this keeps any future one identical.
        self.ctx.provoking_vertex = moderngl.FIRST_VERTEX_CONVENTION
        self._programs: dict[ShaderKey, Any] = {}
        self._meshes: dict[tuple, tuple[Any, Any]] = {}
        self._vaos: dict[tuple, Any] = {}
        self._colour_buffers: dict[tuple, Any] = {}
        self._targets: dict[tuple, Any] = {}
        self._frame = self.ctx.buffer(reserve=layout.FRAME.size)
        self._lights = self.ctx.buffer(reserve=layout.LIGHTS.size)
        self._toon = self.ctx.buffer(reserve=layout.TOON.size)
        self._objects = self.ctx.buffer(reserve=layout.OBJECT_STRIDE * 4)
        self.programs_built = 0

    def info(self) -> BackendInfo:
        return self._info

    # --- life cycle ---------------------------------------------------------------------------

    def close(self) -> None:
        """Free the context now (otherwise when the renderer is collected); closing twice is fine."""
        with getattr(self, "lock", nullcontext()):
            if getattr(self, "ctx", None) is not None:
                self.ctx = None
                self._release()

    def _live(self):
        if self.ctx is None:
            raise RenderError("this GLRenderer is closed")
        return self.ctx

    @contextmanager
    def _current(self):
        """Make this context current on the calling thread, and leave it so.

        moderngl's ``with ctx:`` restores on exit whatever was current before, which may be a
        context since destroyed (another GLRenderer closed, or wgpu's OpenGL adapter); restoring
        that crashes. So the context is only ever made current, never "un-made", and so it
        cannot be made current on another thread (EGL refuses, and the draw reads garbage)."""
        ctx = self._live()
        if threading.get_ident() != self._thread:
            raise RenderError("a GLRenderer draws on the thread that made it; make one GLRenderer per thread")
        ctx.__enter__()
        yield ctx

    # --- caches -------------------------------------------------------------------------------

    def program(self, key: ShaderKey):
        """The linked program of a variant, built once per renderer."""
        program = self._programs.get(key)
        if program is None:
            with self._current():
                program = self._build_program(key)
            self._programs[key] = program
            self.programs_built += 1
        return program

    def _build_program(self, key: ShaderKey):
        vs, fs = stage_source(key, "vertex", self.overrides), stage_source(key, "fragment", self.overrides)
        try:
            program = self.ctx.program(vertex_shader=vs, fragment_shader=fs)
        except Exception as error:
            raise RenderError(f"GLSL of {key.label} does not compile: {error}") from error
        for block, point in BLOCK_BINDINGS.items():
            if block in program:
                program[block].binding = point
        return program

    def _mesh(self, planned: PlannedObject) -> tuple[Any, Any]:
        """The vertex and index buffers of a planned mesh, uploaded once per mesh_key."""
        entry = self._meshes.get(planned.mesh_key)
        if entry is None:
            ctx = self._live()
            entry = (ctx.buffer(planned.vertices), ctx.buffer(planned.indices))
            if len(self._meshes) >= MESH_CACHE_SIZE:
                old_key = next(iter(self._meshes))
                vbo, ibo = self._meshes.pop(old_key)
                for vao_key in [k for k in self._vaos if k[1] == old_key]:
                    self._vaos.pop(vao_key).release()
                vbo.release()
                ibo.release()
                colours = self._colour_buffers.pop(old_key, None)
                if colours is not None:
                    colours.release()
            self._meshes[planned.mesh_key] = entry
        return entry

    def _vao(self, program, planned: PlannedObject):
        vbo, ibo = self._mesh(planned)
        vao_key = (program.glo, planned.mesh_key)
        vao = self._vaos.get(vao_key)
        if vao is None:
            attributes = [a for a in ("p_local", "n_local") if a in program]
            formats = {"p_local": "3f", "n_local": "3f"}
            layout_text = " ".join(formats[a] if a in attributes else "12x" for a in ("p_local", "n_local"))
            buffers = [(vbo, layout_text, *attributes)]
            if "colour" in program:  # a colour material's variant: the colour array, a buffer of its own
                colours = self._colour_buffers.get(planned.mesh_key)
                if colours is None:
                    colours = self._colour_buffers[planned.mesh_key] = self._live().buffer(planned.colours)
                buffers.append((colours, "3f", "colour"))
            vao = self._live().vertex_array(program, buffers, index_buffer=ibo, index_element_size=4)
            self._vaos[vao_key] = vao
        return vao

    def _framebuffer(self, size: tuple[int, int], dtypes: tuple[str, ...], msaa: int):
        """(draw framebuffer, read framebuffer): a multisampled one resolves into the second."""
        cache_key = (size, dtypes, msaa)
        fbos = self._targets.get(cache_key)
        if fbos is None:
            ctx = self._live()
            resolved = [ctx.texture(size, 4, dtype=d) for d in dtypes]
            read = ctx.framebuffer(color_attachments=resolved, depth_attachment=ctx.depth_renderbuffer(size))
            if msaa > 1:
                colour = [ctx.renderbuffer(size, 4, samples=msaa, dtype=d) for d in dtypes]
                draw = ctx.framebuffer(
                    color_attachments=colour, depth_attachment=ctx.depth_renderbuffer(size, samples=msaa)
                )
            else:
                draw = read
            fbos = (draw, read)
            self._targets[cache_key] = fbos
        return fbos

    def _upload(self, plan: FramePlan) -> None:
        """The plan's uniform bytes into the frame's blocks, bound to their points."""
        self._frame.write(plan.frame_bytes(self.DEPTH_RANGE))
        self._lights.write(plan.lights)
        self._toon.write(plan.toon)
        if len(plan.objects_bytes) > self._objects.size:
            self._objects.release()
            self._objects = self._live().buffer(reserve=len(plan.objects_bytes))
        self._objects.write(plan.objects_bytes)
        self._frame.bind_to_uniform_block(BLOCK_BINDINGS["FrameBlock"])
        self._lights.bind_to_uniform_block(BLOCK_BINDINGS["LightsBlock"])
        self._toon.bind_to_uniform_block(BLOCK_BINDINGS["ToonBlock"])

    # --- drawing ------------------------------------------------------------------------------

    def draw_plan(self, plan: FramePlan) -> Frame:
        """Every output of the plan, one pass each: colour into RGBA8, float into the plan's
        float format (both at plan.samples), the G-buffer into GBUFFER_TARGETS at one sample."""
        image = float_image = gbuffer = None
        # Make the context current first: anything else in the process that touches EGL (wgpu
        # enumerating its OpenGL adapter, for one) leaves its own context current on this thread.
        with self.lock, self._current():
            self._upload(plan)
            if plan.wants("colour"):
                (image,) = self._draw_pass(plan, plan.keys["colour"], ("f1",), plan.samples, plan.clear["colour"])
            if plan.wants("float"):
                dtypes = (FLOAT_DTYPES[plan.float_format],)
                (float_image,) = self._draw_pass(plan, plan.keys["colour"], dtypes, plan.samples, plan.clear["float"])
            if plan.wants("gbuffer"):
                position_object, normal_facing, recorded = self._draw_pass(
                    plan, plan.keys["gbuffer"], GBUFFER_TARGETS, 1, plan.clear["gbuffer"]
                )
                decoded = GBuffer.from_targets(position_object, normal_facing)
                gbuffer = replace(decoded, triangle=triangles_from_primitive_id(recorded, decoded.covered))
        # wall_ms is render_plan's: it times the whole call
        return Frame(plan, Timing(wall_ms=0.0), image=image, float_image=float_image, gbuffer=gbuffer)

    def _draw_pass(
        self,
        plan: FramePlan,
        key: ShaderKey,
        dtypes: tuple[str, ...],
        msaa: int,
        clear: tuple[float, float, float, float],
    ) -> list[np.ndarray]:
        ctx = self._live()
        width, height = plan.size
        program = self.program(key)
        vaos = [self._vao(program, planned) for planned in plan.objects]
        draw, read = self._framebuffer(plan.size, dtypes, msaa)
        draw.use()
        ctx.viewport = (0, 0, width, height)
        ctx.enable_only(self._mgl.DEPTH_TEST)  # no blending; culling per object below, as the wgpu pipelines
        ctx.depth_func = "<"
        ctx.front_face = "ccw"
        draw.clear(*clear, depth=1.0)
        for index in plan.draw_order:
            planned = plan.objects[index]
            # the plan's window-space cull as glEnable(GL_CULL_FACE) + glCullFace (the wgpu pipelines' cull mode)
            if planned.cull == "none":
                ctx.disable(self._mgl.CULL_FACE)
            else:
                ctx.enable(self._mgl.CULL_FACE)
                ctx.cull_face = planned.cull
            self._objects.bind_to_uniform_block(
                BLOCK_BINDINGS["ObjectBlock"], offset=planned.index * layout.OBJECT_STRIDE, size=layout.OBJECT.size
            )
            vaos[index].render(self._mgl.TRIANGLES)
        if msaa > 1:
            ctx.copy_framebuffer(read, draw)  # resolves the samples, as WebGPU's resolve target
        images = []
        for i, dtype in enumerate(dtypes):
            data = read.read(components=4, dtype=dtype, attachment=i)
            channel = {"f1": np.uint8, "f2": np.float16, "f4": np.float32}[dtype]
            image = np.frombuffer(data, dtype=channel).reshape(height, width, 4)[::-1]  # OpenGL: bottom row first
            images.append(np.ascontiguousarray(image, dtype=np.float32 if dtype == "f2" else channel))
        if width * height > CACHED_TARGET_PIXELS:
            self._release_framebuffers((plan.size, dtypes, msaa))
        err = ctx.error
        if err != "GL_NO_ERROR":
            raise RenderError(f"OpenGL reported {err} while drawing {key.label}")
        return images

    def release_targets(self) -> None:
        """Release every frame's cached framebuffers; the next frame of a size makes its own again
        (CACHED_TARGET_PIXELS)."""
        with self.lock, self._current():
            for cache_key in list(self._targets):
                self._release_framebuffers(cache_key)

    def _release_framebuffers(self, cache_key: tuple) -> None:
        """Release one frame's framebuffers and their attachments, and forget them (CACHED_TARGET_PIXELS)."""
        fbos = self._targets.pop(cache_key, None)
        if fbos is None:
            return
        # moderngl remembers the bound framebuffer by its GL name and skips binding a new one of
        # the same name, which OpenGL reuses once this is released: bind the default one first
        self._live().detect_framebuffer(0).use()
        for fbo in {id(f): f for f in fbos}.values():
            attachments = [*fbo.color_attachments, fbo.depth_attachment]
            fbo.release()
            for attachment in attachments:
                if attachment is not None:
                    attachment.release()
