"""Normal matrices (docs/spec.md section 5).

The inverse transpose of the upper-left 3x3 is what the lecture derives; the cofactor matrix
det(M) M^-T gives the same direction without a division and stays finite when M is singular;
:func:`normal_matrix` is the cofactor with the sign fixed and a float32-friendly scale, which is
what the renderers upload.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import SceneError

SINGULAR_DET = 1e-12
"""inverse_transpose refuses a 3x3 whose determinant, with the matrix scaled so its largest
entry is 1, is at most this: its inverse would be mostly rounding error."""


# --- Normal matrices --------------------------------------------------------------------------


def _upper_3x3(m: Any) -> np.ndarray:
    """The upper-left 3x3 of a 3x3 or 4x4 matrix (rows, column vectors: p' = M p), as float64."""
    a = np.asarray(m, dtype=np.float64)
    if a.shape not in ((3, 3), (4, 4)):
        raise SceneError("model", f"shape {a.shape} is not 3x3 or 4x4")
    if not np.isfinite(a).all():
        raise SceneError("model", "holds NaN or Inf")
    return a[:3, :3]


def _unit_scaled(m3: np.ndarray) -> np.ndarray:
    """m3 divided by its largest absolute entry (zero stays zero): same directions, and the
    products below can neither overflow nor underflow at any scene scale."""
    biggest = np.abs(m3).max()
    return m3 / biggest if biggest > 0.0 else m3


def _cofactor_of(m3: np.ndarray) -> np.ndarray:
    """Columns b x c, c x a, a x b for columns a, b, c: equals det(M) M^-T, with no division."""
    a, b, c = m3[:, 0], m3[:, 1], m3[:, 2]
    return np.column_stack([np.cross(b, c), np.cross(c, a), np.cross(a, b)])


def _determinant(m3: np.ndarray) -> float:
    """det(M) = a . (b x c), the same products the cofactor uses, so their signs agree."""
    return float(np.dot(m3[:, 0], np.cross(m3[:, 1], m3[:, 2])))


def inverse_transpose(m: Any) -> np.ndarray:
    """inv(M3)^T of the upper-left 3x3: the lecture's normal matrix (n^T M^-1 M v = 0).

    Raises SceneError("model", ...) when M3 is singular (relative determinant <= SINGULAR_DET)."""
    m3 = _upper_3x3(m)
    relative_det = _determinant(_unit_scaled(m3))
    if abs(relative_det) <= SINGULAR_DET:
        raise SceneError(
            "model",
            f"the upper-left 3x3 is singular (determinant {relative_det:.3g} relative to its scale); "
            "it has no inverse transpose, use cofactor() or normal_matrix()",
        )
    return np.linalg.inv(m3).T


def cofactor(m: Any) -> np.ndarray:
    """The cofactor matrix of the upper-left 3x3, det(M) M^-T, from cross products of its
    columns: no division, finite even when M is singular (docs/spec.md section 5)."""
    return _cofactor_of(_upper_3x3(m))


def normal_matrix(m: Any) -> np.ndarray:
    """The matrix renderers transform normals with: cofactor(M) * sign(det M), scaled so its
    Frobenius norm is sqrt(3).

    Why each part: the cofactor needs no inverse, so a singular M (a scale of 0 on one axis)
    still gives finite normals. The sign makes a mirrored M (det < 0) point normals the same way
    as the inverse transpose does; det == 0 counts as positive. The cofactor's entries grow as
    the square of the model scale (1e-8 at scale 1e-4, 1e8 at 1e4, and worse once multiplied
    with the view), which float32 turns into underflow or overflow; only the direction matters,
    since shaders renormalise, so the result is rescaled. The norm sqrt(3) (every entry within
    [-sqrt(3), sqrt(3)], the largest at least 1/sqrt(3)) is chosen so that a rotation times
    any uniform scale gives back exactly that rotation. A matrix of rank 1 or 0 gives zeros."""
    m3 = _unit_scaled(_upper_3x3(m))
    cof = _unit_scaled(_cofactor_of(m3))  # first to the largest entry: a norm of 1e-200 entries underflows
    if _determinant(m3) < 0.0:
        cof = -cof
    norm = np.linalg.norm(cof)
    return cof * (math.sqrt(3.0) / norm) if norm > 0.0 else cof


def is_mirrored(m: Any) -> bool:
    """det of the upper-left 3x3 < 0: the matrix turns counter-clockwise triangles clockwise,
    so a renderer flips its front-face winding for the object."""
    return _determinant(_unit_scaled(_upper_3x3(m))) < 0.0
