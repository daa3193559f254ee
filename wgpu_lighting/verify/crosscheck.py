"""Render one scene with several backends, compare every pair, and judge each against float64.

Backends:

- ``wgpu``: :class:`wgpu_lighting.renderer.Renderer` on lavapipe (Vulkan);
- ``moderngl``: :class:`wgpu_lighting.gl_backend.GLRenderer`, the GLSL ports on llvmpipe (EGL);
- ``wgpu-gl``: the same wgpu Renderer on wgpu's OpenGL adapter (``Renderer(adapter="gl")``).

A disagreement between two backends says *that* something differs; the reference says *who*.
Each backend's image is compared with :func:`wgpu_lighting.reference.shade` evaluated on that
backend's own G-buffer pixels (position, normal, facing, object), which takes rasterization out
of the comparison. Per-vertex variants need the triangle under each pixel: the reference lights
the triangle's three vertices (:func:`reference.shade_vertices`, or toon's intensity) and
interpolates them with the pixel's barycentric coordinates, solved from its view-space position.
The triangle index comes from the OpenGL G-buffer (gl_PrimitiveID; WGSL has none), so per-vertex
references need the moderngl backend. A backend without a G-buffer of its own (wgpu-gl: its
OpenGL adapter cannot render to rgba32float) is judged on another backend's G-buffer, and the
report says which.

A backend that cannot start is reported as unavailable with the reason (what to install) and
the remaining ones are still compared; ``passed`` needs at least one comparison.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from . import metrics
from ..shading import reference
from .metrics import Comparison, Tolerance
from ..backends import BACKENDS, get_renderer, forget_renderer
from ..errors import LightingError
from ..scene.model import Scene

DEFAULT_BACKENDS = BACKENDS
GBUFFER_FALLBACK = ("wgpu", "moderngl")
"""Whose G-buffer judges a backend that has none of its own, in order of preference."""
TOON_AMBIGUITY = 1e-4
"""Toon pixels whose reference intensity is this close to a threshold may fall in either band
in float32; they are left out of the comparison with the reference (and counted)."""

_NO_GBUFFER: dict[str, str] = {}  # backend -> why its render_gbuffer cannot work


# --- results ------------------------------------------------------------------------------------

@dataclass
class BackendRun:
    """One backend's part of a cross-check."""

    name: str
    available: bool
    description: str = ""
    error: str | None = None              # why it is unavailable or failed
    image: np.ndarray | None = None       # (H, W, 4) uint8, top row first
    covered: np.ndarray | None = None     # (H, W) bool from the G-buffer used
    gbuffer_source: str | None = None     # whose G-buffer judged it (its own name when it has one)
    gbuffer_note: str | None = None       # why it is not its own
    reference: np.ndarray | None = None   # (H, W, 4) float64 reference on that G-buffer
    reference_mask: np.ndarray | None = None
    ambiguous: int = 0                    # toon pixels left out (TOON_AMBIGUITY)
    vs_reference: Comparison | None = None
    seconds: float = 0.0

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
    tolerance: Tolerance = field(default_factory=Tolerance)
    reference_tolerance: Tolerance = field(default_factory=Tolerance.reference)
    excluded: int = 0  # toon pixels on a threshold, left out of every comparison

    @property
    def available(self) -> list[str]:
        return [name for name, run in self.runs.items() if run.available]

    @property
    def comparisons(self) -> list[Comparison]:
        return list(self.pairs.values()) + [r.vs_reference for r in self.runs.values() if r.vs_reference is not None]

    @property
    def failures(self) -> list[str]:
        out = [f"{a} vs {b}: {'; '.join(c.failures)}" for (a, b), c in self.pairs.items() if not c.passed]
        out += [f"{name} vs reference: {'; '.join(r.vs_reference.failures)}"
                for name, r in self.runs.items() if r.vs_reference is not None and not r.vs_reference.passed]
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
            "excluded_ambiguous_pixels": self.excluded,
            "tolerance": self.tolerance.to_dict(),
            "reference_tolerance": self.reference_tolerance.to_dict(),
        }

    def table(self) -> str:
        """A plain-text table: one row per pair and per backend against the reference."""
        head = f"{'comparison':<44} {'max/255':>8} {'>1/255':>9} {'one-sided':>9} {'PSNR dB':>8} {'FLIP':>8}  result"
        lines = [f"scene {self.scene} ({self.model}, {self.frequency}) at {self.size[0]}x{self.size[1]}", head,
                 "-" * len(head)]

        def row(label: str, c: Comparison) -> str:
            psnr = "inf" if np.isinf(c.psnr) else f"{c.psnr:.1f}"
            flip = "n/a" if c.flip_mean is None else f"{c.flip_mean:.5f}"
            return (f"{label:<44} {c.max_abs_255:>8.2f} {c.share_above_small:>9.4%} {c.only_a + c.only_b:>9d} "
                    f"{psnr:>8} {flip:>8}  {'PASS' if c.passed else 'FAIL'}")

        for (a, b), c in self.pairs.items():
            lines.append(row(f"{a} vs {b}", c))
        for name, run in self.runs.items():
            if run.vs_reference is not None:
                via = "" if run.gbuffer_source == name else f" (on {run.gbuffer_source} G-buffer)"
                lines.append(row(f"{name} vs reference{via}", run.vs_reference))
        for name, run in self.runs.items():
            if not run.available:
                lines.append(f"{name:<44} unavailable: {run.error}")
            elif run.error:
                lines.append(f"{name:<44} FAILED: {run.error}")
            elif run.gbuffer_note:
                lines.append(f"{name:<44} note: {run.gbuffer_note}")
        if self.excluded:
            lines.append(f"{self.excluded} toon pixels within {TOON_AMBIGUITY:g} of a band threshold were left out")
        lines.append(f"overall: {'PASS' if self.passed else 'FAIL'}")
        return "\n".join(lines)


# --- the reference on a G-buffer ----------------------------------------------------------------

def _barycentric(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """(..., 3) weights of a, b, c for points p in their triangles' planes (least squares)."""
    e1, e2, d = b - a, c - a, p - a
    d00 = np.einsum("...i,...i", e1, e1)
    d01 = np.einsum("...i,...i", e1, e2)
    d11 = np.einsum("...i,...i", e2, e2)
    d20 = np.einsum("...i,...i", d, e1)
    d21 = np.einsum("...i,...i", d, e2)
    denominator = d00 * d11 - d01 * d01
    safe = np.where(denominator != 0.0, denominator, 1.0)
    s = np.where(denominator != 0.0, (d11 * d20 - d01 * d21) / safe, 1.0 / 3.0)
    t = np.where(denominator != 0.0, (d00 * d21 - d01 * d20) / safe, 1.0 / 3.0)
    return np.stack([1.0 - s - t, s, t], axis=-1)


def reference_image(scene: Scene, gbuffer: Any, triangles: np.ndarray | None = None,
                    base_dir: str | Path | None = None) -> tuple[np.ndarray, np.ndarray, int]:
    """The float64 reference on a G-buffer's pixels: (H, W, 4) image (background elsewhere),
    the mask of pixels it judges, and how many toon pixels it left out as ambiguous.

    ``triangles`` (H, W) is each pixel's triangle index (needed per vertex; GLGBuffer.triangle)."""
    from ..scene.meshes import resolve_mesh
    from ..shading.layout import object_matrices
    from ..shading.transforms import view_lights

    lighting = scene.lighting
    lights = view_lights(scene)
    height, width = gbuffer.covered.shape
    image = np.empty((height, width, 4), dtype=np.float64)
    image[...] = np.asarray(scene.background, dtype=np.float64)
    mask = np.array(gbuffer.covered, dtype=bool)
    ambiguous = np.zeros_like(mask)
    per_vertex = lighting.frequency == "per_vertex"
    if per_vertex and triangles is None:
        raise ValueError("a per-vertex reference needs each pixel's triangle (the OpenGL G-buffer's)")
    thresholds = np.asarray(lighting.toon_thresholds, dtype=np.float64)
    base = str(base_dir) if base_dir is not None else None
    for index, obj in enumerate(scene.objects):
        pixels = mask & (gbuffer.object_index == index)
        if not pixels.any():
            continue
        p_view = np.asarray(gbuffer.position, dtype=np.float64)[pixels]
        facing = np.asarray(gbuffer.facing)[pixels]
        two_sided = lighting.two_sided
        lit_side = facing | (not two_sided)  # where the front material and +N apply
        if not per_vertex:
            n_view = np.asarray(gbuffer.normal, dtype=np.float64)[pixels]
            colour = reference.shade(p_view, n_view, lights, obj.material, lighting, obj.back_material, facing=facing)
            near = np.zeros(len(colour), dtype=bool)
            if lighting.model == "toon":
                n_lit = np.where(lit_side[:, None], n_view, -n_view)
                intensity = reference.toon_intensity(p_view, n_lit, lights[0])
                near = (np.abs(intensity[:, None] - thresholds[None, :]) < TOON_AMBIGUITY).any(axis=1)
        else:
            mesh = resolve_mesh(obj, base)
            view_from_local, normal_matrix, _ = object_matrices(scene, obj)
            p_vertices = mesh.positions @ view_from_local[:3, :3].T + view_from_local[:3, 3]
            normals = mesh.normals if mesh.normals is not None else np.zeros_like(mesh.positions)
            n_vertices = normals @ normal_matrix.T
            tri = np.asarray(triangles)[pixels]
            valid = (tri >= 0) & (tri < mesh.triangle_count)
            corners = mesh.indices[np.where(valid, tri, 0)].astype(np.int64)  # (K, 3)
            weights = _barycentric(p_view, *(p_vertices[corners[:, k]] for k in range(3)))

            def interpolate(values: np.ndarray) -> np.ndarray:
                return np.einsum("kc,kc...->k...", weights, values[corners])

            if lighting.model == "toon":
                front = interpolate(reference.toon_intensity(p_vertices, n_vertices, lights[0]))
                back = interpolate(reference.toon_intensity(p_vertices, -n_vertices, lights[0])) if two_sided else front
                intensity = np.where(lit_side, front, back)
                alpha = np.where(lit_side, obj.material.alpha, obj.back.alpha)
                colour = reference.toon_colour(intensity, lighting, alpha)
                near = (np.abs(intensity[:, None] - thresholds[None, :]) < TOON_AMBIGUITY).any(axis=1)
            else:
                front, back = reference.shade_vertices(p_vertices, n_vertices, lights, obj.material, lighting,
                                                       obj.back_material)
                colour = np.where(lit_side[:, None], interpolate(front), interpolate(back))
                near = np.zeros(len(colour), dtype=bool)
            near |= ~valid
        rows, columns = np.nonzero(pixels)
        ambiguous[rows[near], columns[near]] = True
        image[pixels] = colour
    judged = mask & ~ambiguous
    return image, judged, int(ambiguous.sum())


# --- the cross-check ----------------------------------------------------------------------------

def _render_run(name: str, scene: Scene, size: tuple[int, int], renderer: Any | None, base_dir) -> tuple[BackendRun, Any]:
    start = time.perf_counter()
    try:
        renderer = renderer if renderer is not None else get_renderer(name)
    except LightingError as error:  # BackendUnavailable: what to install; or no wgpu adapter of that kind
        return BackendRun(name, available=False, error=str(error)), None
    run = BackendRun(name, available=True, description=str(getattr(renderer, "description", "")))
    gbuffer = None
    try:
        run.image = renderer.render(scene, size, base_dir=base_dir)
    except LightingError as error:
        run.error = f"render failed: {error}"
        forget_renderer(name)
        return run, None
    if name in _NO_GBUFFER:
        run.gbuffer_note = _NO_GBUFFER[name]
    else:
        try:
            gbuffer = renderer.render_gbuffer(scene, size, base_dir=base_dir)
        except LightingError as error:
            lines = [line.strip() for line in str(error).splitlines() if line.strip()]
            reason = lines[-1].rstrip(")").split("); make a new one")[0] if lines else type(error).__name__
            _NO_GBUFFER[name] = f"no G-buffer of its own: {reason}"
            run.gbuffer_note = _NO_GBUFFER[name]
            forget_renderer(name)  # a failed wgpu Renderer is closed; the next call makes a new one
    run.seconds = time.perf_counter() - start
    return run, gbuffer


def crosscheck(scene: Scene, backends: Sequence[str] = DEFAULT_BACKENDS, size: Sequence[int] = (256, 256), *,
               tolerance: Tolerance = Tolerance(), reference_tolerance: Tolerance = Tolerance.reference(),
               renderers: Mapping[str, Any] | None = None, base_dir: str | Path | None = None,
               with_reference: bool = True) -> CrossCheckReport:
    """Render ``scene`` with each backend, compare every pair on the pixels both cover (masks
    from their G-buffers where they have them, else from the background colour) and each
    backend with the reference on its G-buffer pixels. ``renderers`` maps backend names to
    renderers to use instead of the shared ones (tests plant a broken one this way)."""
    for name in backends:
        if name not in BACKENDS and not (renderers and name in renderers):
            raise ValueError(f"unknown backend {name!r}; choose from {', '.join(BACKENDS)}")
    width, height = (int(v) for v in size)
    size = (width, height)
    renderers = dict(renderers or {})
    runs: dict[str, BackendRun] = {}
    gbuffers: dict[str, Any] = {}
    for name in backends:
        run, gbuffer = _render_run(name, scene, size, renderers.get(name), base_dir)
        runs[name] = run
        if gbuffer is not None:
            gbuffers[name] = gbuffer
    for name, run in runs.items():
        if run.image is None:
            continue
        if name in gbuffers:
            run.covered, run.gbuffer_source = gbuffers[name].covered, name
        else:
            source = next((s for s in GBUFFER_FALLBACK if s in gbuffers), None)
            if source is None:
                source = next(iter(gbuffers), None)
            if source is not None:
                run.covered, run.gbuffer_source = gbuffers[source].covered, source
    report = CrossCheckReport(scene.name or "scene", size, scene.lighting.frequency, scene.lighting.model, runs,
                              tolerance=tolerance, reference_tolerance=reference_tolerance)
    images = [(name, run) for name, run in runs.items() if run.image is not None]
    if with_reference:
        triangles_from = next((n for n, g in gbuffers.items() if hasattr(g, "triangle")), None)
        for name, run in images:
            if run.gbuffer_source is None:
                continue
            gbuffer = gbuffers[run.gbuffer_source]
            triangles = None
            if scene.lighting.frequency == "per_vertex":
                if triangles_from is None:
                    run.gbuffer_note = "per-vertex reference skipped: it needs the moderngl G-buffer's triangle index"
                    continue
                triangles = gbuffers[triangles_from].triangle
            ref, judged, run.ambiguous = reference_image(scene, gbuffer, triangles, base_dir)
            run.reference, run.reference_mask = ref, judged
            run.vs_reference = metrics.compare(ref, run.image, mask_a=judged, mask_b=judged & run.covered,
                                               tolerance=reference_tolerance)
    # Toon pixels on a band threshold may fall either way in float32 in either backend: leave
    # the ones the reference flagged out of the pair comparisons too (report.excluded counts them).
    ambiguous = np.zeros((height, width), dtype=bool)
    for _, run in images:
        if run.reference_mask is not None:
            ambiguous |= run.covered & ~run.reference_mask
    report.excluded = int(ambiguous.sum())
    for i, (a, run_a) in enumerate(images):
        for b, run_b in images[i + 1:]:
            if run_a.covered is not None and run_b.covered is not None:
                kwargs = {"mask_a": run_a.covered & ~ambiguous, "mask_b": run_b.covered & ~ambiguous}
            else:
                kwargs = {"background": scene.background}
            report.pairs[(a, b)] = metrics.compare(run_a.image, run_b.image, tolerance=tolerance, **kwargs)
    return report


# --- writing a report ---------------------------------------------------------------------------

def write_report(report: CrossCheckReport, folder: str | Path, *, json_path: str | Path | None = None) -> dict[str, Path]:
    """Each backend's image, the reference, magnified difference heat maps of every pair and of
    each backend against the reference, and report.json, all written atomically into ``folder``."""
    folder = Path(folder)
    written: dict[str, Path] = {}
    stem = report.scene
    for name, run in report.runs.items():
        if run.image is None:
            continue
        written[name] = metrics.write_png(folder / f"{stem}-{name}.png", run.image)
        if run.reference is not None:
            written[f"{name}-reference"] = metrics.write_png(folder / f"{stem}-reference-on-{name}.png", run.reference)
            heat = metrics.diff_heatmap(run.reference, run.image, mask_a=run.reference_mask,
                                        mask_b=run.reference_mask & run.covered)
            heat[~run.reference_mask] = (0, 0, 0, 255)
            written[f"{name}-vs-reference"] = metrics.write_png(folder / f"{stem}-diff-{name}-vs-reference.png", heat)
    for (a, b) in report.pairs:
        run_a, run_b = report.runs[a], report.runs[b]
        heat = metrics.diff_heatmap(run_a.image, run_b.image, mask_a=run_a.covered, mask_b=run_b.covered)
        written[f"{a}-vs-{b}"] = metrics.write_png(folder / f"{stem}-diff-{a}-vs-{b}.png", heat)
    text = json.dumps(report.to_dict(), indent=2) + "\n"
    written["json"] = metrics.write_text(json_path if json_path is not None else folder / f"{stem}-report.json", text)
    return written
