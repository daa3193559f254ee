"""The types of the curated API that __init__.py imports lazily (module __getattr__), for type
checkers and editors; __init__.py is what runs. tests/code/test_api.py checks the two agree."""

from __future__ import annotations

from .api import Comparison as Comparison
from .api import LivePage as LivePage
from .api import compare as compare
from .api import live as live
from .api import render as render
from .backends.wgpu.light_paths import LightPaths as LightPaths
from .backends.wgpu.renderer import Renderer as Renderer
from .errors import BackendUnavailable as BackendUnavailable
from .errors import LightingError as LightingError
from .errors import MissingDependency as MissingDependency
from .errors import RenderError as RenderError
from .errors import SceneError as SceneError
from .frame.result import Frame as Frame
from .geometry.mesh import Mesh as Mesh
from .scene.files import dumps_scene as dumps_scene
from .scene.files import load_scene as load_scene
from .scene.files import loads_scene as loads_scene
from .scene.files import save_scene as save_scene
from .scene.library import SCENES as SCENES
from .scene.library import get_scene as get_scene
from .scene.library import many_lights as many_lights
from .scene.model import BuiltinMesh as BuiltinMesh
from .scene.model import Camera as Camera
from .scene.model import DirectionalLight as DirectionalLight
from .scene.model import Lighting as Lighting
from .scene.model import Material as Material
from .scene.model import MeshFile as MeshFile
from .scene.model import PointLight as PointLight
from .scene.model import Scene as Scene
from .scene.model import SceneObject as SceneObject
from .scene.model import SpotLight as SpotLight

__version__: str
__all__: list[str]
