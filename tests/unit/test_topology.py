"""closed_outward: what counts as a closed, outward mesh for cull = "auto" (no GPU)."""

from __future__ import annotations

import numpy as np

from wgpu_lighting.apps.bench.peers import user_uv_sphere
from wgpu_lighting.geometry.builtin import build_builtin
from wgpu_lighting.geometry.mesh import Mesh
from wgpu_lighting.geometry.topology import closed_outward, solidity, weld


def test_a_seamed_uv_sphere_with_pole_rows_is_closed():
    mesh = user_uv_sphere(8, 16)
    assert len(np.unique(weld(mesh.positions))) < mesh.vertex_count  # the seam and poles weld
    assert closed_outward(mesh.positions, mesh.indices)


def test_inverted_open_and_repeated_meshes_are_not():
    mesh = user_uv_sphere(8, 16)
    assert not closed_outward(mesh.positions, mesh.indices[:, ::-1])  # inward
    assert not closed_outward(mesh.positions, mesh.indices[:-2])  # a hole
    assert not closed_outward(mesh.positions, np.vstack([mesh.indices, mesh.indices[:1]]))  # a face twice
    two = np.vstack([mesh.indices, mesh.indices[:, ::-1] + 0])  # outward and inward copies
    assert not closed_outward(mesh.positions, two)


def test_each_piece_must_be_outward():
    mesh = user_uv_sphere(6, 12)
    n = mesh.vertex_count
    positions = np.vstack([mesh.positions, mesh.positions * 0.5 + 3.0])
    assert closed_outward(positions, np.vstack([mesh.indices, mesh.indices + n]))
    assert not closed_outward(positions, np.vstack([mesh.indices, mesh.indices[:, ::-1] + n]))


def test_weld_is_tight():
    """Only positions equal far below float32 resolution weld: 1e-16 against 0 does, one float32
    step does not."""
    p = np.array([[0.0, 1.0, 0.0], [1e-16, 1.0, -0.0], [0.0, 1.0 + 2.0**-23, 0.0]])
    first = weld(p)
    assert first[0] == first[1] != first[2]


def test_built_in_closed_meshes_are_solid_and_the_plane_is_not():
    for name in ("uv_sphere", "icosphere", "cube", "torus"):
        assert solidity(build_builtin(name)).solid, name
    assert not solidity(build_builtin("plane")).solid


def test_the_answer_is_kept_per_mesh_object():
    mesh = user_uv_sphere(4, 8)
    assert solidity(mesh) is solidity(mesh)
    assert solidity(Mesh(mesh.positions, mesh.indices)) is not solidity(mesh)
