"""The fixed-function backend: OpenGL's own lighting (glLight, glMaterial), with no shader of ours.

The first of the three generations the lecture compares (glLight calls, GLSL uniforms, WGSL
structs). Mesa still implements the fixed-function pipeline of OpenGL 2.1 (specification
section 2.14.1, docs/spec.md section 2) in a compatibility-profile context, so this renderer draws a
scene only by setting that state, as an OpenGL program of the lecture's time did:

- the projection (OpenGL's clip depth [-1, 1]) on GL_PROJECTION; on GL_MODELVIEW the view
  matrix, then ``glLightfv(GL_POSITION / GL_SPOT_DIRECTION)`` with the scene's world-space
  values, so that OpenGL moves them into eye space itself; then per object view_from_local
  (the view times the model matrix, multiplied in float64: see :func:`object_calls`);
- ``glMaterialfv`` front and back, ``GL_LIGHT_MODEL_AMBIENT``, ``GL_LIGHT_MODEL_LOCAL_VIEWER``,
  ``GL_LIGHT_MODEL_TWO_SIDE``, ``GL_NORMALIZE``, ``glShadeModel(GL_SMOOTH)``;
- vertex arrays of local positions and normals (``glVertexPointer``, ``glNormalPointer``) into
  the plan's interleaved vertices (``PlannedObject.vertices``, 24 bytes a vertex);
- a colour material as OpenGL's own: ``glColorMaterial(GL_FRONT_AND_BACK, mode)`` with
  ``glEnable(GL_COLOR_MATERIAL)`` and a colour array (``glColorPointer``) into the plan's
  vertex colours (``PlannedObject.colours``);
- each object's cull decision as ``glCullFace`` in the lighting's sense
  (``PlannedObject.lighting_cull``), with ``glFrontFace(GL_CW)`` under a mirroring model-view
  (the faces the lighting calls front stay front, for culling and two-sided light);
- an offscreen framebuffer object, read back top row first (OpenGL reads the bottom row first).

What the fixed function has is what it can draw: lighting per vertex, Blinn-Phong's half
vector (Lambert: a black specular), shininess and spot exponent in [0, 128], GL_MAX_LIGHTS
lights. :func:`refusal` names the field of any other scene and why. It has no G-buffer of its
own (its capabilities' outputs are colour and float): the cross-check judges it on another
backend's (verify/crosscheck.py).

Every state call comes from :func:`frame_calls` and :func:`object_calls`, lists of
:class:`Call` that this renderer executes and :func:`c_text` prints as the C a lecturer writes,
so the printed calls are the ones that ran.

The context: PyOpenGL on Mesa's surfaceless EGL platform (``PYOPENGL_PLATFORM=egl``, set before
OpenGL is first imported), ``EGL_OPENGL_API``, a compatibility-profile context. The EGL display
is shared with every other EGL user in the process (moderngl, wgpu's OpenGL adapter): it is
never terminated here, and the context is made current before each draw and left current,
as :class:`~wgpu_lighting.backends.gl.GLRenderer` does.
"""

from __future__ import annotations

import ctypes
import os
import threading
import weakref
from collections.abc import Sequence
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import BackendUnavailable, RenderError, SceneError
from ..frame.plan import SAMPLE_COUNTS, FramePlan, PlannedObject, plan_frame
from ..frame.result import Frame, Timing
from ..scene.meshes import resolve_mesh
from ..scene.model import DirectionalLight, Material, PointLight, Scene, SpotLight
from ..shading.reference import ATTENUATION_MIN_DENOMINATOR
from ..shading.transforms import clip_from_view, model_matrix, view_from_world
from .contract import MESA_SUBPIXEL_BITS, BackendInfo, Capabilities, PlanRenderer

INSTALL = "pip install 'wgpu-lighting[fixed-function]'; apt-get install libopengl0 libegl1 libegl-mesa0 libgl1-mesa-dri"
GL_RANGE_MAX = 128.0
"""The fixed function's largest shininess and spot exponent (larger is GL_INVALID_VALUE)."""
SINGULAR = 1e-7
"""A model matrix whose smallest singular value is at most this times its largest has, in
float32, no inverse transpose for the fixed function to move normals with."""
EGL_PLATFORM_SURFACELESS_MESA = 0x31DD
FLOAT_INTERNAL_FORMATS = {"rgba32float": "GL_RGBA32F", "rgba16float": "GL_RGBA16F"}
"""The float formats a plan may ask for and the renderbuffer formats that hold them."""
VERTEX_STRIDE = 24
NORMAL_OFFSET = 12
"""PlannedObject.vertices' layout: float32 position then normal, 24 bytes a vertex."""
CAMERA_RELATIVE_BEYOND = 2.0**12
"""World coordinates (of the eye or a light) beyond which lights are placed relative to the eye.
Mesa moves GL_POSITION by the modelview in float32, whose spacing at 4096 is 2^-12: beyond it the
view's translation cancels against the light's position with too few digits left
(hard_far_from_origin). There ``light - eye`` is taken in float64 and only the view's rotation is
loaded, as fixed-function programs far from the origin placed their lights."""
LIGHT_ON_VERTEX = 1e-9
"""A light this close to a vertex (relative to the light's distance from the origin, at least
1) sits on it: d = 0, where the fixed function normalises a zero vector."""


# --- what the fixed function can draw -------------------------------------------------------------


def refusal(scene: Scene, max_lights: int = 8, base_dir: str | Path | None = None) -> SceneError | None:
    """Why the fixed function cannot draw ``scene`` (a SceneError naming the field), or None.
    ``base_dir`` resolves mesh files: two refusals look at the vertices, where it lights."""
    lighting = scene.lighting
    if lighting.frequency != "per_vertex":
        return SceneError(
            "lighting.frequency",
            f"{lighting.frequency}: the fixed function lights per vertex only "
            "(its per-vertex form: render --frequency per_vertex, compare --per-vertex)",
        )
    if lighting.model == "phong":
        return SceneError(
            "lighting.model", "phong: the fixed function's specular term uses the half vector (Blinn-Phong)"
        )
    if lighting.model == "toon":
        return SceneError("lighting.model", "toon: the fixed function has no bands; they need a fragment shader")
    if lighting.model == "lambert" and lighting.color_material == "specular":
        return SceneError(
            "lighting.color_material",
            '"specular" under lambert: the fixed function draws Lambert as a black specular material, '
            "and GL_SPECULAR colour material would put the colour back into that term",
        )
    if lighting.color_material in ("diffuse", "ambient_and_diffuse"):
        for i, obj in enumerate(scene.objects):
            for field, material in (("material", obj.material), ("back_material", obj.back)):
                if material.alpha != 1.0:
                    return SceneError(
                        f"objects[{i}].{field}.alpha",
                        f"{material.alpha:g}: a GL_DIFFUSE colour material takes the diffuse alpha from the "
                        "colour array, whose colours are opaque (RGB), where our shaders keep the material's alpha",
                    )
    for i, obj in enumerate(scene.objects):
        singular = np.linalg.svd(model_matrix(obj)[:3, :3], compute_uv=False)
        if not singular[-1] > SINGULAR * singular[0]:
            return SceneError(
                f"objects[{i}].model",
                "is singular: the fixed function moves normals by the inverse transpose of the modelview, "
                "which it has not (our renderers use the cofactor matrix)",
            )
    if len(scene.lights) > max_lights:
        return SceneError("lights", f"has {len(scene.lights)} lights; GL_MAX_LIGHTS is {max_lights}")
    if lighting.model == "blinn_phong":
        for i, obj in enumerate(scene.objects):
            sides = [("material", obj.material)]
            if lighting.two_sided and obj.back_material is not None:
                sides.append(("back_material", obj.back_material))
            for field, material in sides:
                if material.shininess > GL_RANGE_MAX:
                    return SceneError(
                        f"objects[{i}].{field}.shininess",
                        f"{material.shininess:g} is above 128, the fixed function's range (GL_INVALID_VALUE)",
                    )
    for i, light in enumerate(scene.lights):
        if isinstance(light, SpotLight) and light.spot_cutoff != 180.0 and light.spot_exponent > GL_RANGE_MAX:
            return SceneError(
                f"lights[{i}].spot_exponent",
                f"{light.spot_exponent:g} is above 128, the fixed function's range (GL_INVALID_VALUE)",
            )
    return _guard_refusal(scene, base_dir)


def _guard_refusal(scene: Scene, base_dir: str | Path | None) -> SceneError | None:
    """Where the fixed function, lacking two guards of ours, has no value the equation can give:
    a light on a vertex (d = 0; we take L = N) and an attenuation denominator below our floor
    (we cap the factor at 1e6; it divides by nearly zero). Both are judged at the vertices,
    since the fixed function lights there."""
    for i, light in enumerate(scene.lights):
        if isinstance(light, DirectionalLight):
            continue
        p_light = np.asarray(light.position, dtype=np.float64)
        k0, k1, k2 = light.attenuation
        for j, obj in enumerate(scene.objects):
            p_world = resolve_mesh(obj, base_dir).positions @ model_matrix(obj)[:3, :3].T + model_matrix(obj)[:3, 3]
            d = np.linalg.norm(p_world - p_light, axis=1)
            if d.size == 0:
                continue
            if d.min() <= LIGHT_ON_VERTEX * max(1.0, float(np.linalg.norm(p_light))):
                return SceneError(
                    f"lights[{i}].position",
                    f"lies on a vertex of objects[{j}] (d = 0): the fixed function normalises the zero "
                    "vector there, where our renderers take L = N",
                )
            denominator = float((k0 + k1 * d + k2 * d * d).min())
            if denominator < ATTENUATION_MIN_DENOMINATOR:
                return SceneError(
                    f"lights[{i}].attenuation",
                    f"k0 + k1 d + k2 d^2 falls to {denominator:.3g} at a vertex of objects[{j}], below "
                    f"{ATTENUATION_MIN_DENOMINATOR:g}: our renderers cap the factor at "
                    f"{1 / ATTENUATION_MIN_DENOMINATOR:g}, the fixed function does not",
                )
    return None


# --- the state, as calls ------------------------------------------------------------------------


@dataclass(frozen=True)
class Matrix:
    """A 4x4 float64 matrix argument (rows, numpy order) shown by name: OpenGL takes columns."""

    name: str
    value: np.ndarray

    def columns(self) -> list[float]:
        return [float(v) for v in np.asarray(self.value, dtype=np.float64).T.ravel()]


@dataclass(frozen=True)
class Call:
    """One OpenGL call: its name and arguments; a str starting ``GL_`` is the constant of that name."""

    function: str
    args: tuple[Any, ...]


def _vec(values: Sequence[float], w: float | None = None) -> tuple[float, ...]:
    out = tuple(float(v) for v in values)
    return out + (float(w),) if w is not None else out


def needs_camera_relative_lights(scene: Scene) -> bool:
    """Whether the eye or a point or spot light lies beyond CAMERA_RELATIVE_BEYOND."""
    points = [scene.camera.eye] + [light.position for light in scene.lights if not isinstance(light, DirectionalLight)]
    return float(np.abs(np.asarray(points, dtype=np.float64)).max()) > CAMERA_RELATIVE_BEYOND


def frame_calls(scene: Scene, aspect: float, *, camera_relative: bool | None = None) -> list[Call]:
    """The state of one frame: projection, light model and lights, placed with the view loaded.
    ``camera_relative`` (by default: where needs_camera_relative_lights says) loads only the
    view's rotation and gives each position as ``light - eye``, subtracted in float64."""
    lighting = scene.lighting
    if camera_relative is None:
        camera_relative = needs_camera_relative_lights(scene)
    eye = np.asarray(scene.camera.eye, dtype=np.float64)
    view_matrix = view_from_world(scene.camera)
    if camera_relative:
        view_matrix = view_matrix.copy()
        view_matrix[:3, 3] = 0.0
    view = Matrix("view_rotation" if camera_relative else "view_from_world", view_matrix)
    projection = Matrix("clip_from_view", clip_from_view(scene.camera, aspect, "negative_one_to_one"))
    calls = [
        Call("glMatrixMode", ("GL_PROJECTION",)),
        Call("glLoadMatrixd", (projection,)),
        Call("glEnable", ("GL_LIGHTING",)),
        Call("glEnable", ("GL_NORMALIZE",)),
        Call("glShadeModel", ("GL_SMOOTH",)),
        Call("glLightModelfv", ("GL_LIGHT_MODEL_AMBIENT", _vec(lighting.global_ambient, 1.0))),
        Call("glLightModeli", ("GL_LIGHT_MODEL_LOCAL_VIEWER", int(lighting.local_viewer))),
        Call("glLightModeli", ("GL_LIGHT_MODEL_TWO_SIDE", int(lighting.two_sided))),
        *_color_material_calls(lighting.color_material),
        Call("glMatrixMode", ("GL_MODELVIEW",)),
        Call("glLoadMatrixd", (view,)),  # GL_POSITION and GL_SPOT_DIRECTION are moved by it
    ]

    def position(light: PointLight | SpotLight) -> tuple[float, ...]:
        p_world = np.asarray(light.position, dtype=np.float64)
        return _vec(tuple(p_world - eye if camera_relative else p_world), 1.0)

    for i, light in enumerate(scene.lights):
        gl_light = f"GL_LIGHT{i}"
        calls.append(Call("glEnable", (gl_light,)))
        for name in ("ambient", "diffuse", "specular"):
            calls.append(Call("glLightfv", (gl_light, f"GL_{name.upper()}", _vec(getattr(light, name), 1.0))))
        if isinstance(light, DirectionalLight):
            calls.append(Call("glLightfv", (gl_light, "GL_POSITION", _vec(light.direction, 0.0))))
            calls.append(Call("glLightf", (gl_light, "GL_SPOT_CUTOFF", 180.0)))
            continue
        calls.append(Call("glLightfv", (gl_light, "GL_POSITION", position(light))))
        k0, k1, k2 = light.attenuation
        calls.append(Call("glLightf", (gl_light, "GL_CONSTANT_ATTENUATION", k0)))
        calls.append(Call("glLightf", (gl_light, "GL_LINEAR_ATTENUATION", k1)))
        calls.append(Call("glLightf", (gl_light, "GL_QUADRATIC_ATTENUATION", k2)))
        if isinstance(light, SpotLight) and light.spot_cutoff != 180.0:
            calls.append(Call("glLightfv", (gl_light, "GL_SPOT_DIRECTION", _vec(light.spot_direction))))
            calls.append(Call("glLightf", (gl_light, "GL_SPOT_CUTOFF", light.spot_cutoff)))
            calls.append(Call("glLightf", (gl_light, "GL_SPOT_EXPONENT", light.spot_exponent)))
        else:  # a point light, or a spot of cutoff 180, which OpenGL treats as one
            calls.append(Call("glLightf", (gl_light, "GL_SPOT_CUTOFF", 180.0)))
    return calls


def _color_material_calls(mode: str) -> list[Call]:
    """glColorMaterial: the terms the colour array replaces, on both faces (glColorMaterial's
    default face, and the rule the shaders and the reference follow), or disabled."""
    if mode == "off":
        return [Call("glDisable", ("GL_COLOR_MATERIAL",))]
    # glColorMaterial first: enabling it makes the current colour track the mode set at that moment
    return [
        Call("glColorMaterial", ("GL_FRONT_AND_BACK", f"GL_{mode.upper()}")),
        Call("glEnable", ("GL_COLOR_MATERIAL",)),
    ]


def _material_calls(face: str, material: Material, model: str) -> list[Call]:
    lambert = model == "lambert"  # Lambert is the equation without its specular term
    specular = (0.0, 0.0, 0.0) if lambert else material.specular
    return [
        Call("glMaterialfv", (face, "GL_EMISSION", _vec(material.emission, 1.0))),
        Call("glMaterialfv", (face, "GL_AMBIENT", _vec(material.ambient, 1.0))),
        Call("glMaterialfv", (face, "GL_DIFFUSE", _vec(material.diffuse, material.alpha))),  # alpha: diffuse's
        Call("glMaterialfv", (face, "GL_SPECULAR", _vec(specular, 1.0))),
        Call("glMaterialf", (face, "GL_SHININESS", 0.0 if lambert else material.shininess)),
    ]


def object_calls(scene: Scene, planned: PlannedObject, *, compose_on_gpu: bool = False) -> list[Call]:
    """One planned object's state: materials, modelview, winding and culling.

    The modelview is the plan's view_from_local, multiplied in float64 on the CPU and loaded
    whole (``glLoadMatrixd``); ``compose_on_gpu`` gives the lecture's glLoadMatrixd(view) then
    glMultMatrixd(model) instead, which Mesa multiplies in float32: far from the origin that
    loses the digits the float64 product keeps (hard_far_from_origin, docs/api-differences.md).
    The cull is the plan's in the lighting's sense (``back``: the faces lit as back faces);
    under a mirroring model-view, glFrontFace(GL_CW) keeps those the faces OpenGL calls back."""
    obj, cull = planned.source, planned.lighting_cull
    two_sided = scene.lighting.two_sided
    back = obj.back if two_sided else obj.material  # GL_BACK is lit only with GL_LIGHT_MODEL_TWO_SIDE
    calls = _material_calls("GL_FRONT", obj.material, scene.lighting.model)
    calls += _material_calls("GL_BACK", back, scene.lighting.model)
    if compose_on_gpu:  # the lecture's glLoadMatrix(view); glMultMatrix(model): Mesa multiplies in float32
        calls += [
            Call("glLoadMatrixd", (Matrix("view_from_world", view_from_world(scene.camera)),)),
            Call("glMultMatrixd", (Matrix("world_from_local", model_matrix(obj)),)),
        ]
    else:  # the product in float64 on the CPU, as the other renderers upload it
        calls.append(Call("glLoadMatrixd", (Matrix("view_from_local", planned.view_from_local),)))
    calls.append(Call("glFrontFace", ("GL_CW" if planned.mirrored else "GL_CCW",)))
    if cull == "none":
        calls.append(Call("glDisable", ("GL_CULL_FACE",)))
    else:
        calls += [Call("glEnable", ("GL_CULL_FACE",)), Call("glCullFace", (f"GL_{cull.upper()}",))]
    return calls


def _c_arg(arg: Any) -> str:
    if isinstance(arg, str):
        return arg
    if isinstance(arg, Matrix):
        return arg.name
    if isinstance(arg, tuple):
        return "{" + ", ".join(f"{v:g}" for v in arg) + "}"
    if isinstance(arg, float):
        return f"{arg:g}"
    return str(arg)


def c_text(calls: Sequence[Call]) -> str:
    """The calls as C, one a line (a vector argument as a brace list; a matrix by its name)."""
    return "\n".join(f"{call.function}({', '.join(_c_arg(a) for a in call.args)});" for call in calls)


def scene_calls(scene: Scene, aspect: float = 1.0, base_dir: str | Path | None = None) -> str:
    """The C of every state call a scene's frame makes (frame_calls, then each object's in draw
    order), from the plan the renderer draws (the object calls do not depend on the size)."""
    plan = plan_frame(scene, base_dir=base_dir)
    parts = [c_text(frame_calls(scene, aspect))]
    for index in plan.draw_order:
        parts.append(c_text(object_calls(scene, plan.objects[index])))
    return "\n".join(parts)


# --- the context -----------------------------------------------------------------------------------


def _import_opengl() -> tuple[Any, Any]:
    """PyOpenGL's GL and EGL, on the EGL platform. PyOpenGL picks its platform when first
    imported, from PYOPENGL_PLATFORM: set it first, unless the user chose one."""
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    try:
        from OpenGL import EGL, GL
    except ImportError as error:
        raise BackendUnavailable(f"PyOpenGL is not installed ({error}); {INSTALL}") from None
    except Exception as error:  # a missing libOpenGL or libEGL surfaces as a plain exception
        raise BackendUnavailable(f"PyOpenGL cannot load OpenGL through EGL ({error}); {INSTALL}") from None
    return GL, EGL


def _egl_context(EGL: Any) -> tuple[Any, Any]:
    """(display, context): a compatibility-profile OpenGL context on Mesa's surfaceless platform."""
    from OpenGL.EGL.EXT.platform_base import eglGetPlatformDisplayEXT

    display = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL.EGL_DEFAULT_DISPLAY, None)
    major, minor = EGL.EGLint(), EGL.EGLint()
    if not display or not EGL.eglInitialize(display, ctypes.pointer(major), ctypes.pointer(minor)):
        raise RuntimeError("no EGL display on Mesa's surfaceless platform")
    if not EGL.eglBindAPI(EGL.EGL_OPENGL_API):
        raise RuntimeError("EGL cannot bind the desktop OpenGL API")
    wanted = (EGL.EGLint * 5)(EGL.EGL_RENDERABLE_TYPE, EGL.EGL_OPENGL_BIT, EGL.EGL_SURFACE_TYPE, 0, EGL.EGL_NONE)
    config, count = EGL.EGLConfig(), EGL.EGLint()
    if not EGL.eglChooseConfig(display, wanted, ctypes.pointer(config), 1, ctypes.pointer(count)) or count.value < 1:
        raise RuntimeError("no EGL config renders desktop OpenGL without a surface")
    profile = (EGL.EGLint * 3)(
        EGL.EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL.EGL_CONTEXT_OPENGL_COMPATIBILITY_PROFILE_BIT, EGL.EGL_NONE
    )
    context = EGL.eglCreateContext(display, config, EGL.EGL_NO_CONTEXT, profile)
    if not context:
        raise RuntimeError(f"eglCreateContext failed (EGL error {EGL.eglGetError():#x})")
    return display, context


def _destroy_context(EGL: Any, display: Any, context: Any) -> None:
    # Not eglTerminate: the display is the process's, shared with moderngl and wgpu.
    if EGL.eglGetCurrentContext() == context:
        EGL.eglMakeCurrent(display, EGL.EGL_NO_SURFACE, EGL.EGL_NO_SURFACE, EGL.EGL_NO_CONTEXT)
    EGL.eglDestroyContext(display, context)


class FixedFunctionRenderer(PlanRenderer):
    """Draws frame plans with OpenGL's fixed-function lighting on a headless compatibility context.

    Its outputs are colour and float (no G-buffer: the fixed function writes colour only). A
    scene the fixed function cannot draw is refused with the SceneError of :func:`refusal`. It
    draws on the thread that made it, under :attr:`lock`."""

    name = "fixed-function"
    COMPOSE_ON_GPU = False  # True: glMultMatrixd(model) after the view (see object_calls); a test sets it
    CAMERA_RELATIVE: bool | None = None  # None: where needs_camera_relative_lights says (frame_calls); a test sets it

    def __init__(self) -> None:
        GL, EGL = _import_opengl()
        import OpenGL

        self._gl, self._egl = GL, EGL
        try:
            self._display, self._context = _egl_context(EGL)
        except Exception as error:
            raise BackendUnavailable(
                f"cannot create a compatibility-profile OpenGL context through EGL ({error}); {INSTALL}"
            ) from None
        self._release = weakref.finalize(self, _destroy_context, EGL, self._display, self._context)
        self._release.atexit = False  # at exit the process frees it; EGL may be gone by then
        self.lock = threading.RLock()
        self._thread = threading.get_ident()
        self._closed = False
        self._targets: dict[tuple, tuple[int, int, list[int]]] = {}
        with self._current():
            version = GL.glGetString(GL.GL_VERSION).decode()
            renderer = GL.glGetString(GL.GL_RENDERER).decode()
            self.max_lights = int(GL.glGetIntegerv(GL.GL_MAX_LIGHTS))
            max_size = int(GL.glGetIntegerv(GL.GL_MAX_RENDERBUFFER_SIZE))
            max_samples = int(GL.glGetIntegerv(GL.GL_MAX_SAMPLES))
        self.description = f"fixed function on {renderer} ({version})"
        self._info = BackendInfo(self.name, renderer, version, {"PyOpenGL": OpenGL.__version__})
        self.capabilities = Capabilities(
            outputs=frozenset({"colour", "float"}),
            float_formats=tuple(FLOAT_INTERNAL_FORMATS),
            sample_counts=tuple(n for n in SAMPLE_COUNTS if n <= max_samples),
            multisampled_formats=frozenset({"rgba8unorm", *FLOAT_INTERNAL_FORMATS}),  # renderbuffers, any format
            subpixel_bits=MESA_SUBPIXEL_BITS,  # llvmpipe
            models=frozenset({"lambert", "blinn_phong"}),
            frequencies=frozenset({"per_vertex"}),
            shader_language=None,  # no shader of ours: the shader mutations do not apply
            max_size=max_size,
            color_material=True,  # glColorMaterial: the plan's colours (PlannedObject.colours)
        )

    def refusal(self, scene: Scene, base_dir: str | Path | None = None) -> SceneError | None:
        return refusal(scene, self.max_lights, base_dir)

    def info(self) -> BackendInfo:
        return self._info

    # --- life cycle ---------------------------------------------------------------------------

    def close(self) -> None:
        """Free the context now (otherwise when the renderer is collected); closing twice is fine."""
        with getattr(self, "lock", nullcontext()):
            if not getattr(self, "_closed", True):
                self._closed = True
                self._release()

    @contextmanager
    def _current(self):
        """Make the context current on this thread (another EGL user may have left its own)."""
        if self._closed:
            raise RenderError("this FixedFunctionRenderer is closed")
        if threading.get_ident() != self._thread:
            raise RenderError("a FixedFunctionRenderer draws on the thread that made it; make one per thread")
        EGL = self._egl
        if not EGL.eglMakeCurrent(self._display, EGL.EGL_NO_SURFACE, EGL.EGL_NO_SURFACE, self._context):
            raise RenderError(f"eglMakeCurrent failed (EGL error {EGL.eglGetError():#x})")
        yield

    # --- resources ----------------------------------------------------------------------------

    def _framebuffer(self, size: tuple[int, int], internal: int, msaa: int) -> tuple[int, int]:
        """(draw, read) framebuffer objects; a multisampled draw one resolves into the read one."""
        key = (size, internal, msaa)
        entry = self._targets.get(key)
        if entry is None:
            GL = self._gl
            width, height = size
            made: list[int] = []

            def framebuffer(samples: int) -> int:
                fbo = int(GL.glGenFramebuffers(1))
                GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, fbo)
                for attachment, fmt in (
                    (GL.GL_COLOR_ATTACHMENT0, internal),
                    (GL.GL_DEPTH_ATTACHMENT, GL.GL_DEPTH_COMPONENT24),
                ):
                    rbo = int(GL.glGenRenderbuffers(1))
                    GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, rbo)
                    GL.glRenderbufferStorageMultisample(GL.GL_RENDERBUFFER, samples, fmt, width, height)
                    GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, attachment, GL.GL_RENDERBUFFER, rbo)
                    made.append(rbo)
                status = GL.glCheckFramebufferStatus(GL.GL_FRAMEBUFFER)
                if status != GL.GL_FRAMEBUFFER_COMPLETE:
                    raise RenderError(f"framebuffer {width}x{height} ({samples} samples) is incomplete: {status:#x}")
                return fbo

            read = framebuffer(0)
            draw = framebuffer(msaa) if msaa > 1 else read
            entry = self._targets[key] = (draw, read, made)
        return entry[0], entry[1]

    # --- drawing ------------------------------------------------------------------------------

    def _execute(self, calls: Sequence[Call]) -> None:
        GL = self._gl
        for call in calls:
            args = []
            for arg in call.args:
                if isinstance(arg, str):
                    args.append(getattr(GL, arg))
                elif isinstance(arg, Matrix):
                    args.append(arg.columns())
                else:
                    args.append(arg)
            getattr(GL, call.function)(*args)

    def draw_plan(self, plan: FramePlan) -> Frame:
        """The plan's colour and float outputs, one pass each at plan.samples. Per vertex the
        fixed function clamps each vertex colour to [0, 1] (GL_CLAMP_VERTEX_COLOR), as the
        shaders' per-vertex variants do, so the float image holds the interpolated clamped
        colours, not unclamped sums."""
        GL = self._gl
        targets = {
            "colour": (GL.GL_RGBA8, GL.GL_UNSIGNED_BYTE),
            "float": (getattr(GL, FLOAT_INTERNAL_FORMATS[plan.float_format]), GL.GL_FLOAT),
        }
        images: dict[str, np.ndarray] = {}
        with self.lock, self._current():
            try:
                for output in plan.outputs:
                    internal, pixel_type = targets[output]
                    images[output] = self._draw_pass(plan, internal, pixel_type, plan.clear[output])
            except GL.GLError as error:
                raise RenderError(f"OpenGL reported {error.err:#x} in {error.baseOperation.__name__}") from None
        # wall_ms is render_plan's: it times the whole call
        return Frame(plan, Timing(wall_ms=0.0), image=images.get("colour"), float_image=images.get("float"))

    def _draw_pass(
        self, plan: FramePlan, internal: int, pixel_type: int, clear: tuple[float, float, float, float]
    ) -> np.ndarray:
        GL = self._gl
        scene = plan.scene
        width, height = plan.size
        draw, read = self._framebuffer(plan.size, internal, plan.samples)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, draw)
        GL.glViewport(0, 0, width, height)
        GL.glDisable(GL.GL_BLEND)
        GL.glEnable(GL.GL_DEPTH_TEST)
        GL.glDepthFunc(GL.GL_LESS)
        GL.glClearColor(*clear)
        GL.glClearDepth(1.0)
        GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
        for i in range(self.max_lights):
            GL.glDisable(GL.GL_LIGHT0 + i)  # a light of the previous scene stays off
        self._execute(frame_calls(scene, plan.aspect, camera_relative=self.CAMERA_RELATIVE))
        GL.glEnableClientState(GL.GL_VERTEX_ARRAY)
        GL.glEnableClientState(GL.GL_NORMAL_ARRAY)
        coloured = scene.lighting.color_material != "off"
        if coloured:
            GL.glEnableClientState(GL.GL_COLOR_ARRAY)
        for index in plan.draw_order:
            planned = plan.objects[index]
            self._execute(object_calls(scene, planned, compose_on_gpu=self.COMPOSE_ON_GPU))
            # Client arrays straight into the plan's interleaved vertices, which outlive the draw
            # (a strided numpy view would be copied by PyOpenGL, so the pointers are given as such).
            address = planned.vertices.ctypes.data
            GL.glVertexPointer(3, GL.GL_FLOAT, VERTEX_STRIDE, ctypes.c_void_p(address))
            GL.glNormalPointer(GL.GL_FLOAT, VERTEX_STRIDE, ctypes.c_void_p(address + NORMAL_OFFSET))
            if coloured:  # the plan's colours, RGB float32 a vertex, which outlive the draw too
                GL.glColorPointer(3, GL.GL_FLOAT, 12, ctypes.c_void_p(planned.colours.ctypes.data))
            GL.glDrawElements(GL.GL_TRIANGLES, planned.indices.size, GL.GL_UNSIGNED_INT, planned.indices)
        GL.glDisableClientState(GL.GL_VERTEX_ARRAY)
        GL.glDisableClientState(GL.GL_NORMAL_ARRAY)
        GL.glDisableClientState(GL.GL_COLOR_ARRAY)
        if plan.samples > 1:  # resolve the samples, as WebGPU's resolve target does
            GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, draw)
            GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, read)
            GL.glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL.GL_COLOR_BUFFER_BIT, GL.GL_NEAREST)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, read)
        GL.glPixelStorei(GL.GL_PACK_ALIGNMENT, 1)
        dtype = np.uint8 if pixel_type == GL.GL_UNSIGNED_BYTE else np.float32
        data = GL.glReadPixels(0, 0, width, height, GL.GL_RGBA, pixel_type)
        image = np.frombuffer(bytes(data) if not isinstance(data, np.ndarray) else data.tobytes(), dtype=dtype)
        return np.ascontiguousarray(image.reshape(height, width, 4)[::-1])  # OpenGL: bottom row first
