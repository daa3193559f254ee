"""The named built-in scenes: the one definition the tests, the CLI, the benchmark and the
gallery share.

``get_scene("default")`` builds a fresh :class:`~wgpu_lighting.scene.Scene`; ``SCENES`` maps every
name to its :class:`SceneEntry` (name, one-line description, factory, tags) in a fixed order.
Tags group the scenes for callers that want a family: ``grid`` (every reflection model x
frequency on one sphere), ``readme`` (the first picture), ``light-kind``, ``lecture`` (the
lecture's figures), ``normals``, ``two-sided``, ``multi-object``, ``gallery`` (the gallery's base
scenes) and ``hard-case`` (docs/spec.md section 8). Any scene gives the others by
``scene.with_lighting(model=..., frequency=...)``; :func:`grid_scene_name` names the grid's.

Every camera is moved off the axes by a small odd offset (:data:`CAMERA_OFFSET`) so that no
symmetric edge or silhouette lands exactly on pixel centres, where OpenGL and WebGPU may
rasterize differently (docs/spec.md section 6). Matrices are built here in plain Python floats so
that they are exact and read the same in a written TOML file.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from .. import checks
from ..errors import RenderError, SceneError
from .model import (
    FREQUENCIES,
    IDENTITY,
    MAX_LIGHTS,
    REFLECTION_MODELS,
    BuiltinMesh,
    Camera,
    DirectionalLight,
    Frequency,
    Light,
    Lighting,
    Material,
    Matrix4,
    PointLight,
    ReflectionModel,
    Scene,
    SceneObject,
    SpotLight,
)

__all__ = [
    "MAX_MANY_LIGHTS",
    "SCENES",
    "LightScene",
    "SceneEntry",
    "light_scene",
    "many_lights",
    "get_scene",
    "grid_scene_name",
    "scene_names",
    "scenes_tagged",
]


@dataclass(frozen=True)
class SceneEntry:
    """A named scene: ``factory()`` builds it; :meth:`build` also stamps the name and description."""

    name: str
    description: str
    factory: Callable[[], Scene]
    tags: frozenset[str] = frozenset()

    def build(self) -> Scene:
        return replace(self.factory(), name=self.name, description=self.description)


SCENES: dict[str, SceneEntry] = {}


def _register(name: str, description: str, *tags: str) -> Callable[[Callable[[], Scene]], Callable[[], Scene]]:
    def add(factory: Callable[[], Scene]) -> Callable[[], Scene]:
        if name in SCENES:
            raise ValueError(f"scene {name!r} is registered twice")
        SCENES[name] = SceneEntry(name, description, factory, frozenset(tags))
        return factory

    return add


def scene_names() -> tuple[str, ...]:
    return tuple(SCENES)


def scenes_tagged(tag: str) -> tuple[str, ...]:
    return tuple(name for name, entry in SCENES.items() if tag in entry.tags)


def get_scene(name: str) -> Scene:
    """The built-in scene ``name``; an unknown name is a SceneError listing the close matches."""
    entry = SCENES.get(name)
    if entry is None:
        close = difflib.get_close_matches(name, SCENES, n=3, cutoff=0.5)
        hint = f"did you mean {', '.join(close)}? " if close else ""
        raise SceneError("", f"unknown scene {name!r}; {hint}known scenes: {', '.join(SCENES)}")
    return entry.build()


def grid_scene_name(model: str, frequency: str) -> str:
    """The grid scene showing ``model`` evaluated at ``frequency``."""
    return f"sphere_{model}_{frequency}"


# ---------------------------------------------------------------------------------------------
# Building blocks: matrices (rows, column vectors: p' = M p), cameras, materials, lights.


def _clean(x: float) -> float:
    return 0.0 if abs(x) < 1e-15 else x  # cos(90 degrees) is 6e-17; write it as the 0 it means


def _matmul(a: Matrix4, b: Matrix4) -> Matrix4:
    return _matrix([[math.fsum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)])


def _matrix(rows: Sequence[Sequence[float]]) -> Matrix4:
    """Four rows of four numbers as a Matrix4, each cleaned of rounding noise."""
    r0, r1, r2, r3 = (_row(row) for row in rows)
    return r0, r1, r2, r3


def _row(row: Sequence[float]) -> tuple[float, float, float, float]:
    a, b, c, d = (_clean(v) for v in row)
    return a, b, c, d


def compose(*matrices: Matrix4) -> Matrix4:
    """The product left to right: ``compose(T, R, S)`` scales first, then rotates, then moves."""
    result = IDENTITY
    for m in matrices:
        result = _matmul(result, m)
    return result


def translate(x: float, y: float, z: float) -> Matrix4:
    return ((1.0, 0.0, 0.0, x), (0.0, 1.0, 0.0, y), (0.0, 0.0, 1.0, z), (0.0, 0.0, 0.0, 1.0))


def scale(x: float, y: float, z: float) -> Matrix4:
    return ((x, 0.0, 0.0, 0.0), (0.0, y, 0.0, 0.0), (0.0, 0.0, z, 0.0), (0.0, 0.0, 0.0, 1.0))


def rotate(axis: tuple[float, float, float], degrees: float) -> Matrix4:
    """A right-handed rotation about ``axis`` (Rodrigues' formula)."""
    n = math.sqrt(sum(c * c for c in axis))
    x, y, z = (c / n for c in axis)
    a = math.radians(degrees)
    c, s, t = math.cos(a), math.sin(a), 1.0 - math.cos(a)
    rows = (
        (t * x * x + c, t * x * y - s * z, t * x * z + s * y, 0.0),
        (t * x * y + s * z, t * y * y + c, t * y * z - s * x, 0.0),
        (t * x * z - s * y, t * y * z + s * x, t * z * z + c, 0.0),
        (0.0, 0.0, 0.0, 1.0),
    )
    return _matrix(rows)


CAMERA_OFFSET = (0.0137, 0.0093, 0.0)
"""Added to every built-in camera's eye and target: keeps edges off exact pixel centres."""


def offset_camera(
    eye: tuple[float, float, float], target: tuple[float, float, float] = (0.0, 0.0, 0.0), **kwargs
) -> Camera:
    """A camera at ``eye`` looking at ``target``, both moved by CAMERA_OFFSET (rounded to 10
    digits, so that scene files show short numbers)."""
    shift = lambda p: tuple(round(a + b, 10) for a, b in zip(p, CAMERA_OFFSET, strict=True))  # noqa: E731
    return Camera(eye=shift(eye), target=shift(target), **kwargs)


RED_PLASTIC = Material(ambient=(0.25, 0.05, 0.05), diffuse=(0.8, 0.12, 0.1), specular=(0.7, 0.7, 0.7), shininess=48.0)
GOLD = Material(ambient=(0.25, 0.2, 0.07), diffuse=(0.75, 0.6, 0.23), specular=(0.63, 0.56, 0.37), shininess=32.0)
BLUE_PLASTIC = Material(ambient=(0.05, 0.08, 0.25), diffuse=(0.15, 0.3, 0.8), specular=(0.6, 0.6, 0.6), shininess=32.0)
GREEN_PLASTIC = Material(ambient=(0.05, 0.2, 0.05), diffuse=(0.2, 0.65, 0.2), specular=(0.5, 0.5, 0.5), shininess=24.0)
WHITE_CERAMIC = Material(ambient=(0.2, 0.2, 0.2), diffuse=(0.85, 0.85, 0.82), specular=(0.9, 0.9, 0.9), shininess=64.0)
FLOOR = Material(ambient=(0.15, 0.15, 0.15), diffuse=(0.55, 0.55, 0.58), specular=(0.5, 0.5, 0.5), shininess=16.0)
ORANGE_FRONT = Material(ambient=(0.25, 0.12, 0.02), diffuse=(0.9, 0.45, 0.08), specular=(0.6, 0.6, 0.6), shininess=32.0)
TEAL_BACK = Material(ambient=(0.02, 0.18, 0.18), diffuse=(0.1, 0.6, 0.6), specular=(0.6, 0.6, 0.6), shininess=32.0)

KEY_LIGHT = DirectionalLight(direction=(-0.45, 0.6, 0.66))
"""From the upper left in front: the classic key light."""

BACKGROUND = (0.05, 0.05, 0.08, 1.0)

SPHERE = BuiltinMesh.of("uv_sphere", segments=64, rings=32)
MEDIUM_SPHERE = BuiltinMesh.of("uv_sphere", segments=24, rings=12)
COARSE_SPHERE = BuiltinMesh.of("uv_sphere", segments=10, rings=5)
PLANE = BuiltinMesh.of("plane")


def _floor(y: float = -1.0, size: float = 4.0, mesh: BuiltinMesh = PLANE) -> SceneObject:
    """A built-in plane (the x-y square [-1, 1]^2 facing +z) laid down facing +y, half-width ``size``."""
    model = compose(translate(0.0, y, 0.0), rotate((1.0, 0.0, 0.0), -90.0), scale(size, size, 1.0))
    return SceneObject(mesh, model=model, material=FLOOR, name="floor")


# ---------------------------------------------------------------------------------------------
# The scenes, in the order the CLI and the gallery list them.


@_register("default", "A red plastic sphere lit by one directional light, Blinn-Phong per pixel", "readme")
def _default() -> Scene:
    return Scene(
        objects=(SceneObject(SPHERE, material=RED_PLASTIC, name="sphere"),),
        lights=(KEY_LIGHT,),
        camera=offset_camera((0.3, 0.45, 3.9)),
        background=BACKGROUND,
    )


def _grid_factory(model: ReflectionModel, frequency: Frequency) -> Callable[[], Scene]:
    def factory() -> Scene:
        return Scene(
            objects=(SceneObject(MEDIUM_SPHERE, material=GOLD, name="sphere"),),
            lights=(PointLight(position=(1.1, 1.3, 2.6), attenuation=(1.0, 0.04, 0.01)),),
            camera=offset_camera((0.2, 0.35, 3.9)),
            lighting=Lighting(model=model, frequency=frequency),
            background=BACKGROUND,
        )

    return factory


_MODEL_NAMES = {"lambert": "Lambert", "phong": "Phong", "blinn_phong": "Blinn-Phong", "toon": "Toon"}

for _model in REFLECTION_MODELS:
    for _frequency in FREQUENCIES:
        _register(
            grid_scene_name(_model, _frequency),
            f"{_MODEL_NAMES[_model]} {_frequency.replace('_', ' ')} on a 24-segment gold sphere under a point light",
            "grid",
        )(_grid_factory(_model, _frequency))
del _model, _frequency


@_register(
    "light_directional", "A sphere on a floor under one directional light: no attenuation, one direction", "light-kind"
)
def _light_directional() -> Scene:
    return Scene(
        objects=(SceneObject(SPHERE, material=BLUE_PLASTIC, name="sphere"), _floor()),
        lights=(DirectionalLight(direction=(0.5, 0.8, 0.4)),),
        camera=offset_camera((0.4, 1.9, 5.2), (0.0, -0.3, 0.0)),
        background=BACKGROUND,
    )


@_register(
    "light_point", "A sphere on a floor under a nearby point light with linear and quadratic attenuation", "light-kind"
)
def _light_point() -> Scene:
    return Scene(
        objects=(SceneObject(SPHERE, material=BLUE_PLASTIC, name="sphere"), _floor()),
        lights=(PointLight(position=(1.0, 1.0, 2.0), attenuation=(1.0, 0.1, 0.08)),),
        camera=offset_camera((0.4, 1.9, 5.2), (0.0, -0.3, 0.0)),
        background=BACKGROUND,
    )


@_register(
    "light_spot", "A sphere on a floor under a spot light (cutoff 25 degrees, exponent 8) from above", "light-kind"
)
def _light_spot() -> Scene:
    return Scene(
        objects=(SceneObject(SPHERE, material=BLUE_PLASTIC, name="sphere"), _floor()),
        lights=(
            SpotLight(
                position=(0.9, 3.2, 1.6), spot_direction=(-0.3, -1.0, -0.55), spot_cutoff=25.0, spot_exponent=8.0
            ),
        ),
        camera=offset_camera((0.4, 1.9, 5.2), (0.0, -0.3, 0.0)),
        background=BACKGROUND,
    )


@_register(
    "lights_all_kinds",
    "A sphere on a floor under a dim blue directional, a warm point and a white spot light",
    "light-kind",
)
def _lights_all_kinds() -> Scene:
    return Scene(
        objects=(SceneObject(SPHERE, material=WHITE_CERAMIC, name="sphere"), _floor()),
        lights=(
            DirectionalLight(direction=(-0.6, 0.7, 0.3), diffuse=(0.2, 0.25, 0.45), specular=(0.2, 0.25, 0.45)),
            PointLight(
                position=(-1.5, 0.0, 1.4),
                attenuation=(1.0, 0.3, 0.15),
                diffuse=(1.0, 0.6, 0.3),
                specular=(1.0, 0.7, 0.4),
            ),
            SpotLight(
                position=(1.2, 3.0, 1.0), spot_direction=(-0.4, -1.0, -0.3), spot_cutoff=20.0, spot_exponent=12.0
            ),
        ),
        camera=offset_camera((0.4, 1.9, 5.2), (0.0, -0.3, 0.0)),
        background=BACKGROUND,
    )


@_register(
    "two_sided",
    "Two planes with orange fronts and teal backs, the right one turned away; two-sided lighting",
    "two-sided",
)
def _two_sided() -> Scene:
    # The plane faces +z, the camera: the left one stays turned towards it, the right one is
    # turned away (its back towards the viewer); both are tilted so that no light grazes them.
    facing = compose(
        translate(-1.1, 0.0, 0.0), rotate((0.0, 1.0, 0.0), 25.0), rotate((1.0, 0.0, 0.0), -15.0), scale(0.8, 0.8, 1.0)
    )
    turned = compose(
        translate(1.1, 0.0, 0.0), rotate((0.0, 1.0, 0.0), 155.0), rotate((1.0, 0.0, 0.0), 15.0), scale(0.8, 0.8, 1.0)
    )
    return Scene(
        objects=(
            SceneObject(PLANE, model=facing, material=ORANGE_FRONT, back_material=TEAL_BACK, name="front"),
            SceneObject(PLANE, model=turned, material=ORANGE_FRONT, back_material=TEAL_BACK, name="back"),
        ),
        lights=(
            DirectionalLight(direction=(0.2, 0.3, 1.0), diffuse=(0.6, 0.6, 0.6), specular=(0.6, 0.6, 0.6)),
            PointLight(position=(0.0, 0.8, 2.0), attenuation=(1.0, 0.1, 0.05), diffuse=(0.4, 0.4, 0.4)),
        ),
        camera=offset_camera((0.0, 0.4, 5.2)),
        lighting=Lighting(two_sided=True),
        background=BACKGROUND,
    )


@_register("teapot_toon", "The lecture's toon teapot: intensity per vertex, four bands per fragment", "lecture")
def _teapot_toon() -> Scene:
    return Scene(
        objects=(
            SceneObject(
                BuiltinMesh.of("teapot"), model=rotate((0.0, 1.0, 0.0), -30.0), material=RED_PLASTIC, name="teapot"
            ),
        ),
        lights=(DirectionalLight(direction=(0.4, 0.7, 0.6)),),
        camera=offset_camera((0.0, 1.0, 2.7)),
        lighting=Lighting(model="toon", frequency="per_vertex"),
        background=(0.9, 0.9, 0.92, 1.0),
    )


def _coarse_sphere(frequency: Frequency) -> Scene:
    return Scene(
        objects=(SceneObject(COARSE_SPHERE, material=WHITE_CERAMIC, name="sphere"),),
        lights=(PointLight(position=(0.45, 0.55, 1.35), attenuation=(1.0, 0.0, 0.6)),),
        camera=offset_camera((0.1, 0.2, 3.6)),
        lighting=Lighting(frequency=frequency),
        background=BACKGROUND,
    )


@_register(
    "coarse_sphere_per_vertex",
    "The lecture's figure: a 10-segment sphere, a close point light, lit per vertex (Gouraud)",
    "lecture",
)
def _coarse_sphere_per_vertex() -> Scene:
    return _coarse_sphere("per_vertex")


@_register(
    "coarse_sphere_per_pixel",
    "The same coarse sphere and close point light lit per pixel: the highlight survives",
    "lecture",
)
def _coarse_sphere_per_pixel() -> Scene:
    return _coarse_sphere("per_pixel")


@_register(
    "nonuniform_scale",
    "A sphere squashed to an ellipsoid (scale 1.7, 0.6, 1) and tilted: needs the normal matrix",
    "normals",
)
def _nonuniform_scale() -> Scene:
    model = compose(rotate((0.0, 0.0, 1.0), 30.0), rotate((1.0, 0.0, 0.0), 20.0), scale(1.7, 0.6, 1.0))
    return Scene(
        objects=(SceneObject(SPHERE, model=model, material=GREEN_PLASTIC, name="ellipsoid"),),
        lights=(KEY_LIGHT, PointLight(position=(1.8, -0.6, 2.0), attenuation=(1.0, 0.1, 0.05))),
        camera=offset_camera((0.2, 0.3, 4.6)),
        background=BACKGROUND,
    )


@_register(
    "multi_object",
    "A cube, a torus, an icosphere and a sphere on a floor under a key light and a point light",
    "multi-object",
)
def _multi_object() -> Scene:
    return Scene(
        objects=(
            _floor(y=-0.6, size=4.0),
            SceneObject(
                BuiltinMesh.of("cube"),
                model=compose(translate(-1.5, -0.15, -0.4), rotate((0.0, 1.0, 0.0), 35.0), scale(0.45, 0.45, 0.45)),
                material=RED_PLASTIC,
                name="cube",
            ),
            SceneObject(
                BuiltinMesh.of("torus"),
                model=compose(translate(0.0, -0.1, 0.6), rotate((1.0, 0.0, 0.0), 60.0), scale(0.5, 0.5, 0.5)),
                material=GOLD,
                name="torus",
            ),
            SceneObject(
                BuiltinMesh.of("icosphere", subdivisions=3),
                model=compose(translate(1.45, -0.1, -0.3), scale(0.5, 0.5, 0.5)),
                material=GREEN_PLASTIC,
                name="icosphere",
            ),
            SceneObject(
                SPHERE,
                model=compose(translate(0.3, 0.0, -1.6), scale(0.6, 0.6, 0.6)),
                material=BLUE_PLASTIC,
                name="sphere",
            ),
        ),
        lights=(KEY_LIGHT, PointLight(position=(1.0, 1.2, 1.8), attenuation=(1.0, 0.1, 0.05), diffuse=(0.6, 0.6, 0.6))),
        camera=offset_camera((0.4, 1.7, 5.2), (0.0, -0.3, -0.4)),
        background=BACKGROUND,
    )


@_register(
    "color_material",
    "glColorMaterial: a sphere's vertex colours as ambient and diffuse; the floor, without colours, white",
    "color-material",
)
def _color_material() -> Scene:
    # the floor has no colour array: under a colour material it takes GL's current colour, white
    return Scene(
        objects=(
            SceneObject(BuiltinMesh.of("colour_sphere", segments=24, rings=12), material=WHITE_CERAMIC, name="sphere"),
            _floor(),
        ),
        lights=(KEY_LIGHT, PointLight(position=(1.5, 1.0, 2.5), attenuation=(1.0, 0.1, 0.05), diffuse=(0.5, 0.5, 0.5))),
        camera=offset_camera((0.4, 1.9, 5.2), (0.0, -0.3, 0.0)),
        lighting=Lighting(color_material="ambient_and_diffuse"),
        background=BACKGROUND,
    )


# ---------------------------------------------------------------------------------------------
# The lecture gallery's base scenes (tag ``gallery``): one per figure that no scene above shows.
# wgpu_lighting.apps.gallery.figures derives each figure's series from its base (a term zeroed, a light
# turned, an exponent changed), so every panel starts from a scene defined here.

TEAPOT = BuiltinMesh.of("teapot")
COARSE_TEAPOT = BuiltinMesh.of("teapot", tessellation=3)
FACETED_SPHERE = BuiltinMesh.of("uv_sphere", segments=16, rings=8)
COARSE_FLOOR = BuiltinMesh.of("plane", divisions=4)
FINE_FLOOR = BuiltinMesh.of("plane", divisions=64)
# Ambient as bright as diffuse ("in the real world diffuse and ambient are equivalent"), so
# the ambient-only panels of the components figure are not black.
TERRACOTTA = Material(ambient=(0.7, 0.22, 0.12), diffuse=(0.7, 0.22, 0.12), specular=(0.8, 0.8, 0.8), shininess=40.0)
MATTE_WHITE = Material(ambient=(0.2, 0.2, 0.2), diffuse=(0.9, 0.9, 0.9))
SMALL_SPHERE_ASIDE = compose(translate(-0.5, -0.45, -0.15), scale(0.55, 0.55, 0.55))
"""A small sphere resting on the floor left of where the lights below fall, so the pool of light stays in view."""


def _aimed_spot(position, target, **kwargs) -> SpotLight:
    """A spot light at ``position`` whose axis passes through ``target``."""
    axis = tuple(round(t - p, 10) for t, p in zip(target, position, strict=True))
    return SpotLight(position=position, spot_direction=axis, **kwargs)


SPOT_FROM_ABOVE = _aimed_spot(
    (0.9, 2.8, 1.5), (0.55, -1.0, 0.65), spot_cutoff=25.0, spot_exponent=0.0, attenuation=(1.0, 0.0, 0.01)
)


def _floor_scene(
    lights, sphere=SPHERE, floor=PLANE, lighting: Lighting = Lighting(), sphere_model=SMALL_SPHERE_ASIDE
) -> Scene:
    """A blue sphere on a floor, seen from the front and above: the light-kind family's camera."""
    return Scene(
        objects=(SceneObject(sphere, model=sphere_model, material=BLUE_PLASTIC, name="sphere"), _floor(mesh=floor)),
        lights=tuple(lights),
        camera=offset_camera((0.4, 1.9, 5.2), (0.0, -0.3, 0.0)),
        lighting=lighting,
        background=BACKGROUND,
    )


@_register(
    "components",
    "The components figure: a teapot with ambient, diffuse and specular terms all on",
    "gallery",
    "lecture",
)
def _components() -> Scene:
    return Scene(
        objects=(SceneObject(TEAPOT, model=rotate((0.0, 1.0, 0.0), -25.0), material=TERRACOTTA, name="teapot"),),
        lights=(DirectionalLight(direction=(-0.4, 0.75, 0.6), ambient=(0.25, 0.25, 0.25)),),
        camera=offset_camera((0.0, 0.8, 2.55), (0.0, 0.02, 0.0)),
        background=BACKGROUND,
    )


@_register(
    "lambert_wall",
    "Lambert's law: a wall facing the camera and a ball, light 60 degrees off the wall's normal",
    "gallery",
    "lecture",
)
def _lambert_wall() -> Scene:
    wall = scale(1.45, 1.45, 1.0)
    ball = compose(translate(0.0, 0.0, 0.55), scale(0.5, 0.5, 0.5))
    return Scene(
        objects=(
            SceneObject(PLANE, model=wall, material=MATTE_WHITE, name="wall"),
            SceneObject(SPHERE, model=ball, material=MATTE_WHITE, name="ball"),
        ),
        lights=(DirectionalLight(direction=(math.sin(math.radians(60.0)), 0.0, math.cos(math.radians(60.0)))),),
        camera=offset_camera((0.0, 0.0, 4.3)),
        lighting=Lighting(model="lambert", global_ambient=(0.0, 0.0, 0.0)),
        background=BACKGROUND,
    )


@_register(
    "flattened_sphere",
    "A sphere flattened to a lens (scale 1.5, 0.35, 1.5) and tilted: the normal matrix's test",
    "gallery",
    "normals",
)
def _flattened_sphere() -> Scene:
    model = compose(rotate((0.0, 0.0, 1.0), 20.0), rotate((1.0, 0.0, 0.0), 25.0), scale(1.5, 0.35, 1.5))
    return Scene(
        objects=(SceneObject(SPHERE, model=model, material=GREEN_PLASTIC, name="lens"),),
        lights=(DirectionalLight(direction=(-0.3, 1.0, 0.45)),),
        camera=offset_camera((0.0, 0.6, 4.4)),
        background=BACKGROUND,
    )


@_register("faceted_sphere", "A 16-segment sphere with a normal per face (flat shading)", "gallery", "normals")
def _faceted_sphere() -> Scene:
    return Scene(
        objects=(SceneObject(FACETED_SPHERE, material=GOLD, normals="face", name="sphere"),),
        lights=(KEY_LIGHT,),
        camera=offset_camera((0.3, 0.45, 3.9)),
        background=BACKGROUND,
    )


@_register(
    "faceted_teapot", "A coarse teapot (tessellation 3) with a normal per face (flat shading)", "gallery", "normals"
)
def _faceted_teapot() -> Scene:
    return Scene(
        objects=(
            SceneObject(
                COARSE_TEAPOT, model=rotate((0.0, 1.0, 0.0), -25.0), material=GOLD, normals="face", name="teapot"
            ),
        ),
        lights=(KEY_LIGHT,),
        camera=offset_camera((0.0, 0.9, 2.9), (0.0, 0.05, 0.0)),
        background=BACKGROUND,
    )


@_register(
    "attenuation_floor",
    "A point light low over a floor, attenuation (1, 0.2, 0.2): the pool of light shrinks",
    "gallery",
)
def _attenuation_floor() -> Scene:
    return _floor_scene(
        [PointLight(position=(0.35, -0.25, 0.55), attenuation=(1.0, 0.2, 0.2), diffuse=(1.3, 1.3, 1.3))]
    )


@_register("spot_floor", "A spot light from above on a floor and a sphere, cutoff 25 degrees, exponent 0", "gallery")
def _spot_floor() -> Scene:
    return _floor_scene([SPOT_FROM_ABOVE], lighting=Lighting(global_ambient=(0.1, 0.1, 0.1)))


@_register(
    "shininess_sphere", "A red plastic sphere under a directional light, Phong, shininess 32", "gallery", "lecture"
)
def _shininess_sphere() -> Scene:
    material = replace(RED_PLASTIC, shininess=32.0, specular=(0.8, 0.8, 0.8))
    return Scene(
        objects=(SceneObject(SPHERE, material=material, name="sphere"),),
        lights=(DirectionalLight(direction=(-0.7, 0.55, 0.45)),),
        camera=offset_camera((0.3, 0.45, 3.9)),
        lighting=Lighting(model="phong"),
        background=BACKGROUND,
    )


def _coarse_spot(sphere: BuiltinMesh, floor: BuiltinMesh) -> Scene:
    spot = _aimed_spot(
        (0.9, 2.8, 1.5), (0.55, -1.0, 0.65), spot_cutoff=22.0, spot_exponent=2.0, attenuation=(1.0, 0.0, 0.01)
    )
    return _floor_scene(
        [spot], sphere=sphere, floor=floor, lighting=Lighting(frequency="per_vertex", global_ambient=(0.1, 0.1, 0.1))
    )


@_register(
    "coarse_spot_per_vertex",
    "The lecture's figure: a spot light on a coarse floor and sphere, lit per vertex",
    "gallery",
    "lecture",
)
def _coarse_spot_per_vertex() -> Scene:
    return _coarse_spot(COARSE_SPHERE, COARSE_FLOOR)


@_register("fine_point_per_vertex", "The coarse sphere's point light on a 64-segment sphere, lit per vertex", "gallery")
def _fine_point_per_vertex() -> Scene:
    return replace(_coarse_sphere("per_vertex"), objects=(SceneObject(SPHERE, material=WHITE_CERAMIC, name="sphere"),))


@_register(
    "fine_spot_per_vertex",
    "The coarse spot light scene on a 64x64 floor and a 64-segment sphere, lit per vertex",
    "gallery",
)
def _fine_spot_per_vertex() -> Scene:
    return _coarse_spot(SPHERE, FINE_FLOOR)


@_register(
    "toon_bands_teapot",
    "The toon teapot lit from the upper left so all four bands show; intensity per vertex",
    "gallery",
    "lecture",
)
def _toon_bands_teapot() -> Scene:
    return replace(_teapot_toon(), lights=(DirectionalLight(direction=(-0.6, 0.6, 0.5)),))


# ---------------------------------------------------------------------------------------------
# The hard cases (tag ``hard-case``, docs/spec.md section 8): inputs where the naive formula gives
# NaN, Inf or a wrong colour. wgpu_lighting.verify.hardcases states, per case, what goes wrong naively,
# what guards it and the error bound every backend is held to; some cases derive a value the
# registry's rules keep out of a stored scene (shininess 0 or 10000) from the scene here.
#
# Cameras marked "exact" look straight down -z from a point whose coordinates float32 holds
# exactly, so view space is world space shifted by exact amounts and a value meant to be
# exact (L + V = 0, dot(N, L) = 1) stays exact on the GPU.


def _exact_camera(z: float = 4.0, **kwargs) -> Camera:
    return Camera(eye=(0.25, 0.125, z), target=(0.25, 0.125, 0.0), **kwargs)


def _tilted_plane(material: Material = GOLD, size: float = 1.6) -> SceneObject:
    """The built-in plane (facing +z) turned a little away, so light and view are not along its normal."""
    model = compose(rotate((1.0, 0.0, 0.0), -35.0), rotate((0.0, 1.0, 0.0), 20.0), scale(size, size, 1.0))
    return SceneObject(BuiltinMesh.of("plane", divisions=8), model=model, material=material, name="plane")


@_register(
    "hard_sliver_triangles", "A sphere of 1024 x 3 sliver triangles with a normal per face (flat shading)", "hard-case"
)
def _hard_sliver_triangles() -> Scene:
    mesh = BuiltinMesh.of("uv_sphere", segments=1024, rings=3)
    return Scene(
        objects=(SceneObject(mesh, material=GOLD, normals="face", name="slivers"),),
        lights=(KEY_LIGHT,),
        camera=offset_camera((0.3, 0.45, 3.9)),
        background=BACKGROUND,
    )


@_register(
    "hard_nonuniform_scale",
    "A sphere scaled (1, 0.01, 100) into a long blade: the normal matrix's extreme",
    "hard-case",
)
def _hard_nonuniform_scale() -> Scene:
    # The long axis lies across the view (turned about x onto -y, then about y and z): a blade
    # through the camera would clip a third of its vertices at the near plane, a hard case of its own.
    model = compose(
        rotate((0.0, 0.0, 1.0), 35.0),
        rotate((0.0, 1.0, 0.0), 50.0),
        rotate((1.0, 0.0, 0.0), 90.0),
        scale(1.0, 0.01, 100.0),
    )
    return Scene(
        objects=(SceneObject(SPHERE, model=model, material=GREEN_PLASTIC, name="blade"),),
        lights=(KEY_LIGHT, PointLight(position=(1.5, 1.0, 2.5), attenuation=(1.0, 0.1, 0.05))),
        camera=offset_camera((0.2, 0.3, 4.6)),
        background=BACKGROUND,
    )


@_register(
    "hard_mirror", "A sphere mirrored by scale (-1, 1, 1), two-sided with a teal back: winding must flip", "hard-case"
)
def _hard_mirror() -> Scene:
    model = compose(rotate((0.0, 1.0, 0.0), 30.0), scale(-1.0, 1.0, 1.0))
    return Scene(
        objects=(SceneObject(SPHERE, model=model, material=ORANGE_FRONT, back_material=TEAL_BACK, name="mirrored"),),
        lights=(KEY_LIGHT,),
        camera=offset_camera((0.3, 0.45, 3.9)),
        lighting=Lighting(two_sided=True),
        background=BACKGROUND,
    )


@_register("hard_singular_matrix", "A sphere scaled by 0 on y (a disc): a model matrix with no inverse", "hard-case")
def _hard_singular_matrix() -> Scene:
    model = compose(rotate((0.0, 0.0, 1.0), 10.0), scale(1.0, 0.0, 1.0))
    return Scene(
        # The sphere's upper and lower halves flatten onto one disc: coincident triangles that
        # each API's depth test breaks differently. Culling the back faces, as an OpenGL program
        # would with glCullFace(GL_BACK), leaves the one side the camera looks at.
        objects=(SceneObject(SPHERE, model=model, material=GOLD, name="disc", cull="back"),),
        lights=(DirectionalLight(direction=(0.3, 1.0, 0.4)),),
        camera=offset_camera((0.2, 2.6, 2.9)),
        background=BACKGROUND,
    )


@_register(
    "hard_shininess", "Blinn-Phong under a low side light: the base of the shininess 0 and 10000 cases", "hard-case"
)
def _hard_shininess() -> Scene:
    material = Material(ambient=(0.1, 0.1, 0.1), diffuse=(0.5, 0.5, 0.5), specular=(0.6, 0.6, 0.6), shininess=32.0)
    return Scene(
        objects=(SceneObject(SPHERE, material=material, name="sphere"),),
        lights=(DirectionalLight(direction=(1.0, 0.15, -0.35)),),
        camera=offset_camera((0.3, 0.45, 3.9)),
        background=BACKGROUND,
    )


@_register(
    "hard_light_behind", "Phong, light from behind the sphere: R.V > 0 where N.L < 0, yet no highlight", "hard-case"
)
def _hard_light_behind() -> Scene:
    return Scene(
        objects=(SceneObject(SPHERE, material=RED_PLASTIC, name="sphere"),),
        lights=(DirectionalLight(direction=(0.35, 0.25, -1.0)),),
        camera=offset_camera((0.3, 0.45, 3.9)),
        lighting=Lighting(model="phong"),
        background=BACKGROUND,
    )


@_register("hard_v_minus_l", "Light straight from behind, eye at infinity: V = -L everywhere, L + V = 0", "hard-case")
def _hard_v_minus_l() -> Scene:
    return Scene(
        objects=(SceneObject(SPHERE, material=RED_PLASTIC, name="sphere"),),
        lights=(DirectionalLight(direction=(0.0, 0.0, -1.0)),),
        camera=_exact_camera(),
        lighting=Lighting(local_viewer=False),
        background=BACKGROUND,
    )


@_register("hard_light_on_surface", "A point light lying on a plane (d = 0 at its vertex), lit per vertex", "hard-case")
def _hard_light_on_surface() -> Scene:
    # exact camera, identity model: the plane's centre vertex and the light are the same float32 point
    plane = SceneObject(BuiltinMesh.of("plane", size=3.0, divisions=8), material=GOLD, name="plane")
    return Scene(
        objects=(plane,),
        lights=(PointLight(position=(0.0, 0.0, 0.0), attenuation=(1.0, 0.5, 0.5)),),
        camera=_exact_camera(3.0),
        lighting=Lighting(frequency="per_vertex"),
        background=BACKGROUND,
    )


@_register(
    "hard_attenuation_tiny",
    "Point light with attenuation (0, 0, 1e-12) and colour 1e-6: the factor is capped at 1e6",
    "hard-case",
)
def _hard_attenuation_tiny() -> Scene:
    # light colours of 1e-6 bring the capped factor 1e6 back to a visible 1: without the cap the
    # sphere would be 1e5 bright, and float32's error of N.L is not multiplied by 1e6
    light = PointLight(
        position=(1.0, 1.2, 2.0), attenuation=(0.0, 0.0, 1e-12), diffuse=(1e-6, 1e-6, 1e-6), specular=(1e-6, 1e-6, 1e-6)
    )
    return Scene(
        objects=(SceneObject(SPHERE, material=GOLD, name="sphere"),),
        lights=(light,),
        camera=offset_camera((0.3, 0.45, 3.9)),
        background=BACKGROUND,
    )


@_register(
    "hard_attenuation_huge", "Point light with attenuation (1e6, 0, 0): only emission and ambient remain", "hard-case"
)
def _hard_attenuation_huge() -> Scene:
    light = PointLight(position=(1.0, 1.2, 2.0), attenuation=(1e6, 0.0, 0.0), ambient=(1.0, 1.0, 1.0))
    material = replace(GOLD, emission=(0.05, 0.02, 0.0))
    return Scene(
        objects=(SceneObject(SPHERE, material=material, name="sphere"),),
        lights=(light,),
        camera=offset_camera((0.3, 0.45, 3.9)),
        background=BACKGROUND,
    )


def _spot_scene(cutoff: float, exponent: float, position=(0.4, 1.5, 0.9), target=(0.0, -1.0, 0.0)) -> Scene:
    spot = _aimed_spot(
        position,
        target,
        spot_cutoff=cutoff,
        spot_exponent=exponent,
        attenuation=(1.0, 0.0, 0.01),
        ambient=(0.2, 0.2, 0.2),
    )
    return _floor_scene([spot], lighting=Lighting(global_ambient=(0.1, 0.1, 0.1)))


@_register("hard_spot_cutoff_0", "A spot light with cutoff 0: only its axis is inside the cone", "hard-case")
def _hard_spot_cutoff_0() -> Scene:
    return _spot_scene(0.0, 0.0)


@_register(
    "hard_spot_cutoff_90", "A spot light with cutoff 90 degrees: a half-space, cos(cutoff) exactly 0", "hard-case"
)
def _hard_spot_cutoff_90() -> Scene:
    return _spot_scene(90.0, 2.0, position=(0.4, -0.2, 0.9), target=(-0.6, -0.2, 0.9))


@_register("hard_spot_cutoff_180", "A spot light with cutoff 180: OpenGL's point light, no cone at all", "hard-case")
def _hard_spot_cutoff_180() -> Scene:
    return _spot_scene(180.0, 10.0)


@_register(
    "hard_spot_exponent_0", "A spot light with cutoff 90 and exponent 0 from above: uniform, cos^0 = 1", "hard-case"
)
def _hard_spot_exponent_0() -> Scene:
    return _spot_scene(90.0, 0.0)


@_register(
    "hard_spot_exponent_128", "A spot light with exponent 128: a tight falloff inside a 40-degree cone", "hard-case"
)
def _hard_spot_exponent_128() -> Scene:
    return _spot_scene(40.0, 128.0)


@_register(
    "hard_spot_cone_edge", "A spot whose cone edge crosses floor and sphere: points on the edge are inside", "hard-case"
)
def _hard_spot_cone_edge() -> Scene:
    return _spot_scene(30.0, 0.0)


@_register(
    "hard_grazing", "A directional light exactly in a plane's plane: dot(N, L) = 0 exactly in float32", "hard-case"
)
def _hard_grazing() -> Scene:
    # exact camera, identity model: n = (0, 0, 1) and L = (1, 0, 0) exactly, so N.L is exactly 0
    plane = SceneObject(BuiltinMesh.of("plane", size=2.5, divisions=4), material=GOLD, name="plane")
    fill = DirectionalLight(direction=(0.3, 0.4, 1.0), diffuse=(0.4, 0.4, 0.4), specular=(0.0, 0.0, 0.0))
    return Scene(
        objects=(plane,),
        lights=(DirectionalLight(direction=(1.0, 0.0, 0.0)), fill),
        camera=_exact_camera(3.0),
        background=BACKGROUND,
    )


FAR_AWAY = 1.0e5
"""How far the far-from-the-origin case sits: float32 spacing there is 0.0078 world units."""


@_register("hard_far_from_origin", "A sphere 1e5 units from the origin, camera and light beside it", "hard-case")
def _hard_far_from_origin() -> Scene:
    far = FAR_AWAY
    dx, dy, _ = CAMERA_OFFSET
    obj = SceneObject(SPHERE, model=translate(far, far, 0.0), material=WHITE_CERAMIC, name="sphere")
    return Scene(
        objects=(obj,),
        lights=(PointLight(position=(far + 1.5, far + 1.0, 2.0), attenuation=(1.0, 0.1, 0.0)),),
        camera=Camera(eye=(far + dx, far + dy + 0.45, 3.9), target=(far + dx, far + dy, 0.0)),
        background=BACKGROUND,
    )


def _scaled_scene(s: float) -> Scene:
    """light_point with every length multiplied by ``s`` (attenuation rescaled to match)."""
    obj = SceneObject(SPHERE, model=scale(s, s, s), material=BLUE_PLASTIC, name="sphere")
    light = PointLight(position=(1.0 * s, 1.0 * s, 2.0 * s), attenuation=(1.0, 0.1 / s, 0.08 / (s * s)))
    camera = Camera(
        eye=(0.313713 * s, 0.4593 * s, 3.9 * s), target=(0.013713 * s, 0.0093 * s, 0.0), near=0.1 * s, far=100.0 * s
    )
    return Scene(objects=(obj,), lights=(light, KEY_LIGHT), camera=camera, background=BACKGROUND)


@_register("hard_scale_tiny", "The point-lit sphere with every length times 1e-4", "hard-case")
def _hard_scale_tiny() -> Scene:
    return _scaled_scene(1e-4)


@_register("hard_scale_huge", "The point-lit sphere with every length times 1e4", "hard-case")
def _hard_scale_huge() -> Scene:
    return _scaled_scene(1e4)


@_register(
    "hard_toon_threshold",
    "Toon on a plane facing the light (intensity exactly 1.0, the first threshold) and a ball",
    "hard-case",
)
def _hard_toon_threshold() -> Scene:
    # exact camera, identity model, light along +z: n = L = (0, 0, 1) exactly, dot = 1 = threshold
    # (a sphere beside it gives intensities off the thresholds too)
    plane = SceneObject(BuiltinMesh.of("plane", size=2.5), material=RED_PLASTIC, name="plane")
    ball = SceneObject(
        MEDIUM_SPHERE,
        model=compose(translate(0.7, 0.55, 0.6), scale(0.45, 0.45, 0.45)),
        material=RED_PLASTIC,
        name="ball",
    )
    return Scene(
        objects=(plane, ball),
        lights=(DirectionalLight(direction=(0.0, 0.0, 1.0)),),
        camera=_exact_camera(),
        lighting=Lighting(model="toon", toon_thresholds=(1.0, 0.5, 0.25)),
        background=BACKGROUND,
    )


@_register(
    "hard_bright_colours", "Light colours of 3 and emission 0.6: sums above 1, clamped in rgba8 only", "hard-case"
)
def _hard_bright_colours() -> Scene:
    material = replace(GOLD, emission=(0.6, 0.3, 0.1))
    light = PointLight(
        position=(1.0, 1.2, 2.0), attenuation=(1.0, 0.1, 0.05), diffuse=(3.0, 3.0, 3.0), specular=(2.0, 2.0, 2.0)
    )
    return Scene(
        objects=(SceneObject(SPHERE, material=material, name="sphere"),),
        lights=(light,),
        camera=offset_camera((0.3, 0.45, 3.9)),
        background=BACKGROUND,
    )


# --- scenes with many lights -----------------------------------------------------------------


@dataclass(frozen=True)
class LightScene:
    """A scene lit by any number of lights. ``scene`` holds the objects, camera and lighting
    options (and up to MAX_LIGHTS of the lights: toon's intensity light is ``lights[0]``);
    ``lights`` is the whole list, which the deferred and tiled paths draw."""

    scene: Scene
    lights: tuple[Light, ...]

    def forward_scene(self) -> Scene:
        """The same scene for the forward path; only when it has at most MAX_LIGHTS lights."""
        if len(self.lights) > MAX_LIGHTS:
            raise RenderError(
                f"{len(self.lights)} lights: the forward path holds at most {MAX_LIGHTS}; use path deferred or tiled"
            )
        return replace(self.scene, lights=self.lights)


def light_scene(scene: Scene, lights: Sequence[Light] | None = None) -> LightScene:
    lights = tuple(scene.lights if lights is None else lights)
    return LightScene(replace(scene, lights=lights[:MAX_LIGHTS]), lights)


MAX_MANY_LIGHTS = 16384
"""The most lights :func:`many_lights` makes. On lavapipe at 512x512 the tiled path draws 16384
in about 2 s and the deferred one (every light at every pixel) in about 13 s at 256x256; a
million would take minutes, and at 512x512 the tiled light lists (4 bytes per tile and light)
outgrow lavapipe's 128 MiB storage binding above 32768 lights (docs/many-lights.md)."""


def many_lights(
    count: int, seed: int = 0, *, kinds: Sequence[str] = ("point", "spot"), model: ReflectionModel = "blinn_phong"
) -> LightScene:
    """``count`` coloured point and spot lights (alternating by ``kinds``) scattered over a
    floor with three spheres, seeded. Their attenuation (1, 0, k2) scales with the spacing of
    the lights, so each lights a patch about 7 spacings wide at epsilon 1/255: the situation
    tiled culling is for."""
    if count < 1:
        raise ValueError(f"count {count} must be at least 1")
    if count > MAX_MANY_LIGHTS:
        raise SceneError("count", f"{checks.format_number(count)} is more than MAX_MANY_LIGHTS ({MAX_MANY_LIGHTS})")
    rng = np.random.default_rng(seed)
    spacing = 8.0 / math.sqrt(count)
    k2 = 16.0 / spacing**2
    height = min(max(0.5 * spacing, 0.1), 1.5)
    lights: list[Light] = []
    for i in range(count):
        kind = kinds[i % len(kinds)]
        x, z = rng.uniform(-4.0, 4.0, 2)
        position = (float(x), float(-1.0 + height * rng.uniform(0.5, 1.5)), float(z))
        hue = rng.uniform(0.0, 1.0, 3)
        red, green, blue = (float(c) for c in 4.0 * (0.25 + 0.75 * hue / hue.max()))
        colour = (red, green, blue)
        attenuation = (1.0, 0.0, float(k2))
        if kind == "spot":
            tilt = rng.normal(0.0, 0.3, 2)
            lights.append(
                SpotLight(
                    position=position,
                    attenuation=attenuation,
                    diffuse=colour,
                    specular=colour,
                    spot_direction=(float(tilt[0]), -1.0, float(tilt[1])),
                    spot_cutoff=float(rng.uniform(20.0, 60.0)),
                    spot_exponent=float(rng.uniform(0.0, 8.0)),
                )
            )
        else:
            lights.append(PointLight(position=position, attenuation=attenuation, diffuse=colour, specular=colour))
    floor = compose(translate(0.0, -1.0, 0.0), rotate((1.0, 0.0, 0.0), -90.0), scale(4.0, 4.0, 1.0))
    sphere = BuiltinMesh.of("uv_sphere", segments=32, rings=16)
    objects = (
        SceneObject(BuiltinMesh.of("plane", divisions=8), model=floor, material=FLOOR, name="floor"),
        SceneObject(
            sphere,
            model=compose(translate(-1.2, -0.4, 0.0), scale(0.6, 0.6, 0.6)),
            material=BLUE_PLASTIC,
            name="blue sphere",
        ),
        SceneObject(
            sphere,
            model=compose(translate(0.9, -0.55, -0.8), scale(0.45, 0.45, 0.45)),
            material=GOLD,
            name="gold sphere",
        ),
        SceneObject(
            sphere,
            model=compose(translate(0.4, -0.7, 1.2), scale(0.3, 0.3, 0.3)),
            material=WHITE_CERAMIC,
            name="white sphere",
        ),
    )
    scene = Scene(
        objects=objects,
        lights=tuple(lights[:MAX_LIGHTS]),
        camera=Camera(eye=(0.0137, 3.2093, 6.0), target=(0.0137, -0.9907, 0.0)),
        lighting=Lighting(model=model, local_viewer=True),
        background=BACKGROUND,
        name=f"many_lights_{count}_{seed}",
        description=f"{count} point and spot lights over a floor (seed {seed})",
    )
    return LightScene(scene, tuple(lights))
