"""Tests of wgpu_lighting.geometry: built-in meshes, face and vertex normals, normal matrices and
resolving a scene object's mesh (docs/spec.md sections 5 and 8)."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from wgpu_lighting import geometry
from wgpu_lighting.errors import SceneError
from wgpu_lighting.geometry import (
    BUILTIN_MESHES,
    FALLBACK_NORMAL,
    build_builtin,
    cofactor,
    cube,
    face_areas,
    face_normals,
    flat_shaded,
    icosphere,
    inverse_transpose,
    is_mirrored,
    normal_matrix,
    plane,
    teapot,
    torus,
    uv_sphere,
    vertex_normals,
)
from wgpu_lighting.geometry import newell_teapot as teapot_module
from wgpu_lighting.geometry.mesh import Mesh
from wgpu_lighting.geometry.teapot_data import PATCHES, POINTS
from wgpu_lighting.scene.meshes import resolve_mesh
from wgpu_lighting.scene.model import BuiltinMesh, MeshFile, SceneObject

# --- helpers ----------------------------------------------------------------------------------


def _named(spec: BuiltinMesh) -> tuple:
    return spec.name, spec.params


def signed_volume(mesh: Mesh) -> float:
    """Volume enclosed by a closed mesh: positive when its triangles face outwards."""
    p = mesh.positions[mesh.indices]
    return float(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0)


def edge_counts(indices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Undirected edges and how many triangles use each."""
    tris = np.asarray(indices, dtype=np.int64)
    edges = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    return np.unique(edges, axis=0, return_counts=True)


def is_closed_and_oriented(indices: np.ndarray) -> bool:
    """Every directed edge appears once and its reverse once: closed, consistently wound."""
    tris = np.asarray(indices, dtype=np.int64)
    directed = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    forward = {tuple(e) for e in directed}
    return len(forward) == len(directed) and all((b, a) in forward for a, b in forward)


def welded(mesh: Mesh) -> Mesh:
    """The same mesh with vertices at equal positions merged (for the 24-vertex cube)."""
    unique, inverse = np.unique(mesh.positions, axis=0, return_inverse=True)
    return Mesh(unique, inverse.ravel()[mesh.indices])


def unit_lengths(normals: np.ndarray) -> np.ndarray:
    return np.linalg.norm(normals, axis=1)


def rotation(axis, angle_deg) -> np.ndarray:
    axis = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    a = math.radians(angle_deg)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(a) * k + (1 - math.cos(a)) * k @ k


def parallel(a: np.ndarray, b: np.ndarray) -> float:
    """Cosine of the angle between two matrices seen as 9-vectors (1: same direction)."""
    return float(np.sum(a * b) / (np.linalg.norm(a) * np.linalg.norm(b)))


ALL_DEFAULTS = {name: build() for name, (build, _) in BUILTIN_MESHES.items()}


# --- built-in meshes --------------------------------------------------------------------------


def test_registry_names_and_descriptions():
    assert set(BUILTIN_MESHES) == {"uv_sphere", "colour_sphere", "icosphere", "cube", "torus", "plane", "teapot"}
    for name, (build, description) in BUILTIN_MESHES.items():
        assert build.__name__ == name and description


@pytest.mark.parametrize("name", sorted(ALL_DEFAULTS))
def test_builtin_normals_are_unit_and_agree_with_winding(name):
    mesh = ALL_DEFAULTS[name]
    assert mesh.normals is not None and np.isfinite(mesh.normals).all()
    assert np.allclose(unit_lengths(mesh.normals), 1.0, atol=1e-12)
    assert not mesh.positions.flags.writeable and not mesh.normals.flags.writeable
    # counter-clockwise triangles face the same way as their vertices' analytic normals
    n_face = face_normals(mesh.positions, mesh.indices)
    n_corners = mesh.normals[mesh.indices].sum(axis=1)
    assert (np.einsum("ij,ij->i", n_face, n_corners) > 0).all()


@pytest.mark.parametrize("name", ["uv_sphere", "icosphere", "torus"])
def test_round_meshes_are_closed_and_consistently_wound(name):
    mesh = ALL_DEFAULTS[name]
    assert is_closed_and_oriented(mesh.indices)
    assert signed_volume(mesh) > 0


def test_cube_is_24_flat_vertices_and_closed_once_welded():
    mesh = cube(size=3.0)
    assert mesh.vertex_count == 24 and mesh.triangle_count == 12
    assert np.allclose(np.abs(mesh.positions), 1.5)
    assert np.allclose(face_normals(mesh.positions, mesh.indices), mesh.normals[mesh.indices[:, 0]])
    assert is_closed_and_oriented(welded(mesh).indices)
    assert signed_volume(mesh) == pytest.approx(27.0)


@pytest.mark.parametrize("build", [uv_sphere, icosphere])
def test_sphere_normals_are_positions_over_radius(build):
    mesh = build(radius=2.5)
    assert np.allclose(mesh.normals, mesh.positions / 2.5, atol=1e-12)
    assert np.allclose(unit_lengths(mesh.positions), 2.5)
    centroid = mesh.positions.mean(axis=0)
    assert (np.einsum("ij,ij->i", mesh.normals, mesh.positions - centroid) > 0).all()
    # smooth normals computed from the faces approach the analytic ones
    computed = vertex_normals(mesh.positions, mesh.indices, "angle")
    assert np.einsum("ij,ij->i", computed, mesh.normals).min() > 0.99


def test_uv_sphere_poles_are_single_vertices_without_degenerate_triangles():
    mesh = uv_sphere(segments=3, rings=2)
    assert mesh.vertex_count == 2 + 3 and mesh.triangle_count == 6
    assert (face_areas(mesh.positions, mesh.indices) > 0).all()
    assert is_closed_and_oriented(mesh.indices)
    assert np.allclose(mesh.normals[0], [0, 1, 0]) and np.allclose(mesh.normals[-1], [0, -1, 0])


def test_torus_is_y_up_and_normals_point_away_from_the_tube_centre():
    mesh = torus(major_radius=2.0, minor_radius=0.5, segments=24, sides=12)
    p = mesh.positions
    ring = p.copy()
    ring[:, 1] = 0.0
    tube_centre = 2.0 * ring / np.linalg.norm(ring, axis=1, keepdims=True)
    assert np.allclose(mesh.normals, (p - tube_centre) / 0.5, atol=1e-12)
    assert np.allclose(p[:, 1].max(), 0.5) and np.allclose(np.abs(p[:, [0, 2]]).max(), 2.5)
    assert signed_volume(mesh) == pytest.approx(2 * math.pi**2 * 2.0 * 0.25, rel=0.1)  # 12 sides: about 6 % under


def test_plane_faces_plus_z():
    mesh = plane(size=4.0, divisions=3)
    assert mesh.vertex_count == 16 and mesh.triangle_count == 18
    assert np.allclose(face_normals(mesh.positions, mesh.indices), [0, 0, 1])
    assert np.allclose(mesh.normals, [0, 0, 1])
    assert np.allclose(mesh.positions[:, 2], 0) and np.allclose(np.abs(mesh.positions[:, :2]).max(), 2.0)
    assert face_areas(mesh.positions, mesh.indices).sum() == pytest.approx(16.0)


@pytest.mark.parametrize(
    "spec, triangles",
    [
        (BuiltinMesh.of("uv_sphere", segments=8, rings=7), 2 * 8 * 6),
        (BuiltinMesh.of("uv_sphere", segments=1024, rings=512), 2 * 1024 * 511),
        (BuiltinMesh.of("icosphere", subdivisions=1), 80),
        (BuiltinMesh.of("icosphere", subdivisions=7), 20 * 4**7),
        (BuiltinMesh.of("torus", segments=10, sides=5), 100),
        (BuiltinMesh.of("plane", divisions=7), 98),
        (BuiltinMesh.of("teapot", tessellation=2), 64 * 4 - 16),
        (BuiltinMesh.of("teapot", tessellation=32), 64 * 32**2 - 8 * 32),
    ],
)
def test_triangle_counts_scale_from_about_100_to_about_a_million(spec, triangles):
    assert build_builtin(*_named(spec)).triangle_count == triangles


def test_a_million_triangle_sphere_builds_quickly():
    start = time.perf_counter()
    mesh = uv_sphere(segments=1000, rings=500)
    elapsed = time.perf_counter() - start
    assert mesh.triangle_count == 2 * 1000 * 499
    assert elapsed < 5.0, f"{elapsed:.2f} s: the builder is no longer vectorised"


# --- the teapot -------------------------------------------------------------------------------


def test_teapot_data_has_newells_32_patches_and_306_points():
    assert len(PATCHES) == 32 and all(len(p) == 16 for p in PATCHES)
    assert len(POINTS) == 306
    used = {i for p in PATCHES for i in p}
    assert min(used) == 1 and max(used) == 306
    # the data is mirror-symmetric about its xz plane (the spout and handle lie in it)
    points = {tuple(p) for p in POINTS}
    assert all((x, -y, z) in points for x, y, z in points)


@pytest.mark.parametrize("tessellation", [2, 5, 8])
def test_teapot_is_welded_along_every_seam(tessellation):
    mesh = teapot(tessellation)
    assert mesh.triangle_count == 64 * tessellation**2 - 8 * tessellation
    edges, counts = edge_counts(mesh.indices)
    assert counts.max() == 2
    # open only where the data is open: rim and lid edge (4 patches each), both ends of the
    # spout and the handle (2 patches each), t edges per patch
    assert (counts == 1).sum() == 16 * tessellation
    assert trimesh.Trimesh(mesh.positions, mesh.indices, process=False).is_winding_consistent


def test_teapot_is_unit_sized_centred_y_up_and_spout_towards_plus_x():
    mesh = teapot(16)
    low, high = mesh.positions.min(axis=0), mesh.positions.max(axis=0)
    assert (low >= -1 - 1e-12).all() and (high <= 1 + 1e-12).all()
    assert high[0] - low[0] == pytest.approx(2.0, abs=0.05)  # handle to spout tip, the longest side
    assert low[1] == pytest.approx(-high[1])  # bottom and knob top equally far from the centre
    assert high[1] - low[1] == pytest.approx(2 * 3.15 / 6.525)
    assert low[2] == pytest.approx(-high[2])  # symmetric front to back
    spout_tip = mesh.positions[np.argmax(mesh.positions[:, 0])]
    assert spout_tip[1] > 0.2  # the spout rises towards +x


def test_teapot_normals_are_finite_unit_and_exact_at_the_collapsed_corners():
    mesh = teapot(8)
    assert np.isfinite(mesh.normals).all()
    assert np.allclose(unit_lengths(mesh.normals), 1.0, atol=1e-12)
    top, bottom = np.argmax(mesh.positions[:, 1]), np.argmin(mesh.positions[:, 1])
    assert np.allclose(mesh.normals[top], [0, 1, 0], atol=1e-12)
    assert np.allclose(mesh.normals[bottom], [0, -1, 0], atol=1e-12)
    # one welded vertex at each collapsed point
    assert (mesh.positions[:, 1] == mesh.positions[top, 1]).sum() == 1


def test_teapot_analytic_normals_match_the_fine_mesh():
    mesh = teapot(24)
    computed = vertex_normals(mesh.positions, mesh.indices, "area")
    cosines = np.einsum("ij,ij->i", computed, mesh.normals)
    assert np.median(cosines) > 0.9999 and cosines.min() > 0.95


def test_teapot_body_and_handle_face_outwards():
    points, normals, _ = teapot_module._teapot_patches(8)  # z-up data frame, per patch
    body = np.r_[4:12, 28:32]  # body and bottom: outwards from a point on the axis
    away = points[body] - np.array([0.0, 0.0, 1.2])
    assert (np.einsum("...k,...k", normals[body], away) > 0).all()
    for a, b in ((12, 13), (14, 15), (16, 17)):  # handle and spout tube: away from each ring's centre
        ring = np.concatenate([points[a], points[b]], axis=1)
        ring_normals = np.concatenate([normals[a], normals[b]], axis=1)
        assert (np.einsum("...k,...k", ring_normals, ring - ring.mean(axis=1, keepdims=True)) > 0).all()


# --- parameter checks -------------------------------------------------------------------------


def test_unknown_parameter_is_named_with_the_known_ones():
    with pytest.raises(SceneError) as caught:
        build_builtin(*_named(BuiltinMesh.of("uv_sphere", segmnts=8)))
    assert str(caught.value) == "params.segmnts: unknown parameter of uv_sphere; known: radius, rings, segments"


def test_unknown_mesh_name():
    known = "known: colour_sphere, cube, icosphere"
    with pytest.raises(SceneError, match=f"'sphere' is not a built-in mesh; {known}") as caught:
        build_builtin(*_named(BuiltinMesh.of("sphere")))
    assert caught.value.path == "name"


@pytest.mark.parametrize(
    "name, params, path, message",
    [
        ("uv_sphere", {"segments": 2}, "params.segments", "2 must be >= 3"),
        ("uv_sphere", {"rings": 4.5}, "params.rings", "4.5 is not an integer"),
        ("uv_sphere", {"radius": 0}, "params.radius", "must be > 0"),
        ("icosphere", {"subdivisions": -1}, "params.subdivisions", ">= 0"),
        ("icosphere", {"subdivisions": 40}, "params.subdivisions", "must be <= 9"),
        ("torus", {"minor_radius": -0.1}, "params.minor_radius", "must be > 0"),
        ("torus", {"minor_radius": 1.5}, "params.minor_radius", "less than major_radius"),
        ("plane", {"divisions": 0}, "params.divisions", ">= 1"),
        ("teapot", {"tessellation": 0}, "params.tessellation", ">= 1"),
        ("cube", {"size": -2}, "params.size", "must be > 0"),
    ],
)
def test_bad_parameter_values(name, params, path, message):
    with pytest.raises(SceneError, match=message) as caught:
        build_builtin(*_named(BuiltinMesh.of(name, **params)))
    assert caught.value.path == path


def test_integral_floats_count_as_integers():
    assert build_builtin(*_named(BuiltinMesh.of("uv_sphere", segments=8.0, rings=4.0))).triangle_count == 48


def test_builtin_meshes_are_cached_and_read_only():
    spec = BuiltinMesh.of("icosphere", subdivisions=3)
    first = build_builtin(*_named(spec))
    assert build_builtin(*_named(BuiltinMesh.of("icosphere", subdivisions=3))) is first
    with pytest.raises(ValueError):
        first.positions[0, 0] = 5.0


# --- face normals -----------------------------------------------------------------------------

DEGENERATE_CASES = {
    "repeated vertex": [[0, 0, 0], [1, 0, 0], [0, 0, 0]],
    "all three equal": [[2, 2, 2], [2, 2, 2], [2, 2, 2]],
    "collinear": [[0, 0, 0], [1, 1, 1], [3, 3, 3]],
    "collinear up to rounding": [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6], [0.7, 0.8, 0.9]],
}


@pytest.mark.parametrize("case", sorted(DEGENERATE_CASES))
def test_degenerate_triangles_have_the_zero_normal(case):
    n_face = face_normals(np.array(DEGENERATE_CASES[case], dtype=float), [[0, 1, 2]])
    assert np.array_equal(n_face, np.zeros((1, 3)))


@pytest.mark.parametrize("scale", [1e-200, 1e-9, 1.0, 1e9, 1e200])
def test_sliver_and_scaled_triangles_have_finite_unit_normals(scale):
    sliver = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1e-7, 0]]) * scale
    needle = np.array([[0, 0, 0], [1, 0, 0], [1, 1e-9, 0]]) * scale
    positions = np.vstack([sliver, needle])
    n_face = face_normals(positions, [[0, 1, 2], [3, 4, 5]])
    assert np.allclose(n_face, [[0, 0, 1], [0, 0, 1]])
    areas = face_areas(positions, [[0, 1, 2], [3, 4, 5]])
    assert np.isfinite(areas).all() or scale == 1e200  # the true area of a 1e200 triangle overflows
    for weighting in geometry.WEIGHTINGS:
        assert np.allclose(vertex_normals(positions, [[0, 1, 2], [3, 4, 5]], weighting), [0, 0, 1])


def test_face_normal_follows_the_counter_clockwise_rule():
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    assert np.allclose(face_normals(positions, [[0, 1, 2], [0, 2, 1]]), [[0, 0, 1], [0, 0, -1]])
    assert face_areas(positions, [[0, 1, 2]]) == pytest.approx([0.5])


# --- vertex normals ---------------------------------------------------------------------------


def test_cancelling_normals_fall_back_to_the_first_largest_face():
    # two coincident triangles of opposite winding: every sum is exactly zero
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5]], dtype=float)
    indices = [[0, 1, 2], [0, 2, 1]]
    for weighting in geometry.WEIGHTINGS:
        normals = vertex_normals(positions, indices, weighting)
        assert np.isfinite(normals).all()
        assert np.allclose(normals[:3], [0, 0, 1])  # face 0's normal: the first of the equal largest
        assert np.allclose(normals[3], FALLBACK_NORMAL)  # used by no triangle


def test_cancelling_normals_prefer_the_larger_face():
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0], [0, 2, 0]], dtype=float)
    # a small face up and a large face down share vertex 0; uniform weighting cancels there
    normals = vertex_normals(positions, [[0, 1, 2], [0, 4, 3]], "uniform")
    assert np.allclose(normals[0], [0, 0, -1])


def test_only_degenerate_triangles_give_the_fallback():
    positions = np.array([[0, 0, 0], [1, 1, 1], [2, 2, 2]], dtype=float)
    assert np.allclose(vertex_normals(positions, [[0, 1, 2]], "angle"), FALLBACK_NORMAL)


def test_degenerate_triangles_do_not_change_vertex_normals():
    mesh = icosphere(subdivisions=1)
    extra = np.array([[0, 0, 0], [0, 0, 1], [1, 1, 2]])  # repeated and zero-area triangles
    with_junk = np.vstack([mesh.indices, extra])
    for weighting in geometry.WEIGHTINGS:
        clean = vertex_normals(mesh.positions, mesh.indices, weighting)
        assert np.allclose(vertex_normals(mesh.positions, with_junk, weighting), clean)


def irregular_mesh(seed: int = 7) -> Mesh:
    """An icosphere with its vertices pushed in and out: faces of very different size and shape."""
    base = icosphere(subdivisions=2)
    rng = np.random.default_rng(seed)
    radii = rng.uniform(0.6, 1.4, size=(base.vertex_count, 1))
    return Mesh(base.positions * radii, base.indices)


def test_angle_weighting_matches_trimesh():
    # trimesh's Trimesh.vertex_normals is angle-weighted (geometry.weighted_vertex_normals,
    # Thuerrner and Wuethrich 1998)
    mesh = irregular_mesh()
    reference = trimesh.Trimesh(mesh.positions, mesh.indices, process=False).vertex_normals
    assert np.allclose(vertex_normals(mesh.positions, mesh.indices, "angle"), reference, atol=1e-9)


def test_uniform_and_area_weightings_match_direct_sums():
    mesh = irregular_mesh(3)
    n_face = face_normals(mesh.positions, mesh.indices)
    area = face_areas(mesh.positions, mesh.indices)
    for weighting, weight in (("uniform", np.ones_like(area)), ("area", area)):
        expected = np.zeros_like(mesh.positions)
        for corner in range(3):
            np.add.at(expected, mesh.indices[:, corner], weight[:, None] * n_face)
        expected /= np.linalg.norm(expected, axis=1, keepdims=True)
        assert np.allclose(vertex_normals(mesh.positions, mesh.indices, weighting), expected, atol=1e-12)


def test_the_three_weightings_differ_the_expected_way():
    # vertex 0 has a large face with a small angle there (normal +z) and a small face with a
    # wide angle there (normal +x)
    positions = np.array([[0, 0, 0], [10, 0, 0], [10, 1, 0], [0, 0.1, 0], [0, -0.0866, 0.05]])
    indices = [[0, 1, 2], [0, 3, 4]]
    uniform, area, angle = (vertex_normals(positions, indices, w)[0] for w in ("uniform", "area", "angle"))
    assert np.allclose(uniform, np.array([1, 0, 1]) / math.sqrt(2))
    assert area[2] > 0.999  # the large face dominates
    assert angle[0] > 0.99  # the wide angle dominates
    assert area[2] > uniform[2] > angle[2]


def test_weightings_differ_on_an_irregular_mesh():
    mesh = irregular_mesh()
    normals = {w: vertex_normals(mesh.positions, mesh.indices, w) for w in geometry.WEIGHTINGS}
    for a, b in (("uniform", "area"), ("uniform", "angle"), ("area", "angle")):
        cosines = np.einsum("ij,ij->i", normals[a], normals[b])
        assert cosines.min() < 0.9999 and cosines.min() > 0.5


def test_unknown_weighting_is_rejected():
    with pytest.raises(SceneError, match="weighting"):
        vertex_normals(np.eye(3), [[0, 1, 2]], "mean")


def test_flat_shaded_unwelds_and_carries_face_normals():
    mesh = Mesh(
        np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [2, 2, 2]], dtype=float),
        [[0, 1, 2], [0, 3, 1], [0, 0, 4]],
    )
    flat = flat_shaded(mesh)
    assert flat.vertex_count == 9 and flat.triangle_count == 3
    assert np.array_equal(flat.indices.ravel(), np.arange(9))
    assert np.allclose(flat.normals[:3], [0, 0, 1]) and np.allclose(flat.normals[3:6], [0, 1, 0])
    assert np.allclose(flat.normals[6:], FALLBACK_NORMAL)  # the degenerate triangle
    assert np.array_equal(flat.positions, mesh.positions[mesh.indices].reshape(-1, 3))


@st.composite
def meshes_with_degenerate_triangles(draw):
    """Small random meshes whose vertices repeat and whose triangles repeat vertices, so that
    zero-area, collinear, duplicated and opposite triangles are common."""
    count = draw(st.integers(3, 8))
    coordinate = st.sampled_from([0.0, 1.0, -1.0, 0.5, 1e-8, 3.0]) | st.floats(-10, 10, allow_nan=False)
    positions = draw(hnp.arrays(np.float64, (count, 3), elements=coordinate))
    if draw(st.booleans()):  # put every vertex on one line
        positions = np.outer(positions[:, 0], [1.0, 2.0, -0.5])
    indices = draw(hnp.arrays(np.int64, (draw(st.integers(1, 10)), 3), elements=st.integers(0, count - 1)))
    return positions, indices


@settings(max_examples=150, deadline=None)
@given(meshes_with_degenerate_triangles(), st.sampled_from(geometry.WEIGHTINGS))
def test_vertex_normals_are_never_nan(mesh, weighting):
    positions, indices = mesh
    normals = vertex_normals(positions, indices, weighting)
    assert normals.shape == positions.shape
    assert np.allclose(unit_lengths(normals), 1.0)
    n_face = face_normals(positions, indices)
    assert np.isfinite(n_face).all()
    lengths = unit_lengths(n_face)
    assert np.all((lengths == 0.0) | np.isclose(lengths, 1.0))
    flat = flat_shaded(Mesh(positions, indices))
    assert np.allclose(unit_lengths(flat.normals), 1.0)


# --- normal matrices --------------------------------------------------------------------------


def affine(m3: np.ndarray, translation=(3.0, -2.0, 7.0)) -> np.ndarray:
    """A 4x4 with the given upper 3x3 and a translation (which must not matter)."""
    m4 = np.eye(4)
    m4[:3, :3] = m3
    m4[:3, 3] = translation
    return m4


@pytest.mark.parametrize("axis, angle", [((0, 0, 1), 45.0), ((1, 1, 1), 70.0), ((1, -2, 0.5), 200.0)])
def test_normal_matrix_of_a_rotation_is_the_rotation(axis, angle):
    r = rotation(axis, angle)
    assert np.allclose(normal_matrix(affine(r)), r, atol=1e-14)
    assert np.allclose(inverse_transpose(r), r, atol=1e-14)
    assert np.allclose(cofactor(r), r, atol=1e-14)
    assert not is_mirrored(r)


@pytest.mark.parametrize("k", [1e-4, 0.5, 3.0, 1e4])
def test_uniform_scale_keeps_the_rotation(k):
    r = rotation((1, 2, 3), 33.0)
    assert np.allclose(normal_matrix(affine(k * r)), r, atol=1e-13)
    assert np.allclose(inverse_transpose(k * r), r / k)
    assert np.allclose(cofactor(k * r), k * k * r)


def test_non_uniform_scale_matches_the_inverse_transpose_direction():
    m = np.diag([1.0, 0.01, 100.0])
    expected = np.diag([1.0, 100.0, 0.01])
    assert np.allclose(inverse_transpose(m), expected)
    assert np.allclose(cofactor(m), np.diag([1.0, 100.0, 0.01]))  # det = 1
    n = normal_matrix(affine(m))
    assert parallel(n, expected) == pytest.approx(1.0, abs=1e-14)
    assert np.abs(n).max() <= math.sqrt(3)


def test_shear_maps_normals_perpendicular_to_the_sheared_surface():
    shear = np.array([[1.0, 0.8, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    # the plane y = 0 (normal +y) is sheared into itself; the plane x = 0 (normal +x) tilts
    for n_local, tangents in (((0, 1, 0), [(1, 0, 0), (0, 0, 1)]), ((1, 0, 0), [(0, 1, 0), (0, 0, 1)])):
        n_world = normal_matrix(shear) @ n_local
        for t_local in tangents:
            assert abs(np.dot(n_world, shear @ t_local)) < 1e-12
        assert np.dot(n_world, inverse_transpose(shear) @ n_local) > 0


def test_mirror_keeps_the_inverse_transposes_orientation():
    mirror = np.diag([-1.0, 2.0, 0.5]) @ rotation((0, 1, 1), 20.0)
    assert is_mirrored(affine(mirror))
    inv_t = inverse_transpose(mirror)
    assert parallel(normal_matrix(mirror), inv_t) == pytest.approx(1.0, abs=1e-14)
    # the bare cofactor points the other way (det < 0), which is what the sign fixes
    assert parallel(cofactor(mirror), inv_t) == pytest.approx(-1.0, abs=1e-14)
    assert not is_mirrored(np.diag([-1.0, -1.0, 1.0]))  # a half turn, not a mirror


def test_singular_matrix():
    flat = affine(np.diag([2.0, 0.0, 3.0]))
    with pytest.raises(SceneError, match="singular") as caught:
        inverse_transpose(flat)
    assert caught.value.path == "model"
    cof = cofactor(flat)
    assert np.isfinite(cof).all() and np.allclose(cof, np.diag([0.0, 6.0, 0.0]))
    n = normal_matrix(flat)
    assert np.allclose(n, np.diag([0.0, math.sqrt(3), 0.0]))  # every normal becomes +-y: the flattened object's
    assert not is_mirrored(flat)
    assert np.array_equal(normal_matrix(np.zeros((3, 3))), np.zeros((3, 3)))


def test_nearly_singular_is_singular_but_small_uniform_scale_is_not():
    with pytest.raises(SceneError):
        inverse_transpose(np.diag([1.0, 1e-13, 1.0]))
    assert np.allclose(inverse_transpose(np.eye(3) * 1e-4), np.eye(3) * 1e4)


@pytest.mark.parametrize("scale", [1e-4, 1e4, 1e-30, 1e30])
def test_normal_matrix_is_float32_safe_at_any_scene_scale(scale):
    m = scale * np.diag([1.0, 0.01, 100.0]) @ rotation((3, 1, 2), 50.0)
    n32 = normal_matrix(m).astype(np.float32)
    assert np.isfinite(n32).all() and 1 / math.sqrt(3) <= np.abs(n32).max() <= math.sqrt(3)
    assert parallel(n32.astype(np.float64), inverse_transpose(m)) == pytest.approx(1.0, abs=1e-6)


def test_bad_matrix_shape_is_rejected():
    with pytest.raises(SceneError, match="not 3x3 or 4x4"):
        normal_matrix(np.eye(2))


# No subnormal entries: they carry fewer bits (2e-313 has ~35), so the 1e-12 relative bound
# would measure their lost precision, not the normal matrix.
matrices = hnp.arrays(
    np.float64, (3, 3), elements=st.floats(-10, 10, allow_nan=False, allow_infinity=False, allow_subnormal=False)
)
vectors = hnp.arrays(np.float64, 3, elements=st.floats(-1, 1, allow_nan=False)).filter(
    lambda v: np.linalg.norm(v) > 0.1
)


@settings(max_examples=200, deadline=None)
@given(matrices, vectors, vectors)
def test_transformed_normal_stays_perpendicular_to_transformed_tangents(m, n_local, other):
    t_local = np.cross(n_local, other)  # a tangent of the plane with normal n_local
    if np.linalg.norm(t_local) < 1e-3:
        return
    n_matrix = normal_matrix(m)
    m_unit = m / max(np.abs(m).max(), 1e-300)  # only directions matter; keeps the bound from underflowing
    n_world, t_world = n_matrix @ n_local, m_unit @ t_local
    bound = np.linalg.norm(n_matrix) * np.linalg.norm(m_unit) * np.linalg.norm(n_local) * np.linalg.norm(t_local)
    assert abs(np.dot(n_world, t_world)) <= 1e-12 * bound
    assert np.isfinite(n_matrix).all()
    relative_det = np.dot(m_unit[:, 0], np.cross(m_unit[:, 1], m_unit[:, 2]))
    if abs(relative_det) > 1e-6:  # well conditioned: the same direction as the inverse transpose
        assert parallel(n_matrix, inverse_transpose(m_unit)) == pytest.approx(1.0, abs=1e-9)
        assert is_mirrored(m) == (relative_det < 0)


# --- resolve_mesh -----------------------------------------------------------------------------


def test_resolve_builtin_with_each_normal_source():
    spec = BuiltinMesh.of("uv_sphere", segments=12, rings=6)
    given = resolve_mesh(SceneObject(spec))
    assert given is build_builtin(*_named(spec))  # analytic normals, no copy
    face = resolve_mesh(SceneObject(spec, normals="face"))
    assert face.vertex_count == 3 * given.triangle_count
    for source in ("uniform", "area", "angle"):
        mesh = resolve_mesh(SceneObject(spec, normals=source))
        assert np.allclose(mesh.normals, vertex_normals(given.positions, given.indices, source))
        assert mesh is resolve_mesh(SceneObject(spec, normals=source))  # cached


def test_resolve_builtin_error_is_under_mesh():
    obj = SceneObject(BuiltinMesh.of("uv_sphere", segmnts=8))
    with pytest.raises(SceneError) as caught:
        resolve_mesh(obj)
    assert str(caught.value) == "mesh.params.segmnts: unknown parameter of uv_sphere; known: radius, rings, segments"


def test_resolve_a_mesh_object_as_is_or_with_computed_normals():
    bare = Mesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float), [[0, 1, 2]])
    assert np.allclose(resolve_mesh(SceneObject(bare)).normals, [0, 0, 1])  # given, but none: uniform
    scaled = bare.with_normals(np.array([[0, 0, 3.0], [0, 0, 0], [0, 0, 1]]))
    assert np.allclose(resolve_mesh(SceneObject(scaled)).normals, [0, 0, 1])  # renormalised, zero filled


@pytest.mark.parametrize("suffix", ["obj", "ply", "stl", "off"])
def test_resolve_mesh_files(tmp_path, suffix):
    source = icosphere(subdivisions=1)
    trimesh.Trimesh(source.positions, source.indices, process=False).export(tmp_path / f"ball.{suffix}")
    mesh = resolve_mesh(SceneObject(MeshFile(f"ball.{suffix}"), normals="uniform"), base_dir=tmp_path)
    assert mesh.triangle_count == source.triangle_count
    assert mesh.vertex_count == source.vertex_count  # an STL triangle soup is welded on loading
    assert np.allclose(np.sort(np.linalg.norm(mesh.positions, axis=1)), 1.0, atol=1e-6)
    assert np.einsum("ij,ij->i", mesh.normals, mesh.positions).min() > 0.9


def test_resolve_obj_keeps_its_own_normals(tmp_path):
    source = uv_sphere(segments=8, rings=5)
    tm = trimesh.Trimesh(source.positions, source.indices, vertex_normals=source.normals, process=False)
    tm.export(tmp_path / "ball.obj")
    mesh = resolve_mesh(SceneObject(MeshFile(str(tmp_path / "ball.obj"))))
    assert np.allclose(mesh.normals, mesh.positions, atol=1e-5)  # the analytic normals, not averaged ones


def test_resolve_gltf_scene_is_concatenated(tmp_path):
    scene = trimesh.Scene()
    scene.add_geometry(
        trimesh.creation.box(), node_name="a", transform=trimesh.transformations.translation_matrix([-2, 0, 0])
    )
    scene.add_geometry(
        trimesh.creation.box(), node_name="b", transform=trimesh.transformations.translation_matrix([2, 0, 0])
    )
    scene.export(tmp_path / "two.glb")
    mesh = resolve_mesh(SceneObject(MeshFile("two.glb"), normals="face"), base_dir=str(tmp_path))
    assert mesh.triangle_count == 24
    assert np.allclose([mesh.positions[:, 0].min(), mesh.positions[:, 0].max()], [-2.5, 2.5])


def test_resolve_missing_file(tmp_path):
    with pytest.raises(SceneError, match="does not exist") as caught:
        resolve_mesh(SceneObject(MeshFile("nothing.obj")), base_dir=tmp_path)
    assert caught.value.path == "mesh.path"


UNREADABLE = [("bad.ply", b"ply\nformat nonsense\n\x00\x01"), ("notes.txt", b"hello"), ("empty.obj", b"# nothing\n")]


@pytest.mark.parametrize("name, content", UNREADABLE)
def test_resolve_unreadable_file(tmp_path, name, content):
    (tmp_path / name).write_bytes(content)
    with pytest.raises(SceneError, match="cannot be read") as caught:
        resolve_mesh(SceneObject(MeshFile(name)), base_dir=tmp_path)
    assert caught.value.path == "mesh.path"


def test_with_normals_checks_only_the_normals_and_shares_the_rest():
    from wgpu_lighting.errors import SceneError
    from wgpu_lighting.geometry.mesh import Mesh

    mesh = Mesh(np.eye(3), np.array([[0, 1, 2]]), name="tri")
    lit = mesh.with_normals(np.ones((3, 3)))
    assert lit.positions is mesh.positions and lit.indices is mesh.indices and lit.name == "tri"
    assert not lit.normals.flags.writeable
    with pytest.raises(SceneError, match="tri.normals"):
        mesh.with_normals(np.ones((2, 3)))
    with pytest.raises(SceneError, match="tri.normals"):
        mesh.with_normals(np.full((3, 3), np.nan))
