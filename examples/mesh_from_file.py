"""Light a mesh loaded from a file (any format trimesh reads: OBJ, PLY, STL, OFF, glTF).

Without an argument it writes a small OBJ first (a capsule made by trimesh), so the example runs
anywhere; pass your own file to light that instead. The scene is also written as TOML beside it,
ready to edit and render with `wgpu-lighting render capsule_scene.toml -o out.png`.

    python examples/mesh_from_file.py [MESH_FILE] [OUT.png]
"""

import sys
from pathlib import Path

import trimesh
from PIL import Image

from wgpu_lighting.backends.wgpu.renderer import Renderer
from wgpu_lighting.scene.files import load_scene, save_scene
from wgpu_lighting.scene.model import Camera, Material, MeshFile, PointLight, Scene, SceneObject

if len(sys.argv) > 1:
    mesh_path = Path(sys.argv[1])
else:
    mesh_path = Path("capsule.obj")
    trimesh.creation.capsule(height=1.0, radius=0.5, count=[24, 24]).export(mesh_path)
out = sys.argv[2] if len(sys.argv) > 2 else "mesh_from_file.png"

scene = Scene(
    objects=(
        SceneObject(
            MeshFile(str(mesh_path.resolve())),
            normals="angle",
            material=Material(diffuse=(0.3, 0.8, 0.4), specular=(0.6, 0.6, 0.6), shininess=32),
        ),
    ),
    lights=(PointLight(position=(3, 3, 2), attenuation=(1, 0.05, 0)),),
    camera=Camera(eye=(3.2, 1.0, 1.2)),
)

scene_file = mesh_path.with_name(mesh_path.stem + "_scene.toml")
save_scene(scene, scene_file)  # the mesh path is stored relative to the TOML file
scene = load_scene(scene_file)  # ...and resolved against it on load

image = Renderer().render(scene, size=(256, 256))
Image.fromarray(image).save(out)
print(f"lit {mesh_path} -> {out}; scene saved as {scene_file}")
