"""The pytest plugin (a ``pytest11`` entry point: installed with the package, active in every
pytest run, and costing nothing until a test asks for it).

- ``lighting_backend``: a fixture parametrised over the registered backends (or those of
  ``--lighting-backends a,b``), each the process's started instance; a backend that cannot start
  here skips its tests, saying what to install.
- ``assert_lit_like(image_or_frame, scene, ...)``: judge any RGBA image (or a Frame) against the
  float64 reference with our tolerances and rules, on the given G-buffer or on one the wgpu
  backend rasterizes from the scene; a failure raises AssertionError with the verdict, the pixels
  each rule excused and the lighting term the attribution names, and writes the image, the
  reference and their difference into ``--lighting-out DIR`` (default ``lighting-results``).
  Importable (``from wgpu_lighting.apps.conformance.pytest_plugin import assert_lit_like``) and a
  fixture of the same name.
- ``--lighting-summary html,json``: every judged image of the run as one conformance matrix
  (results.json, index.html) in ``--lighting-out``/summary. Under pytest-xdist each worker sends
  its cases to the controller, which writes the one summary.

Only pytest and the standard library are imported here: the judge is imported by the first
assertion, so that a test run that never judges an image pays nothing for the plugin.
"""

from __future__ import annotations

import base64
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

DEFAULT_OUT = "lighting-results"
SUMMARY_FOLDER, FAILURES_FOLDER = "summary", "failures"
SUMMARY_KINDS = frozenset({"html", "json"})
WORKER_KEY = "wgpu_lighting_cases"


@dataclass
class _State:
    """The run's plugin state: the options, the current test, and the cases judged so far (the
    workers' too, on the xdist controller)."""

    out: Path = Path(DEFAULT_OUT)
    summary: frozenset[str] = frozenset()
    test: str = ""
    backend: Any = None  # the lighting_backend of the current test, if it asked for one
    backends: list[str] | None = None  # --lighting-backends (None: every registered one)
    cases: list[dict[str, Any]] = field(default_factory=list)


_state = _State()


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("wgpu-lighting", "judging rendered images by the wgpu-lighting float64 reference")
    group.addoption(
        "--lighting-backends", metavar="A,B", help="the registered backends lighting_backend runs over (default: all)"
    )
    group.addoption(
        "--lighting-out",
        metavar="DIR",
        default=DEFAULT_OUT,
        help=f"where a failing assert_lit_like writes its images, and the summary goes (default {DEFAULT_OUT})",
    )
    group.addoption("--lighting-summary", metavar="html,json", default="", help="write the run's matrix: html, json")


def pytest_configure(config: pytest.Config) -> None:
    kinds = frozenset(k.strip() for k in (config.getoption("lighting_summary") or "").split(",") if k.strip())
    if kinds - SUMMARY_KINDS:
        raise pytest.UsageError(f"--lighting-summary: {', '.join(sorted(kinds - SUMMARY_KINDS))} is not html or json")
    _state.out = Path(config.getoption("lighting_out") or DEFAULT_OUT)
    _state.summary = kinds
    _state.cases = []
    _state.backends = _chosen_backends(config.getoption("lighting_backends"))


def _chosen_backends(text: str | None) -> list[str] | None:
    """The names --lighting-backends gives, checked against the registry (None: all, read when
    a test first asks for lighting_backend)."""
    if not text:
        return None
    from ...backends import backend_names

    known = backend_names()
    names = [name.strip() for name in text.split(",") if name.strip()]
    unknown = [name for name in names if name not in known]
    if unknown or not names:
        raise pytest.UsageError(f"--lighting-backends: {', '.join(unknown) or text!r} is not one of {', '.join(known)}")
    return names


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    if "lighting_backend" in metafunc.fixturenames:
        from ...backends import backend_names

        names = _state.backends if _state.backends is not None else list(backend_names())
        metafunc.parametrize("lighting_backend", names, indirect=True, ids=names)


@pytest.fixture
def lighting_backend(request: pytest.FixtureRequest) -> Any:
    """A started backend of the registry (the process's shared instance), one per parameter."""
    from ...backends import availability, get_renderer

    found = availability(request.param)
    if not found.available:
        pytest.skip(
            f"{request.param} cannot start here: {found.why}" + (f" ({found.install})" if found.install else "")
        )
    _state.backend = get_renderer(request.param)
    return _state.backend


@pytest.fixture(name="assert_lit_like")
def assert_lit_like_fixture() -> Any:
    """:func:`assert_lit_like`, for a test that takes it as an argument."""
    return assert_lit_like


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item: pytest.Item) -> Any:
    _state.test = item.nodeid
    try:
        return (yield)
    finally:
        _state.test, _state.backend = "", None


def assert_lit_like(
    image_or_frame: Any,
    scene: Any,
    *,
    gbuffer: Any = None,
    samples: int | None = None,
    backend: str | None = None,
    base_dir: str | os.PathLike | None = None,
    tolerance: Any = None,
) -> None:
    """Judge an image (H x W x 4, uint8 or float in [0, 1]) or a Frame of ``scene`` (a Scene, a
    built-in scene's name or a scene file) against the float64 reference; an AssertionError
    saying why on failure. ``gbuffer`` is the renderer's own (a GBuffer; a Frame's is used when it
    has one), else the wgpu backend rasterizes one; ``samples`` the image's sample count (a Frame
    says it); ``backend`` names the image in messages and the summary (default: the test's
    lighting_backend, else "image"); ``tolerance`` a verify.metrics.Tolerance for the reference."""
    __tracebackhide__ = True
    from .image_judge import judge_image

    image, gbuffer, samples = _unpack(image_or_frame, gbuffer, samples)
    the_scene, scene_dir = _scene_of(scene)
    used = _state.backend
    name = backend or (used.name if used is not None else "image")
    info = used.info() if used is not None and used.name == name else None
    verdict = judge_image(
        image,
        the_scene,
        name=name,
        samples=samples,
        gbuffer=gbuffer,
        base_dir=os.fspath(base_dir) if base_dir is not None else scene_dir,
        tolerance=tolerance,
        info=info,
    )
    record = _record(verdict, info)
    _state.cases.append(record)
    if not verdict.passed:
        written = _write_failure(record, verdict.images)
        where = f"\n  images: {', '.join(map(str, written))}" if written else ""
        raise AssertionError(verdict.message() + where)


def _unpack(image_or_frame: Any, gbuffer: Any, samples: int | None) -> tuple[Any, Any, int]:
    plan = getattr(image_or_frame, "plan", None)
    if plan is None:
        return image_or_frame, gbuffer, samples or 1
    if image_or_frame.image is None:
        raise ValueError("assert_lit_like: the frame has no colour image (its plan asked for none)")
    own = image_or_frame.gbuffer if gbuffer is None else gbuffer
    return image_or_frame.image, own, samples or plan.samples


def _scene_of(scene: Any) -> tuple[Any, str | None]:
    from ...scene.files import load_scene
    from ...scene.library import get_scene

    if not isinstance(scene, str | os.PathLike):
        return scene, None
    text = os.fspath(scene)
    if text.endswith(".toml") or os.path.exists(text):
        return load_scene(text), os.path.dirname(os.path.abspath(text))
    return get_scene(text), None


def _record(verdict: Any, info: Any) -> dict[str, Any]:
    from .run import case_id, verdict_of

    report, found = verdict.report, verdict.found
    outcome = found["outcome"]
    label, unexpected = verdict_of(outcome, 1, None)
    case = {
        "id": case_id(report.scene, verdict.label, report.msaa),
        "test": _state.test,
        "scene": report.scene,
        "backend": verdict.label,
        "samples": report.msaa,
        "info": (info.to_dict() if info is not None else {"adapter": "an image", "driver": "", "versions": {}}),
        "outcome": outcome,
        "verdict": label,
        "unexpected": unexpected,
        "expectation": None,
        "attempts": 1,
        "wall_s": round(sum(run.seconds for run in report.runs.values()), 4),
        **{key: found.get(key) for key in ("reason", "failures", "gbuffer_source", "metrics", "judged")},
        **{key: found.get(key) for key in ("excused", "no_reference", "worst", "attribution")},
        "png": {role: base64.b64encode(data).decode("ascii") for role, data in verdict.images.items()},
    }
    case["reason"] = case["reason"] or ""
    return case


def _write_failure(record: dict[str, Any], images: dict[str, bytes]) -> list[Path]:
    from ... import atomic
    from ...verify.crosscheck import file_stem

    folder = _state.out / FAILURES_FOLDER
    folder.mkdir(parents=True, exist_ok=True)
    stem = file_stem(f"{record['test'] or record['id']}-{record['backend']}-msaa{record['samples']}")
    return [atomic.write_bytes(folder / f"{stem}-{role}.png", data) for role, data in images.items()]


# --- the summary, once per run (the xdist controller's, merging its workers') ---------------------


def pytest_sessionfinish(session: pytest.Session) -> None:
    config = session.config
    if hasattr(config, "workerinput"):  # an xdist worker: the controller writes the summary
        config.workeroutput[WORKER_KEY] = json.dumps(_state.cases)  # type: ignore[attr-defined]
        return
    if _state.summary and _state.cases:
        _write_summary(_state.cases, _state.out / SUMMARY_FOLDER, _state.summary)


@pytest.hookimpl(optionalhook=True)
def pytest_testnodedown(node: Any, error: Any) -> None:
    """xdist's: a worker finished; keep the cases it judged."""
    sent = getattr(node, "workeroutput", {}).get(WORKER_KEY)
    if sent:
        _state.cases.extend(json.loads(sent))


def _write_summary(cases: list[dict[str, Any]], folder: Path, kinds: frozenset[str]) -> None:
    from . import results
    from .run import CaseResult

    judged = []
    for case in sorted(cases, key=lambda c: (c["id"], c["test"])):
        record = {key: value for key, value in case.items() if key not in ("png", "test")}
        record["reason"] = f"{case['test']}: {record['reason']}" if record["reason"] else case["test"]
        images = {role: base64.b64decode(data) for role, data in case["png"].items()}
        judged.append(CaseResult(record, images))
    judged = _distinct(judged)
    scenes = list(dict.fromkeys(result.record["scene"] for result in judged))
    size = next(iter(case["metrics"]["shape"][::-1] for case in cases if case.get("metrics")), [0, 0])
    document = results.build_results(judged, {}, {}, {"size": size or [1, 1], "scenes": scenes, "workers": 1})
    results.write_run(folder, document, judged)
    for kind, name in (("json", results.RESULTS_FILE), ("html", results.PAGE_FILE)):
        if kind not in kinds:  # written whole with the other, then taken away: only what was asked stays
            (folder / name).unlink()


def _distinct(judged: list[Any]) -> list[Any]:
    """One case per (scene, backend, samples) in the matrix: a second test judging the same one
    gets its test's name in the scene's place, so that nothing is dropped."""
    seen: set[str] = set()
    for result in judged:
        record = result.record
        if record["id"] in seen:
            record["scene"] = f"{record['scene']} ({record['reason'].split(':')[0]})"
            record["id"] = f"{record['scene']}/{record['backend']}/msaa{record['samples']}"
        seen.add(record["id"])
    return judged
