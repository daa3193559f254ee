"""Framing: a camera placed so that the scene's meshes fill the view (``camera.fit = true``).

A mesh read from a file comes at whatever scale and place its author chose (a bunny 0.15 units
tall at (-0.02, 0.1, 0)); the default camera, 4 units from the origin, shows it 20 px tall. The
fit keeps the camera's direction (eye towards target) and its field of view, and moves it to the
bounding sphere of every object's mesh after the object's world_from_local: centred on the
sphere's centre, at the distance where the sphere fills the narrower of the two fields of view
(:meth:`~wgpu_lighting.scene.model.Camera.fitted_to`), near and far around the sphere. Lights
with a ``camera_offset`` follow, since the Scene places them from its camera.
"""

from __future__ import annotations

import os
from dataclasses import replace

import numpy as np

from ..errors import SceneError
from .meshes import local_positions
from .model import Scene


def bounding_sphere(
    scene: Scene, base_dir: str | os.PathLike | None = None
) -> tuple[tuple[float, float, float], float]:
    """(centre, radius) in world space holding every vertex of every object: the centre of
    their bounding box, the radius to the farthest vertex from it (within a few percent of the
    smallest sphere for the usual meshes, and found in one pass). A scene whose vertices all
    coincide has radius 0, which :func:`fit_camera` refuses."""
    points = []
    for i, obj in enumerate(scene.objects):
        try:
            local = local_positions(obj, None if base_dir is None else os.fspath(base_dir))
        except SceneError as error:
            raise error.under(f"objects[{i}]") from None
        world_from_local = np.array(obj.world_from_local, dtype=np.float64)
        points.append(local @ world_from_local[:3, :3].T + world_from_local[:3, 3])
    world = np.vstack(points)
    centre = (world.min(axis=0) + world.max(axis=0)) / 2.0
    radius = float(np.max(np.linalg.norm(world - centre, axis=1)))
    return (float(centre[0]), float(centre[1]), float(centre[2])), radius


def fit_camera(scene: Scene, aspect: float = 1.0, base_dir: str | os.PathLike | None = None) -> Scene:
    """``scene`` with its camera fitted to its meshes for a frame of width/height ``aspect`` (the
    camera's ``fit`` set); relative mesh paths are read against ``base_dir``."""
    centre, radius = bounding_sphere(scene, base_dir)
    if not radius > 0.0:
        raise SceneError("camera.fit", "every vertex of the scene is at one point; there is nothing to frame")
    return replace(scene, camera=scene.camera.fitted_to(centre, radius, aspect))
