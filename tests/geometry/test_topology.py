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


def test_pieces_are_scipys_connected_components():
    """The numpy components (hooking and pointer jumping) against scipy.sparse.csgraph on
    shuffled meshes of many pieces: the same pieces, so the same volumes."""
    import scipy.sparse
    import scipy.sparse.csgraph

    from wgpu_lighting.geometry.topology import _closed_edges, _components

    rng = np.random.default_rng(13)
    sphere = user_uv_sphere(5, 9)
    for pieces in (1, 2, 7, 40):
        positions = np.vstack([sphere.positions * rng.uniform(0.2, 1.0) + rng.uniform(-9, 9, 3) for _ in range(pieces)])
        indices = np.vstack([sphere.indices.astype(np.int64) + k * sphere.vertex_count for k in range(pieces)])
        shuffle = rng.permutation(len(positions))  # vertex k becomes vertex where[k]
        where = np.argsort(shuffle)
        positions, indices = positions[shuffle], where[indices]
        welded = weld(positions)
        tri = welded[indices]
        tri = tri[(tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 2] != tri[:, 0])]
        u, v = _closed_edges(tri, len(welded))
        ours = _components(len(welded), u, v)
        graph = scipy.sparse.coo_matrix((np.ones(len(u)), (u, v)), shape=(len(welded),) * 2)
        _, theirs = scipy.sparse.csgraph.connected_components(graph, directed=False)
        used = np.unique(tri)  # welded-away copies are lone vertices to scipy
        count = len(np.unique(theirs[used]))
        assert len(np.unique(ours[used])) == count == pieces
        # the same partition: each of our labels maps to one of theirs and back
        pairs = np.unique(np.stack([ours[used], theirs[used]], axis=1), axis=0)
        assert len(pairs) == count
        assert closed_outward(positions, indices)


def test_weld_keeps_the_first_copy():
    rng = np.random.default_rng(5)
    points = rng.normal(size=(50, 3))
    positions = points[rng.integers(0, 50, 400)]
    first = weld(positions)
    _, expected_first, inverse = np.unique(positions, axis=0, return_index=True, return_inverse=True)
    assert np.array_equal(first, expected_first[inverse.reshape(-1)])
