"""Render one scene with several backends, compare every pair, and judge each against float64.

The backends are those of the registry (wgpu_lighting.backends), or any object that meets the
contract (backends/contract.py: ``render(plan) -> Frame`` and its ``capabilities``). The judge
knows none of them by name: it asks each one's Capabilities which outputs it has (a G-buffer
that judges lighting, one that only tells surfaces apart, or none), on which sub-pixel grid its
rasterizer snaps vertices, and hands every backend the same frame plans (one for the colour
image at the sample count asked, one for the G-buffer).

A disagreement between two backends says *that* something differs; the reference says *who*.
Each backend's image is compared with the reference evaluated on that backend's own G-buffer
pixels (position, normal, facing, object: :func:`wgpu_lighting.shading.reference.shade_gbuffer`),
which takes rasterization out of the comparison. Per-vertex variants need the triangle under
each pixel: the reference lights the triangle's three vertices (:func:`reference.shade_vertices`,
or toon's intensity) and interpolates them with the weights the rasterizer used, solved from the
pixel's view-space position and normal (:func:`reference.interpolation_weights`).
Every rgba32float G-buffer names its triangles: OpenGL's from gl_PrimitiveID, the others' from
a pass that draws the mesh unindexed (``ShaderKey.triangles()``: WGSL has no primitive index,
GLSL ES 3.00 none either); a G-buffer without them borrows another's. A backend without a
G-buffer of its own (wgpu's OpenGL adapter cannot render to rgba32float; the fixed function
writes colour only) is judged on another backend's G-buffer, one on the same sub-pixel grid
where there is one, and the report says which.

Visibility is told apart from lighting (:mod:`~wgpu_lighting.verify.visibility`): where two
backends' G-buffers show different surfaces (a depth tie between coincident faces, an edge),
the pixels are counted as a visibility difference of their own and left out of the lighting
comparison of that pair. A backend without a full G-buffer of its own still renders an
rgba16float one where it can, to say which surface each pixel shows.

Two rasterizers (SwiftShader against Mesa's) put one surface point at a pixel a hair apart; where
a pair's G-buffers show that, the pair is compared on the difference the reference on the two
G-buffers does not explain (:func:`_moved_inputs`), and a per-vertex reference that borrows another
backend's triangle index does so only where it is sure to be the pixel's (:data:`BORROWED_MIN_WEIGHT`).
Their vertices snap to different sub-pixel grids, so a pixel centre beside a projected edge may fall
to either side: such pixels, where the pair shows different surfaces or one covers only, are left
out of that pair (:func:`snap_distance`, :func:`_snapped_apart`).

A backend that cannot start is reported as unavailable with the reason (what to install) and
the remaining ones are still compared; ``passed`` needs at least one comparison.
"""

from __future__ import annotations

import json
import math
import re
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from ..backends import DEFAULT_COMPARE, backend_names, forget_renderer, get_renderer
from ..backends.contract import Capabilities
from ..errors import LightingError
from ..frame.plan import plan_frame
from ..scene.meshes import resolve_mesh
from ..scene.model import Scene
from ..shading import reference
from ..shading.transforms import clip_from_view, object_matrices
from . import metrics
from .metrics import Comparison, Tolerance
from .visibility import (
    TIE_RELATIVE,
    TIE_RELATIVE_HALF,
    Visibility,
    compare_surfaces,
    msaa_edges,
    near_segments,
    triangles_of,
)

DEFAULT_BACKENDS = DEFAULT_COMPARE
"""What compare runs unless told (backends.DEFAULT_COMPARE: the backends that draw every scene)."""


# --- results ------------------------------------------------------------------------------------


@dataclass
class BackendRun:
    """One backend's part of a cross-check."""

    name: str
    available: bool
    description: str = ""
    error: str | None = None  # why it is unavailable or failed
    image: np.ndarray | None = None  # (H, W, 4) uint8, top row first
    covered: np.ndarray | None = None  # (H, W) bool from the G-buffer used
    gbuffer_source: str | None = None  # whose G-buffer judged it (its own name when it has one)
    gbuffer_note: str | None = None  # why it is not its own
    reference: np.ndarray | None = None  # (H, W, 4) float64 reference on that G-buffer
    reference_mask: np.ndarray | None = None
    ambiguous: int = 0  # pixels left out: toon near a threshold, or no valid triangle
    vs_reference: Comparison | None = None
    seconds: float = 0.0
    # Its rgba16float G-buffer where it has no full one: which surface each pixel shows, no more.
    surfaces: Any = None
    visibility: Visibility | None = None  # its surfaces against gbuffer_source's, when that is another's
    capabilities: Capabilities | None = None  # what the judge asked of it (None: it did not start)

    def to_dict(self) -> dict[str, Any]:
        return {
            "available": self.available,
            "description": self.description,
            "error": self.error,
            "gbuffer_source": self.gbuffer_source,
            "gbuffer_note": self.gbuffer_note,
            "ambiguous_pixels": self.ambiguous,
            "seconds": round(self.seconds, 4),
            "vs_reference": None if self.vs_reference is None else self.vs_reference.to_dict(),
            "visibility_vs_gbuffer_source": None if self.visibility is None else self.visibility.to_dict(),
        }


@dataclass
class CrossCheckReport:
    """Every backend's run, every pair's comparison and each one against the reference."""

    scene: str
    size: tuple[int, int]
    frequency: str
    model: str
    runs: dict[str, BackendRun]
    pairs: dict[tuple[str, str], Comparison] = field(default_factory=dict)
    # where both backends of a pair said which surface each pixel shows
    visibility: dict[tuple[str, str], Visibility] = field(default_factory=dict)
    # pixels where a pair's two rasterizations of one point moved the reference (_moved_inputs)
    splits: dict[tuple[str, str], int] = field(default_factory=dict)
    # pixels beside a projected edge that two sub-pixel grids gave to different surfaces (snap_distance)
    snapped: dict[tuple[str, str], int] = field(default_factory=dict)
    snap_distances: dict[tuple[str, str], float] = field(default_factory=dict)
    tolerance: Tolerance = field(default_factory=Tolerance)
    reference_tolerance: Tolerance = field(default_factory=Tolerance.reference)
    # pixels some backend's reference could not judge (toon on a threshold; per vertex, no
    # triangle known), left out of every comparison
    excluded: int = 0
    msaa: int = 1  # the sample count of every backend's image
    # At msaa above 1: the pixels next to a G-buffer edge, left out of the lighting comparisons,
    # and each pair compared on them alone with edge_tolerance.
    edges: np.ndarray | None = None
    edge_pairs: dict[tuple[str, str], Comparison] = field(default_factory=dict)
    edge_tolerance: Tolerance = field(default_factory=Tolerance.msaa_edges)
    triangle_edges: bool = True  # whether a G-buffer gave triangle indices for ``edges``

    @property
    def available(self) -> list[str]:
        return [name for name, run in self.runs.items() if run.available]

    @property
    def comparisons(self) -> list[Comparison]:
        return (
            list(self.pairs.values())
            + list(self.edge_pairs.values())
            + [r.vs_reference for r in self.runs.values() if r.vs_reference is not None]
        )

    @property
    def failures(self) -> list[str]:
        out = [f"{a} vs {b}: {'; '.join(c.failures)}" for (a, b), c in self.pairs.items() if not c.passed]
        out += [
            f"{a} vs {b} on MSAA edges: {'; '.join(c.failures)}"
            for (a, b), c in self.edge_pairs.items()
            if not c.passed
        ]
        out += [
            f"{name} vs reference: {'; '.join(r.vs_reference.failures)}"
            for name, r in self.runs.items()
            if r.vs_reference is not None and not r.vs_reference.passed
        ]
        out += [
            f"{a} vs {b}: visibility: {'; '.join(v.failures)}" for (a, b), v in self.visibility.items() if not v.passed
        ]
        out += [
            f"{name} vs {r.gbuffer_source}'s G-buffer: visibility: {'; '.join(r.visibility.failures)}"
            for name, r in self.runs.items()
            if r.visibility is not None and not r.visibility.passed
        ]
        out += [f"{name}: {r.error}" for name, r in self.runs.items() if r.available and r.error]
        if not self.comparisons:
            out.append("nothing was compared: fewer than two backends ran and none had a reference")
        return out

    @property
    def passed(self) -> bool:
        return not self.failures

    def to_dict(self) -> dict[str, Any]:
        return {
            "scene": self.scene,
            "size": list(self.size),
            "model": self.model,
            "frequency": self.frequency,
            "passed": self.passed,
            "failures": self.failures,
            "backends": {name: run.to_dict() for name, run in self.runs.items()},
            "pairs": {f"{a} vs {b}": c.to_dict() for (a, b), c in self.pairs.items()},
            "visibility": {f"{a} vs {b}": v.to_dict() for (a, b), v in self.visibility.items()},
            "reference_splits": {f"{a} vs {b}": n for (a, b), n in self.splits.items()},
            "snapped_edge_pixels": {f"{a} vs {b}": n for (a, b), n in self.snapped.items()},
            "excluded_ambiguous_pixels": self.excluded,
            "msaa": self.msaa,
            "msaa_edge_pixels": None if self.edges is None else int(self.edges.sum()),
            "msaa_edge_pairs": {f"{a} vs {b}": c.to_dict() for (a, b), c in self.edge_pairs.items()},
            "msaa_edge_tolerance": self.edge_tolerance.to_dict(),
            "tolerance": self.tolerance.to_dict(),
            "reference_tolerance": self.reference_tolerance.to_dict(),
        }

    def table(self) -> str:
        """A plain-text table: one row per pair and per backend against the reference; the
        ``surfaces`` column counts the pixels where the two showed different surfaces (left out
        of the lighting columns; "-" where one side has no G-buffer to tell)."""
        head = (
            f"{'comparison':<44} {'max/255':>8} {'>1/255':>9} {'one-sided':>9} {'surfaces':>9} {'PSNR dB':>8} "
            f"{'FLIP':>8}  result"
        )
        sampled = f", {self.msaa}x MSAA" if self.msaa != 1 else ""
        lines = [
            f"scene {self.scene} ({self.model}, {self.frequency}) at {self.size[0]}x{self.size[1]}{sampled}",
            head,
            "-" * len(head),
        ]

        def row(label: str, c: Comparison, visibility: Visibility | None) -> str:
            psnr = "inf" if np.isinf(c.psnr) else f"{c.psnr:.1f}"
            flip = "n/a" if c.flip_mean is None else f"{c.flip_mean:.5f}"
            surfaces = "-" if visibility is None else str(visibility.pixels)
            passed = c.passed and (visibility is None or visibility.passed)
            return (
                f"{label:<44} {c.max_abs_255:>8.2f} {c.share_above_small:>9.4%} {c.only_a + c.only_b:>9d} "
                f"{surfaces:>9} {psnr:>8} {flip:>8}  {'PASS' if passed else 'FAIL'}"
            )

        for (a, b), c in self.pairs.items():
            lines.append(row(f"{a} vs {b}", c, self.visibility.get((a, b))))
        for (a, b), c in self.edge_pairs.items():
            lines.append(row(f"{a} vs {b} (MSAA edges)", c, None))
        for name, run in self.runs.items():
            if run.vs_reference is not None:
                via = "" if run.gbuffer_source == name else f" (on {run.gbuffer_source} G-buffer)"
                lines.append(row(f"{name} vs reference{via}", run.vs_reference, run.visibility))
        shown = [(f"{a} vs {b}", v) for (a, b), v in self.visibility.items()]
        shown += [(f"{n} vs {r.gbuffer_source}'s G-buffer", r.visibility) for n, r in self.runs.items() if r.visibility]
        for label, visibility in shown:
            if visibility.pixels:
                lines.append(f"{label}: {visibility.summary()}; left out of the lighting comparison")
        for (a, b), count in self.splits.items():
            if count:
                lines.append(
                    f"{a} vs {b}: {count} pixels where the two rasterizations moved the reference by over 0.5/255; "
                    "compared on the difference it does not explain"
                )
        for (a, b), count in self.snapped.items():
            if count:
                lines.append(
                    f"{a} vs {b}: {count} pixels within {self.snap_distances[(a, b)]:.3f} px of a projected edge "
                    "shown as different surfaces (or one only) by sub-pixel grids apart; left out of the pair "
                    "comparison"
                )
        for name, run in self.runs.items():
            if not run.available:
                lines.append(f"{name:<44} unavailable: {run.error}")
            elif run.error:
                lines.append(f"{name:<44} FAILED: {run.error}")
            elif run.gbuffer_note:
                lines.append(f"{name:<44} note: {run.gbuffer_note}")
        if self.excluded:
            reasons = []
            if self.model == "toon":
                reasons.append(f"toon: within {metrics.TOON_THRESHOLD_TOLERANCE:g} of a band threshold")
            if self.frequency == "per_vertex":
                reasons.append("per vertex: no triangle of the pixel's object known there")
            reasons = reasons or ["the reference is not finite there"]
            lines.append(
                f"{self.excluded} pixels without a reference in some backend's G-buffer ({'; '.join(reasons)}) "
                "were left out of every comparison"
            )
        if self.edges is not None:
            interior = [
                int((r.reference_mask & ~self.edges).sum()) for r in self.runs.values() if r.reference_mask is not None
            ]
            judged = f"; {min(interior)} interior pixels were judged against the reference" if interior else ""
            lines.append(
                f"{int(self.edges.sum())} pixels within 1 pixel of an edge (of a triangle, object or the background) "
                f"were compared between backends apart (MSAA edges, at most "
                f"{self.edge_tolerance.max_abs * 255:.0f}/255){judged}"
            )
            if not self.triangle_edges:
                lines.append(
                    "no G-buffer here knows triangles: edges between triangles of one surface "
                    "were not left out, and MSAA blends them"
                )
        lines.append(f"overall: {'PASS' if self.passed else 'FAIL'}")
        return "\n".join(lines)


# --- the reference on a G-buffer ----------------------------------------------------------------


BORROWED_MIN_WEIGHT = 2e-3
"""A triangle index from another backend's G-buffer judges a pixel only where the pixel's
barycentric weights in that triangle are all above this: near an edge its own rasterizer may have
put the pixel centre in the neighbouring triangle, and per vertex the colour jumps there."""


def judged_reference(
    scene: Scene,
    gbuffer: Any,
    triangles: np.ndarray | None = None,
    base_dir: str | Path | None = None,
    min_weight: float | None = None,
) -> tuple[np.ndarray, np.ndarray, int]:
    """The float64 reference on a G-buffer's pixels (reference.shade_gbuffer: (H, W, 4),
    background elsewhere), the mask of pixels it judges, and how many covered pixels it leaves
    out: toon pixels near a band threshold (metrics.near_toon_threshold) and, per vertex, pixels
    without a valid triangle.

    ``triangles`` (H, W) is each pixel's triangle index (needed per vertex; GLGBuffer.triangle)."""
    per_vertex = scene.lighting.frequency == "per_vertex"
    if per_vertex and triangles is None:
        raise ValueError("a per-vertex reference needs each pixel's triangle (the OpenGL G-buffer's)")
    triangles = triangles if per_vertex else None
    image = reference.shade_gbuffer(scene, gbuffer, triangles=triangles, base_dir=base_dir, min_weight=min_weight)
    covered = np.asarray(gbuffer.covered, dtype=bool)
    left_out = covered & ~np.isfinite(image).all(axis=-1)
    if scene.lighting.model == "toon":
        intensity = reference.toon_intensity_gbuffer(
            scene, gbuffer, triangles=triangles, base_dir=base_dir, min_weight=min_weight
        )
        left_out |= covered & metrics.near_toon_threshold(intensity, scene.lighting.toon_thresholds)
    return image, covered & ~left_out, int(left_out.sum())


# --- the cross-check ----------------------------------------------------------------------------


def _render_run(
    name: str, scene: Scene, size: tuple[int, int], renderer: Any | None, base_dir, msaa: int = 1
) -> tuple[BackendRun, Any]:
    """One backend's image (the colour plan at ``msaa``) and, as its capabilities allow, its own
    G-buffer (the single-sampled G-buffer plan): rgba32float judges its lighting, rgba16float
    only says which surface each pixel shows (``run.surfaces``)."""
    start = time.perf_counter()
    shared = renderer is None
    try:
        renderer = renderer if renderer is not None else get_renderer(name)
        capabilities = renderer.capabilities
    except LightingError as error:  # BackendUnavailable: what to install; or no wgpu adapter of that kind
        return BackendRun(name, available=False, error=str(error)), None
    run = BackendRun(
        name, available=True, description=str(getattr(renderer, "description", "")), capabilities=capabilities
    )
    gbuffer = None
    try:
        run.image = renderer.render(plan_frame(scene, size, samples=msaa, base_dir=base_dir)).image
    except LightingError as error:
        run.error = f"render failed: {error}"
        if shared:
            forget_renderer(name)
        return run, None
    if "gbuffer" not in capabilities.outputs:
        run.gbuffer_note = "no G-buffer of its own: it renders colour only"
    elif not capabilities.judged_gbuffer:
        run.gbuffer_note = "no G-buffer of its own: its adapter cannot render into rgba32float"
        try:
            plan = plan_frame(scene, size, outputs=("gbuffer",), gbuffer_format="rgba16float", base_dir=base_dir)
            run.surfaces = renderer.render(plan).gbuffer
        except LightingError:
            pass  # judged as before, on another G-buffer, without telling surfaces apart
    else:
        try:
            gbuffer = renderer.render(plan_frame(scene, size, outputs=("gbuffer",), base_dir=base_dir)).gbuffer
        except LightingError as error:
            lines = [line.strip() for line in str(error).splitlines() if line.strip()]
            reason = lines[-1].rstrip(")").split("); make a new one")[0] if lines else type(error).__name__
            run.gbuffer_note = f"no G-buffer of its own: {reason}"
            if shared:
                forget_renderer(name)  # a failed wgpu Renderer is closed; the next call makes a new one
    run.seconds = time.perf_counter() - start
    return run, gbuffer


def _gbuffer_source(run: BackendRun, gbuffers: Mapping[str, Any], runs: Mapping[str, BackendRun]) -> str | None:
    """Whose G-buffer judges a backend without one of its own: one on the same sub-pixel grid
    (the same pixel centres fall in the same triangles), else the first there is."""
    bits = run.capabilities.subpixel_bits if run.capabilities is not None else None
    same_grid = [
        name for name in gbuffers if (caps := runs[name].capabilities) is not None and caps.subpixel_bits == bits
    ]
    return next(iter(same_grid or list(gbuffers)), None)


def crosscheck(
    scene: Scene,
    backends: Sequence[str] = DEFAULT_BACKENDS,
    size: Sequence[int] = (256, 256),
    *,
    tolerance: Tolerance = Tolerance(),
    reference_tolerance: Tolerance = Tolerance.reference(),
    renderers: Mapping[str, Any] | None = None,
    base_dir: str | Path | None = None,
    with_reference: bool = True,
    msaa: int = 1,
    edge_tolerance: Tolerance = Tolerance.msaa_edges(),
) -> CrossCheckReport:
    """Render ``scene`` with each backend, compare every pair on the pixels both cover (masks
    from their G-buffers where they have them, else from the background colour) and each
    backend with the reference on its G-buffer pixels. ``renderers`` maps backend names to
    renderers to use instead of the shared ones (tests plant a broken one this way).

    ``msaa`` is the sample count every backend renders its image at. G-buffers are always
    single-sampled (the reference lights one surface per pixel centre), so at ``msaa`` above 1
    the pixels within one pixel of an edge of a G-buffer (visibility.msaa_edges: coverage,
    object, facing or a facet's normal changes) resolve a blend of surfaces: they are left out
    of the comparisons with the reference and of the pairs' lighting comparison, and each pair
    is compared on them apart, with ``edge_tolerance`` (report.edge_pairs)."""
    for name in backends:
        if not (renderers and name in renderers) and name not in backend_names():
            raise ValueError(f"unknown backend {name!r}; choose from {', '.join(backend_names())}")
    width, height = (int(v) for v in size)
    size = (width, height)
    renderers = dict(renderers or {})
    runs: dict[str, BackendRun] = {}
    gbuffers: dict[str, Any] = {}
    for name in backends:
        run, gbuffer = _render_run(name, scene, size, renderers.get(name), base_dir, msaa)
        runs[name] = run
        if gbuffer is not None:
            gbuffers[name] = gbuffer
    for name, run in runs.items():
        if run.image is None:
            continue
        if name in gbuffers:
            run.covered, run.gbuffer_source = gbuffers[name].covered, name
        else:
            source = _gbuffer_source(run, gbuffers, runs)
            if source is not None:
                run.covered, run.gbuffer_source = gbuffers[source].covered, source
    report = CrossCheckReport(
        scene.name or "scene",
        size,
        scene.lighting.frequency,
        scene.lighting.model,
        runs,
        tolerance=tolerance,
        reference_tolerance=reference_tolerance,
        msaa=msaa,
        edge_tolerance=edge_tolerance,
    )
    images = [(name, run, run.image) for name, run in runs.items() if run.image is not None]
    edges = np.zeros((height, width), dtype=bool)
    if msaa != 1:
        # one mask for every backend: each G-buffer's edges, or the background's without one
        for name, run, image in images:
            found = gbuffers.get(name, run.surfaces)
            edges |= msaa_edges(found) if found is not None else _background_edges(image, scene.background)
        report.edges = edges
        report.triangle_edges = any(triangles_of(g) is not None for g in gbuffers.values())
    # Which surface each pixel shows: a full G-buffer, else a backend's rgba16float one.
    surfaces = {name: gbuffers.get(name, run.surfaces) for name, run, _ in images}
    surfaces = {name: g for name, g in surfaces.items() if g is not None}
    coarse = {name for name, run, _ in images if name not in gbuffers and run.surfaces is not None}

    def pair_snap(a: str, b: str) -> float:
        caps_a, caps_b = runs[a].capabilities, runs[b].capabilities
        if caps_a is None or caps_b is None:
            return 0.0
        return snap_distance(caps_a.subpixel_bits, caps_b.subpixel_bits)

    def surface_differences(a: str, b: str) -> Visibility:
        tie = TIE_RELATIVE_HALF if {a, b} & coarse else TIE_RELATIVE
        apart = pair_snap(a, b) > 0.0  # triangles then say which side of an edge, not which surface
        return compare_surfaces(surfaces[a], surfaces[b], tie_relative=tie, triangle_ties_only=apart)

    for name, run, _ in images:
        if run.gbuffer_source is not None and run.gbuffer_source != name and name in surfaces:
            run.visibility = surface_differences(name, run.gbuffer_source)
    if with_reference:
        triangles_from = next((n for n, g in gbuffers.items() if triangles_of(g) is not None), None)
        for _, run, image in images:
            covered = run.covered  # set with gbuffer_source, from that G-buffer
            if run.gbuffer_source is None or covered is None:
                continue
            gbuffer = gbuffers[run.gbuffer_source]
            triangles, borrowed = None, False
            if scene.lighting.frequency == "per_vertex":
                if triangles_of(gbuffer) is not None:  # its own rasterizer's
                    triangles = gbuffer.triangle
                elif triangles_from is None:
                    run.gbuffer_note = "per-vertex reference skipped: it needs a G-buffer with triangle indices"
                    continue
                else:
                    # another rasterizer's triangle index is only this
                    # pixel's where it shows the same object: elsewhere none is known
                    source = gbuffers[triangles_from]
                    triangles = np.where(source.object_index == gbuffer.object_index, source.triangle, -1)
                    borrowed = True
            ref, judged, run.ambiguous = judged_reference(scene, gbuffer, triangles, base_dir)
            if triangles is not None and borrowed and triangles_from is not None:
                # where the two G-buffers put another point, the borrowed triangle is trusted
                # only well inside it: near an edge this rasterizer may have picked the neighbour
                source = gbuffers[triangles_from]
                p_run, p_source = np.asarray(gbuffer.position, np.float64), np.asarray(source.position, np.float64)
                distance = np.linalg.norm(p_run, axis=-1)
                agree = np.linalg.norm(p_run - p_source, axis=-1) <= MOVED_RELATIVE[0] * distance
                strict, judged_strict, _ = judged_reference(scene, gbuffer, triangles, base_dir, BORROWED_MIN_WEIGHT)
                ref = np.where(agree[..., None], ref, strict)
                judged = np.where(agree, judged, judged_strict)
                run.ambiguous = int((np.asarray(gbuffer.covered, dtype=bool) & ~judged).sum())
            run.reference, run.reference_mask = ref, judged
            if run.visibility is not None:  # judged on another's G-buffer: not where it showed another surface
                judged = judged & ~run.visibility.mask
            judged = judged & ~edges  # MSAA blends surfaces there; the reference lights one
            run.vs_reference = metrics.compare(
                ref, image, mask_a=judged, mask_b=judged & covered, tolerance=reference_tolerance
            )
    # Toon pixels on a band threshold may fall either way in float32 in either backend: leave
    # the ones the reference flagged out of the pair comparisons too (report.excluded counts them).
    ambiguous = np.zeros((height, width), dtype=bool)
    for _, run, _ in images:
        if run.covered is not None and run.reference_mask is not None:
            ambiguous |= run.covered & ~run.reference_mask
    report.excluded = int(ambiguous.sum())
    edge_cache: dict[str, np.ndarray] = {}  # the scene's projected edges, made once, for the pairs that need them
    for i, (a, run_a, image_a) in enumerate(images):
        for b, run_b, image_b in images[i + 1 :]:
            left_out = ambiguous | edges
            if a in surfaces and b in surfaces:
                report.visibility[(a, b)] = surface_differences(a, b)
                left_out = left_out | report.visibility[(a, b)].mask
            snap = pair_snap(a, b)
            snapped = _snapped_apart(snap, run_a, run_b, gbuffers, scene, size, base_dir, edge_cache)
            if snapped is not None:
                report.snap_distances[(a, b)] = snap
                report.snapped[(a, b)] = int((snapped & ~left_out).sum())
                left_out = left_out | snapped
            pair_images = (image_a, image_b)
            moved = _moved_inputs(run_a, run_b, gbuffers)
            if moved is not None:
                # the part of the difference the moved inputs explain is not the APIs' (image_b
                # is brought toward image_a by at most what the reference itself moved there)
                same_point, explained = moved
                colour_a = np.asarray(image_a, np.float64) / 255.0
                colour_b = np.asarray(image_b, np.float64) / 255.0
                pair_images = (colour_a, colour_b + np.clip(colour_a - colour_b, -explained, explained))
                report.splits[(a, b)] = int((same_point & ~left_out & (explained.max(-1) > 0.5 / 255)).sum())
            if run_a.covered is not None and run_b.covered is not None:
                report.pairs[(a, b)] = metrics.compare(
                    *pair_images,
                    mask_a=run_a.covered & ~left_out,
                    mask_b=run_b.covered & ~left_out,
                    tolerance=tolerance,
                )
            else:
                report.pairs[(a, b)] = metrics.compare(
                    image_a, image_b, background=scene.background, tolerance=tolerance
                )
            if msaa != 1:  # the edge pixels as they are, covered or not: a blend in both
                on_edges = edges & ~ambiguous
                report.edge_pairs[(a, b)] = metrics.compare(
                    image_a, image_b, mask_a=on_edges, mask_b=on_edges, tolerance=edge_tolerance
                )
    return report


MOVED_RELATIVE = (1e-6, 1e-2)
"""At one pixel, two G-buffers' positions this far apart, as a share of the distance to the eye,
are one surface point rasterized on two sub-pixel grids (measured, SwiftShader against llvmpipe:
1e-4 typical, 6e-3 at a silhouette). Below the first bound the rasterizers agree (Mesa's two:
1e-7), and nothing is explained away."""
MOVED_DEGREES = 8.0
"""...and their normals within this angle. SwiftShader's interpolated normals stray from
llvmpipe's more than the positions explain: above 2 degrees on at most 1.2% of a scene's pixels,
12 degrees at most (faceted_teapot, 128x96); inside one triangle both G-buffers name, up to 33
degrees on hard_nonuniform_scale's slivers, so triangle identity cannot tighten this. A normal
transformed by the model-view matrix is off by more than 10 degrees on 96% of nonuniform_scale's
pixels (tests/browser/test_browser_mutations.py)."""


def _moved_inputs(run_a: BackendRun, run_b: BackendRun, gbuffers: Mapping[str, Any]):
    """Where two backends, each judged on its own G-buffer, rasterized one surface point on two
    sub-pixel grids (MOVED_RELATIVE, MOVED_DEGREES), and how far the reference on their two
    G-buffers moved there, per channel (0 elsewhere): that much of the pair's difference is the
    rasterizers', not the lighting's (a spot cone's edge, a toon band, a steep highlight). Each
    backend's lighting is judged against the reference on its own pixels all the same. None when
    the pair has no two references."""
    name_a, name_b = run_a.gbuffer_source, run_b.gbuffer_source
    if name_a is None or name_b is None or name_a == name_b or run_a.reference is None or run_b.reference is None:
        return None
    if run_a.reference_mask is None or run_b.reference_mask is None:
        return None
    g_a, g_b = gbuffers[name_a], gbuffers[name_b]
    p_a, p_b = np.asarray(g_a.position, np.float64), np.asarray(g_b.position, np.float64)
    n_a, n_b = np.asarray(g_a.normal, np.float64), np.asarray(g_b.normal, np.float64)
    moved = np.linalg.norm(p_a - p_b, axis=-1) / np.maximum(np.linalg.norm(p_a, axis=-1), 1e-30)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = (n_a * n_b).sum(-1) / (np.linalg.norm(n_a, axis=-1) * np.linalg.norm(n_b, axis=-1))
    along = np.nan_to_num(cos) >= np.cos(np.radians(MOVED_DEGREES))
    near = (moved > MOVED_RELATIVE[0]) & (moved <= MOVED_RELATIVE[1])
    same_point = run_a.reference_mask & run_b.reference_mask & near & along
    clamped = [np.clip(np.nan_to_num(reference), 0.0, 1.0) for reference in (run_a.reference, run_b.reference)]
    explained = np.where(same_point[..., None], np.abs(clamped[0] - clamped[1]), 0.0)
    return same_point, explained


def snap_distance(bits_a: int, bits_b: int) -> float:
    """How far apart, in pixels, two rasterizers that snap vertices to ``bits_a`` and ``bits_b``
    sub-pixel bits (Capabilities.subpixel_bits) may put one projected triangle edge: each snaps a
    vertex to its own grid, up to half a step on each axis (sqrt(2)/2 of a step) away. 0 for two
    rasterizers on one grid: they snap to the same points, and no edge moves (Mesa's pairs, and
    the two browser APIs on SwiftShader). SwiftShader's 4 bits against Mesa's 8: 0.047."""
    if bits_a == bits_b:
        return 0.0
    return math.sqrt(2.0) / 2.0 * (2.0**-bits_a + 2.0**-bits_b)


def projected_edges(scene: Scene, size: tuple[int, int], base_dir: str | Path | None = None) -> np.ndarray:
    """(E, 2, 2): every triangle edge of the scene's meshes in pixels (x right, y down from the top
    left corner), in float64; an edge through the near plane is cut there (its part in front)."""
    width, height = size
    clip_from_view_ = clip_from_view(scene.camera, width / height)
    found = []
    for obj in scene.objects:
        mesh = resolve_mesh(obj, None if base_dir is None else str(base_dir))
        view_from_local, _, _ = object_matrices(scene, obj)
        clip = np.c_[mesh.positions, np.ones(len(mesh.positions))] @ (clip_from_view_ @ view_from_local).T
        corners = np.asarray(mesh.indices, dtype=np.int64).reshape(-1, 3)
        pairs = np.sort(np.concatenate([corners[:, [0, 1]], corners[:, [1, 2]], corners[:, [2, 0]]]), axis=1)
        start, end = clip[np.unique(pairs, axis=0)].transpose(1, 0, 2)
        near_w = scene.camera.near if scene.camera.projection == "perspective" else 0.5  # orthographic: w = 1
        kept = (start[:, 3] >= near_w) | (end[:, 3] >= near_w)
        start, end = start[kept], end[kept]
        with np.errstate(invalid="ignore", divide="ignore"):
            cut = np.clip((near_w - start[:, 3]) / (end[:, 3] - start[:, 3]), 0.0, 1.0)[:, None]
        start, end = (
            np.where(start[:, 3:] < near_w, start + cut * (end - start), start),
            np.where(end[:, 3:] < near_w, start + cut * (end - start), end),
        )
        for_pixels = [
            np.stack([(p[:, 0] / p[:, 3] + 1.0) / 2.0 * width, (1.0 - p[:, 1] / p[:, 3]) / 2.0 * height], -1)
            for p in (start, end)
        ]
        found.append(np.stack(for_pixels, axis=1))
    return np.concatenate(found) if found else np.zeros((0, 2, 2))


def _snapped_apart(
    snap: float,
    run_a: BackendRun,
    run_b: BackendRun,
    gbuffers: Mapping[str, Any],
    scene: Scene,
    size: tuple[int, int],
    base_dir: str | Path | None,
    edge_cache: dict[str, np.ndarray],
) -> np.ndarray | None:
    """Where two rasterizers on different sub-pixel grids (snap_distance) may put a pixel centre on
    either side of a triangle edge, and did: pixels within snap_distance of an edge of the scene
    (projected_edges) that one covers only, or where their own G-buffers show different surfaces
    (another object or facing, normals further apart than MOVED_DEGREES, or positions than
    MOVED_RELATIVE allows for one point). None for a pair on one grid (``snap`` 0) or without two
    G-buffers."""
    name_a, name_b = run_a.gbuffer_source, run_b.gbuffer_source
    if snap == 0.0 or name_a is None or name_b is None or name_a == name_b:
        return None
    g_a, g_b = gbuffers[name_a], gbuffers[name_b]
    covered_a, covered_b = np.asarray(g_a.covered, dtype=bool), np.asarray(g_b.covered, dtype=bool)
    p_a, p_b = np.asarray(g_a.position, np.float64), np.asarray(g_b.position, np.float64)
    n_a, n_b = np.asarray(g_a.normal, np.float64), np.asarray(g_b.normal, np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = (n_a * n_b).sum(-1) / (np.linalg.norm(n_a, axis=-1) * np.linalg.norm(n_b, axis=-1))
        moved = np.linalg.norm(p_a - p_b, axis=-1) / np.linalg.norm(p_a, axis=-1)
    apart = np.asarray(g_a.object_index) != np.asarray(g_b.object_index)
    apart |= np.asarray(g_a.facing, dtype=bool) != np.asarray(g_b.facing, dtype=bool)
    apart |= ~(np.nan_to_num(cos) >= np.cos(np.radians(MOVED_DEGREES))) | ~(moved <= MOVED_RELATIVE[1])
    candidates = (covered_a != covered_b) | (covered_a & covered_b & apart)
    if not candidates.any():
        return candidates
    if "edges" not in edge_cache:
        edge_cache["edges"] = projected_edges(scene, size, base_dir)
    return candidates & near_segments(edge_cache["edges"], candidates.shape, snap)


def _background_edges(image: np.ndarray, background: Sequence[float]) -> np.ndarray:
    """msaa_edges for a run without any G-buffer: where coverage by the background colour changes
    between neighbours (an MSAA image's blended edge pixels count as covered)."""

    covered = metrics.coverage_from_background(image, background)
    flat = SimpleNamespace(covered=covered, object_index=np.zeros(covered.shape, dtype=np.int32), facing=covered)
    flat.normal = np.broadcast_to(np.array([0.0, 0.0, 1.0]), covered.shape + (3,))
    return msaa_edges(flat)


# --- writing a report ---------------------------------------------------------------------------


MAX_STEM = 80


def file_stem(name: str) -> str:
    """A file-name stem made from a scene name, which is input from anywhere and must never
    choose where files go: word characters, '.' and '-' are kept, every other run (a '/', a
    NUL, a space) becomes one '_', leading and trailing '.', '_' and '-' go (no '..', no hidden
    file, no name that reads as an option), at most MAX_STEM characters; "scene" when nothing
    is left."""
    stem = re.sub(r"[^\w.-]+", "_", name)[:MAX_STEM].strip("._-")
    return stem or "scene"


def write_report(
    report: CrossCheckReport, folder: str | Path, *, json_path: str | Path | None = None, stem: str | None = None
) -> dict[str, Path]:
    """Each backend's image, the reference, magnified difference heat maps of every pair and of
    each backend against the reference, and report.json, all written atomically into ``folder``.
    File names start with :func:`file_stem` of ``stem`` (the scene file's stem, say) or of the
    scene's name, so they stay inside ``folder`` whatever the name holds; ``json_path`` is the
    caller's own choice."""
    folder = Path(folder)
    inside = folder.resolve()
    prefix = file_stem(report.scene if stem is None else stem)
    written: dict[str, Path] = {}

    def path(suffix: str) -> Path:
        target = folder / f"{prefix}-{suffix}"
        if target.resolve().parent != inside:  # file_stem makes this impossible; a check, not a hope
            raise ValueError(f"{target} is not inside {folder}")
        return target

    for name, run in report.runs.items():
        if run.image is None:
            continue
        written[name] = metrics.write_png(path(f"{name}.png"), run.image)
        if run.reference is not None:
            assert run.reference_mask is not None and run.covered is not None, "set with the reference"
            written[f"{name}-reference"] = metrics.write_png(path(f"reference-on-{name}.png"), run.reference)
            heat = metrics.diff_heatmap(
                run.reference, run.image, mask_a=run.reference_mask, mask_b=run.reference_mask & run.covered
            )
            heat[~run.reference_mask] = (0, 0, 0, 255)
            written[f"{name}-vs-reference"] = metrics.write_png(
                path(f"diff-{name}-vs-reference-{metrics.heatmap_scale()}.png"), heat
            )
    for a, b in report.pairs:
        run_a, run_b = report.runs[a], report.runs[b]
        assert run_a.image is not None and run_b.image is not None, "only runs with images are paired"
        heat = metrics.diff_heatmap(run_a.image, run_b.image, mask_a=run_a.covered, mask_b=run_b.covered)
        written[f"{a}-vs-{b}"] = metrics.write_png(path(f"diff-{a}-vs-{b}-{metrics.heatmap_scale()}.png"), heat)
    text = json.dumps(report.to_dict(), indent=2) + "\n"
    written["json"] = metrics.write_text(json_path if json_path is not None else path("report.json"), text)
    return written
