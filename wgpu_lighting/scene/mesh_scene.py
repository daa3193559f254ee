"""A mesh file given where a scene is expected: the scene that shows it, as PyVista's
``pv.read(f).plot()`` does - the mesh framed (camera.fit), lit by a default lamp beside the
camera, in the file's own material when it has one, in its colours when it has them.

Which a path is, a scene or a mesh, is decided by its suffix alone (:func:`kind_of_path`): a
``.toml`` is a scene file; a suffix in :data:`MESH_SUFFIXES` is a mesh; any other suffix is
refused naming both lists, rather than read as TOML and reported as "invalid TOML".
"""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import SceneError
from .meshes import file_material, file_mesh
from .model import Camera, ColorMaterial, Lighting, Material, MeshFile, PointLight, Scene, SceneObject

SCENE_SUFFIXES = (".toml",)
MESH_SUFFIXES = (".obj", ".ply", ".stl", ".off", ".gltf", ".glb")
"""The mesh formats a scene's MeshFile reads (trimesh's readers that hold triangles)."""

DEFAULT_MATERIAL = Material(specular=(0.3, 0.3, 0.3), shininess=32.0)
"""A file without a material: glMaterial's grey, with a modest highlight that shows the shape."""

HEADLAMP = PointLight(camera_offset=(-0.3, 0.4, 0.0))
"""The default lamp: beside the camera, up and to the left (a third of the eye's distance to
the target), so every surface the camera sees is lit and the shading still shows the shape. It
follows the fitted camera (camera_offset), at any scale the file has."""

COLOURED_MODE: ColorMaterial = "ambient_and_diffuse"
"""The colour material of a file with vertex colours or a texture: the colour is what the
surface is, so it replaces the terms that say what the surface is (ambient and diffuse), and the
highlight stays the material's (a white lamp's highlight is white on any colour), as
glColorMaterial's default mode GL_AMBIENT_AND_DIFFUSE does."""


def kind_of_path(path: str) -> str | None:
    """``scene``, ``mesh`` or None (no suffix: read as a scene file, as before) by the suffix;
    any other suffix is a SceneError naming it and the accepted ones."""
    suffix = Path(path).suffix.lower()
    if not suffix:
        return None
    if suffix in SCENE_SUFFIXES:
        return "scene"
    if suffix in MESH_SUFFIXES:
        return "mesh"
    raise SceneError(
        "",
        f"has the suffix {suffix!r}, which is neither a scene file ({', '.join(SCENE_SUFFIXES)}) "
        f"nor a mesh file ({', '.join(MESH_SUFFIXES)})",
    )


def mesh_scene(path: str | os.PathLike) -> Scene:
    """The scene that shows the mesh file at ``path`` (see the module doc). The mesh is read
    here, so a bad file is a SceneError under ``path`` before anything is drawn."""
    source = MeshFile(os.path.abspath(os.fspath(path)))
    try:
        mesh = file_mesh(source)  # read and checked once (cached): the renderer reuses it
    except SceneError as error:
        raise error.under("mesh") from None
    try:
        material = Material(**file_material(source))
    except SceneError:  # no material, or several: the file's geometry is fine, draw it in grey
        material = DEFAULT_MATERIAL
    coloured = mesh.colours is not None
    lighting = Lighting(
        # real files are often open (scans) or wound inward: light the side the camera sees
        two_sided=True,
        color_material=COLOURED_MODE if coloured else "off",
    )
    obj = SceneObject(source, material=material, name=Path(source.path).stem)
    return Scene(
        objects=(obj,),
        lights=(HEADLAMP,),
        camera=Camera(eye=(0.0, 0.0, 4.0), fit=True),
        lighting=lighting,
        name=Path(source.path).name,
        description=f"the mesh file {Path(source.path).name}, framed, with a default lamp",
    )
