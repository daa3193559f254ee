"""Meshes and their normals, float64 numpy on the CPU (docs/spec.md sections 5 and 8).

One module a concern: :mod:`.normals` (face and vertex normals), :mod:`.normal_matrix`,
:mod:`.builtin` (the built-in meshes and their registry), :mod:`.newell_teapot`, :mod:`.topology`
(whether a mesh is a closed, outward surface) and :mod:`.mesh` (the mesh value itself).
Which mesh a scene object draws is :func:`wgpu_lighting.scene.meshes.resolve_mesh`.
This package re-exports their public names, so ``geometry.uv_sphere`` reads as before.
"""

from __future__ import annotations

from .builtin import BUILTIN_MESHES, build_builtin, cube, icosphere, plane, torus, uv_sphere
from .mesh import Mesh
from .newell_teapot import teapot
from .normal_matrix import SINGULAR_DET, cofactor, inverse_transpose, is_mirrored, normal_matrix
from .normals import (
    CANCELLED,
    DEGENERATE_FLATNESS,
    FALLBACK_NORMAL,
    WEIGHTINGS,
    face_areas,
    face_normals,
    flat_shaded,
    vertex_normals,
)
from .topology import closed_outward

__all__ = [
    "Mesh",
    "BUILTIN_MESHES",
    "CANCELLED",
    "DEGENERATE_FLATNESS",
    "FALLBACK_NORMAL",
    "SINGULAR_DET",
    "WEIGHTINGS",
    "build_builtin",
    "closed_outward",
    "cofactor",
    "cube",
    "face_areas",
    "face_normals",
    "flat_shaded",
    "icosphere",
    "inverse_transpose",
    "is_mirrored",
    "normal_matrix",
    "plane",
    "teapot",
    "torus",
    "uv_sphere",
    "vertex_normals",
]
