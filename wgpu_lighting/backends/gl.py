"""The OpenGL cross-check renderer: the same scenes through moderngl on a headless EGL context.

It draws what :class:`wgpu_lighting.backends.wgpu.renderer.Renderer` draws, from the same inputs, so that a
difference between the two images is a difference between the APIs (or a bug in one port):

- the same meshes (:func:`wgpu_lighting.scene.meshes.resolve_mesh`) and the same interleaved
  float32 vertex buffer (local position, local normal);
- the same float64 matrices and lights (:mod:`wgpu_lighting.shading.transforms`), except the
  projection, built for OpenGL's clip depth [-1, 1] (``depth="negative_one_to_one"``);
- the same uniform bytes (:mod:`wgpu_lighting.shading.layout`): the std140 blocks in ``glsl/bindings.glsl``
  are generated from the declaration that generates ``wgsl/types.wgsl``;
- the same shader structure: ``glsl/`` mirrors ``wgsl/`` file by file (same stems, same
  function names, the same bodies up to syntax: tests/crosscheck/test_twins.py), joined per
  :class:`~wgpu_lighting.shaders.variants.ShaderKey` in ``variants.FILE_ORDER`` with the
  dispatch that the WGSL's comes from (``variants.dispatch``);
- the same pipeline state: depth test LESS, each object's ``cull`` (``geometry.topology.window_cull``),
  counter-clockwise front faces, linear RGBA8 (no sRGB), the first vertex as the provoking
  vertex (WebGPU's; OpenGL's default is the last).

Images come back top row first, like the wgpu renderer's: OpenGL reads the bottom row first,
so rows are flipped after the read. See docs/api-differences.md for every difference found.

moderngl and EGL are loaded lazily; without them :class:`GLRenderer` raises
:class:`~wgpu_lighting.errors.BackendUnavailable` saying what to install.
"""

from __future__ import annotations

import threading
import time
import weakref
from collections.abc import Mapping, Sequence
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import BackendUnavailable, RenderError, image_size
from ..geometry.mesh import Mesh
from ..geometry.topology import window_cull
from ..scene.meshes import mesh_key, resolve_mesh
from ..scene.model import Scene, SceneObject, require_scene
from ..shaders.glsl_stage import stage_source
from ..shaders.variants import ShaderKey
from ..shading import layout
from ..shading.transforms import DepthRange, object_matrices

INSTALL_EGL = "apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri"
INSTALL_MODERNGL = "pip install moderngl"
BLOCK_BINDINGS = {f"{struct.name}Block": point for point, (_, _, struct, _) in enumerate(layout.BINDINGS)}
"""Uniform block -> binding point, in layout.BINDINGS order (GLSL 330 cannot say it in the shader)."""
SAMPLE_COUNTS = (1, 4)
MESH_CACHE_SIZE = 64
FLOAT_FORMATS = {"rgba32float": "f4", "rgba16float": "f2"}
"""The wgpu renderer's float formats and the moderngl texture dtypes that match them."""


@dataclass
class Timing:
    """The last frame's wall time in milliseconds (call to returned array), as the wgpu
    renderer's ``last_timing``; OpenGL timer queries are not used, so ``gpu_ms`` is None."""

    wall_ms: float
    gpu_ms: float | None = None


# --- the renderer -------------------------------------------------------------------------------


@dataclass(frozen=True)
class GLGBuffer:
    """The fields of :class:`wgpu_lighting.backends.wgpu.renderer.GBuffer` (same meaning, top row first), plus
    ``triangle``: the triangle's index in its object's mesh (-1 where not covered), from
    gl_PrimitiveID, which the per-vertex reference needs."""

    position: np.ndarray
    normal: np.ndarray
    facing: np.ndarray
    covered: np.ndarray
    object_index: np.ndarray
    triangle: np.ndarray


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


class GLRenderer:
    """Draws scenes with the GLSL ports on one headless OpenGL context (EGL, core 3.3+).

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
        self.description = f"{self.ctx.info['GL_RENDERER']} ({self.ctx.info['GL_VERSION']})"
        # WebGPU takes flat-interpolated values from a triangle's first vertex; OpenGL's default
        # is the last. No variant interpolates flat today; this keeps any future one identical.
        self.ctx.provoking_vertex = moderngl.FIRST_VERTEX_CONVENTION
        self.max_samples = int(self.ctx.max_samples)
        self._programs: dict[ShaderKey, Any] = {}
        self._meshes: dict[tuple, tuple[Mesh, Any, Any]] = {}
        self._vaos: dict[tuple, Any] = {}
        self._targets: dict[tuple, Any] = {}
        self._frame = self.ctx.buffer(reserve=layout.FRAME.size)
        self._lights = self.ctx.buffer(reserve=layout.LIGHTS.size)
        self._toon = self.ctx.buffer(reserve=layout.TOON.size)
        self._objects = self.ctx.buffer(reserve=layout.OBJECT_STRIDE * 4)
        self.programs_built = 0
        self.last_timing: Timing | None = None

    # --- life cycle ---------------------------------------------------------------------------

    def close(self) -> None:
        """Free the context now (otherwise when the renderer is collected); closing twice is fine."""
        with getattr(self, "lock", nullcontext()):
            if getattr(self, "ctx", None) is not None:
                self.ctx = None
                self._release()

    def __enter__(self) -> GLRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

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

    def _mesh(self, obj: SceneObject, base_dir: str | None) -> tuple[Mesh, Any, Any]:
        cache_key = mesh_key(obj, base_dir)
        entry = self._meshes.get(cache_key)
        if entry is None:
            mesh = resolve_mesh(obj, base_dir)
            normals = mesh.normals if mesh.normals is not None else np.zeros_like(mesh.positions)
            interleaved = np.ascontiguousarray(np.hstack([mesh.positions, normals]).astype(np.float32))
            ctx = self._live()
            entry = (
                mesh,
                ctx.buffer(interleaved.tobytes()),
                ctx.buffer(np.ascontiguousarray(mesh.indices, dtype=np.uint32).tobytes()),
            )
            if len(self._meshes) >= MESH_CACHE_SIZE:
                old_key = next(iter(self._meshes))
                _, vbo, ibo = self._meshes.pop(old_key)
                for vao_key in [k for k in self._vaos if k[1] == old_key]:
                    self._vaos.pop(vao_key).release()
                vbo.release()
                ibo.release()
            self._meshes[cache_key] = entry
        return entry

    def _vao(self, program, obj: SceneObject, base_dir: str | None):
        _, vbo, ibo = self._mesh(obj, base_dir)
        vao_key = (program.glo, mesh_key(obj, base_dir))
        vao = self._vaos.get(vao_key)
        if vao is None:
            attributes = [a for a in ("p_local", "n_local") if a in program]
            formats = {"p_local": "3f", "n_local": "3f"}
            layout_text = " ".join(formats[a] if a in attributes else "12x" for a in ("p_local", "n_local"))
            vao = self._live().vertex_array(
                program, [(vbo, layout_text, *attributes)], index_buffer=ibo, index_element_size=4
            )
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

    def _upload(self, scene: Scene, aspect: float) -> None:
        self._frame.write(layout.pack_frame(scene, aspect, self.DEPTH_RANGE))
        self._lights.write(layout.pack_lights(scene))
        self._toon.write(layout.pack_toon(scene.lighting))
        objects = layout.pack_objects(scene)
        if len(objects) > self._objects.size:
            self._objects.release()
            self._objects = self._live().buffer(reserve=len(objects))
        self._objects.write(objects)

    # --- drawing ------------------------------------------------------------------------------

    def _draw(
        self,
        scene: Scene,
        size,
        key: ShaderKey,
        dtypes: tuple[str, ...],
        msaa: int,
        clear: tuple[float, float, float, float],
        base_dir,
    ) -> list[np.ndarray]:
        # Make the context current first: anything else in the process that touches EGL (wgpu
        # enumerating its OpenGL adapter, for one) leaves its own context current on this thread.
        start = time.perf_counter()
        with self.lock, self._current():
            images = self._draw_current(scene, size, key, dtypes, msaa, clear, base_dir)
        self.last_timing = Timing((time.perf_counter() - start) * 1e3)
        return images

    def _draw_current(
        self,
        scene: Scene,
        size,
        key: ShaderKey,
        dtypes: tuple[str, ...],
        msaa: int,
        clear: tuple[float, float, float, float],
        base_dir,
    ) -> list[np.ndarray]:
        if msaa not in SAMPLE_COUNTS or msaa > self.max_samples:
            raise RenderError(f"msaa {msaa!r} is not supported; use 1 or 4")
        width, height = image_size(size, int(self._live().info["GL_MAX_TEXTURE_SIZE"]), "GL_MAX_TEXTURE_SIZE")
        ctx = self._live()
        base = str(base_dir) if base_dir is not None else None
        program = self.program(key)
        vaos = [self._vao(program, obj, base) for obj in scene.objects]
        self._upload(scene, width / height)
        draw, read = self._framebuffer((width, height), dtypes, msaa)
        draw.use()
        ctx.viewport = (0, 0, width, height)
        ctx.enable_only(self._mgl.DEPTH_TEST)  # no blending; culling per object below, as the wgpu pipelines
        ctx.depth_func = "<"
        ctx.front_face = "ccw"
        draw.clear(*clear, depth=1.0)
        self._frame.bind_to_uniform_block(BLOCK_BINDINGS["FrameBlock"])
        self._lights.bind_to_uniform_block(BLOCK_BINDINGS["LightsBlock"])
        self._toon.bind_to_uniform_block(BLOCK_BINDINGS["ToonBlock"])
        for i, (obj, vao) in enumerate(zip(scene.objects, vaos, strict=True)):
            # SceneObject.cull as glEnable(GL_CULL_FACE) + glCullFace (the wgpu renderer's rule)
            view_from_local, _, mirrored = object_matrices(scene, obj)
            cull = window_cull(obj.cull, self._mesh(obj, base)[0], view_from_local, mirrored, scene.camera.near)
            if cull == "none":
                ctx.disable(self._mgl.CULL_FACE)
            else:
                ctx.enable(self._mgl.CULL_FACE)
                ctx.cull_face = cull
            self._objects.bind_to_uniform_block(
                BLOCK_BINDINGS["ObjectBlock"], offset=i * layout.OBJECT_STRIDE, size=layout.OBJECT.size
            )
            vao.render(self._mgl.TRIANGLES)
        if msaa > 1:
            ctx.copy_framebuffer(read, draw)  # resolves the samples, as WebGPU's resolve target
        images = []
        for i, dtype in enumerate(dtypes):
            data = read.read(components=4, dtype=dtype, attachment=i)
            channel = {"f1": np.uint8, "f2": np.float16, "f4": np.float32}[dtype]
            image = np.frombuffer(data, dtype=channel).reshape(height, width, 4)[::-1]  # OpenGL: bottom row first
            images.append(np.ascontiguousarray(image, dtype=np.float32 if dtype == "f2" else channel))
        err = ctx.error
        if err != "GL_NO_ERROR":
            raise RenderError(f"OpenGL reported {err} while drawing {key.label}")
        return images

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
        key = ShaderKey.for_scene(scene, all_features=all_features)
        (image,) = self._draw(scene, size, key, ("f1",), msaa, scene.background, base_dir)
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
    ) -> np.ndarray:
        """The scene as (H, W, 4) float32 from an RGBA32F (or RGBA16F) target, unclamped like the
        wgpu one."""
        require_scene(scene)
        if format not in FLOAT_FORMATS:
            raise RenderError(f"format {format!r} is not one of {tuple(FLOAT_FORMATS)}")
        key = ShaderKey.for_scene(scene, all_features=all_features)
        (image,) = self._draw(scene, size, key, (FLOAT_FORMATS[format],), msaa, scene.background, base_dir)
        return image

    def render_gbuffer(
        self, scene: Scene, size: Sequence[int] = (256, 256), *, base_dir: str | Path | None = None
    ) -> GLGBuffer:
        """View-space position and normal of every pixel the per-pixel pass shades, plus the
        triangle index (see :class:`GLGBuffer`)."""
        require_scene(scene)
        key = ShaderKey.gbuffer()
        position_object, normal_facing, triangle = self._draw(
            scene, size, key, ("f4", "f4", "f4"), 1, (0.0, 0.0, 0.0, 0.0), base_dir
        )
        covered = position_object[..., 3] > 0.0
        return GLGBuffer(
            position=position_object[..., :3],
            normal=normal_facing[..., :3],
            facing=normal_facing[..., 3] > 0.0,
            covered=covered,
            object_index=np.where(covered, position_object[..., 3].astype(np.int64) - 1, -1),
            triangle=np.where(covered, triangle[..., 0].astype(np.int64) - 1, -1),
        )
