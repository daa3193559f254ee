"""Visibility apart from lighting: the pixels where two backends show different surfaces.

Two backends given the same triangles may show different surfaces at one pixel, for reasons
that are not lighting:

- a **depth tie**: two surfaces at the same depth (a sphere scaled flat to a disc has its front
  and back halves in one plane; two objects that touch), which each API breaks its own way,
  because each rounds depth in its own order;
- an **edge**: where surfaces meet (a shared edge of a faceted mesh, a silhouette over another
  object), a pixel centre on the edge may fall to either side.

There the two images differ, each backend right for the surface it shows (the reference on
each backend's own G-buffer judges that); the pair comparison leaves such pixels out and
counts them here, so a visibility difference never passes as, nor hides, a lighting one.

A pixel both G-buffers cover shows different surfaces when they differ in object, facing or
triangle (where both G-buffers know it), or, standing in for the triangle where one does not
(WGSL has no primitive index), when their normals are more than NORMAL_SPLIT_DEGREES apart.
The difference is explained by:

- a tie: object, facing or triangle differ and both surfaces pass through the same point
  (view-space positions within ``tie_relative`` of the distance to the eye);
- an edge: the surface one backend shows there, the other shows in a neighbouring pixel (same
  object and facing, normals within NORMAL_MATCH_DEGREES).

A difference of normal alone is explained only by an edge: a wrong normal transform moves
normals at the same positions everywhere, and must stay a lighting difference. Different
objects or facings at different depths with no edge nearby are an **occlusion** difference:
one backend's depth test disagrees, a failure of its own (``max_share_occlusion``).

What this cannot see: a port that gets facing wrong everywhere while positions agree would
read as ties everywhere (the table then shows nearly every pixel as a visibility difference).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import numpy as np

NORMAL_SPLIT_DEGREES = 1.0
"""Normals further apart than this are different surfaces (triangles of a faceted mesh are
22.5 degrees apart or more; two backends' float32 normals of one surface agree within 1e-4
degrees, an rgba16float G-buffer's within 0.05)."""
NORMAL_MATCH_DEGREES = 0.5
"""A neighbour shows the same surface when its normal is this close (flat faces: equal)."""
TIE_RELATIVE = 1e-3
"""Positions within this share of the distance to the eye are one point (float32: about 1e-7)."""
TIE_RELATIVE_HALF = 4e-3
"""The same for an rgba16float G-buffer (10-bit mantissa: about 1e-3 seen)."""
MAX_SHARE_OCCLUSION = 0.002
"""Occlusion differences allowed, as a share of the pixels both cover (the coverage tolerance)."""

_NEIGHBOURS = tuple((dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if (dy, dx) != (0, 0))


@dataclass(frozen=True)
class Visibility:
    """Where two G-buffers show different surfaces (see the module docstring). ``mask`` is the
    pixels left out of the lighting comparison: ties, edges and occlusions."""

    shape: tuple[int, int]
    compared: int  # pixels both cover
    ties: int
    edges: int
    occlusions: int
    mask: np.ndarray = field(repr=False, compare=False)
    max_share_occlusion: float = MAX_SHARE_OCCLUSION

    @property
    def pixels(self) -> int:
        return self.ties + self.edges + self.occlusions

    @property
    def share(self) -> float:
        return self.pixels / self.compared if self.compared else 0.0

    @property
    def share_occlusion(self) -> float:
        return self.occlusions / self.compared if self.compared else 0.0

    @property
    def failures(self) -> list[str]:
        if self.share_occlusion <= self.max_share_occlusion:
            return []
        return [
            f"{self.occlusions} pixels ({self.share_occlusion:.4%}) show different surfaces at different depths "
            f"away from any edge (a depth test disagrees); at most {self.max_share_occlusion:.4%} allowed"
        ]

    @property
    def passed(self) -> bool:
        return not self.failures

    def summary(self) -> str:
        return (
            f"{self.pixels} pixels ({self.share:.2%}) show different surfaces: {self.ties} depth ties, "
            f"{self.edges} edges, {self.occlusions} occlusions"
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "passed": self.passed,
            "failures": self.failures,
            "pixels": self.pixels,
            "share": self.share,
            "depth_ties": self.ties,
            "edges": self.edges,
            "occlusions": self.occlusions,
            "compared": self.compared,
            "max_share_occlusion": self.max_share_occlusion,
        }


def _unit(normal: np.ndarray) -> np.ndarray:
    normal = np.asarray(normal, dtype=np.float64)
    length = np.linalg.norm(normal, axis=-1, keepdims=True)
    return np.where(length > 0.0, normal / np.where(length > 0.0, length, 1.0), 0.0)


def _shifted(array: np.ndarray, dy: int, dx: int, fill) -> np.ndarray:
    """``array`` moved so that out[y, x] = array[y + dy, x + dx] (``fill`` beyond the border)."""
    out = np.full_like(array, fill)
    height, width = array.shape[:2]
    ys, yd = slice(max(dy, 0), height + min(dy, 0)), slice(max(-dy, 0), height + min(-dy, 0))
    xs, xd = slice(max(dx, 0), width + min(dx, 0)), slice(max(-dx, 0), width + min(-dx, 0))
    out[yd, xd] = array[ys, xs]
    return out


MSAA_EDGE_NORMAL_DEGREES = 10.0
"""Neighbouring pixels whose normals are further apart than this meet at an edge that
multisampling blends (a facet edge, a silhouette over the same object); a smooth surface's
normal turns less from pixel to pixel except at its outermost silhouette pixels."""


def msaa_edges(gbuffer: Any) -> np.ndarray:
    """(H, W) bool: the pixels within one pixel of an edge of the single-sampled ``gbuffer``,
    where 4x MSAA resolves samples of two surfaces (or of surface and background) and the
    resolved colour is no longer the one surface the reference lights at the pixel centre.
    A pixel is on an edge when one of its eight neighbours differs in coverage, object or
    facing, or in normal by more than :data:`MSAA_EDGE_NORMAL_DEGREES`; marking both pixels of
    every such pair puts every pixel whose square an edge crosses in the mask, because the
    edge also crosses the line from its centre to a neighbour's."""
    covered = np.asarray(gbuffer.covered, dtype=bool)
    objects = np.where(covered, np.asarray(gbuffer.object_index), -1)
    facing = np.asarray(gbuffer.facing, dtype=bool) & covered
    normal = _unit(gbuffer.normal)
    cos_split = np.cos(np.radians(MSAA_EDGE_NORMAL_DEGREES))
    triangle = triangles_of(gbuffer)
    edges = np.zeros(covered.shape, dtype=bool)
    for dy, dx in _NEIGHBOURS:
        differs = _shifted(covered, dy, dx, False) != covered
        if triangle is not None:
            differs |= covered & (_shifted(triangle, dy, dx, -1) != triangle)
        differs |= _shifted(objects, dy, dx, -1) != objects
        differs |= _shifted(facing, dy, dx, False) != facing
        differs |= covered & ((_shifted(normal, dy, dx, 0.0) * normal).sum(axis=-1) < cos_split)
        # pixels beyond the border are not an edge: the image ends there for both APIs
        inside = _shifted(np.ones(covered.shape, dtype=bool), dy, dx, False)
        edges |= differs & inside
    return edges


def triangles_of(gbuffer: Any) -> np.ndarray | None:
    """A G-buffer's triangle indices, or None where it has none (an rgba16float one)."""
    triangle = getattr(gbuffer, "triangle", None)
    return None if triangle is None else np.asarray(triangle)


def _shown_nearby(
    seen: Any, seen_normal: np.ndarray, other: Any, other_normal: np.ndarray, by_triangle: bool = True
) -> np.ndarray:
    """Where the surface ``other`` shows at a pixel is what ``seen`` shows at a neighbour."""
    cos_match = np.cos(np.radians(NORMAL_MATCH_DEGREES))
    seen_triangle, other_triangle = (triangles_of(seen), triangles_of(other)) if by_triangle else (None, None)
    found = np.zeros(np.shape(seen.covered), dtype=bool)
    for dy, dx in _NEIGHBOURS:
        same = _shifted(np.asarray(seen.covered, dtype=bool), dy, dx, False)
        same &= _shifted(np.asarray(seen.object_index), dy, dx, -1) == other.object_index
        same &= _shifted(np.asarray(seen.facing, dtype=bool), dy, dx, False) == other.facing
        same &= (_shifted(seen_normal, dy, dx, 0.0) * other_normal).sum(axis=-1) >= cos_match
        if seen_triangle is not None and other_triangle is not None:
            same &= _shifted(seen_triangle, dy, dx, -1) == other_triangle
        found |= same
    return found


SURFACE_BAND_ROWS = 256
"""Rows :func:`compare_surfaces` works on at once (with one more above and below, the neighbours
an edge is looked for in): its float64 temporaries, some 170 bytes a pixel, then take a band's
size, not the image's (compare at 2048x2048)."""


def compare_surfaces(
    a: Any, b: Any, *, tie_relative: float = TIE_RELATIVE, triangle_ties_only: bool = False
) -> Visibility:
    """Where G-buffers ``a`` and ``b`` (each with covered, object_index, facing, normal,
    position, and optionally triangle, top row first) show different surfaces.

    ``triangle_ties_only``: for two rasterizers on different sub-pixel grids, a different
    triangle counts only where both show one point (a tie: two patches meeting at a crease, say).
    Elsewhere it tells which side of a shared edge each grid put the pixel centre, which differs
    all along a smooth mesh's edges, so the normal split stands in, as where one G-buffer has no
    triangles."""
    covered_a, covered_b = np.asarray(a.covered, dtype=bool), np.asarray(b.covered, dtype=bool)
    if covered_a.shape != covered_b.shape:
        raise ValueError(f"G-buffer sizes differ: {covered_a.shape} and {covered_b.shape}")
    height = covered_a.shape[0]
    mask = np.zeros(covered_a.shape, dtype=bool)
    compared = ties = edges = occlusions = 0
    for top in range(0, height, SURFACE_BAND_ROWS):
        bottom = min(top + SURFACE_BAND_ROWS, height)
        above, below = max(top - 1, 0), min(bottom + 1, height)  # the band's neighbours, for edges
        both, tie, edge, occlusion = _surface_masks(
            _rows(a, above, below), _rows(b, above, below), tie_relative, triangle_ties_only
        )
        inner = slice(top - above, bottom - above)
        compared += int(both[inner].sum())
        ties += int(tie[inner].sum())
        edges += int(edge[inner].sum())
        occlusions += int(occlusion[inner].sum())
        mask[top:bottom] = (tie | edge | occlusion)[inner]
    return Visibility(
        shape=(int(covered_a.shape[0]), int(covered_a.shape[1])),
        compared=compared,
        ties=ties,
        edges=edges,
        occlusions=occlusions,
        mask=mask,
    )


def _rows(gbuffer: Any, above: int, below: int) -> SimpleNamespace:
    """The G-buffer's rows ``above`` to ``below`` (views, not copies), with the fields
    :func:`_surface_masks` reads."""
    triangle = triangles_of(gbuffer)
    return SimpleNamespace(
        covered=np.asarray(gbuffer.covered, dtype=bool)[above:below],
        object_index=np.asarray(gbuffer.object_index)[above:below],
        facing=np.asarray(gbuffer.facing, dtype=bool)[above:below],
        normal=np.asarray(gbuffer.normal)[above:below],
        position=np.asarray(gbuffer.position)[above:below],
        triangle=None if triangle is None else triangle[above:below],
    )


def _surface_masks(
    a: Any, b: Any, tie_relative: float, triangle_ties_only: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(both covered, ties, edges, occlusions) of two G-buffers of one size: compare_surfaces on
    one band, its edge pixels looked for among the band's own neighbours."""
    covered_a, covered_b = np.asarray(a.covered, dtype=bool), np.asarray(b.covered, dtype=bool)
    both = covered_a & covered_b
    normal_a, normal_b = _unit(a.normal), _unit(b.normal)
    position_a, position_b = np.asarray(a.position, np.float64), np.asarray(b.position, np.float64)
    distance = np.maximum(np.linalg.norm(position_a, axis=-1), np.linalg.norm(position_b, axis=-1))
    with np.errstate(invalid="ignore"):
        one_point = np.linalg.norm(position_a - position_b, axis=-1) <= tie_relative * distance
    discrete = (np.asarray(a.object_index) != np.asarray(b.object_index)) | (
        np.asarray(a.facing, dtype=bool) != np.asarray(b.facing, dtype=bool)
    )
    triangle_a, triangle_b = triangles_of(a), triangles_of(b)
    if triangle_a is not None and triangle_b is not None:
        discrete |= (triangle_a != triangle_b) & (one_point if triangle_ties_only else True)
    discrete &= both
    cos_split = np.cos(np.radians(NORMAL_SPLIT_DEGREES))
    normal_only = both & ~discrete & ((normal_a * normal_b).sum(axis=-1) < cos_split)
    tie = discrete & one_point
    candidates = (discrete & ~tie) | normal_only
    edge = np.zeros_like(both)
    if candidates.any():
        by_triangle = not triangle_ties_only
        nearby = _shown_nearby(a, normal_a, b, normal_b, by_triangle) | _shown_nearby(
            b, normal_b, a, normal_a, by_triangle
        )
        edge = candidates & nearby
    occlusion = discrete & ~tie & ~edge
    return both, tie, edge, occlusion


def near_segments(segments: np.ndarray, shape: tuple[int, int], distance: float) -> np.ndarray:
    """(H, W) bool: the pixels whose centre lies within ``distance`` (below 0.5) pixels of one of
    ``segments`` ((E, 2, 2): two (x, y) ends each, in pixels from the top left corner). Walks each
    segment along its major axis, one pixel centre at a time, and tests the two centres beside it
    across: with a slope of at most 1 a centre that close is one of them."""
    height, width = shape
    mask = np.zeros((height, width), dtype=bool)
    segments = np.asarray(segments, dtype=np.float64).reshape(-1, 2, 2)
    if distance <= 0.0 or not len(segments):
        return mask
    delta = segments[:, 1] - segments[:, 0]
    steep = np.abs(delta[:, 1]) > np.abs(delta[:, 0])
    for major in (0, 1):  # x is the major axis of the shallow segments, y of the steep ones
        picked = segments[steep == bool(major)]
        if not len(picked):
            continue
        start, end = picked[:, 0, [major, 1 - major]], picked[:, 1, [major, 1 - major]]
        first = np.ceil(np.minimum(start[:, 0], end[:, 0]) - distance - 0.5).astype(np.int64)
        last = np.floor(np.maximum(start[:, 0], end[:, 0]) + distance - 0.5).astype(np.int64)
        counts = np.maximum(last - first + 1, 0)
        which = np.repeat(np.arange(len(picked)), counts)
        step = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
        u = (first[which] + step) + 0.5
        a, b = start[which], end[which]
        ab = b - a
        span = np.where(ab[:, 0] != 0.0, ab[:, 0], 1.0)
        t = np.clip((u - a[:, 0]) / span, 0.0, 1.0)
        v = a[:, 1] + t * ab[:, 1]
        for side in (0.0, 1.0):
            centre = np.stack([u, np.floor(v - 0.5) + 0.5 + side], axis=-1)
            length2 = np.maximum((ab * ab).sum(-1), 1e-30)
            s = np.clip(((centre - a) * ab).sum(-1) / length2, 0.0, 1.0)
            close = np.linalg.norm(a + s[:, None] * ab - centre, axis=-1) <= distance
            column, row = (centre[:, 0], centre[:, 1]) if major == 0 else (centre[:, 1], centre[:, 0])
            x, y = np.floor(column).astype(np.int64), np.floor(row).astype(np.int64)
            inside = close & (x >= 0) & (x < width) & (y >= 0) & (y < height)
            mask[y[inside], x[inside]] = True
    return mask
