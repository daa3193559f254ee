"""The analytic truth: rays through the renderer's camera, the sphere and the torus cast exactly."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wgpu_lighting import geometry
from wgpu_lighting.scene.library import compose, rotate, scale, translate
from wgpu_lighting.scene.model import BuiltinMesh, Camera, Material, PointLight, Scene, SceneObject
from wgpu_lighting.shading import reference
from wgpu_lighting.shading.transforms import model_matrix, view_from_world, view_lights
from wgpu_lighting.verify import truth

MATERIAL = Material(diffuse=(0.7, 0.5, 0.3), specular=(0.6, 0.6, 0.6), shininess=20.0)
LIGHT = PointLight(position=(1.0, 1.5, 3.0))


def _sphere_scene(model=None, camera=Camera(eye=(0.0, 0.0, 4.0)), **mesh):
    obj = SceneObject(BuiltinMesh.of("uv_sphere", **mesh), material=MATERIAL, **({"model": model} if model else {}))
    return Scene(objects=(obj,), lights=(LIGHT,), camera=camera)


def _hand_ray(camera: Camera, size, col: int, row: int) -> np.ndarray:
    """The view-space direction through a pixel centre, from the field of view alone."""
    width, height = size
    half_h = math.tan(math.radians(camera.fov_y) / 2.0)
    x = (2.0 * (col + 0.5) / width - 1.0) * half_h * width / height
    y = (1.0 - 2.0 * (row + 0.5) / height) * half_h
    d = np.array([x, y, -1.0])
    return d / np.linalg.norm(d)


def test_centre_pixel_of_the_sphere_is_the_nearest_point():
    # Odd size: the middle pixel's centre is on the optical axis. Eye at z = 4 looking at the
    # unit sphere: the ray meets it at view (0, 0, -3) with normal (0, 0, 1).
    scene = _sphere_scene()
    size = (65, 65)
    hits = truth.cast(scene, size)
    assert hits.covered[0, 32, 32]
    np.testing.assert_allclose(hits.position[0, 32, 32], [0.0, 0.0, -3.0], atol=1e-12)
    np.testing.assert_allclose(hits.normal[0, 32, 32], [0.0, 0.0, 1.0], atol=1e-12)
    image = truth.analytic_truth(scene, size, coverage_samples=None).image
    expected = reference.shade(
        np.array([0.0, 0.0, -3.0]), np.array([0.0, 0.0, 1.0]), view_lights(scene), MATERIAL, scene.lighting
    )
    np.testing.assert_allclose(image[32, 32], expected, atol=1e-12)


@pytest.mark.parametrize("col,row", [(40, 30), (10, 25), (33, 50), (2, 2), (60, 3)])
def test_sphere_hits_match_the_closed_form(col, row):
    # |e + t d - c|^2 = r^2 with e = 0 (eye), c = (0, 0, -4), r = 1: t = -b - sqrt(b^2 - |c|^2 + 1), b = -d.c
    scene = _sphere_scene()
    size = (64, 56)
    hits = truth.cast(scene, size)
    d = _hand_ray(scene.camera, size, col, row)
    c = np.array([0.0, 0.0, -4.0])
    b = -d @ c
    disc = b * b - (c @ c - 1.0)
    assert hits.covered[0, row, col] == (disc >= 0.0)
    if disc >= 0.0:
        p = (-b - math.sqrt(disc)) * d
        np.testing.assert_allclose(hits.position[0, row, col], p, atol=1e-12)
        np.testing.assert_allclose(hits.normal[0, row, col], p - c, atol=1e-12)


def test_a_moved_squashed_sphere_has_the_inverse_transpose_normal():
    model = compose(translate(0.3, -0.2, 0.1), rotate((0.0, 0.0, 1.0), 30.0), scale(1.5, 0.6, 1.0))
    scene = _sphere_scene(model=model, camera=Camera(eye=(0.2, 0.4, 5.0)))
    hits = truth.cast(scene, (48, 40))
    view_from_local = view_from_world(scene.camera) @ model_matrix(scene.objects[0])
    local = np.linalg.inv(view_from_local)
    p_view = hits.position[hits.covered]
    p_local = p_view @ local[:3, :3].T + local[:3, 3]
    np.testing.assert_allclose(np.linalg.norm(p_local, axis=1), 1.0, atol=1e-10)
    n = p_local @ geometry.inverse_transpose(view_from_local).T
    np.testing.assert_allclose(hits.normal[hits.covered], n / np.linalg.norm(n, axis=1, keepdims=True), atol=1e-10)


def test_orthographic_rays_are_parallel():
    camera = Camera(eye=(0.0, 0.0, 4.0), projection="orthographic", ortho_height=3.0)
    origin, direction = truth.pixel_rays(camera, (8, 6))
    np.testing.assert_allclose(direction.reshape(-1, 3), [[0.0, 0.0, -1.0]] * 48, atol=1e-12)
    np.testing.assert_allclose(origin[0, :, :, 2], -camera.near, atol=1e-12)


def _torus_scene():
    model = compose(translate(0.1, 0.0, -0.2), rotate((0.0, 1.0, 0.0), 20.0), rotate((1.0, 0.0, 0.0), 60.0))
    obj = SceneObject(BuiltinMesh.of("torus", major_radius=1.0, minor_radius=0.4), model=model, material=MATERIAL)
    return Scene(objects=(obj,), lights=(LIGHT,), camera=Camera(eye=(0.1, 0.3, 4.6)))


def test_torus_hits_lie_on_the_torus_with_the_gradient_as_normal():
    scene = _torus_scene()
    hits = truth.cast(scene, (96, 80))
    assert 0.15 < hits.covered.mean() < 0.6
    view_from_local = view_from_world(scene.camera) @ model_matrix(scene.objects[0])
    local = np.linalg.inv(view_from_local)
    p_local = hits.position[hits.covered] @ local[:3, :3].T + local[:3, 3]
    # (|p|^2 + R^2 - r^2)^2 = 4 R^2 (x^2 + z^2), scaled by its size so the bound is relative
    f = truth.torus_implicit(p_local, 1.0, 0.4)
    assert np.abs(f).max() < 1e-10
    s = np.sum(p_local * p_local, axis=1) + 1.0 - 0.16
    gradient = 4.0 * s[:, None] * p_local - 8.0 * p_local * np.array([1.0, 0.0, 1.0])
    n_from_gradient = gradient @ geometry.inverse_transpose(view_from_local).T
    n_from_gradient /= np.linalg.norm(n_from_gradient, axis=1, keepdims=True)
    np.testing.assert_allclose(hits.normal[hits.covered], n_from_gradient, atol=1e-9)
    # the first hit faces the ray
    _, direction = truth.pixel_rays(scene.camera, (96, 80))
    assert (np.sum(hits.normal[hits.covered] * direction[hits.covered], axis=1) < 0).all()


def test_torus_first_roots_agree_with_numpy_roots():
    rng = np.random.default_rng(7)
    origin = rng.uniform(-3.0, 3.0, (400, 3)) + np.array([0.0, 0.0, 4.0])
    target = rng.uniform(-1.5, 1.5, (400, 3))
    direction = target - origin
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    t = truth.torus_hits(origin, direction, 1.0, 0.4)
    for o, d, got, q in zip(origin, direction, t, truth.torus_quartic(origin, direction, 1.0, 0.4), strict=True):
        roots = np.roots(q)
        real = roots[(np.abs(roots.imag) < 1e-7) & (roots.real >= 0.0)].real
        want = real.min() if real.size else np.inf
        if np.isfinite(want) and np.isfinite(got):
            assert abs(got - want) < 1e-8
        else:
            # only a grazing ray may be judged differently, and then the miss is within rounding
            assert np.isinf(want) and np.isinf(got), (o, d, got, want)


def test_coverage_samples_blend_the_silhouette_only():
    scene = _sphere_scene()
    plain = truth.analytic_truth(scene, (64, 64), coverage_samples=None)
    blended = truth.analytic_truth(scene, (64, 64))
    np.testing.assert_allclose(blended.image[blended.full], plain.image[blended.full], atol=1e-12)
    edge = blended.covered & ~blended.full
    assert edge.any() and (plain.covered | edge).sum() == blended.covered.sum()
