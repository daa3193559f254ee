"""The scene: what is drawn and how it is lit, as frozen, validated values.

:mod:`.model` holds the types (named after glLight and glMaterial), :mod:`.library` the named
scenes every command shares, :mod:`.files` their TOML form, and :mod:`.meshes` the mesh a scene
object draws. The model's types and the entry points a user starts from are re-exported here:
``from wgpu_lighting.scene import Scene, PointLight, get_scene``.
"""

from __future__ import annotations

from ..geometry.mesh import Mesh
from .files import dumps_scene, load_scene, loads_scene, save_scene
from .library import SCENES, get_scene, many_lights
from .model import (
    FREQUENCIES,
    MAX_LIGHTS,
    REFLECTION_MODELS,
    BuiltinMesh,
    Camera,
    DirectionalLight,
    Light,
    Lighting,
    Material,
    MeshFile,
    PointLight,
    Scene,
    SceneObject,
    SpotLight,
)

__all__ = [
    "FREQUENCIES",
    "MAX_LIGHTS",
    "REFLECTION_MODELS",
    "SCENES",
    "BuiltinMesh",
    "Camera",
    "DirectionalLight",
    "Light",
    "Lighting",
    "Material",
    "Mesh",
    "MeshFile",
    "PointLight",
    "Scene",
    "SceneObject",
    "SpotLight",
    "dumps_scene",
    "get_scene",
    "load_scene",
    "loads_scene",
    "many_lights",
    "save_scene",
]
