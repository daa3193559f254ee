"""Whether back-face culling is invisible for a mesh: closed, outward surfaces.

The renderers cull back faces of such a mesh only to skip shading them (the depth test would
hide them anyway); an open or inward-wound mesh is drawn with both faces.
"""

from __future__ import annotations

import numpy as np


def _components(edges_a: np.ndarray, edges_b: np.ndarray, count: int) -> np.ndarray:
    """Connected-component label of each of ``count`` vertices joined by the edges (a, b):
    min-label propagation with pointer jumping, in numpy."""
    label = np.arange(count)
    while True:
        previous = label
        low = np.minimum(label[edges_a], label[edges_b])
        label = label.copy()
        np.minimum.at(label, edges_a, low)
        np.minimum.at(label, edges_b, low)
        for _ in range(4):
            label = label[label]
        if np.array_equal(label, previous):
            return label


def closed_outward(positions: np.ndarray, indices: np.ndarray) -> bool:
    """Whether back-face culling cannot change what this mesh shows from outside its bounds.

    True when the triangles, welded by exact (float32) position as the rasterizer sees them,
    form closed surfaces: every directed edge occurs once and its reverse once, no triangle
    repeats a vertex, and every connected piece encloses positive volume (counter-clockwise
    faces outwards). Then a ray from an eye outside the mesh enters it through a front face
    before it reaches any back face, so the depth test already hides every back face; culling
    only skips shading them. Inverted (inward-wound) pieces and open meshes (planes, whose
    back faces show) give False."""
    _, weld = np.unique(np.asarray(positions, dtype=np.float32), axis=0, return_inverse=True)
    weld = weld.reshape(-1)
    tri = weld[np.asarray(indices, dtype=np.int64)]
    if len(tri) == 0 or ((tri[:, 0] == tri[:, 1]) | (tri[:, 1] == tri[:, 2]) | (tri[:, 2] == tri[:, 0])).any():
        return False
    count = int(weld.max()) + 1
    a, b = tri.reshape(-1), tri[:, [1, 2, 0]].reshape(-1)
    forward, backward = np.sort(a * count + b), np.sort(b * count + a)
    if (forward[1:] == forward[:-1]).any() or not np.array_equal(forward, backward):
        return False
    label = _components(a, b, count)[tri[:, 0]]
    p = np.asarray(positions, dtype=np.float64)[np.asarray(indices, dtype=np.int64)]
    p = p - p.reshape(-1, 3).mean(axis=0)  # volume is translation-free; this keeps digits
    volume = np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])) / 6.0
    per_piece = np.bincount(np.unique(label, return_inverse=True)[1].reshape(-1), weights=volume)
    return bool((per_piece > 0.0).all())
