"""wgpu-lighting: the classic OpenGL lighting pipeline on WebGPU, checked against OpenGL and float64.

``import wgpu_lighting as wl``: :data:`__all__` is the public API (docs/api.md documents each
name): the scene model, the built-in scenes and scene files, ``wl.render``, ``wl.compare``,
``wl.live``, the wgpu ``Renderer`` and the errors. Every name is imported on first use (module
``__getattr__``), so ``import wgpu_lighting`` costs what it did before it had an API, and a
program that only builds scenes never imports wgpu.
"""

from __future__ import annotations

__version__ = "0.1.0"

_PUBLIC = {
    # the scene model
    "Scene": "scene.model",
    "SceneObject": "scene.model",
    "BuiltinMesh": "scene.model",
    "MeshFile": "scene.model",
    "Mesh": "geometry.mesh",
    "Material": "scene.model",
    "Camera": "scene.model",
    "Lighting": "scene.model",
    "DirectionalLight": "scene.model",
    "PointLight": "scene.model",
    "SpotLight": "scene.model",
    # scenes by name and in files
    "SCENES": "scene.library",
    "get_scene": "scene.library",
    "load_scene": "scene.files",
    "save_scene": "scene.files",
    "loads_scene": "scene.files",
    "dumps_scene": "scene.files",
    "many_lights": "scene.library",
    # drawing, judging, showing
    "render": "api",
    "compare": "api",
    "live": "api",
    "Frame": "frame.result",
    "Comparison": "api",
    "LivePage": "api",
    "Renderer": "backends.wgpu.renderer",
    "LightPaths": "backends.wgpu.light_paths",
    # the errors
    "LightingError": "errors",
    "SceneError": "errors",
    "BackendUnavailable": "errors",
    "MissingDependency": "errors",
    "RenderError": "errors",
}
"""Each public name and the module it lives in (below this package)."""

__all__ = [
    "__version__",
    "Scene",
    "SceneObject",
    "BuiltinMesh",
    "MeshFile",
    "Mesh",
    "Material",
    "Camera",
    "Lighting",
    "DirectionalLight",
    "PointLight",
    "SpotLight",
    "SCENES",
    "get_scene",
    "load_scene",
    "save_scene",
    "loads_scene",
    "dumps_scene",
    "many_lights",
    "render",
    "compare",
    "live",
    "Frame",
    "Comparison",
    "LivePage",
    "Renderer",
    "LightPaths",
    "LightingError",
    "SceneError",
    "BackendUnavailable",
    "MissingDependency",
    "RenderError",
]
"""The public API: what docs/api.md documents (tests/code/test_api.py pins it)."""


def __getattr__(name: str):  # the types of the names are in __init__.pyi, for checkers and editors
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from importlib import import_module

    value = getattr(import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
