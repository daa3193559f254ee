"""The host side's matrices as the lecture's C++ computes them, with glm (PyGLM), in double precision.

The lecture's program builds its matrices on the CPU with glm and uploads them::

    glm::dmat4 view = glm::lookAt(eye, center, up);
    glm::mat4 projection = glm::perspective(glm::radians(fov_y), aspect, near, far);
    glm::dmat3 normal_matrix = glm::inverseTranspose(glm::dmat3(view * model));

and so does ours, call for call: :func:`view_from_world` is ``glm.lookAt`` on ``dvec3``s, and
:func:`view_from_local` the double product the object uniforms upload (shading/layout.py's
pack_object). :func:`clip_from_view` and :func:`inverse_transpose` are the other two calls, shown
beside the lecture's in the docs and checked against ours: PyGLM makes projections in single
precision only, so the projection we upload stays shading/transforms.py's float64 one (equal to
glm's to float32 rounding), and the normal matrix we upload is geometry.normal_matrix, the
cofactor (glm's inverse transpose up to a positive scale, finite where the model is singular).

The float64 reference (shading/reference.py, verify/) computes every matrix in numpy on its own
(shading/transforms.py), so the judge shares no arithmetic with what it judges;
tests/shading/test_host_matrices.py proves the two equal.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .. import geometry
from ..scene.model import Camera, Scene, SceneObject
from .transforms import DepthRange

if TYPE_CHECKING:
    from pyglm import glm


def glm_module():
    """PyGLM, imported on first use: about 9 ms of a process's start-up, which the wgpu backend
    spends on a thread of its own while wgpu-native opens the device (backends/wgpu/device.py)."""
    from pyglm import glm

    return glm


def as_numpy(matrix: glm.dmat4x4 | glm.dmat3x3 | glm.mat4x4) -> np.ndarray:
    """A glm matrix (columns) as a float64 numpy array in the usual row-major reading: ``a[row, column]``."""
    return np.array(matrix, dtype=np.float64)  # PyGLM's buffer is read row by row already


def view_from_world(camera: Camera) -> glm.dmat4x4:
    """``glm::lookAt(eye, center, up)`` in double precision."""
    glm = glm_module()
    return glm.lookAt(glm.dvec3(*camera.eye), glm.dvec3(*camera.target), glm.dvec3(*camera.up))


def world_from_local(obj: SceneObject) -> glm.dmat4x4:
    """The object's model matrix (after its up_axis turn) as a glm dmat4."""
    rows = np.asarray(obj.world_from_local, dtype=np.float64)
    return glm_module().dmat4(*rows.T.ravel().tolist())  # glm takes columns


def view_from_local(camera: Camera, obj: SceneObject) -> np.ndarray:
    """``view * model`` in double precision, as float64 numpy (what pack_object uploads)."""
    return as_numpy(view_from_world(camera) * world_from_local(obj))


def clip_from_view(camera: Camera, aspect: float, depth: DepthRange = "zero_to_one") -> glm.mat4x4:
    """``glm::perspective`` (or ``glm::ortho``) for one API's depth range: WebGPU's zero_to_one is
    glm's ``_ZO``, OpenGL's negative_one_to_one its ``_NO``. Single precision: PyGLM's only."""
    glm = glm_module()
    n, f = camera.near, camera.far
    zero_to_one = depth == "zero_to_one"
    if camera.projection == "perspective":
        perspective = glm.perspectiveRH_ZO if zero_to_one else glm.perspectiveRH_NO
        return perspective(math.radians(camera.fov_y), aspect, n, f)
    half_h = camera.ortho_height / 2.0
    ortho = glm.orthoRH_ZO if zero_to_one else glm.orthoRH_NO
    return ortho(-half_h * aspect, half_h * aspect, -half_h, half_h, n, f)


def inverse_transpose(view_from_local_: np.ndarray) -> np.ndarray:
    """``glm::inverseTranspose(glm::dmat3(view * model))``, the lecture's normal matrix, as numpy."""
    glm = glm_module()
    m3 = np.asarray(view_from_local_, dtype=np.float64)[:3, :3]
    return as_numpy(glm.inverseTranspose(glm.dmat3(*m3.T.ravel().tolist())))


def object_matrices(scene: Scene, obj: SceneObject) -> tuple[np.ndarray, np.ndarray, bool]:
    """What the object uniforms upload, as transforms.object_matrices gives it but with the view
    and the product from glm: view_from_local, its 3x3 normal matrix (geometry.normal_matrix, the
    cofactor) and whether it mirrors."""
    view_from_local_ = view_from_local(scene.camera, obj)
    normal = np.asarray(geometry.normal_matrix(view_from_local_), dtype=np.float64)[:3, :3]
    return view_from_local_, normal, bool(geometry.is_mirrored(view_from_local_))
