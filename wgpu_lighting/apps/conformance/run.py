"""The cases of a conformance run and how one is judged, in this process, in worker processes
or on a Dask cluster.

A case is one scene on one backend at one sample count (1 and 4 where the backend's capabilities
have them). It is judged by the float64 reference alone (``crosscheck`` with that backend, plus,
for a backend without an rgba32float G-buffer of its own, a *helper* that lends one: a backend on
the same sub-pixel grid where there is one). Only the case's own backend is judged: its image
against the reference, and its surfaces against the helper's G-buffer; the helper is judged in
cases of its own.

:func:`judge_case` runs wherever the case is sent and returns plain data (the record and the PNG
bytes of its images), so that the parent writes every file: a Dask worker on another machine
needs no shared disk, and reports its own adapter and driver, which name the case's column.
"""

from __future__ import annotations

import io
import os
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ...backends import Availability, get_renderer
from ...backends.contract import lighting_refusal
from ...errors import LightingError, RenderError, SceneError
from ...scene.files import load_scene
from ...scene.library import get_scene, scene_names
from ...scene.model import Scene
from ...verify import metrics
from ...verify.crosscheck import crosscheck
from .expectations import Expectation, Expectations

SAMPLE_COUNTS = (1, 4)
DEFAULT_SIZE = (192, 192)
"""At 4 samples the judge leaves out every pixel within one pixel of a triangle edge (its
msaa-edges rule): measured on wgpu, 24 of the 53 built-in scenes have no pixel left to judge at
64x64 and 21 at 128x128, 2 at 192x192 (hard_sliver_triangles and hard_singular_matrix, which
have no interior by design)."""


@dataclass(frozen=True)
class SceneSource:
    """A scene of the run: its name in the matrix and, for a scene file, the file."""

    key: str
    path: str | None = None

    def load(self) -> tuple[Scene, str | None]:
        """The scene and the folder its relative mesh paths start from."""
        if self.path is None:
            return get_scene(self.key), None
        return load_scene(self.path), os.path.dirname(os.path.abspath(self.path))


@dataclass(frozen=True)
class Case:
    scene: SceneSource
    backend: str
    samples: int
    helper: str | None = None  # whose G-buffer judges a backend without one of its own

    @property
    def id(self) -> str:
        return case_id(self.scene.key, self.backend, self.samples)


def case_id(scene: str, backend: str, samples: int) -> str:
    return f"{scene}/{backend}/msaa{samples}"


@dataclass(frozen=True)
class Settings:
    """What every case of a run shares (sent to each worker with the case)."""

    size: tuple[int, int] = DEFAULT_SIZE
    expectations: Expectations = field(default_factory=Expectations)


@dataclass
class CaseResult:
    """A judged case: its record (results.py's schema) and its images as PNG bytes by role."""

    record: dict[str, Any]
    images: dict[str, bytes] = field(default_factory=dict)


# --- which cases ---------------------------------------------------------------------------------


def find_scenes(names: Sequence[str] | None = None, directory: str | None = None) -> list[SceneSource]:
    """Every built-in scene, the named ones (each checked now), or every ``*.toml`` of a folder."""
    if directory is not None:
        if not os.path.isdir(directory):
            raise SceneError("--scene-dir", f"{directory!r} is not a folder")
        files = sorted(Path(directory).glob("*.toml"))
        if not files:
            raise SceneError("--scene-dir", f"{directory!r} holds no .toml scene file")
        sources = [SceneSource(path.stem, str(path)) for path in files]
        for source in sources:
            source.load()  # a broken file is bad input before anything is drawn
        return sources
    if names is None:
        return [SceneSource(name) for name in scene_names()]
    for name in names:
        get_scene(name)  # an unknown name raises, with the close matches
    return [SceneSource(name) for name in dict.fromkeys(names)]


def plan_cases(scenes: Sequence[SceneSource], started: Mapping[str, Availability]) -> list[Case]:
    """Every scene on every started backend at each of SAMPLE_COUNTS it draws, in a stable order."""
    cases = []
    for name, found in started.items():
        helper = helper_for(name, started)
        counts = [n for n in SAMPLE_COUNTS if n in found.capabilities.sample_counts]
        cases += [Case(scene, name, n, helper) for scene in scenes for n in counts]
    return sorted(cases, key=lambda case: case.id)


def helper_for(name: str, started: Mapping[str, Availability]) -> str | None:
    """None for a backend with a G-buffer that judges it; else the started backend that lends one
    (on the same sub-pixel grid where one is), as the cross-check would pick it."""
    capabilities = started[name].capabilities
    if capabilities.judged_gbuffer:
        return None
    lenders = [n for n, found in started.items() if n != name and found.capabilities.judged_gbuffer]
    same_grid = [n for n in lenders if started[n].capabilities.subpixel_bits == capabilities.subpixel_bits]
    return next(iter(same_grid or lenders), None)


def parse_shard(text: str) -> tuple[int, int]:
    """``--shard I/N``: the I-th (from 1) of N shards."""
    index, _, count = text.partition("/")
    try:
        i, n = int(index), int(count)
    except ValueError:
        raise SceneError("--shard", f"{text!r} is not I/N, say 1/2") from None
    if not 1 <= i <= n:
        raise SceneError("--shard", f"{text!r}: I must be 1 to N")
    return i, n


def shard_cases(cases: Sequence[Case], index: int, count: int, seconds: Mapping[str, float] | None) -> list[Case]:
    """The cases of shard ``index`` (from 1) of ``count``. With the wall times of an earlier run,
    the longest case goes first to the least loaded shard (a case not timed counts as the median
    of those that were); without, the cases are dealt out in turn. Every machine computes the same
    split from the same inputs: ties go by case id and to the lowest shard."""
    ordered = sorted(cases, key=lambda case: case.id)
    if not seconds:
        return [case for i, case in enumerate(ordered) if i % count == index - 1]
    known = [seconds[case.id] for case in ordered if case.id in seconds]
    default = float(np.median(known)) if known else 1.0
    cost = {case.id: seconds.get(case.id, default) for case in ordered}
    loads = [0.0] * count
    chosen: list[Case] = []
    for case in sorted(ordered, key=lambda c: (-cost[c.id], c.id)):
        shard = min(range(count), key=lambda s: (loads[s], s))
        loads[shard] += cost[case.id]
        if shard == index - 1:
            chosen.append(case)
    return sorted(chosen, key=lambda case: case.id)


# --- judging one case ----------------------------------------------------------------------------


def judge_case(case: Case, settings: Settings) -> CaseResult:
    """Judge one case here (a worker process or a Dask worker runs exactly this), rerunning it as
    a flaky expectation says; a backend that will not start here is an error of the case."""
    start = time.perf_counter()
    try:
        renderer = get_renderer(case.backend)
        info = renderer.info()
    except LightingError as error:
        return _result(case, {"outcome": "error", "reason": f"it did not start here: {error}"}, None, None, start)
    scene, base_dir = case.scene.load()
    expected = settings.expectations.find(case.backend, info.adapter, info.driver, case.scene.key, case.samples)
    if expected is not None and expected.status == "skip":
        return _result(case, {"outcome": "skip", "reason": expected.reason}, expected, info, start)
    tries = 1 + (expected.reruns if expected is not None and expected.status == "flaky" else 0)
    attempt = 0
    while attempt < tries:
        attempt += 1
        found, images = _attempt(case, scene, base_dir, settings.size, renderer)
        if found["outcome"] not in ("fail", "error"):
            break
    result = _result(case, {**found, "attempts": attempt}, expected, info, start)
    result.images = images
    return result


def _result(case: Case, found: dict[str, Any], expected: Expectation | None, info: Any, start: float) -> CaseResult:
    verdict, unexpected = verdict_of(found["outcome"], found.get("attempts", 1), expected)
    record = {
        "id": case.id,
        "scene": case.scene.key,
        "backend": case.backend,
        "samples": case.samples,
        "info": None if info is None else info.to_dict(),
        "outcome": found["outcome"],
        "verdict": verdict,
        "unexpected": unexpected,
        "expectation": None if expected is None else expected.to_dict(),
        "attempts": found.get("attempts", 0),
        "reason": found.get("reason", ""),
        "failures": found.get("failures", []),
        "gbuffer_source": found.get("gbuffer_source"),
        "metrics": found.get("metrics"),
        "judged": found.get("judged"),
        "excused": found.get("excused", {}),
        "no_reference": found.get("no_reference"),
        "worst": found.get("worst", []),
        "attribution": found.get("attribution"),
        "wall_s": round(time.perf_counter() - start, 4),
    }
    return CaseResult(record)


def verdict_of(outcome: str, attempts: int, expected: Expectation | None) -> tuple[str, bool]:
    """The verdict of a case's outcome under its expectation, and whether it is unexpected."""
    if outcome in ("skip", "refused"):
        return outcome, False
    status = None if expected is None else expected.status
    if status == "fail":
        return ("stale", True) if outcome == "pass" else ("xfail", False)
    if outcome == "pass":
        return ("flaky", False) if status == "flaky" and attempts > 1 else ("pass", False)
    return outcome, True  # fail or error, not expected


def _attempt(case: Case, scene: Scene, base_dir: str | None, size, renderer: Any) -> tuple[dict[str, Any], dict]:
    """One judging of the case: its outcome and findings, and its images as PNG bytes."""
    refused = renderer.refusal(scene, base_dir) or lighting_refusal(renderer.capabilities, scene)
    if refused is not None:
        return {"outcome": "refused", "reason": str(refused)}, {}
    names = [case.backend] + ([case.helper] if case.helper else [])
    renderers = {name: get_renderer(name) for name in names}
    report = crosscheck(scene, names, size, msaa=case.samples, renderers=renderers, base_dir=base_dir)
    return findings(report, case.backend), images_of(report, case.backend)


def findings(report: Any, name: str) -> dict[str, Any]:
    """One backend's part of a cross-check report as a case's findings: its verdict against the
    reference (and against the lender's surfaces), the metrics, what each rule excused, the term
    the attribution names. Read from ``report.to_dict()``, whose keys the judge owns."""
    data = report.to_dict()
    run = report.runs[name]
    mine = data["backends"][name]
    account = mine.get("vs_reference_account") or data.get("accounts", {}).get(f"{name} vs reference") or {}
    own = (f"{name} vs reference", f"{name} vs {run.gbuffer_source}'s G-buffer", f"{name}: ")
    found: dict[str, Any] = {
        "failures": [line for line in data["failures"] if line.startswith(own)],
        "gbuffer_source": mine.get("gbuffer_source"),
        "metrics": mine.get("vs_reference"),
        "judged": account.get("judged"),
        "excused": dict(account.get("excused", {})),
        "no_reference": account.get("no_reference"),
        "worst": list(account.get("worst", []))[:5],
        "attribution": data.get("attributions", {}).get(name),
    }
    if run.error:
        return {**found, "outcome": "error", "reason": run.error}
    if run.vs_reference is None:
        return {
            **found,
            "outcome": "error",
            "reason": f"not judged: {run.gbuffer_note or 'no G-buffer to judge it on'}",
        }
    passed = run.vs_reference.passed and (run.visibility is None or run.visibility.passed)
    return {**found, "outcome": "pass" if passed else "fail", "reason": "" if passed else "; ".join(found["failures"])}


def images_of(report: Any, name: str) -> dict[str, bytes]:
    """A backend's image, the reference on its G-buffer and their difference heat map, as PNG."""
    run = report.runs[name]
    if run.image is None:
        return {}
    out = {"image": png_bytes(run.image)}
    if run.reference is not None and run.reference_mask is not None and run.covered is not None:
        heat = metrics.diff_heatmap(
            run.reference, run.image, mask_a=run.reference_mask, mask_b=run.reference_mask & run.covered
        )
        heat[~run.reference_mask] = (0, 0, 0, 255)
        out["reference"] = png_bytes(run.reference)
        out["difference"] = png_bytes(heat)
    return out


def png_bytes(image: np.ndarray) -> bytes:
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(metrics.as_uint8(np.asarray(image))).save(buffer, format="PNG")
    return buffer.getvalue()


# --- where the cases run -------------------------------------------------------------------------


def run_serial(cases: Sequence[Case], settings: Settings, progress: Callable[[CaseResult], None]) -> list[CaseResult]:
    results = []
    for case in cases:
        results.append(judge_case(case, settings))
        progress(results[-1])
    return results


def rasterizer_threads(workers: int) -> int:
    """Threads per worker for lavapipe and llvmpipe (LP_NUM_THREADS), so that workers times
    rasterizer threads do not exceed the cores."""
    return max(1, (os.cpu_count() or 1) // workers)


def _start_worker(threads: int) -> None:
    # read by Mesa when the worker first loads lavapipe or llvmpipe, which is after this
    os.environ["LP_NUM_THREADS"] = str(threads)


def run_processes(
    cases: Sequence[Case], settings: Settings, workers: int, progress: Callable[[CaseResult], None]
) -> list[CaseResult]:
    """The cases over ``workers`` fresh processes (spawned: no driver state inherited), each
    starting its own backends once."""
    import multiprocessing

    context = multiprocessing.get_context("spawn")
    threads = rasterizer_threads(workers)
    with ProcessPoolExecutor(workers, mp_context=context, initializer=_start_worker, initargs=(threads,)) as pool:
        futures = [pool.submit(judge_case, case, settings) for case in cases]
        try:
            return _collect(futures, progress)
        except BrokenProcessPool as error:  # a driver that crashed its process: nothing more runs
            raise RenderError(f"a worker process died ({error}); run serially to see which case") from None


def run_dask(
    cases: Sequence[Case], settings: Settings, address: str, progress: Callable[[CaseResult], None]
) -> list[CaseResult]:
    """The cases on a Dask distributed scheduler at ``address`` (the ``dask`` extra); each worker
    starts its own backends and reports its own adapter. Start workers with ``--nthreads 1``:
    one case at a time per process, as a backend's device is not shared between threads."""
    try:
        from distributed import Client
    except ImportError as error:
        raise ImportError("--dask needs the dask extra: pip install 'wgpu-lighting[dask]'", name=error.name) from None
    with Client(address, timeout="30s") as client:
        futures = client.map(judge_case, list(cases), settings=settings, pure=False)
        results = []
        for future in futures:  # in case order; progress as each arrives would reorder nothing we keep
            results.append(future.result())
            progress(results[-1])
        return results


def _collect(futures: Iterable[Any], progress: Callable[[CaseResult], None]) -> list[CaseResult]:
    results = []
    for future in futures:
        results.append(future.result())
        progress(results[-1])
    return results
