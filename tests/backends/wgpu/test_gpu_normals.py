"""GPU vertex normals (wgsl/normals.wgsl) against the float64 numpy ones (geometry.vertex_normals).

Tolerance. The GPU works in float32 (unit roundoff u = 2^-24). Each face normal is off by a few u
times its triangle's conditioning f_t = 1 / sin(smallest angle) (the cross product of nearly
parallel edges cancels), and the sum around a vertex magnifies that by how much its terms
cancel. So a vertex's angle error is held to

    TOLERANCE_U * u * kappa_v,   kappa_v = sum_t w_t f_t / |sum_t w_t n_t|   (>= 1),

with TOLERANCE_U = 8: the largest error / (u kappa_v) measured is 1.6 on the built-in meshes and
2.2 over 4500 random triangle soups, so 8 leaves a margin of about 4 while still failing on any
real bug (a wrong weight or a lost triangle is off by far more than 8 u). On smooth meshes
kappa_v is 1 to 20, and they are also held to a flat MAX_SMOOTH_ERROR = 1e-6 rad (measured
worst: 4.8e-7). A component-wise tolerance would say less: the result is a direction.

Two kinds of vertex are compared differently: one whose float64 sum cancels (both take the
normal of an adjacent face; the designed cases pin which) and one float32 cannot resolve
(kappa_v (k + 4) u >= 1/8, k its live faces: the GPU may call the sum cancelled), which is only
required to be rare and finite.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wgpu_lighting import geometry
from wgpu_lighting.backends.wgpu import gpu_normals
from wgpu_lighting.backends.wgpu.device import open_gpu
from wgpu_lighting.backends.wgpu.gpu_normals import gpu_vertex_normals, vertex_adjacency, with_gpu_normals
from wgpu_lighting.errors import BackendUnavailable, RenderError, SceneError
from wgpu_lighting.geometry.mesh import Mesh
from wgpu_lighting.shading import layout

pytestmark = pytest.mark.gpu

U = 2.0**-24
TOLERANCE_U = 8.0
MAX_SMOOTH_ERROR = 1e-6


@pytest.fixture(scope="module")
def gpu():
    try:
        return open_gpu()
    except BackendUnavailable as error:
        pytest.skip(str(error))


# --- the error model ------------------------------------------------------------------------


def angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.einsum("ij,ij->i", a, b))


def condition(positions: np.ndarray, indices: np.ndarray, weighting: str):
    """Per vertex: kappa_v (see the module docstring), k_v (the live faces around it) and
    whether the float64 sum cancels (geometry.CANCELLED), which sends it to the fallback."""
    p = np.asarray(positions, dtype=np.float64)
    p = p / np.abs(p).max()  # kappa does not change with scale; this keeps its products finite
    tris = np.asarray(indices, dtype=np.int64).reshape(-1, 3)
    v0, v1, v2 = p[tris[:, 0]], p[tris[:, 1]], p[tris[:, 2]]
    e1, e2, e3 = v1 - v0, v2 - v0, v2 - v1
    n_face = geometry.face_normals(p, tris)
    live = n_face.any(axis=1)
    twice_area = np.linalg.norm(np.cross(e1, e2), axis=1)
    lengths = np.sort(np.stack([np.linalg.norm(e, axis=1) for e in (e1, e2, e3)], axis=1), axis=1)
    f_t = np.where(live, lengths[:, 1] * lengths[:, 2] / np.where(live, twice_area, 1.0), 0.0)
    if weighting == "uniform":
        w = np.ones((len(tris), 3))
    elif weighting == "area":
        w = np.repeat(0.5 * twice_area[:, None], 3, axis=1)
    else:
        dots = np.stack([(e1 * e2).sum(1), (-e1 * e3).sum(1), (e2 * e3).sum(1)], axis=1)
        w = np.arctan2(twice_area[:, None], dots)
    w = np.where(live[:, None], w, 0.0)
    corner_vertex = tris.ravel()

    def per_vertex(per_corner: np.ndarray) -> np.ndarray:
        return np.bincount(corner_vertex, per_corner.ravel(), minlength=len(p))

    sums = np.stack([per_vertex(w * n_face[:, None, axis]) for axis in range(3)], axis=1)
    total = per_vertex(w)
    spread = per_vertex(w * f_t[:, None])
    terms = per_vertex(np.repeat(live[:, None], 3, axis=1).astype(float))
    length = np.linalg.norm(sums, axis=1)
    cancelled = (terms > 0) & (length <= geometry.CANCELLED * total)
    kappa = np.maximum(spread / np.where(cancelled | (terms == 0), 1.0, length), 1.0)
    return kappa, terms, cancelled


def assert_matches_cpu(positions, indices, weighting, gpu, max_unresolved=0.0):
    """GPU normals equal geometry.vertex_normals within the error model; no NaN, unit length.
    Returns the angle errors of the vertices checked against the bound."""
    normals = gpu_vertex_normals((positions, indices), weighting, gpu)
    expected = geometry.vertex_normals(positions, indices, weighting)
    assert np.isfinite(normals).all()
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=4 * U)
    kappa, terms, cancelled = condition(positions, indices, weighting)
    # No live face: the fallback normal on both sides, to the bit.
    unused = terms == 0
    assert np.array_equal(normals[unused], expected[unused])
    # Cancelled: both take an adjacent face's normal. Which one is the largest face, and faces
    # equal in exact arithmetic can differ in the last bit of their area, so only "one of the
    # adjacent faces" is checked here; the fallback tests below pin the choice.
    tris = np.asarray(indices, dtype=np.int64).reshape(-1, 3)
    n_face = geometry.face_normals(positions, tris)
    for v in np.flatnonzero(cancelled):
        around = n_face[(tris == v).any(axis=1)]
        assert angle_between(np.broadcast_to(normals[v], around.shape), around).min() < 1e-5
    # Beyond float32: (k + 4) u of the total is as far as the GPU can tell a sum from zero.
    unresolved = ~unused & ~cancelled & (kappa * (terms + 4) * U >= 1 / 8)
    assert unresolved.sum() <= max_unresolved * (~unused).sum(), f"{unresolved.sum()} vertices beyond float32"
    checked = ~unused & ~cancelled & ~unresolved
    error = angle_between(normals[checked], expected[checked])
    bound = TOLERANCE_U * U * kappa[checked]
    bad = error > bound
    assert not bad.any(), (
        f"{bad.sum()} of {len(error)} vertices off; worst {error[bad].max():.3g} rad "
        f"(bound {bound[bad][np.argmax(error[bad])]:.3g})"
    )
    return error


# --- meshes ---------------------------------------------------------------------------------


def irregular_mesh(seed: int = 7) -> Mesh:
    """A lumpy icosphere: vertices moved radially and sideways, vertex order shuffled, triangle
    order shuffled and each triangle's corners rotated, so valences, sizes and shapes vary."""
    rng = np.random.default_rng(seed)
    base = geometry.icosphere(1.0, 4)
    p = base.positions * rng.uniform(0.8, 1.25, size=(base.vertex_count, 1))
    p = p + rng.normal(scale=0.01, size=p.shape)
    permutation = rng.permutation(base.vertex_count)
    inverse = np.argsort(permutation)
    tris = inverse[base.indices][rng.permutation(base.triangle_count)]
    tris = np.array([np.roll(t, r) for t, r in zip(tris, rng.integers(0, 3, len(tris)), strict=True)])
    return Mesh(p[permutation], tris, name="irregular")


SMOOTH_MESHES = {
    "uv_sphere": lambda: geometry.uv_sphere(1.0, 64, 32),
    "icosphere": lambda: geometry.icosphere(1.0, 4),
    "torus": lambda: geometry.torus(),
    "teapot": lambda: geometry.teapot(8),
    "irregular": irregular_mesh,
}


@pytest.mark.parametrize("weighting", geometry.WEIGHTINGS)
@pytest.mark.parametrize("name", sorted(SMOOTH_MESHES))
def test_matches_numpy_on_smooth_meshes(gpu, name, weighting):
    mesh = SMOOTH_MESHES[name]()
    error = assert_matches_cpu(mesh.positions, mesh.indices, weighting, gpu)
    assert error.max() < MAX_SMOOTH_ERROR


@pytest.mark.parametrize("weighting", geometry.WEIGHTINGS)
@pytest.mark.parametrize(
    "offset, scale", [(1e6, 1.0), (-3e4, 1e-3), (0.0, 1e-30), (0.0, 1e30), (0.0, 1e-300), (0.0, 1.5e308)]
)
def test_far_tiny_and_huge_meshes(gpu, weighting, offset, scale):
    # float32 alone would lose the edges of a sphere 1e6 from the origin (ULP 0.06), flush a
    # 1e-30 one to zero and overflow the cross products of a 1e30 one; recentring, a power-of-two scale and hi + lo
    # positions keep them all exact. A 1.5e308 sphere is 3e308 wide, beyond float64 itself.
    mesh = geometry.icosphere(1.0, 3)
    positions = mesh.positions * scale + offset
    error = assert_matches_cpu(positions, mesh.indices, weighting, gpu)
    assert error.max() < MAX_SMOOTH_ERROR


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n_vertices=st.integers(3, 200),
    n_triangles=st.integers(1, 400),
    weighting=st.sampled_from(geometry.WEIGHTINGS),
)
def test_matches_numpy_on_random_triangle_soups(gpu, seed, n_vertices, n_triangles, weighting):
    # Arbitrary triangles over shared vertices: slivers, repeated indices, non-manifold fans,
    # normals that nearly cancel. The error model follows their conditioning.
    rng = np.random.default_rng(seed)
    positions = rng.normal(size=(n_vertices, 3)) * 10.0 ** rng.uniform(-3, 3) + rng.normal(size=3) * 100
    indices = rng.integers(0, n_vertices, size=(n_triangles, 3))
    assert_matches_cpu(positions, indices, weighting, gpu, max_unresolved=0.02)


# --- degenerate triangles and cancelling normals --------------------------------------------


@pytest.mark.parametrize("weighting", geometry.WEIGHTINGS)
def test_degenerate_triangles_contribute_nothing(gpu, weighting):
    rng = np.random.default_rng(3)
    direction = rng.normal(size=3)
    positions = np.array(
        [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],  # 0-2 a real triangle
            [0.0, 0.0, 0.0],  # 3 a copy of vertex 0's position
            [2.0, 2.0, 2.0],
            [3.0, 3.0, 3.0],  # 4-5 on a line through vertex 0
            *(0.1 * k * direction + 0.3 for k in (1, 2, 7)),  # 6-8 collinear up to rounding
            [5.0, 5.0, 5.0],  # 9 used by no triangle
        ]
    )
    indices = np.array([[0, 1, 2], [0, 0, 1], [0, 3, 2], [0, 4, 5], [6, 7, 8], [1, 1, 1], [4, 5, 4]])
    normals = gpu_vertex_normals((positions, indices), weighting, gpu)
    expected = geometry.vertex_normals(positions, indices, weighting)
    assert np.isfinite(normals).all()
    np.testing.assert_allclose(normals, expected, atol=4 * U)
    # vertices 0-2 see the real triangle only; 3-8 only degenerate ones; 9 none
    np.testing.assert_allclose(normals[:3], [[0, 0, 1]] * 3, atol=4 * U)
    np.testing.assert_array_equal(normals[3:], np.tile(geometry.FALLBACK_NORMAL, (7, 1)))


@pytest.mark.parametrize("weighting", geometry.WEIGHTINGS)
def test_double_sided_sheet_cancels_to_the_first_face(gpu, weighting):
    # Each triangle twice, once per winding: every sum is exactly zero, the two faces tie on
    # area, and the fallback takes the first (lowest index) one.
    positions = np.array([[0, 0, 0], [2, 0, 0], [0, 1, 0], [2, 1, 0.5]], dtype=float)
    indices = np.array([[0, 1, 2], [0, 2, 1], [1, 3, 2], [1, 2, 3]])
    normals = gpu_vertex_normals((positions, indices), weighting, gpu)
    expected = geometry.vertex_normals(positions, indices, weighting)
    assert np.isfinite(normals).all()
    np.testing.assert_allclose(normals, expected, atol=4 * U)
    np.testing.assert_allclose(normals[0], [0, 0, 1], atol=4 * U)


def test_opposite_faces_cancel_only_for_uniform_weights(gpu):
    # Vertex 0 joins a large triangle facing +z and a small one facing -z. Their unit normals
    # cancel (uniform): the fallback is the larger face. Area and angle weights do not cancel.
    positions = np.array([[0, 0, 0], [4, 0, 0], [0, 4, 0], [0, 0.5, 0], [0.5, 0, 0]], dtype=float)
    indices = np.array([[0, 1, 2], [0, 3, 4]])
    for weighting in geometry.WEIGHTINGS:
        normals = gpu_vertex_normals((positions, indices), weighting, gpu)
        expected = geometry.vertex_normals(positions, indices, weighting)
        np.testing.assert_allclose(normals, expected, atol=4 * U)
    uniform = gpu_vertex_normals((positions, indices), "uniform", gpu)
    np.testing.assert_allclose(uniform[0], [0, 0, 1], atol=4 * U)


# --- size: a million triangles, more than 65535 workgroups ----------------------------------


@pytest.mark.slow
def test_a_million_triangle_mesh(gpu):
    mesh = geometry.uv_sphere(1.0, 1000, 500)
    assert mesh.triangle_count > 990_000
    error = assert_matches_cpu(mesh.positions, mesh.indices, "angle", gpu)
    assert error.max() < MAX_SMOOTH_ERROR


def test_two_dimensional_dispatch(gpu, monkeypatch):
    # Rows of 2 workgroups: 1280 triangles and 642 vertices need 10 and 6 rows, the last one
    # partly empty. The result must not change by a bit.
    mesh = geometry.icosphere(1.0, 3)
    wide = gpu_vertex_normals(mesh, "angle", gpu)
    monkeypatch.setattr(gpu_normals, "_row_cap", 2)
    assert gpu_normals._grid(mesh.triangle_count, 65535) == (2, 10, 128)
    assert gpu_normals._grid(mesh.vertex_count, 65535) == (2, 6, 128)
    np.testing.assert_array_equal(gpu_vertex_normals(mesh, "angle", gpu), wide)


def test_more_vertices_than_one_dispatch_row_holds(gpu):
    # 65535 workgroups of 64 cover 4 194 240 vertices; the rest need a second row. The extra
    # vertices are used by no triangle and get the fallback normal.
    base = geometry.icosphere(1.0, 2)
    extra = 65535 * 64 + 1000 - base.vertex_count
    positions = np.vstack([base.positions, np.zeros((extra, 3))])
    normals = gpu_vertex_normals((positions, base.indices), "uniform", gpu)
    expected = geometry.vertex_normals(base.positions, base.indices, "uniform")
    assert np.max(angle_between(normals[: base.vertex_count], expected)) < MAX_SMOOTH_ERROR
    assert np.array_equal(normals[base.vertex_count :], np.broadcast_to(geometry.FALLBACK_NORMAL, (extra, 3)))


def test_grid_limits():
    assert gpu_normals._grid(1, 65535) == (1, 1, 64)
    assert gpu_normals._grid(65535 * 64, 65535) == (65535, 1, 65535 * 64)
    assert gpu_normals._grid(65535 * 64 + 1, 65535) == (65535, 2, 65535 * 64)
    with pytest.raises(RenderError, match="workgroups"):
        gpu_normals._grid(64 * 17, 4)


def test_binding_limit_is_a_clear_error():
    mesh = geometry.icosphere(1.0, 1)
    sizes = gpu_normals._buffer_sizes(mesh.vertex_count, mesh.triangle_count)
    limits = {"max-storage-buffer-binding-size": 256, "max-buffer-size": 1 << 30}
    with pytest.raises(RenderError, match="storage binding limit"):
        gpu_normals._check_sizes(mesh, sizes, limits)


# --- the CSR adjacency ----------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(
    st.integers(1, 50).flatmap(
        lambda n: st.tuples(st.just(n), st.lists(st.integers(0, n - 1), min_size=3, max_size=300))
    )
)
def test_adjacency_lists_every_corner_once_by_vertex(case):
    n_vertices, flat = case
    indices = np.array(flat[: len(flat) // 3 * 3], dtype=np.uint32).reshape(-1, 3)
    offsets, corners = vertex_adjacency(indices, n_vertices)
    assert offsets.dtype == np.uint32 and corners.dtype == np.uint32
    assert offsets[0] == 0 and offsets[-1] == indices.size and np.all(np.diff(offsets.astype(np.int64)) >= 0)
    assert np.array_equal(np.sort(corners), np.arange(indices.size))
    corner_vertex = indices.reshape(-1)
    for v in range(n_vertices):
        mine = corners[offsets[v] : offsets[v + 1]]
        assert np.all(corner_vertex[mine] == v)
        assert np.all(np.diff(mine.astype(np.int64)) > 0)


def test_split_positions_is_exact_to_float32_squared():
    rng = np.random.default_rng(0)
    positions = rng.normal(size=(1000, 3)) * 3.0 + 1e5
    hi, lo = gpu_normals.split_positions(positions)
    assert hi.dtype == lo.dtype == np.float32
    low, high = positions.min(0), positions.max(0)
    scale = 2.0 ** -np.frexp((high - low).max())[1]
    local = (positions - 0.5 * (low + high)) * scale
    assert np.abs(hi.astype(float) + lo - local).max() < 2 * U * U
    assert np.abs(hi).max() <= 0.5


# --- the API --------------------------------------------------------------------------------


def test_params_and_workgroup_size_come_from_the_layout():
    # tests/shading/test_layout.py checks the WGSL on disk against the same declaration.
    source = gpu_normals.load_wgsl()
    assert layout.normals_wgsl() in source
    assert gpu_normals._grid(1, 65535)[2] == layout.NORMALS_WORKGROUP_SIZE


def test_pipelines_are_made_once_per_device_and_weighting(gpu):
    mesh = geometry.icosphere(1.0, 1)
    for weighting in geometry.WEIGHTINGS:
        gpu_vertex_normals(mesh, weighting, gpu)
    kernels = gpu_normals._kernels(gpu.device)
    passes = dict(kernels.vertex_passes)
    assert sorted(passes) == sorted(geometry.WEIGHTINGS)
    for weighting in geometry.WEIGHTINGS:
        gpu_vertex_normals(mesh, weighting, gpu)
    assert gpu_normals._kernels(gpu.device) is kernels
    assert all(kernels.vertex_passes[w] is passes[w] for w in passes)


def test_with_gpu_normals_fills_in_a_mesh_without_normals(gpu):
    source = geometry.torus()
    bare = Mesh(source.positions, source.indices, None, "bare torus")
    mesh = with_gpu_normals(bare, "area", gpu)
    assert isinstance(mesh, Mesh) and mesh.name == "bare torus"
    assert mesh.positions is bare.positions or np.array_equal(mesh.positions, bare.positions)
    assert np.array_equal(mesh.indices, bare.indices)
    assert mesh.normals.shape == bare.positions.shape
    np.testing.assert_array_equal(mesh.normals, gpu_vertex_normals(bare, "area", gpu))


def test_default_device_and_given_normals_ignored():
    mesh = geometry.icosphere(1.0, 2)  # comes with analytic normals, which are not used
    try:
        normals = gpu_vertex_normals(mesh)
    except BackendUnavailable as error:
        pytest.skip(str(error))
    expected = geometry.vertex_normals(mesh.positions, mesh.indices, "uniform")
    assert np.max(angle_between(normals, expected)) < MAX_SMOOTH_ERROR


def test_rejected_inputs(gpu):
    mesh = geometry.icosphere(1.0, 1)
    with pytest.raises(SceneError, match="weighting"):
        gpu_vertex_normals(mesh, "cotangent", gpu)
    with pytest.raises(SceneError, match="NaN"):
        gpu_vertex_normals((np.array([[0, 0, 0], [1, 0, 0], [np.nan, 1, 0]]), [[0, 1, 2]]), gpu=gpu)
    with pytest.raises(SceneError, match="out of range"):
        gpu_vertex_normals((np.zeros((3, 3)), [[0, 1, 3]]), gpu=gpu)
    with pytest.raises(SceneError, match="Mesh or a"):
        gpu_vertex_normals(42, gpu=gpu)
