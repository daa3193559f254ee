"""Render one scene with several backends, compare every pair, and judge each against float64.

The backends are those of the registry (wgpu_lighting.backends), or any object that meets the
contract (backends/contract.py: ``render(plan) -> Frame`` and its ``capabilities``). The judge
knows none of them by name: it asks each one's Capabilities which outputs it has (a G-buffer
that judges lighting, one that only tells surfaces apart, or none), on which sub-pixel grid its
rasterizer snaps vertices, and hands every backend the same frame plans (one for the colour
image at the sample count asked, one for the G-buffer).

A disagreement between two backends says *that* something differs; the reference says *who*.
Each backend's image is compared with the reference evaluated on that backend's own G-buffer
pixels (position, normal, facing, object: :func:`wgpu_lighting.verify.gbuffer_reference.shade_gbuffer`),
which takes rasterization out of the comparison. Per-vertex variants need the triangle under
each pixel: the reference lights the triangle's three vertices (:func:`reference.shade_vertices`,
or toon's intensity) and interpolates them with the weights the rasterizer used, solved from the
pixel's view-space position and normal (:func:`gbuffer_reference.interpolation_weights`).
Every rgba32float G-buffer names its triangles: OpenGL's from gl_PrimitiveID, the others' from
a pass that draws the mesh unindexed (``ShaderKey.triangles()``: WGSL has no primitive index,
GLSL ES 3.00 none either); a G-buffer without them borrows another's. A backend without a
G-buffer of its own (an OpenGL adapter of wgpu-py cannot render to rgba32float; the fixed function
writes colour only) is judged on another backend's G-buffer, one on the same sub-pixel grid
where there is one, and the report says which.

What the judge forgives is one ordered table of named rules (:mod:`~wgpu_lighting.verify.rules`):
after rendering, every comparison (each backend against the reference, each pair) runs the table,
each rule returning the mask of pixels it excuses, and what remains is measured on the images as
rendered; no rule changes an image. The report's accounts say per comparison how many pixels were
judged, how many each rule excused and where the worst ones left are; ``crosscheck(rules=...)``
(``compare --without RULE``, ``--strict``) switches rules off. Visibility is told apart from
lighting (:mod:`~wgpu_lighting.verify.visibility`, the different-surfaces rule); two rasterizers on
different sub-pixel grids (SwiftShader against Mesa's) put one point a hair apart (moved-inputs:
the pair may differ by what the reference itself moved there) and a pixel centre beside a projected
edge on either side (snapped-edges: :func:`snap_distance`, :func:`_snapped_apart`).

A backend that fails against the reference gets the lighting term that explains its failing pixels
named (:mod:`~wgpu_lighting.verify.attribution`: each term dropped, doubled, the other model's, in
the wrong space); a failing pair whose sides pass against their references is checked for a
G-buffer whose normals are not the mesh's.

A backend that cannot start is reported as unavailable with the reason (what to install) and
the remaining ones are still compared; ``passed`` needs at least one comparison.
"""

from __future__ import annotations

import functools
import html
import json
import math
import re
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace
from typing import Any, NamedTuple

import numpy as np

from ..backends import DEFAULT_COMPARE, backend_names, forget_renderer, get_renderer
from ..backends.contract import Capabilities
from ..errors import LightingError
from ..extras import pip_command
from ..frame.plan import plan_frame
from ..scene.meshes import resolve_mesh
from ..scene.model import Scene
from ..shading.transforms import clip_from_view, object_matrices
from . import attribution, gbuffer_reference, metrics
from . import rules as judge_rules
from .metrics import Comparison, Tolerance
from .rules import RULES, Rule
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
    judged_mask: np.ndarray | None = None  # reference_mask less the pixels a rule excused: what was measured
    ambiguous: int = 0  # pixels left out: toon near a threshold, or no valid triangle
    vs_reference: Comparison | None = None
    seconds: float = 0.0
    # Its rgba16float G-buffer where it has no full one: which surface each pixel shows, no more.
    surfaces: Any = None
    visibility: Visibility | None = None  # its surfaces against gbuffer_source's, when that is another's
    capabilities: Capabilities | None = None  # what the judge asked of it (None: it did not start)
    account: Any = None  # Account of its comparison with the reference: what each rule excused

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
            "vs_reference_account": None if self.account is None else self.account.to_dict(),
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
    rules: tuple[str, ...] = tuple(judge_rules.RULE_NAMES)  # the rules that judged (verify/rules.py)
    # per pair: pixels judged, excused by each rule, the worst left (each run's own: run.account)
    accounts: dict[tuple[str, str], Any] = field(default_factory=dict)
    # per backend failing against the reference: the lighting term that explains it best
    attributions: dict[str, Any] = field(default_factory=dict)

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
            "rules": list(self.rules),
            "accounts": {label: account.to_dict() for label, account in self.all_accounts().items()},
            "attributions": {name: found.to_dict() for name, found in self.attributions.items()},
            "stale_bounds": self.stale_bounds(),
            "needed": self.needed(),
        }

    def all_accounts(self) -> dict[str, Any]:
        """Every comparison's account by label: each pair, and each backend against the reference."""
        out: dict[str, Any] = {f"{a} vs {b}": account for (a, b), account in self.accounts.items()}
        out.update({f"{n} vs reference": r.account for n, r in self.runs.items() if r.account is not None})
        return out

    def needed(self) -> dict[str, dict[str, float]]:
        """Per rule and measured quantity: the most any pixel it excused needed, over every comparison."""
        out: dict[str, dict[str, float]] = {}
        for account in self.all_accounts().values():
            for rule, values in account.needed.items():
                for key, value in values.items():
                    out.setdefault(rule, {})[key] = max(value, out.get(rule, {}).get(key, value))
        return out

    def stale_bounds(self) -> list[str]:
        """The bounds far looser than the most any pixel their rule excused needed in this run
        (over every comparison: a pair that agrees exactly needs nothing of a rule)."""
        needed = self.needed()
        return [line for rule in judge_rules.RULES if rule.name in needed for line in rule.stale(needed[rule.name])]

    def rules_text(self) -> str:
        """Per comparison: the pixels judged, those each rule excused, and the worst ones left."""
        lines = [f"rules: {', '.join(self.rules) or 'none (strict)'}"]
        for label, account in self.all_accounts().items():
            excused = ", ".join(f"{name} {count}" for name, count in account.excused.items() if count)
            worst = ", ".join(f"({w['x']}, {w['y']}) {w['difference_255']:g}/255" for w in account.worst[:3])
            extra = f"; {account.no_reference} without a reference" if account.no_reference else ""
            lines.append(
                f"{label}: {account.judged} judged; excused: {excused or 'none'}{extra}; worst left: {worst or 'none'}"
            )
        lines += [f"{name}: {found.summary()}" for name, found in self.attributions.items()]
        lines += [f"stale bound: {line}" for line in self.stale_bounds()]
        return "\n".join(lines)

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
        lines += self._notes()
        lines.append(self.rules_text())
        lines.append(f"overall: {'PASS' if self.passed else 'FAIL'}")
        return "\n".join(lines)

    def _notes(self) -> list[str]:
        """The table's lines below the rows: what was left out, and why."""
        lines: list[str] = []
        if not metrics.flip_available():
            lines.append(f"FLIP n/a: flip-evaluator is not installed ({pip_command('flip')})")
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
        return lines


# --- the reference on a G-buffer ----------------------------------------------------------------


BORROWED_MIN_WEIGHT = judge_rules.BORROWED_MIN_WEIGHT
MOVED_RELATIVE = judge_rules.MOVED_RELATIVE
MOVED_DEGREES = judge_rules.MOVED_DEGREES


def judged_reference(
    scene: Scene,
    gbuffer: Any,
    triangles: np.ndarray | None = None,
    base_dir: str | Path | None = None,
    min_weight: float | None = None,
) -> tuple[np.ndarray, np.ndarray, int]:
    """The float64 reference on a G-buffer's pixels (gbuffer_reference.shade_gbuffer: (H, W, 4),
    background elsewhere), the mask of pixels it judges, and how many covered pixels it leaves
    out: toon pixels near a band threshold (metrics.near_toon_threshold) and, per vertex, pixels
    without a valid triangle.

    ``triangles`` (H, W) is each pixel's triangle index (needed per vertex; GLGBuffer.triangle)."""
    image, distance = _reference_and_toon_distance(scene, gbuffer, triangles, base_dir, min_weight)
    covered = np.asarray(gbuffer.covered, dtype=bool)
    left_out = covered & ~np.isfinite(image).all(axis=-1)
    if distance is not None:
        left_out |= covered & (distance < metrics.TOON_THRESHOLD_TOLERANCE)
    return image, covered & ~left_out, int(left_out.sum())


def _reference_and_toon_distance(
    scene: Scene, gbuffer: Any, triangles: np.ndarray | None, base_dir, min_weight: float | None
) -> tuple[np.ndarray, np.ndarray | None]:
    """The reference on a G-buffer and, for toon, each pixel's distance of the intensity from the
    nearest band threshold (inf where there is no reference)."""
    per_vertex = scene.lighting.frequency == "per_vertex"
    if per_vertex and triangles is None:
        raise ValueError("a per-vertex reference needs each pixel's triangle (the OpenGL G-buffer's)")
    # a per-pixel colour material interpolates the vertex colours: the triangles give the weights
    colour_triangles = triangles if not per_vertex and scene.lighting.color_material != "off" else None
    triangles = triangles if per_vertex else None
    image = gbuffer_reference.shade_gbuffer(
        scene, gbuffer, triangles=triangles, base_dir=base_dir, min_weight=min_weight, colour_triangles=colour_triangles
    )
    if scene.lighting.model != "toon":
        return image, None
    intensity = gbuffer_reference.toon_intensity_gbuffer(
        scene, gbuffer, triangles=triangles, base_dir=base_dir, min_weight=min_weight
    )
    thresholds = np.asarray(scene.lighting.toon_thresholds, dtype=np.float64)
    distance = np.full(intensity.shape, np.inf)
    for threshold in thresholds:
        distance = np.fmin(distance, np.abs(intensity - threshold))
    return image, np.where(np.isfinite(intensity), distance, np.inf)


@dataclass(frozen=True)
class RunFacts:
    """What the judge found about one run before any rule: its coverage, the covered pixels the
    reference has no value for, each toon pixel's distance from a band threshold, and, per
    vertex, the pixels whose triangle is unknown or unsure (BORROWED_MIN_WEIGHT)."""

    covered: np.ndarray
    no_reference: np.ndarray
    toon_distance: np.ndarray | None
    borrowed_unsure: np.ndarray | None


def _triangles_for(gbuffer: Any, gbuffers: Mapping[str, Any], scene: Scene):
    """(triangles, the G-buffer they were borrowed from or None), or None when a per-vertex
    reference has no triangle index to use."""
    # per pixel, a colour material's interpolated vertex colours need the triangles too
    if scene.lighting.frequency != "per_vertex" and scene.lighting.color_material == "off":
        return None, None
    if triangles_of(gbuffer) is not None:  # its own rasterizer's
        return gbuffer.triangle, None
    triangles_from = next((n for n, g in gbuffers.items() if triangles_of(g) is not None), None)
    if triangles_from is None:
        return None
    # another rasterizer's triangle index is only this pixel's where it shows the same object
    source = gbuffers[triangles_from]
    return np.where(source.object_index == gbuffer.object_index, source.triangle, -1), source


def _same_points(position: np.ndarray, other: np.ndarray) -> np.ndarray:
    """(H, W): where two G-buffers' positions are within MOVED_RELATIVE of each other, widened to
    float64 a band of rows at a time (metrics.row_bands; each pixel's is its own) rather than two
    whole (H, W, 3) float64 copies."""
    position, other = np.asarray(position), np.asarray(other)
    agree = np.empty(position.shape[:2], dtype=bool)
    for rows in metrics.row_bands(len(position)):
        p_run, p_other = np.asarray(position[rows], np.float64), np.asarray(other[rows], np.float64)
        agree[rows] = np.linalg.norm(p_run - p_other, axis=-1) <= MOVED_RELATIVE[0] * np.linalg.norm(p_run, axis=-1)
    return agree


def _light_gbuffer(
    scene: Scene, source: str, gbuffers: Mapping[str, Any], base_dir
) -> tuple[np.ndarray, RunFacts] | None:
    """The reference on G-buffer ``source`` and its facts; None when a per-vertex reference has
    no triangles to light. It depends on the G-buffer alone, so every run judged on one shares it."""
    gbuffer = gbuffers[source]
    chosen = _triangles_for(gbuffer, gbuffers, scene)
    if chosen is None:
        return None
    triangles, lent_by = chosen
    ref, distance = _reference_and_toon_distance(scene, gbuffer, triangles, base_dir, None)
    covered = np.asarray(gbuffer.covered, dtype=bool)
    no_reference = covered & ~np.isfinite(ref).all(axis=-1)
    unsure = None
    if scene.lighting.frequency == "per_vertex":
        unsure = no_reference.copy()
        if lent_by is not None:
            # where the two G-buffers put another point, the borrowed triangle is trusted only
            # well inside it: near an edge this rasterizer may have picked the neighbour
            agree = _same_points(gbuffer.position, lent_by.position)
            strict, _ = _reference_and_toon_distance(scene, gbuffer, triangles, base_dir, BORROWED_MIN_WEIGHT)
            unsure |= covered & ~agree & ~np.isfinite(strict).all(axis=-1)
    return ref, RunFacts(covered, no_reference, distance, unsure)


# --- running the rules --------------------------------------------------------------------------


WORST_PIXELS = 5
"""How many of the largest differences left after the rules each account lists."""


@dataclass
class Comparand:
    """One comparison as the rules see it (rules.py): a backend against the reference on its
    G-buffer (``kind`` "reference") or two backends (``kind`` "pair"), the two images as rendered
    (uint8, or the float64 reference; :meth:`widened` gives a band of rows of both in float64), and
    what the judge gathered. ``snapped`` and ``moved`` compare the pair's two G-buffers."""

    kind: str
    runs: tuple[BackendRun, ...]
    all_runs: tuple[BackendRun, ...]
    images: tuple[np.ndarray, np.ndarray]
    facts: Mapping[str, RunFacts]
    edges: np.ndarray | None
    visibility: Visibility | None
    tolerance: Tolerance
    snapped: Any = field(default=lambda: None)
    moved: Any = field(default=lambda: None)
    _difference: np.ndarray | None = None
    # the pixels no earlier rule of the table excused: a rule measures what it needed on these only
    left: np.ndarray | None = None

    @property
    def shape(self) -> tuple[int, int]:
        return self.images[0].shape[:2]

    def widened(self, rows: slice) -> tuple[np.ndarray, np.ndarray]:
        """The two images' ``rows`` as float64 in [0, 1] (metrics.as_float): the rules widen a band
        at a time, so no whole image is held in float64 (32 bytes a pixel) besides the reference."""
        first, second = self.images
        return metrics.as_float(first[rows]), metrics.as_float(second[rows])

    def difference(self) -> np.ndarray:
        """(H, W): the largest colour-channel difference of the two images as rendered."""
        if self._difference is None:
            difference = np.empty(self.shape)
            for rows in metrics.row_bands(self.shape[0]):
                first, second = self.widened(rows)
                colour = np.subtract(first[..., :3], second[..., :3])
                difference[rows] = np.nan_to_num(np.abs(colour, out=colour).max(axis=-1))
            self._difference = difference
        return self._difference


@dataclass
class Account:
    """How one comparison was judged: the pixels measured, the pixels each rule excused (a pixel
    by the first rule that excuses it), the covered pixels without a reference, the largest
    differences left (x right, y down from the top left) and, per rule, the most its excused pixels
    needed of each checked bound (the report's stale_bounds weigh them over every comparison)."""

    judged: int
    excused: dict[str, int]
    no_reference: int = 0
    worst: list[dict[str, Any]] = field(default_factory=list)
    needed: dict[str, dict[str, float]] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {
            "judged": self.judged,
            "excused": dict(self.excused),
            "no_reference": self.no_reference,
            "worst": list(self.worst),
            "needed": {k: dict(v) for k, v in self.needed.items()},
        }


def apply_rules(
    comparand: Comparand, table: Sequence[Rule], candidates: np.ndarray
) -> tuple[np.ndarray, Account, dict[str, np.ndarray]]:
    """Run the table over one comparison's ``candidates`` (the pixels it could judge): the pixels
    left to measure, the account of who excused what, and each rule's own mask."""
    left = candidates.copy()
    excused: dict[str, int] = {}
    masks: dict[str, np.ndarray] = {}
    needed: dict[str, dict[str, float]] = {}
    for rule in table:
        comparand.left = left
        found = rule.excuse(comparand)
        masks[rule.name] = found.mask
        claimed = found.mask & left
        excused[rule.name] = int(claimed.sum())
        left &= ~found.mask
        if found.needed:
            needed[rule.name] = dict(found.needed)
    difference = comparand.difference()
    order = np.argsort(np.where(left, difference, -1.0), axis=None)[::-1][:WORST_PIXELS]
    worst = []
    for flat in order:
        y, x = np.unravel_index(flat, left.shape)
        if left[y, x] and difference[y, x] > 0.0:
            worst.append({"x": int(x), "y": int(y), "difference_255": round(float(difference[y, x]) * 255, 3)})
    return left, Account(int(left.sum()), excused, 0, worst, needed), masks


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
    except LightingError as error:  # BackendUnavailable: what to install; or no adapter of that kind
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
                forget_renderer(name)  # a failed renderer may be closed; the next call makes a new one
    release = getattr(renderer, "release_targets", None)
    if callable(release):  # compare holds every backend's frame at once; not their render targets too
        release()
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


def _without_reference(claimed: Mapping[str, np.ndarray], shape: tuple[int, ...]) -> np.ndarray:
    """The pixels the rules about the reference itself excused: the ones it cannot judge for sure."""
    out = np.zeros(shape, dtype=bool)
    for name in ("toon-band-threshold", "unsure-triangle"):
        if name in claimed:
            out |= claimed[name]
    return out


def _render_all(scene: Scene, backends: Sequence[str], size, renderers: Mapping[str, Any], base_dir, msaa: int):
    """Every backend's run and the judged G-buffers by name; each run's coverage and whose
    G-buffer judges it set."""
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
        source = name if name in gbuffers else _gbuffer_source(run, gbuffers, runs)
        if source is not None:
            run.covered, run.gbuffer_source = gbuffers[source].covered, source
    return runs, gbuffers


@dataclass
class _Judging:
    """One cross-check's rendered evidence while the rules judge it (lives for one call)."""

    scene: Scene
    size: tuple[int, int]
    base_dir: Any
    runs: dict[str, BackendRun]
    gbuffers: dict[str, Any]
    table: tuple[Rule, ...]
    report: CrossCheckReport
    flip: bool = True  # each comparison's mean FLIP error measured (metrics.compare's flip)
    edges: np.ndarray | None = None  # the MSAA edge pixels, where that rule applies
    facts: dict[str, RunFacts] = field(default_factory=dict)
    surfaces: dict[str, Any] = field(default_factory=dict)
    coarse: set[str] = field(default_factory=set)
    edge_cache: dict[str, np.ndarray] = field(default_factory=dict)
    failing_pairs: dict[tuple[str, str], np.ndarray] = field(default_factory=dict)  # pixels each failing pair failed

    @property
    def drawn(self) -> list[BackendRun]:
        return [run for run in self.runs.values() if run.image is not None]

    def pair_snap(self, a: str, b: str) -> float:
        caps_a, caps_b = self.runs[a].capabilities, self.runs[b].capabilities
        if caps_a is None or caps_b is None:
            return 0.0
        return snap_distance(caps_a.subpixel_bits, caps_b.subpixel_bits)

    def surface_differences(self, a: str, b: str) -> Visibility:
        tie = TIE_RELATIVE_HALF if {a, b} & self.coarse else TIE_RELATIVE
        apart = self.pair_snap(a, b) > 0.0  # triangles then say which side of an edge, not which surface
        return compare_surfaces(self.surfaces[a], self.surfaces[b], tie_relative=tie, triangle_ties_only=apart)

    def find_edges(self, msaa: int) -> None:
        """At msaa above 1: one mask for every backend, each G-buffer's edges (or the background's
        without one); the msaa-edges rule excuses them when it is in the table."""
        if msaa == 1:
            return
        edges = np.zeros(self.size[::-1], dtype=bool)
        for run in self.drawn:
            found = self.gbuffers.get(run.name, run.surfaces)
            assert run.image is not None, "drawn"
            edges |= msaa_edges(found) if found is not None else _background_edges(run.image, self.scene.background)
        if any(rule.name == "msaa-edges" for rule in self.table):
            self.edges = edges
            self.report.edges = edges
            self.report.triangle_edges = any(triangles_of(g) is not None for g in self.gbuffers.values())

    def find_surfaces(self) -> None:
        """Which surface each pixel shows: a full G-buffer, else a backend's rgba16float one; and
        each run judged on another's G-buffer against that one."""
        for run in self.drawn:
            found = self.gbuffers.get(run.name, run.surfaces)
            if found is not None:
                self.surfaces[run.name] = found
                if run.name not in self.gbuffers:
                    self.coarse.add(run.name)
        for run in self.drawn:
            if run.gbuffer_source is not None and run.gbuffer_source != run.name and run.name in self.surfaces:
                run.visibility = self.surface_differences(run.name, run.gbuffer_source)

    def judge_references(self, reference_tolerance: Tolerance) -> None:
        """Each run against the reference on its G-buffer, on the pixels no rule excuses."""
        # per G-buffer: a run judged on another's shares that one's reference (32 bytes a pixel)
        lit: dict[str, tuple[np.ndarray, RunFacts] | None] = {}
        for run in self.drawn:
            if run.gbuffer_source is None or run.covered is None:
                continue
            if run.gbuffer_source not in lit:
                lit[run.gbuffer_source] = _light_gbuffer(self.scene, run.gbuffer_source, self.gbuffers, self.base_dir)
            found = lit[run.gbuffer_source]
            if found is None:
                run.gbuffer_note = "per-vertex reference skipped: it needs a G-buffer with triangle indices"
                continue
            run.reference, facts = found
            self.facts[run.name] = facts
            assert run.image is not None, "drawn"
            comparand = Comparand(
                "reference",
                (run,),
                tuple(self.drawn),
                (run.reference, run.image),
                self.facts,
                self.edges,
                run.visibility,
                reference_tolerance,
            )
            judged, account, claimed = apply_rules(comparand, self.table, facts.covered & ~facts.no_reference)
            account.no_reference = int(facts.no_reference.sum())
            unsure = _without_reference(claimed, facts.covered.shape)
            run.reference_mask = facts.covered & ~facts.no_reference & ~unsure
            run.ambiguous = int((facts.covered & ~run.reference_mask).sum())
            run.account = account
            run.judged_mask = judged
            run.vs_reference = metrics.compare(
                *comparand.images,
                mask_a=judged,
                mask_b=judged & run.covered,
                tolerance=reference_tolerance,
                flip=self.flip,
            )
        ambiguous = np.zeros(self.size[::-1], dtype=bool)
        for run in self.drawn:
            if run.covered is not None and run.reference_mask is not None:
                ambiguous |= run.covered & ~run.reference_mask
        self.report.excluded = int(ambiguous.sum())

    def judge_pair(self, run_a: BackendRun, run_b: BackendRun) -> None:
        """Two backends against each other, on the pixels no rule excuses."""
        a, b = run_a.name, run_b.name
        report = self.report
        assert run_a.image is not None and run_b.image is not None, "only drawn runs are paired"
        if a in self.surfaces and b in self.surfaces:
            report.visibility[(a, b)] = self.surface_differences(a, b)
        if run_a.covered is None or run_b.covered is None:
            report.pairs[(a, b)] = metrics.compare(
                run_a.image, run_b.image, background=self.scene.background, tolerance=report.tolerance, flip=self.flip
            )
            report.accounts[(a, b)] = Account(report.pairs[(a, b)].compared, {})
            return
        snap = self.pair_snap(a, b)
        comparand = Comparand(
            "pair",
            (run_a, run_b),
            tuple(self.drawn),
            (run_a.image, run_b.image),
            self.facts,
            self.edges,
            report.visibility.get((a, b)),
            report.tolerance,
            snapped=functools.cache(
                lambda: _snapped_apart(
                    snap, run_a, run_b, self.gbuffers, self.scene, self.size, self.base_dir, self.edge_cache
                )
            ),
            moved=lambda: _moved_inputs(run_a, run_b, self.gbuffers, self.facts),
        )
        kept, account, claimed = apply_rules(comparand, self.table, run_a.covered | run_b.covered)
        report.accounts[(a, b)] = account
        if snap > 0.0 and "snapped-edges" in claimed:
            report.snap_distances[(a, b)] = snap
            report.snapped[(a, b)] = account.excused["snapped-edges"]
        if "moved-inputs" in claimed and comparand.moved() is not None:
            report.splits[(a, b)] = account.excused["moved-inputs"]
        comparand.snapped.cache_clear()  # the rules are done with it: gone before compare's own
        report.pairs[(a, b)] = metrics.compare(
            *comparand.images,
            mask_a=run_a.covered & kept,
            mask_b=run_b.covered & kept,
            tolerance=report.tolerance,
            flip=self.flip,
        )
        if not report.pairs[(a, b)].passed:
            both = run_a.covered & run_b.covered & kept
            self.failing_pairs[(a, b)] = both & (comparand.difference() > report.tolerance.small)
        if self.edges is not None:  # the edge pixels as they are, covered or not: a blend in both
            unsure = _without_reference(claimed, self.edges.shape)
            on_edges = self.edges & ~unsure
            report.edge_pairs[(a, b)] = metrics.compare(
                *comparand.images, mask_a=on_edges, mask_b=on_edges, tolerance=report.edge_tolerance, flip=self.flip
            )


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
    rules: Sequence[Rule] = RULES,
    attribute: bool = True,
    flip: bool = True,
) -> CrossCheckReport:
    """Render ``scene`` with each backend, then judge each backend against the reference on its
    G-buffer pixels and every pair against each other, each on the pixels that no rule of
    ``rules`` (verify/rules.py, in table order) excuses; the report's ``accounts`` say which rule
    excused how many pixels of each comparison. ``renderers`` maps backend names to renderers to
    use instead of the shared ones (tests plant a broken one this way).

    ``msaa`` is the sample count every backend renders its image at. G-buffers are always
    single-sampled (the reference lights one surface per pixel centre); at ``msaa`` above 1 the
    msaa-edges rule leaves the pixels next to an edge of a G-buffer out of those comparisons,
    and each pair is compared on them apart, with ``edge_tolerance`` (report.edge_pairs).
    ``attribute``: for a backend that fails against the reference, name the lighting term whose
    change explains its failing pixels best (report.attributions). ``flip``: measure each
    comparison's mean FLIP error (the table's FLIP column; a tolerance that bounds it is always
    measured). A sweep that reads only the verdicts passes False: FLIP is a sixth of a judge's time."""
    for name in backends:
        if not (renderers and name in renderers) and name not in backend_names():
            raise ValueError(f"unknown backend {name!r}; choose from {', '.join(backend_names())}")
    width, height = (int(v) for v in size)
    runs, gbuffers = _render_all(scene, backends, (width, height), dict(renderers or {}), base_dir, msaa)
    report = CrossCheckReport(
        scene.name or "scene",
        (width, height),
        scene.lighting.frequency,
        scene.lighting.model,
        runs,
        tolerance=tolerance,
        reference_tolerance=reference_tolerance,
        msaa=msaa,
        edge_tolerance=edge_tolerance,
        rules=tuple(rule.name for rule in rules),
    )
    judging = _Judging(scene, (width, height), base_dir, runs, gbuffers, tuple(rules), report, flip)
    judging.find_edges(msaa)
    judging.find_surfaces()
    if with_reference:
        judging.judge_references(reference_tolerance)
    drawn = judging.drawn
    for i, run_a in enumerate(drawn):
        for run_b in drawn[i + 1 :]:
            judging.judge_pair(run_a, run_b)
    if attribute:
        _attribute_failures(report, scene, gbuffers, judging.facts, base_dir)
        _attribute_pair_failures(report, scene, gbuffers, judging.failing_pairs, base_dir)
    return report


def _attribute_pair_failures(report: CrossCheckReport, scene: Scene, gbuffers, failing_pairs, base_dir) -> None:
    """A failing pair whose side passes against the reference on its own G-buffer: per pixel that
    G-buffer's normals may be wrong with the image (verify/attribution.attribute_normals)."""
    for (a, b), failing in failing_pairs.items():
        for name in (a, b):
            run = report.runs[name]
            if name in report.attributions or run.gbuffer_source != name or triangles_of(gbuffers[name]) is None:
                continue
            if run.vs_reference is not None and not run.vs_reference.passed:
                continue  # named from its own failing pixels
            found = attribution.attribute_normals(
                scene, gbuffers[name], failing, gbuffers[name].triangle, base_dir=base_dir
            )
            if found is not None:
                report.attributions[name] = found


def _attribute_failures(report: CrossCheckReport, scene: Scene, gbuffers, facts, base_dir) -> None:
    """Name the lighting term behind each failure against the reference (verify/attribution.py)."""
    for name, run in report.runs.items():
        if run.vs_reference is None or run.vs_reference.passed or run.image is None or name not in facts:
            continue
        gbuffer = gbuffers[run.gbuffer_source]
        chosen = _triangles_for(gbuffer, gbuffers, scene)
        triangles = None if chosen is None else chosen[0]
        # only the pixels the verdict measured: one a rule excused (an MSAA edge, say) failed nothing
        judged = run.judged_mask if run.judged_mask is not None else run.reference_mask
        failing = judged & (
            np.abs(run.reference - metrics.as_float(run.image))[..., :3].max(axis=-1) > report.reference_tolerance.small
        )
        report.attributions[name] = attribution.attribute(
            scene, gbuffer, run.image, failing, triangles=triangles, base_dir=base_dir
        )


MOVED_BAND_ROWS = 128
"""Rows :func:`_moved_inputs` yields at once."""


class MovedBand(NamedTuple):
    """:func:`_moved_inputs` on one band of rows (each array that band's)."""

    rows: slice
    same_point: np.ndarray  # (h, W) bool: one surface point rasterized on two sub-pixel grids
    explained: np.ndarray  # (h, W, 4): how far the reference moved there, per channel (0 elsewhere)
    angle: np.ndarray  # (h, W) degrees between the two G-buffers' normals
    relative: np.ndarray  # (h, W) distance between their positions, as a share of the distance to the eye


def _moved_inputs(
    run_a: BackendRun, run_b: BackendRun, gbuffers: Mapping[str, Any], facts: Mapping[str, RunFacts]
) -> Iterator[MovedBand] | None:
    """Where two backends, each judged on its own G-buffer, rasterized one surface point on two
    sub-pixel grids (MOVED_RELATIVE, MOVED_DEGREES), how far the reference on their two
    G-buffers moved there, per channel (0 elsewhere), and the angle (degrees) and relative
    distance between the two G-buffers' normals and positions: band by band of MOVED_BAND_ROWS
    rows, top first. None when the pair has no two references."""
    name_a, name_b = run_a.gbuffer_source, run_b.gbuffer_source
    if name_a is None or name_b is None or name_a == name_b or run_a.reference is None or run_b.reference is None:
        return None
    if run_a.name not in facts or run_b.name not in facts:
        return None
    g_a, g_b = gbuffers[name_a], gbuffers[name_b]
    judged_a, judged_b = (facts[r.name].covered & ~facts[r.name].no_reference for r in (run_a, run_b))
    references = (np.asarray(run_a.reference), np.asarray(run_b.reference))  # checked above: both there
    return _moved_bands(g_a, g_b, judged_a & judged_b, references)


def _moved_bands(g_a: Any, g_b: Any, judged: np.ndarray, references: tuple[np.ndarray, np.ndarray]):
    # In bands of rows: every step is per pixel, so the bands give the whole image's values, and
    # the float64 copies of two G-buffers and references (some 300 bytes a pixel), and the bounds
    # themselves (some 50), stay a band's size: the rule uses each band and lets it go
    for rows in metrics.row_bands(judged.shape[0], MOVED_BAND_ROWS):
        p_a, p_b = np.asarray(g_a.position[rows], np.float64), np.asarray(g_b.position[rows], np.float64)
        n_a, n_b = np.asarray(g_a.normal[rows], np.float64), np.asarray(g_b.normal[rows], np.float64)
        relative = np.linalg.norm(p_a - p_b, axis=-1) / np.maximum(np.linalg.norm(p_a, axis=-1), 1e-30)
        with np.errstate(invalid="ignore", divide="ignore"):
            cos = (n_a * n_b).sum(-1) / (np.linalg.norm(n_a, axis=-1) * np.linalg.norm(n_b, axis=-1))
        cos = np.clip(np.nan_to_num(cos), -1.0, 1.0)
        along = cos >= np.cos(np.radians(MOVED_DEGREES))
        near = (relative > MOVED_RELATIVE[0]) & (relative <= MOVED_RELATIVE[1])
        same_point = judged[rows] & near & along
        clamped = [np.clip(np.nan_to_num(reference[rows]), 0.0, 1.0) for reference in references]
        explained = np.where(same_point[..., None], np.abs(clamped[0] - clamped[1]), 0.0)
        yield MovedBand(rows, same_point, explained, np.degrees(np.arccos(cos)), relative)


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
    written["html"] = metrics.write_text(path("report.html"), report_html(report, written))
    text = json.dumps(report.to_dict(), indent=2) + "\n"
    written["json"] = metrics.write_text(json_path if json_path is not None else path("report.json"), text)
    return written


def _html_account(label: str, passed: bool, account: Any, rule_names: Sequence[str]) -> str:
    cells = "".join(f"<td>{account.excused.get(name, 0)}</td>" for name in rule_names)
    worst = "<br>".join(f"({w['x']}, {w['y']}): {w['difference_255']:g}/255" for w in account.worst) or "none"
    verdict = "PASS" if passed else "FAIL"
    return (
        f"<tr class='{verdict.lower()}'><td>{html.escape(label)}</td><td>{verdict}</td><td>{account.judged}</td>"
        f"<td>{account.no_reference}</td>{cells}<td>{worst}</td></tr>"
    )


def report_html(report: CrossCheckReport, images: Mapping[str, Path]) -> str:
    """The report as one HTML page beside its PNGs (relative links): per comparison the pixels
    judged, the pixels each rule excused, the worst left; attributions; stale bounds; the rules."""
    names = list(judge_rules.RULE_NAMES)
    head = "".join(f"<th>{html.escape(name)}</th>" for name in names)
    rows = []
    for (a, b), account in report.accounts.items():
        rows.append(_html_account(f"{a} vs {b}", report.pairs[(a, b)].passed, account, names))
    for name, run in report.runs.items():
        if run.account is not None and run.vs_reference is not None:
            rows.append(_html_account(f"{name} vs reference", run.vs_reference.passed, run.account, names))
    found = "".join(f"<li>{html.escape(n)}: {html.escape(a.summary())}</li>" for n, a in report.attributions.items())
    stale = "".join(f"<li>{html.escape(line)}</li>" for line in report.stale_bounds())
    failures = "".join(f"<li>{html.escape(line)}</li>" for line in report.failures)
    pictures = "".join(
        f"<figure><img src='{html.escape(p.name)}' alt='{html.escape(k)}'><figcaption>{html.escape(k)}</figcaption>"
        "</figure>"
        for k, p in images.items()
        if p.suffix == ".png"
    )
    rules_rows = "".join(
        f"<tr><td>{html.escape(r.name)}</td><td>{'on' if r.name in report.rules else 'off'}</td>"
        f"<td>{html.escape(r.excuses)}</td><td>{html.escape(r.applies_when)}</td></tr>"
        for r in judge_rules.RULES
    )
    title = html.escape(f"{report.scene}: {'PASS' if report.passed else 'FAIL'}")
    return (
        f"<!doctype html><html><head><meta charset='utf-8'><title>{title}</title><style>"
        "body{font-family:sans-serif}td,th{border:1px solid #999;padding:2px 6px}table{border-collapse:collapse}"
        "tr.fail td{background:#fdd}figure{display:inline-block;margin:4px}img{image-rendering:pixelated}"
        f"</style></head><body><h1>{title}</h1>"
        f"<p>{html.escape(report.model)}, {html.escape(report.frequency)}, {report.size[0]}x{report.size[1]}, "
        f"{report.msaa} sample(s)</p><ul>{failures}</ul>"
        "<h2>What was judged, and what each rule excused</h2>"
        f"<table><tr><th>comparison</th><th>result</th><th>judged</th><th>no reference</th>{head}"
        f"<th>worst pixels left (x, y)</th></tr>{''.join(rows)}</table>"
        f"<h2>Attribution</h2><ul>{found or '<li>nothing failed against the reference</li>'}</ul>"
        f"<h2>Stale bounds</h2><ul>{stale or '<li>none</li>'}</ul>"
        f"<h2>Images</h2>{pictures}"
        f"<h2>The rules</h2><table><tr><th>rule</th><th>here</th><th>excuses</th><th>applies with</th></tr>"
        f"{rules_rows}</table></body></html>\n"
    )
