"""Camera matrices and lights in eye space, in float64 on the CPU.

Spaces (named destination_from_source, so products read right to left):

- local: the mesh's own coordinates;
- world: the scene's; ``SceneObject.world_from_local`` (its model after its up_axis turn);
- view (eye): the camera at the origin looking down -z, +y up, right-handed (as in OpenGL);
  all lighting happens here (docs/spec.md section 2);
- clip: after the projection. OpenGL maps view depth to [-1, 1], WebGPU to [0, 1], so each
  API gets its own projection (``depth="negative_one_to_one"`` or ``"zero_to_one"``).

Everything is float64 numpy, with column vectors: ``p_view = view_from_world @ p_world``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .. import geometry
from ..scene.model import Camera, DirectionalLight, Light, PointLight, Scene, SceneObject, SpotLight

DepthRange = Literal["zero_to_one", "negative_one_to_one"]


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def view_from_world(camera: Camera) -> np.ndarray:
    """The look-at matrix (gluLookAt): the eye to the origin, the target along -z."""
    eye = np.array(camera.eye, dtype=np.float64)
    forward = _unit(np.array(camera.target, dtype=np.float64) - eye)
    right = _unit(np.cross(forward, np.array(camera.up, dtype=np.float64)))
    up = np.cross(right, forward)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = right, up, -forward
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def clip_from_view(camera: Camera, aspect: float, depth: DepthRange = "zero_to_one") -> np.ndarray:
    """The projection for one API's depth convention; ``aspect`` is width / height."""
    n, f = camera.near, camera.far
    m = np.zeros((4, 4))
    if camera.projection == "perspective":
        t = 1.0 / math.tan(math.radians(camera.fov_y) / 2.0)
        m[0, 0], m[1, 1], m[3, 2] = t / aspect, t, -1.0
        if depth == "zero_to_one":  # z_ndc = f (z + n) / ((n - f) z) ... maps -n -> 0, -f -> 1
            m[2, 2], m[2, 3] = f / (n - f), n * f / (n - f)
        else:  # OpenGL: -n -> -1, -f -> 1
            m[2, 2], m[2, 3] = (f + n) / (n - f), 2.0 * n * f / (n - f)
    else:
        half_h = camera.ortho_height / 2.0
        m[0, 0], m[1, 1], m[3, 3] = 1.0 / (half_h * aspect), 1.0 / half_h, 1.0
        if depth == "zero_to_one":
            m[2, 2], m[2, 3] = 1.0 / (n - f), n / (n - f)
        else:
            m[2, 2], m[2, 3] = 2.0 / (n - f), (f + n) / (n - f)
    return m


def model_matrix(obj: SceneObject) -> np.ndarray:
    """world_from_local of an object as a float64 array (its model after its up_axis turn)."""
    return np.array(obj.world_from_local, dtype=np.float64)


def cos_degrees(angle: float) -> float:
    """cos of an angle in degrees, exact at 90 (math.cos gives 6e-17 there, which would put a
    point exactly 90 degrees off a spot's axis outside a 90-degree cone)."""
    return 0.0 if angle == 90.0 else math.cos(math.radians(angle))


@dataclass(frozen=True, eq=False)
class ViewLight:
    """A light moved into view space, in the form the shaders and the reference use.

    ``kind`` is the effective kind: a SpotLight with cutoff 180 is a point light (OpenGL).
    ``position`` is (x, y, z, w): w = 0 gives the unit direction towards a directional light,
    w = 1 a position. The spot direction is moved by the upper 3x3 of view_from_world, not by
    its inverse transpose (docs/spec.md section 5): it is a direction, not a normal.
    """

    kind: Literal["directional", "point", "spot"]
    position: np.ndarray
    spot_direction: np.ndarray
    cos_cutoff: float
    spot_exponent: float
    attenuation: np.ndarray
    ambient: np.ndarray
    diffuse: np.ndarray
    specular: np.ndarray


def view_light(light: Light, view_from_world_: np.ndarray) -> ViewLight:
    view_from_world_3x3 = view_from_world_[:3, :3]  # moves directions: no translation
    colours = {name: np.array(getattr(light, name), dtype=np.float64) for name in ("ambient", "diffuse", "specular")}
    if isinstance(light, DirectionalLight):
        direction = _unit(view_from_world_3x3 @ _unit(np.array(light.direction, dtype=np.float64)))
        return ViewLight(
            "directional",
            np.append(direction, 0.0),
            np.array([0.0, 0.0, -1.0]),
            -1.0,
            0.0,
            np.array([1.0, 0.0, 0.0]),
            **colours,
        )
    position = view_from_world_ @ np.append(np.array(light.position, dtype=np.float64), 1.0)
    position[3] = 1.0
    attenuation = np.array(light.attenuation, dtype=np.float64)
    if isinstance(light, SpotLight) and light.spot_cutoff != 180.0:
        axis = _unit(view_from_world_3x3 @ _unit(np.array(light.spot_direction, dtype=np.float64)))
        return ViewLight(
            "spot", position, axis, cos_degrees(light.spot_cutoff), light.spot_exponent, attenuation, **colours
        )
    assert isinstance(light, (PointLight, SpotLight))
    return ViewLight("point", position, np.array([0.0, 0.0, -1.0]), -1.0, 0.0, attenuation, **colours)


def object_matrices(scene: Scene, obj: SceneObject) -> tuple[np.ndarray, np.ndarray, bool]:
    """view_from_local (float64 product), its 3x3 normal matrix and whether it mirrors: what the
    renderers upload per object and what the reference lights vertices with."""
    view_from_local = view_from_world(scene.camera) @ model_matrix(obj)
    normal = np.asarray(geometry.normal_matrix(view_from_local), dtype=np.float64)[:3, :3]
    return view_from_local, normal, bool(geometry.is_mirrored(view_from_local))


def view_lights(scene: Scene) -> tuple[ViewLight, ...]:
    """The scene's lights in view space, in scene order."""
    view = view_from_world(scene.camera)
    return tuple(view_light(light, view) for light in scene.lights)


def effective_light_kind(light: Light) -> str:
    """A light's kind as the shaders see it (a 180-degree spot is a point light)."""
    return "point" if isinstance(light, SpotLight) and light.spot_cutoff == 180.0 else light.kind


def effective_light_kinds(scene: Scene) -> frozenset[str]:
    """Light kinds as the shaders see them (a 180-degree spot is a point light)."""
    return frozenset(effective_light_kind(light) for light in scene.lights)
