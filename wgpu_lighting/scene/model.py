"""The scene model: materials, lights, camera, objects and lighting options. Pure data, no GPU.

Names follow glMaterial and glLight (``spot_cutoff``, ``spot_exponent``, ``attenuation`` as
k0, k1, k2) so the model can be read beside the lecture and docs/spec.md section 1. Every value is
checked when it is made; a bad one raises :class:`~wgpu_lighting.errors.SceneError` naming the
field and the rule. A :class:`Scene` re-checks its parts under their paths
(``lights[2].spot_cutoff``), so a scene that exists can be rendered.

Spaces: light positions and directions, the camera and the model matrices are in world space.
The renderers move lights into eye (view) space on the CPU in float64 and light there, as
OpenGL did (docs/spec.md section 2).

Defaults are OpenGL's (docs/spec.md section 1), except where a modern default serves better:

- every light is white in diffuse and specular (OpenGL gave that to GL_LIGHT0 only);
- ``Lighting.frequency`` is ``per_pixel`` (OpenGL's fixed function was per vertex);
- ``Lighting.local_viewer`` is True (OpenGL's default, an eye at infinity, is a 1990s speed-up);
- ``SpotLight.spot_cutoff`` is 30 degrees (180, OpenGL's default, is not a spot at all).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any, Literal

from .. import checks
from ..errors import RenderError, SceneError
from ..geometry.mesh import Mesh

RGB = tuple[float, float, float]
Vec3 = tuple[float, float, float]
Matrix4 = tuple[tuple[float, float, float, float], ...]

ReflectionModel = Literal["lambert", "phong", "blinn_phong", "toon"]
Frequency = Literal["per_vertex", "per_pixel"]
NormalSource = Literal["given", "face", "uniform", "area", "angle"]
CullMode = Literal["auto", "back", "front", "none"]
ColorMaterial = Literal["off", "ambient", "diffuse", "specular", "emission", "ambient_and_diffuse"]

REFLECTION_MODELS: tuple[ReflectionModel, ...] = ("lambert", "phong", "blinn_phong", "toon")
FREQUENCIES: tuple[Frequency, ...] = ("per_vertex", "per_pixel")
NORMAL_SOURCES: tuple[NormalSource, ...] = ("given", "face", "uniform", "area", "angle")
CULL_MODES: tuple[CullMode, ...] = ("auto", "back", "front", "none")
COLOR_MATERIAL_MODES: tuple[ColorMaterial, ...] = (
    "off",
    "ambient",
    "diffuse",
    "specular",
    "emission",
    "ambient_and_diffuse",
)
"""glColorMaterial's modes (GL_AMBIENT, GL_DIFFUSE, ...) and ``off`` (glDisable(GL_COLOR_MATERIAL))."""
COLOR_MATERIAL_TERMS: dict[str, tuple[str, ...]] = {
    "off": (),
    "ambient": ("ambient",),
    "diffuse": ("diffuse",),
    "specular": ("specular",),
    "emission": ("emission",),
    "ambient_and_diffuse": ("ambient", "diffuse"),
}
"""The material terms each mode replaces by the vertex colour."""
UpAxis = Literal["y", "z"]
UP_AXES: tuple[UpAxis, ...] = ("y", "z")
PROJECTIONS = ("perspective", "orthographic")
IDENTITY: Matrix4 = ((1.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0))
Y_UP_FROM_Z_UP: Matrix4 = ((1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0), (0.0, -1.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
"""-90 degrees about x: a z-up file's +z becomes +y and its +y becomes -z (a rotation, so the
winding and the handedness stay)."""


def _under(prefix: str, check, *args):
    """Run ``check`` and re-raise its error under ``prefix``."""
    try:
        return check(*args)
    except SceneError as error:
        raise error.under(prefix) from None


def _set(obj: Any, name: str, value: Any) -> None:
    object.__setattr__(obj, name, value)


@dataclass(frozen=True)
class Material:
    """glMaterial: the colours a surface reflects, and its shininess (the specular exponent)."""

    emission: RGB = (0.0, 0.0, 0.0)
    ambient: RGB = (0.2, 0.2, 0.2)
    diffuse: RGB = (0.8, 0.8, 0.8)
    specular: RGB = (0.0, 0.0, 0.0)
    shininess: float = 0.0
    alpha: float = 1.0

    def __post_init__(self) -> None:
        for name in ("emission", "ambient", "diffuse", "specular"):
            _set(self, name, checks.vector(name, getattr(self, name), 3))
        _set(self, "shininess", checks.non_negative("shininess", self.shininess))
        _set(self, "alpha", checks.in_range("alpha", self.alpha, 0.0, 1.0))


def _light_colours(light: Any) -> None:
    for name in ("ambient", "diffuse", "specular"):
        _set(light, name, checks.vector(name, getattr(light, name), 3))


def _camera_offset(light: Any) -> None:
    if light.camera_offset is not None:
        _set(light, "camera_offset", checks.vector("camera_offset", light.camera_offset, 3))


def _attenuation(value: Any) -> tuple[float, float, float]:
    k = checks.vector("attenuation", value, 3)
    for i, c in enumerate(k):
        if c < 0:
            raise SceneError(f"attenuation[{i}]", f"{checks.format_number(c)} is negative; k0, k1, k2 must be >= 0")
    if k == (0.0, 0.0, 0.0):
        raise SceneError("attenuation", "(0, 0, 0) divides by zero; at least one of k0, k1, k2 must be > 0")
    return k[0], k[1], k[2]


@dataclass(frozen=True)
class DirectionalLight:
    """A light at infinity (w = 0): ``direction`` points FROM the surface TOWARDS the light."""

    direction: Vec3 = (0.0, 0.0, 1.0)
    ambient: RGB = (0.0, 0.0, 0.0)
    diffuse: RGB = (1.0, 1.0, 1.0)
    specular: RGB = (1.0, 1.0, 1.0)

    kind = "directional"

    def __post_init__(self) -> None:
        _set(self, "direction", checks.nonzero_vector("direction", self.direction))
        _light_colours(self)


@dataclass(frozen=True)
class PointLight:
    """A positional light (w = 1) with attenuation 1 / (k0 + k1 d + k2 d^2).

    ``camera_offset``, when set, places the light relative to the camera instead (see
    :meth:`Camera.point_from_view`): a Scene then derives ``position`` from it, so the lamp moves
    with the camera, also when the camera is fitted to the meshes."""

    position: Vec3 = (0.0, 0.0, 5.0)
    attenuation: tuple[float, float, float] = (1.0, 0.0, 0.0)
    ambient: RGB = (0.0, 0.0, 0.0)
    diffuse: RGB = (1.0, 1.0, 1.0)
    specular: RGB = (1.0, 1.0, 1.0)
    camera_offset: Vec3 | None = None

    kind = "point"

    def __post_init__(self) -> None:
        _set(self, "position", checks.vector("position", self.position, 3))
        _set(self, "attenuation", _attenuation(self.attenuation))
        _light_colours(self)
        _camera_offset(self)


@dataclass(frozen=True)
class SpotLight:
    """A positional light limited to a cone: half-angle ``spot_cutoff`` degrees around
    ``spot_direction``, falling off as cos^spot_exponent inside it. A cutoff of exactly 180
    makes it a point light, as in OpenGL. ``camera_offset`` as for :class:`PointLight` (the
    position only: ``spot_direction`` stays in world space)."""

    position: Vec3 = (0.0, 0.0, 5.0)
    spot_direction: Vec3 = (0.0, 0.0, -1.0)
    spot_cutoff: float = 30.0
    spot_exponent: float = 0.0
    attenuation: tuple[float, float, float] = (1.0, 0.0, 0.0)
    ambient: RGB = (0.0, 0.0, 0.0)
    diffuse: RGB = (1.0, 1.0, 1.0)
    specular: RGB = (1.0, 1.0, 1.0)
    camera_offset: Vec3 | None = None

    kind = "spot"

    def __post_init__(self) -> None:
        _set(self, "position", checks.vector("position", self.position, 3))
        _set(self, "spot_direction", checks.nonzero_vector("spot_direction", self.spot_direction))
        cutoff = checks.real("spot_cutoff", self.spot_cutoff)
        if not (0.0 <= cutoff <= 90.0 or cutoff == 180.0):
            raise SceneError("spot_cutoff", f"{checks.format_number(cutoff)} is not in [0, 90] and not 180")
        _set(self, "spot_cutoff", cutoff)
        _set(self, "spot_exponent", checks.non_negative("spot_exponent", self.spot_exponent))
        _set(self, "attenuation", _attenuation(self.attenuation))
        _light_colours(self)
        _camera_offset(self)


Light = DirectionalLight | PointLight | SpotLight
LIGHT_TYPES = {"directional": DirectionalLight, "point": PointLight, "spot": SpotLight}


FIT_MARGIN = 1.05
"""How much wider than the meshes' bounding sphere a fitted view is, so the silhouette does not
touch the frame."""


def _sub(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _cross(a: Vec3, b: Vec3) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _unit(v: Vec3) -> Vec3:
    length = math.sqrt(math.fsum(c * c for c in v))
    return (v[0] / length, v[1] / length, v[2] / length)


NEAREST_NEAR_OF_FAR = 2.0**-24
"""The smallest near a camera takes, as a fraction of its far: float32's 24-bit significand tells
far - near from far only above it."""


@dataclass(frozen=True)
class Camera:
    """A look-at camera. ``fov_y`` is the vertical field of view in degrees (perspective);
    ``ortho_height`` the height of the view volume in world units (orthographic).

    ``fit``: place the camera so that the scene's meshes fill the view, looking along the
    direction from ``eye`` to ``target`` (scene.framing.fit_camera does it, and load_scene and
    ``render`` call it for a scene that asks); the other fields are then the fitted ones."""

    eye: Vec3 = (0.0, 0.0, 4.0)
    target: Vec3 = (0.0, 0.0, 0.0)
    up: Vec3 = (0.0, 1.0, 0.0)
    projection: Literal["perspective", "orthographic"] = "perspective"
    fov_y: float = 45.0
    ortho_height: float = 2.5
    near: float = 0.1
    far: float = 100.0
    fit: bool = False

    def __post_init__(self) -> None:
        checks.boolean("fit", self.fit)
        for name in ("eye", "target"):
            _set(self, name, checks.vector(name, getattr(self, name), 3))
        _set(self, "up", checks.nonzero_vector("up", self.up))
        checks.choice("projection", self.projection, PROJECTIONS)
        view = tuple(t - e for t, e in zip(self.target, self.eye, strict=True))
        length = math.sqrt(math.fsum(c * c for c in view))
        if length == 0.0:
            raise SceneError("target", "equals eye; the camera has no view direction")
        up_len = math.sqrt(math.fsum(c * c for c in self.up))
        cross = (
            view[1] * self.up[2] - view[2] * self.up[1],
            view[2] * self.up[0] - view[0] * self.up[2],
            view[0] * self.up[1] - view[1] * self.up[0],
        )
        if math.sqrt(math.fsum(c * c for c in cross)) <= 1e-9 * length * up_len:
            raise SceneError("up", f"{checks.format_vector(self.up)} is parallel to the view direction")
        _set(self, "fov_y", checks.real("fov_y", self.fov_y))
        if not 0.0 < self.fov_y < 180.0:
            raise SceneError("fov_y", f"{checks.format_number(self.fov_y)} is not in (0, 180)")
        _set(self, "ortho_height", checks.positive("ortho_height", self.ortho_height))
        near = checks.positive("near", self.near)
        far = checks.real("far", self.far)
        if near >= far:
            raise SceneError(
                "far", f"{checks.format_number(far)} must be greater than near ({checks.format_number(near)})"
            )
        if near < far * NEAREST_NEAR_OF_FAR:
            # the GPU's matrices are float32: there far - near rounds to far and near itself to 0
            # (1e-300 is 0 in float32), so depth collapses and the backends disagree on what is in front
            raise SceneError(
                "near",
                f"{near:g} is too small for far = {checks.format_number(far)}: float32 (the GPU's) cannot tell "
                f"far - near from far below far / 2^24 = {far * NEAREST_NEAR_OF_FAR:.6g}; use a near of at least that",
            )
        _set(self, "near", near)
        _set(self, "far", far)

    def fitted_to(self, center: Vec3, radius: float, aspect: float = 1.0) -> Camera:
        """This camera moved along its view direction so that a sphere (``center``, ``radius``, in
        world space) fills a frame of width/height ``aspect``: the distance at which the sphere
        touches the narrower field of view (perspective) or the view-volume height that holds it
        (orthographic), with near and far hugging the sphere. ``fit`` is set on the result."""
        cx, cy, cz = checks.vector("center", center, 3)
        radius = checks.positive("radius", radius) * FIT_MARGIN
        aspect = checks.positive("aspect", aspect)
        forward = _unit(_sub(self.target, self.eye))
        if self.projection == "perspective":
            half_y = math.radians(self.fov_y) / 2.0
            half = min(half_y, math.atan(math.tan(half_y) * aspect))  # the narrower of the two half-angles
            distance = radius / math.sin(half)  # the sphere's tangent cone has this half-angle
            changes: dict[str, Any] = {"near": (distance - radius) * 0.5}
        else:
            distance = 2.0 * radius
            changes = {"near": 0.5 * radius, "ortho_height": 2.0 * radius / min(1.0, aspect)}
        eye = (cx - forward[0] * distance, cy - forward[1] * distance, cz - forward[2] * distance)
        return replace(self, eye=eye, target=(cx, cy, cz), far=distance + 2.0 * radius, fit=True, **changes)

    def point_from_view(self, offset: Vec3) -> Vec3:
        """The world position of ``offset`` given in the camera's frame (x right, y up, z back
        towards the viewer: view space, docs/spec.md section 2) in units of the eye's distance to
        the target, so that a lamp keeps its angle to the view at any scale of a fitted scene."""
        view = _sub(self.target, self.eye)
        distance = math.sqrt(math.fsum(c * c for c in view))
        back = _unit((-view[0], -view[1], -view[2]))
        right = _unit(_cross(view, self.up))
        up = _cross(back, right)
        x, y, z = (
            e + distance * (offset[0] * r + offset[1] * u + offset[2] * b)
            for e, r, u, b in zip(self.eye, right, up, back, strict=True)
        )
        return x, y, z


@dataclass(frozen=True)
class BuiltinMesh:
    """A mesh made by :mod:`wgpu_lighting.geometry`: a name (``uv_sphere``, ``icosphere``, ``cube``,
    ``torus``, ``plane``, ``teapot``) and its parameters, stored sorted so equal meshes compare equal."""

    name: str
    params: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise SceneError("name", f"{self.name!r} is not a mesh name")
        params = dict(self.params)
        for key, value in params.items():
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise SceneError(f"params.{key}", f"{value!r} is not a number")
            checks.real(f"params.{key}", value)
        _set(self, "params", tuple(sorted(params.items())))

    @classmethod
    def of(cls, name: str, **params: Any) -> BuiltinMesh:
        return cls(name, tuple(params.items()))


@dataclass(frozen=True)
class MeshFile:
    """A mesh in a file trimesh reads (OBJ, PLY, STL, OFF, glTF); a relative path is resolved
    against the scene file's folder when the scene is loaded from one."""

    path: str

    def __post_init__(self) -> None:
        if not isinstance(self.path, str) or not self.path:
            raise SceneError("path", f"{self.path!r} is not a file path")


MeshSource = BuiltinMesh | MeshFile | Mesh


@dataclass(frozen=True)
class SceneObject:
    """One drawn mesh: where it is (``model``, world from local, rows of a 4x4 matrix), what it
    is made of, and where its normals come from.

    ``normals``: ``given`` uses the mesh's own normals (the analytic ones of a built-in mesh)
    and falls back to ``uniform`` when it has none; ``face`` gives each triangle its own
    normal (flat shading); ``uniform``, ``area`` and ``angle`` average the face normals per
    vertex with that weighting (``uniform`` is the lecture's). ``back_material`` is used by
    two-sided lighting; when None the front material serves both sides.

    ``cull`` is glEnable(GL_CULL_FACE) with glCullFace: ``back`` or ``front`` skips the faces
    that the lighting treats as back or front faces (counter-clockwise in local space faces
    out, so a mirroring model matrix flips the window-space winding culled, as flipping
    glFrontFace would), ``none`` draws both (OpenGL's default). ``auto`` culls back faces only
    where that cannot change the image: a closed, outward mesh (welded by position, so texture
    seams do not count as holes) wholly in front of the camera (docs/renderer.md, "Culling").

    ``up_axis`` is the mesh's up: ``z`` (common for scans and CAD files) turns it to stand up
    along +y before ``model`` applies (:attr:`world_from_local` is the product the renderers use)."""

    mesh: MeshSource
    model: Matrix4 = IDENTITY
    material: Material = field(default_factory=Material)
    back_material: Material | None = None
    normals: NormalSource = "given"
    name: str = ""
    cull: CullMode = "auto"
    up_axis: UpAxis = "y"

    def __post_init__(self) -> None:
        if not isinstance(self.mesh, (BuiltinMesh, MeshFile, Mesh)):
            raise SceneError("mesh", f"{type(self.mesh).__name__} is not a BuiltinMesh, MeshFile or Mesh")
        _set(self, "model", checks.matrix4("model", self.model))
        if not isinstance(self.material, Material):
            raise SceneError("material", f"{type(self.material).__name__} is not a Material")
        if self.back_material is not None and not isinstance(self.back_material, Material):
            raise SceneError("back_material", f"{type(self.back_material).__name__} is not a Material")
        checks.choice("normals", self.normals, NORMAL_SOURCES)
        checks.text("name", self.name)
        checks.choice("cull", self.cull, CULL_MODES)
        checks.choice("up_axis", self.up_axis, UP_AXES)

    @property
    def world_from_local(self) -> Matrix4:
        """``model`` after the turn ``up_axis`` asks for: world from the file's own coordinates."""
        if self.up_axis == "y":
            return self.model
        rows = []
        for row in self.model:
            a, b, c, d = (math.fsum(row[k] * Y_UP_FROM_Z_UP[k][j] for k in range(4)) for j in range(4))
            rows.append((a, b, c, d))
        return tuple(rows)

    @property
    def back(self) -> Material:
        return self.back_material if self.back_material is not None else self.material


DEFAULT_TOON_THRESHOLDS = (0.95, 0.5, 0.25)
DEFAULT_TOON_COLOURS: tuple[RGB, ...] = ((1.0, 0.5, 0.5), (0.6, 0.3, 0.3), (0.4, 0.2, 0.2), (0.2, 0.1, 0.1))


@dataclass(frozen=True)
class Lighting:
    """How the scene is lit: the two independent choices (reflection ``model`` and evaluation
    ``frequency``), the viewer and sidedness, the global ambient a_s, and the toon bands.

    Toon (docs/spec.md section 4): intensity = dot(L, n) for the first light; the colour is
    ``toon_colours[i]`` for the first threshold the intensity exceeds, else the last colour.
    Thresholds are strictly decreasing; there is one more colour than thresholds.

    ``color_material`` is glColorMaterial with glEnable(GL_COLOR_MATERIAL): each vertex's colour
    (the mesh's ``colours``; white where a mesh has none, GL's current colour) replaces the
    material terms the mode names, on both faces (GL_FRONT_AND_BACK, glColorMaterial's default
    face), so two-sided lighting colours the back material's terms too. ``off`` (the default)
    lights with the materials alone. Toon takes its colours from its bands, not the material,
    so it refuses a colour material (docs/spec.md section 1)."""

    model: ReflectionModel = "blinn_phong"
    frequency: Frequency = "per_pixel"
    local_viewer: bool = True
    two_sided: bool = False
    global_ambient: RGB = (0.2, 0.2, 0.2)
    toon_thresholds: tuple[float, ...] = DEFAULT_TOON_THRESHOLDS
    toon_colours: tuple[RGB, ...] = DEFAULT_TOON_COLOURS
    color_material: ColorMaterial = "off"

    MAX_TOON_BANDS = 8

    def __post_init__(self) -> None:
        checks.choice("model", self.model, REFLECTION_MODELS)
        checks.choice("frequency", self.frequency, FREQUENCIES)
        checks.boolean("local_viewer", self.local_viewer)
        checks.boolean("two_sided", self.two_sided)
        _set(self, "global_ambient", checks.vector("global_ambient", self.global_ambient, 3))
        thresholds = tuple(
            checks.real(f"toon_thresholds[{i}]", t)
            for i, t in enumerate(checks.sequence("toon_thresholds", self.toon_thresholds))
        )
        for i in range(1, len(thresholds)):
            if thresholds[i] >= thresholds[i - 1]:
                raise SceneError(
                    f"toon_thresholds[{i}]",
                    f"{checks.format_number(thresholds[i])} is not below the one before; thresholds must decrease",
                )
        colours = tuple(
            checks.vector(f"toon_colours[{i}]", c, 3)
            for i, c in enumerate(checks.sequence("toon_colours", self.toon_colours))
        )
        if len(colours) != len(thresholds) + 1:
            raise SceneError(
                "toon_colours", f"has {len(colours)} colours; {len(thresholds)} thresholds need {len(thresholds) + 1}"
            )
        if len(colours) > self.MAX_TOON_BANDS:
            raise SceneError("toon_colours", f"has {len(colours)} bands; at most {self.MAX_TOON_BANDS} are supported")
        _set(self, "toon_thresholds", thresholds)
        _set(self, "toon_colours", colours)
        checks.choice("color_material", self.color_material, COLOR_MATERIAL_MODES)
        if self.color_material != "off" and self.model == "toon":
            raise SceneError(
                "color_material",
                f'"{self.color_material}" has nothing to colour under toon: its colours are toon_colours, '
                'not the material; use color_material = "off" or another model',
            )


MAX_LIGHTS = 8
"""Lights per scene that every shader variant holds without recompiling (OpenGL guaranteed 8)."""

MAX_OBJECTS = 1000
"""Objects per scene. Each object is a draw of its own (its uniforms, its mesh upload, its cull
decision, and in the reference its own G-buffer pass): about 2 ms an object on lavapipe, so 1000
draw in about 2 s where 20,000 took 42 s and 400 MB. A model of more pieces is one mesh file."""


def too_many_objects(count: int) -> str:
    """The rule a scene of ``count`` objects breaks, said the same way by the model and the file reader."""
    return f"has {count} objects; at most MAX_OBJECTS = {MAX_OBJECTS} (merge the pieces into one mesh file)"


@dataclass(frozen=True)
class Scene:
    """Everything a backend needs to draw one image. ``background`` is RGBA in [0, 1]."""

    objects: tuple[SceneObject, ...]
    lights: tuple[Light, ...] = (DirectionalLight(),)
    camera: Camera = field(default_factory=Camera)
    lighting: Lighting = field(default_factory=Lighting)
    background: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    name: str = ""
    description: str = ""

    def __post_init__(self) -> None:
        objects = (self.objects,) if isinstance(self.objects, SceneObject) else checks.sequence("objects", self.objects)
        if not objects:
            raise SceneError("objects", "the scene has no objects to draw")
        if len(objects) > MAX_OBJECTS:
            raise SceneError("objects", too_many_objects(len(objects)))
        for i, obj in enumerate(objects):
            if not isinstance(obj, SceneObject):
                raise SceneError(f"objects[{i}]", f"{type(obj).__name__} is not a SceneObject")
            _under(f"objects[{i}]", obj.__post_init__)
        lights = checks.sequence("lights", self.lights)
        if len(lights) > MAX_LIGHTS:
            raise SceneError("lights", f"has {len(lights)} lights; at most {MAX_LIGHTS} are supported")
        for i, light in enumerate(lights):
            if not isinstance(light, (DirectionalLight, PointLight, SpotLight)):
                raise SceneError(f"lights[{i}]", f"{type(light).__name__} is not a light")
            _under(f"lights[{i}]", light.__post_init__)
        if not isinstance(self.camera, Camera):
            raise SceneError("camera", f"{type(self.camera).__name__} is not a Camera")
        if not isinstance(self.lighting, Lighting):
            raise SceneError("lighting", f"{type(self.lighting).__name__} is not a Lighting")
        if self.lighting.model == "toon" and not lights:
            raise SceneError("lighting.model", "toon needs at least one light for its intensity")
        _set(self, "objects", objects)
        _set(self, "lights", tuple(_placed(light, self.camera) for light in lights))
        background = checks.vector("background", self.background, 4)
        for i, c in enumerate(background):
            if not 0.0 <= c <= 1.0:
                raise SceneError(f"background[{i}]", f"{checks.format_number(c)} is not in [0, 1]")
        _set(self, "background", background)
        checks.text("name", self.name)
        checks.text("description", self.description)

    def with_lighting(self, **changes: Any) -> Scene:
        """A copy with some lighting options changed, e.g. ``scene.with_lighting(model="phong")``."""
        try:
            return replace(self, lighting=replace(self.lighting, **changes))
        except SceneError as error:
            raise error.under("lighting") from None

    @property
    def light_kinds(self) -> frozenset[str]:
        return frozenset(light.kind for light in self.lights)


def _placed(light: Light, camera: Camera) -> Light:
    """``light`` with its world position derived from its camera_offset, if it has one."""
    if isinstance(light, PointLight) and light.camera_offset is not None:
        return replace(light, position=camera.point_from_view(light.camera_offset))
    if isinstance(light, SpotLight) and light.camera_offset is not None:
        return replace(light, position=camera.point_from_view(light.camera_offset))
    return light


def field_names(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in fields(cls))


def require_scene(scene: Any) -> Scene:
    """``scene`` itself when it is a Scene; otherwise a RenderError naming what a renderer got."""
    if not isinstance(scene, Scene):
        raise RenderError(f"{type(scene).__name__} is not a Scene")
    return scene
