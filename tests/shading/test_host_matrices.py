"""The host side's glm matrices (shading/host.py, PyGLM as the lecture's C++ uses glm) equal the
float64 reference's numpy ones (shading/transforms.py, geometry/normal_matrix.py), on every
built-in scene and on cameras and models drawn at random."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wgpu_lighting import geometry
from wgpu_lighting.scene.library import SCENES, get_scene
from wgpu_lighting.scene.model import BuiltinMesh, Camera, SceneObject
from wgpu_lighting.shading import host, layout, transforms

FLOAT64_CLOSE = 1e-12  # relative to the matrices' scale: the two differ in summation order only
FLOAT32_CLOSE = 1e-6  # PyGLM's projections are single precision: a few float32 ulps (its tan)


def _close(a: np.ndarray, b: np.ndarray, tolerance: float) -> bool:
    return bool(np.abs(a - b).max() <= tolerance * max(1.0, np.abs(b).max()))


@pytest.mark.parametrize("name", sorted(SCENES))
def test_every_scene_uploads_the_references_matrices(name):
    scene = get_scene(name)
    for obj in scene.objects:
        ours, normal, mirrored = host.object_matrices(scene, obj)
        theirs, reference_normal, reference_mirrored = transforms.object_matrices(scene, obj)
        assert _close(ours, theirs, FLOAT64_CLOSE) and _close(normal, reference_normal, FLOAT64_CLOSE)
        assert mirrored == reference_mirrored


def test_the_uploaded_object_bytes_are_the_references_matrices_in_float32():
    scene = get_scene("lights_all_kinds")
    for index, obj in enumerate(scene.objects):
        record = np.frombuffer(layout.pack_object(scene, obj, index), dtype=layout.OBJECT.dtype)[0]
        uploaded = np.asarray(record["view_from_local"], dtype=np.float64).reshape(4, 4).T  # columns
        theirs = transforms.object_matrices(scene, obj)[0]
        assert np.array_equal(uploaded, theirs.astype(np.float32).astype(np.float64))


vectors = st.tuples(*[st.floats(-50, 50, allow_nan=False, allow_infinity=False)] * 3)


@settings(max_examples=60, deadline=None)
@given(eye=vectors, target=vectors, fov=st.floats(5, 170), aspect=st.floats(0.2, 5), scale=vectors)
def test_look_at_perspective_and_inverse_transpose_equal_the_references(eye, target, fov, aspect, scale):
    if np.linalg.norm(np.subtract(target, eye)) < 1e-3:
        return  # no direction to look along
    forward = np.subtract(target, eye) / np.linalg.norm(np.subtract(target, eye))
    if abs(forward[1]) > 0.999:
        return  # looking along up: the look-at is undefined in both
    camera = Camera(eye=eye, target=target, fov_y=fov, near=0.1, far=200.0)
    assert _close(host.as_numpy(host.view_from_world(camera)), transforms.view_from_world(camera), FLOAT64_CLOSE)
    for depth in ("zero_to_one", "negative_one_to_one"):
        glm_projection = host.as_numpy(host.clip_from_view(camera, aspect, depth))
        assert _close(glm_projection, transforms.clip_from_view(camera, aspect, depth), FLOAT32_CLOSE)
    if min(abs(v) for v in scale) < 1e-2:
        return  # singular enough that the inverse is mostly rounding (the reference refuses it)
    model = np.diag([*scale, 1.0])
    obj = SceneObject(BuiltinMesh("cube"), model=model)
    view_from_local = transforms.view_from_world(camera) @ transforms.model_matrix(obj)
    assert _close(host.inverse_transpose(view_from_local), geometry.inverse_transpose(view_from_local), 1e-9)


def test_an_orthographic_camera_too():
    camera = Camera(eye=(1, 2, 3), projection="orthographic", ortho_height=4.0, near=0.5, far=20.0)
    for depth in ("zero_to_one", "negative_one_to_one"):
        glm_projection = host.as_numpy(host.clip_from_view(camera, 1.6, depth))
        assert _close(glm_projection, transforms.clip_from_view(camera, 1.6, depth), FLOAT32_CLOSE)


def test_the_uploaded_normal_matrix_is_glms_inverse_transpose_up_to_a_positive_scale():
    """The cofactor we upload (finite for a singular model) points normals as the lecture's
    glm::inverseTranspose does."""
    scene = get_scene("lights_all_kinds")
    for obj in scene.objects:
        view_from_local, normal, _ = host.object_matrices(scene, obj)
        lecture = host.inverse_transpose(view_from_local)
        ratio = normal / lecture
        assert np.all(ratio[np.abs(lecture) > 1e-9] > 0)
        assert _close(normal / np.linalg.norm(normal), lecture / np.linalg.norm(lecture), 1e-12)
