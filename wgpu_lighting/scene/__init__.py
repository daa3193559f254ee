"""The scene: what is drawn and how it is lit, as frozen, validated values.

:mod:`.model` holds the types (named after glLight and glMaterial), :mod:`.library` the named
scenes every command shares, :mod:`.files` their TOML form, and :mod:`.meshes` the mesh a scene
object draws. The model's types and the entry points a user starts from are re-exported here:
``from wgpu_lighting.scene import Scene, PointLight, get_scene``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..geometry.mesh import Mesh
from .model import (
    FREQUENCIES,
    MAX_LIGHTS,
    MAX_OBJECTS,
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

if TYPE_CHECKING:
    from .files import dumps_scene, load_scene, loads_scene, save_scene
    from .library import SCENES, get_scene, many_lights

_LAZY = {
    "dumps_scene": "files",
    "load_scene": "files",
    "loads_scene": "files",
    "save_scene": "files",
    "SCENES": "library",
    "get_scene": "library",
    "many_lights": "library",
}
"""Names imported on first use: drawing a Mesh needs neither TOML nor the named scenes
(about 20 ms of a renderer's start-up)."""


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from importlib import import_module

    value = getattr(import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


__all__ = [
    "FREQUENCIES",
    "MAX_LIGHTS",
    "MAX_OBJECTS",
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
