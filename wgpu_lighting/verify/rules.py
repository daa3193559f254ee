"""What the judge forgives, as data: one ordered table of named rules.

A cross-check renders the plans, then runs this table over every comparison (each backend
against the reference on its G-buffer, each pair of backends): each rule returns the mask of
the pixels it excuses, and what no rule excuses is measured. A pixel two rules would excuse is
counted by the first of them in the table. No rule changes an image; where the evidence is a
size (the reference's own movement between two rasterizations), the rule is a per-pixel bound on
the two images as rendered.

Each rule says what it excuses and why, the capability that makes it apply (never a backend's
name), and its bounds, each with the measurement behind it and the driver that set it. A run
measures what each rule needed on the pixels it excused; a bound more than :data:`STALE_FACTOR`
times looser than that is reported as stale, so tolerances can shrink when drivers improve.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from . import metrics, visibility

STALE_FACTOR = 4.0
"""A bound more than this many times looser than the largest value a run needed is stale."""


@dataclass(frozen=True)
class Bound:
    """One threshold of a rule, with where its value comes from."""

    name: str  # the constant's name in the code
    value: float
    unit: str
    measured: str  # what was measured, on which driver, that set the value
    # What a run measures against it on the pixels the rule excused (a key of Excused.needed),
    # or "" for a bound derived rather than measured per run.
    checked_as: str = ""


class Excused(NamedTuple):
    """What one rule excused in one comparison: the pixels, and per checked bound the largest
    value those pixels needed (absent where it excused none)."""

    mask: np.ndarray
    needed: Mapping[str, float]


@dataclass(frozen=True)
class Rule:
    """A named excuse of the judge (see the module docstring)."""

    name: str
    excuses: str  # one sentence: what it excuses and why
    applies_when: str  # the capability or scene property that makes it apply
    bounds: tuple[Bound, ...]
    # (comparison) -> Excused; ``comparison`` is crosscheck's Comparand (the two sides, their
    # G-buffers and the facts the judge gathered)
    excuse: Callable[[Any], Excused] = field(repr=False, compare=False)

    def stale(self, needed: Mapping[str, float]) -> list[str]:
        """The bounds ``needed`` shows to be far looser than anything it measured."""
        out = []
        for bound in self.bounds:
            value = needed.get(bound.checked_as) if bound.checked_as else None
            if value is not None and bound.value > STALE_FACTOR * value:
                out.append(
                    f"{self.name}: {bound.name} = {bound.value:g} {bound.unit} is stale: the most any excused "
                    f"pixel needed here was {value:.3g} {bound.unit}"
                )
        return out


def _none(shape: tuple[int, ...]) -> np.ndarray:
    return np.zeros(shape, dtype=bool)


def _largest(values: np.ndarray, where: np.ndarray) -> dict[str, float]:
    return {} if not where.any() else {"value": float(np.max(values[where]))}


# --- the rules' masks ---------------------------------------------------------------------------
# Each takes crosscheck's Comparand ``c``: c.kind ("reference" or "pair"), c.shape, c.runs (the
# one or two runs compared), c.all_runs (every run that rendered), c.images ((H, W, 4), the two
# sides as rendered: uint8, or the float64 reference), c.widened(rows) (a band of rows of both as
# float64 in [0, 1]), c.difference(), c.facts (per run name: RunFacts), c.edges, c.visibility,
# c.tolerance, c.left (the pixels no earlier rule excused: what a rule needed is measured there)
# and, for the pairs, c.snapped() and c.moved() (band by band), which compare two G-buffers.


def toon_band_threshold(c: Any) -> Excused:
    """Toon pixels whose reference intensity is within the tolerance of a band threshold."""
    runs = c.runs if c.kind == "reference" else c.all_runs
    mask = _none(c.shape)
    for run in runs:
        facts = c.facts.get(run.name)
        if facts is not None and facts.toon_distance is not None:
            mask |= facts.covered & (facts.toon_distance < metrics.TOON_THRESHOLD_TOLERANCE)
    if not mask.any():
        return Excused(mask, {})
    distance = np.fmin.reduce(
        [c.facts[r.name].toon_distance for r in runs if r.name in c.facts and c.facts[r.name].toon_distance is not None]
    )
    differs = mask & c.left & (c.difference() > c.tolerance.max_abs)  # the pixels that fell in another band
    return Excused(mask, {"intensity": float(np.max(distance[differs]))} if differs.any() else {})


def unsure_triangle(c: Any) -> Excused:
    """Per-vertex pixels whose triangle is unknown (no index of the pixel's object) or unsure (an
    index borrowed from another rasterization, the pixel too near that triangle's edge)."""
    runs = c.runs if c.kind == "reference" else c.all_runs
    mask = _none(c.shape)
    for run in runs:
        facts = c.facts.get(run.name)
        if facts is not None and facts.borrowed_unsure is not None:
            mask |= facts.borrowed_unsure
    return Excused(mask, {})


def msaa_edge_pixels(c: Any) -> Excused:
    """At more than one sample, the pixels within one pixel of an edge of a G-buffer."""
    if c.edges is None:
        return Excused(_none(c.shape), {})
    mask = c.edges.copy()
    if c.kind != "pair":  # the bound is on two resolves of one edge; the reference resolves none
        return Excused(mask, {})
    return Excused(mask, {k: v * 255 for k, v in _largest(c.difference(), mask & c.left).items()})


def different_surfaces(c: Any) -> Excused:
    """Where two G-buffers show different surfaces (visibility.compare_surfaces)."""
    found = c.visibility
    return Excused(_none(c.shape) if found is None else found.mask.copy(), {})


def snapped_edges(c: Any) -> Excused:
    """Pixels beside a projected edge that two sub-pixel grids gave to different surfaces."""
    if c.kind != "pair":
        return Excused(_none(c.shape), {})
    found = c.snapped()
    return Excused(_none(c.shape) if found is None else found, {})


def moved_inputs(c: Any) -> Excused:
    """Pair pixels where two G-buffers put one surface point a hair apart and the two images
    differ by no more than the reference moved between those G-buffers (plus one rounding step)."""
    if c.kind != "pair":
        return Excused(_none(c.shape), {})
    bands = c.moved()
    if bands is None:
        return Excused(_none(c.shape), {})
    mask = _none(c.shape)
    needed: dict[str, float] = {}
    for band in bands:  # per pixel, so band by band; the largest needed is the largest of the bands'
        first, second = c.widened(band.rows)
        difference = np.abs(first - second)[..., :3]
        beyond = difference.max(axis=-1) > c.tolerance.small  # within a step it passes on its own
        within = (difference <= band.explained[..., :3] + c.tolerance.small).all(axis=-1)
        mask[band.rows] = band.same_point & beyond & within
        claimed = mask[band.rows] & c.left[band.rows]
        if claimed.any():
            for key, values in (("degrees", band.angle), ("relative", band.relative)):
                needed[key] = max(needed.get(key, -np.inf), float(values[claimed].max()))
    return Excused(mask, needed)


# --- the bounds ---------------------------------------------------------------------------------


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
pixels (tests/backends/browser/test_browser_mutations.py)."""
BORROWED_MIN_WEIGHT = 2e-3
"""A triangle index from another backend's G-buffer judges a pixel only where the pixel's
barycentric weights in that triangle are all above this: near an edge its own rasterizer may have
put the pixel centre in the neighbouring triangle, and per vertex the colour jumps there."""


RULES: tuple[Rule, ...] = (
    Rule(
        "toon-band-threshold",
        "Toon pixels whose float64 intensity lies on a band threshold: float32 rounding of P, N and L "
        "may put them in either band, so they are left out of every comparison.",
        "the toon model",
        (
            Bound(
                "TOON_THRESHOLD_TOLERANCE",
                metrics.TOON_THRESHOLD_TOLERANCE,
                "intensity",
                "float32 intensities differ from float64 by about 1e-6; the farthest pixel that fell in the "
                "other band was 9.7e-5 from its threshold (hard_toon_threshold per vertex, 128x96; lavapipe, "
                "llvmpipe, SwiftShader)",
                "intensity",
            ),
        ),
        toon_band_threshold,
    ),
    Rule(
        "unsure-triangle",
        "Per-vertex pixels whose triangle is not known for sure: no triangle index of the pixel's object, or "
        "one borrowed from another rasterization that put the point elsewhere, with the pixel within a hair "
        "of that triangle's edge (its own rasterizer may have picked the neighbour, where the colour jumps).",
        "per-vertex lighting, judged on a G-buffer without triangle indices",
        (
            Bound(
                "BORROWED_MIN_WEIGHT",
                BORROWED_MIN_WEIGHT,
                "barycentric weight",
                "SwiftShader (4 sub-pixel bits) against llvmpipe's triangle index (8 bits)",
            ),
        ),
        unsure_triangle,
    ),
    Rule(
        "msaa-edges",
        "At more than one sample, pixels within one pixel of a G-buffer edge resolve a blend of surfaces "
        "that the reference (one surface per pixel centre) cannot light; each pair is compared on them "
        "apart, with the MSAA edge tolerance.",
        "an image rendered at more than one sample",
        (
            Bound(
                "MSAA_EDGE_NORMAL_DEGREES",
                visibility.MSAA_EDGE_NORMAL_DEGREES,
                "degrees",
                "a smooth surface's normal turns less between neighbouring pixels (llvmpipe, built-in scenes)",
            ),
            Bound(
                "MSAA_EDGE_MAX_255",
                metrics.MSAA_EDGE_MAX_255,
                "/255",
                "102/255 at most over every built-in scene at 256x256 (lavapipe, llvmpipe; toon bands)",
                "value",
            ),
        ),
        msaa_edge_pixels,
    ),
    Rule(
        "different-surfaces",
        "Pixels where two G-buffers show different surfaces (a depth tie between coincident faces, a "
        "pixel centre on an edge): each side is right for the surface it shows, so they are left out "
        "of the lighting comparison and counted as visibility (occlusions still fail).",
        "two G-buffers that tell surfaces apart (object, facing, normal or triangle)",
        (
            Bound(
                "TIE_RELATIVE",
                visibility.TIE_RELATIVE,
                "of the distance",
                "float32 positions of one point agree within about 1e-7 (lavapipe against llvmpipe)",
            ),
            Bound(
                "TIE_RELATIVE_HALF",
                visibility.TIE_RELATIVE_HALF,
                "of the distance",
                "an rgba16float G-buffer's positions, about 1e-3 seen (llvmpipe)",
            ),
            Bound(
                "NORMAL_SPLIT_DEGREES",
                visibility.NORMAL_SPLIT_DEGREES,
                "degrees",
                "float32 normals agree within 1e-4 degrees, rgba16float within 0.05 (llvmpipe)",
            ),
        ),
        different_surfaces,
    ),
    Rule(
        "snapped-edges",
        "Pixels within the snap distance of a projected triangle edge that two rasterizers on different "
        "sub-pixel grids gave to different surfaces (or one covers only): each snapped the vertices to "
        "its own grid, so the pixel centre fell on either side.",
        "two backends whose Capabilities.subpixel_bits differ",
        (
            Bound(
                "snap_distance",
                float(np.sqrt(2.0) / 2.0 * (2.0**-4 + 2.0**-8)),
                "px",
                "derived: half a grid step on each axis of each rasterizer (SwiftShader's 4 bits against "
                "Mesa's 8 give 0.047 px)",
            ),
        ),
        snapped_edges,
    ),
    Rule(
        "moved-inputs",
        "Pair pixels where two G-buffers put one surface point a hair apart (two sub-pixel grids) and "
        "the images differ by no more than the reference itself moved between the two G-buffers, plus "
        "one rounding step: a steep highlight, spot edge or toon band moves with the point.",
        "two judged G-buffers of rasterizers that put one point apart",
        (
            Bound(
                "MOVED_RELATIVE",
                MOVED_RELATIVE[1],
                "of the distance",
                "SwiftShader against lavapipe: 1e-4 typical; the most an excused pixel needed over every "
                "built-in scene and form at 128x96 was 8.7e-3 (nonuniform_scale per vertex)",
                "relative",
            ),
            Bound(
                "MOVED_DEGREES",
                MOVED_DEGREES,
                "degrees",
                "SwiftShader against lavapipe normals: the most an excused pixel needed over every built-in "
                "scene and form at 128x96 was 7.4 degrees (components); 0.85 on light_spot",
                "degrees",
            ),
        ),
        moved_inputs,
    ),
)
"""The judge's rules, in the order they claim pixels."""

RULE_NAMES = tuple(rule.name for rule in RULES)


def chosen_rules(without: Iterable[str] = (), *, strict: bool = False) -> tuple[Rule, ...]:
    """The table with the rules named in ``without`` switched off (all of them when ``strict``);
    an unknown name is a ValueError naming it and the known ones."""
    without = list(without)
    unknown = [name for name in without if name not in RULE_NAMES]
    if unknown:
        raise ValueError(f"unknown rule {', '.join(map(repr, unknown))}; the rules are {', '.join(RULE_NAMES)}")
    return () if strict else tuple(rule for rule in RULES if rule.name not in without)


def rules_text(rules: Sequence[Rule] = RULES) -> str:
    """The table as plain text, for ``compare --rules``."""
    lines = []
    for number, rule in enumerate(rules, 1):
        lines.append(f"{number}. {rule.name} (applies with {rule.applies_when})")
        lines.append(f"   {rule.excuses}")
        for bound in rule.bounds:
            lines.append(f"   - {bound.name} = {bound.value:g} {bound.unit}: {bound.measured}")
    return "\n".join(lines)


def rules_markdown(rules: Sequence[Rule] = RULES) -> str:
    """The table as Markdown, for docs/api-differences.md (a test keeps the two alike)."""
    lines = ["| rule | what it excuses, and why | applies with | bounds (measured on) |", "|---|---|---|---|"]
    for rule in rules:
        bounds = "<br>".join(f"`{b.name}` = {b.value:g} {b.unit} ({b.measured})" for b in rule.bounds)
        lines.append(f"| `{rule.name}` | {rule.excuses} | {rule.applies_when} | {bounds} |")
    return "\n".join(lines)
