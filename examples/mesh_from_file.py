"""Light a mesh loaded from a file (any format trimesh reads: OBJ, PLY, STL, OFF, glTF).

Without an argument it writes a small OBJ first (a capsule made by trimesh, standing along z as
scans and CAD files do), so the example runs anywhere; pass your own file to light that instead
(add "y" after it for a y-up file). The camera is fitted to the mesh, whatever its size and place,
and the light rides on the camera, so any mesh comes out framed and lit. The scene is also written
as TOML beside it (`camera.fit = true` keeps it framed), ready to edit and render with
`wgpu-lighting render capsule_scene.toml -o out.png`.

    python examples/mesh_from_file.py [MESH_FILE [UP_AXIS]] [OUT.png]
"""

import sys
from pathlib import Path

import trimesh

import wgpu_lighting as wl

args = sys.argv[1:]
if args and not args[0].endswith(".png"):
    mesh_path = Path(args.pop(0))
    up_axis = args.pop(0) if args and args[0] in ("y", "z") else "z"
else:
    mesh_path = Path("capsule.obj")
    trimesh.creation.capsule(height=1.0, radius=0.5, count=[24, 24]).export(mesh_path)  # along z
    up_axis = "z"
out = args[0] if args else "mesh_from_file.png"

scene = wl.Scene(
    objects=(
        wl.SceneObject(
            wl.MeshFile(str(mesh_path.resolve())),
            normals="angle",
            material=wl.Material(diffuse=(0.3, 0.8, 0.4), specular=(0.6, 0.6, 0.6), shininess=32),
            up_axis=up_axis,
        ),
    ),
    # above and to the right of the viewer, in units of the viewing distance: the light moves with the camera
    lights=(wl.PointLight(camera_offset=(0.6, 0.8, 0.0)),),
    # only the direction counts: fit = true frames the mesh's bounding sphere whatever its size
    camera=wl.Camera(eye=(3.2, 1.0, 1.2), fit=True),
)

scene_file = mesh_path.with_name(mesh_path.stem + "_scene.toml")
wl.save_scene(scene, scene_file)  # the mesh path is stored relative to the TOML file
scene = wl.load_scene(scene_file)  # ...and resolved against it on load

wl.render(scene, size=(256, 256)).save(out)
print(f"lit {mesh_path} -> {out}; scene saved as {scene_file}")
