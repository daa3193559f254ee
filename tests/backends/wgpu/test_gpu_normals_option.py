"""The renderer's gpu_normals option: a mesh that comes without normals gets them from the
compute shader, and lights the same as with numpy's."""

import subprocess
import sys

import numpy as np
import pytest
import trimesh

from wgpu_lighting import geometry
from wgpu_lighting.backends.wgpu.renderer import Renderer
from wgpu_lighting.geometry.mesh import Mesh
from wgpu_lighting.scene.files import save_scene
from wgpu_lighting.scene.meshes import resolve_mesh
from wgpu_lighting.scene.model import Material, MeshFile, PointLight, Scene, SceneObject

pytestmark = pytest.mark.gpu


def _scene(mesh) -> Scene:
    return Scene(
        objects=(SceneObject(mesh, material=Material(specular=(1, 1, 1), shininess=32)),),
        lights=(PointLight(position=(2, 2, 3)),),
    )


def test_a_mesh_without_normals_is_lit_with_gpu_normals(renderer):
    sphere = geometry.icosphere(subdivisions=3)
    bare = Mesh(sphere.positions, sphere.indices)  # no normals: the renderer must make them
    with_gpu = Renderer(gpu=renderer.gpu, gpu_normals=True)
    gpu_mesh = resolve_mesh(SceneObject(bare), averaged_normals=renderer.averaged_normals)
    cpu_mesh = resolve_mesh(SceneObject(bare))
    assert np.abs(gpu_mesh.normals - cpu_mesh.normals).max() < 1e-6
    a = with_gpu.render(_scene(bare), (96, 96)).astype(int)
    b = renderer.render(_scene(bare), (96, 96)).astype(int)
    assert np.abs(a - b).max() <= 1
    assert a.max() > 100  # lit, not black


def test_the_render_command_takes_gpu_normals(tmp_path):
    box = trimesh.creation.icosphere(subdivisions=2)
    path = tmp_path / "ball.stl"  # STL holds no vertex normals
    box.export(path)
    save_scene(_scene(MeshFile(str(path))), tmp_path / "ball.toml")
    out = tmp_path / "ball.png"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "wgpu_lighting",
            "render",
            str(tmp_path / "ball.toml"),
            "-o",
            str(out),
            "--size",
            "64x64",
            "--gpu-normals",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert out.exists()
