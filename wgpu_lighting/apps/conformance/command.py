"""``wgpu-lighting conformance`` and ``wgpu-lighting conformance merge``: the parsers and runs
(apps/cli.py adds them with :func:`add_command`). Bad input (an unknown scene or backend, a
broken expectations or results file, a named backend that cannot start, a folder that cannot be
written) raises an error naming it before any case runs: the CLI prints it and exits 2. A run
exits 1 when a case is unexpected (a failure or error not expected, a stale expectation).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Any

from ... import atomic
from ...backends import availability, backend_names
from ...errors import BackendUnavailable, SceneError
from . import results as results_module
from . import run as runner
from .expectations import Expectations, load_expectations

FAILS_WHEN = "a case is unexpected: a failure or error no expectation names, or an expected failure that passed (stale)"


def add_command(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "conformance",
        help="every scene on every backend at 1 and 4 samples, judged by the reference: results.json + an HTML matrix",
        description="Judge every built-in scene (or --scenes, or a folder of scene files) on every registered backend "
        "that starts here (or --backends), at 1 and 4 samples where the backend has them, against the float64 "
        "reference; write DIR/results.json (docs/conformance.md: the schema), DIR/index.html (scenes x backends, "
        "opens from disk) and each case's images. `conformance merge` joins shards and other machines' runs.",
    )
    parser.add_argument("--out", metavar="DIR", help="the folder to write (replaced whole)")
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--scenes", metavar="A,B", help="these built-in scenes only (default: every one)")
    which.add_argument("--scene-dir", metavar="DIR", help="every *.toml scene file of this folder instead")
    parser.add_argument("--backends", metavar="A,B", help="these registered backends (default: every one that starts)")
    default_size = "x".join(map(str, runner.DEFAULT_SIZE))
    parser.add_argument("--size", metavar="WxH", default=default_size, help=f"image size (default {default_size})")
    parser.add_argument("--expectations", metavar="FILE", help="the expectations TOML (docs/conformance.md)")
    parser.add_argument("--shard", metavar="I/N", help="run only the I-th of N shards of the cases (I from 1)")
    parser.add_argument("--timings", metavar="FILE", help="an earlier results.json: split the shards by its wall times")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=1, metavar="N", help="run the cases in N processes (default 1)")
    where.add_argument("--dask", metavar="ADDRESS", help="send the cases to this Dask scheduler (the dask extra)")
    parser.set_defaults(run=run_command, fails_when=FAILS_WHEN)
    commands = parser.add_subparsers(dest="conformance_command", metavar="merge", required=False)
    merge = commands.add_parser(
        "merge",
        help="join results files (shards, other machines) into one results.json and HTML matrix",
        description="Join results files into one: a column per (backend, adapter, driver), every case of every "
        "file, images copied; one case twice in one column is bad input.",
    )
    merge.add_argument("files", nargs="+", metavar="RESULTS", help="results.json files of earlier runs")
    merge.add_argument("--out", metavar="DIR", dest="merge_out", required=True, help="the folder to write")
    merge.set_defaults(run=run_merge, fails_when=FAILS_WHEN)


def parse_size(text: str) -> tuple[int, int]:
    width, sep, height = text.lower().partition("x")
    if not sep or not width.strip().isdigit() or not height.strip().isdigit() or min(int(width), int(height)) < 1:
        raise SceneError("--size", f"{text!r} is not WIDTHxHEIGHT with both at least 1, say 64x64")
    return int(width), int(height)


def names_of(text: str, option: str) -> list[str]:
    names = [name.strip() for name in text.split(",") if name.strip()]
    if not names:
        raise SceneError(option, f"{text!r} names nothing")
    return names


def start_backends(asked: list[str] | None) -> tuple[dict[str, Any], dict[str, Any]]:
    """Start each backend asked (default: every registered one): those that started and those
    that did not. A backend named by --backends that cannot start is bad input (exit 2)."""
    known = backend_names()
    for name in asked or []:
        if name not in known:
            raise SceneError("--backends", f"{name!r} is not one of {', '.join(known)}")
    started, unavailable = {}, {}
    for name in asked or known:
        found = availability(name)
        if found.available:
            started[name] = found
        elif asked:
            raise BackendUnavailable(f"--backends: {name} cannot start here: {found.why}")
        else:
            unavailable[name] = found
    if not started:
        raise BackendUnavailable("no backend starts here (`wgpu-lighting backends` says why)")
    return started, unavailable


def run_command(args: argparse.Namespace) -> int:
    if args.out is None:
        raise SceneError("--out", "name the folder to write: conformance --out DIR")
    atomic.check_output_folder(args.out)
    atomic.refuse_foreign_folder(args.out, results_module.OWNED, "a conformance run", label="--out ")
    size = parse_size(args.size)
    if args.workers < 1:
        raise SceneError("--workers", f"{args.workers} must be at least 1")
    if args.timings and not args.shard:
        raise SceneError("--timings", "splits shards: give --shard I/N with it")
    shard = runner.parse_shard(args.shard) if args.shard else None
    seconds = results_module.recorded_seconds(results_module.load_results(args.timings)) if args.timings else None
    expectations = load_expectations(args.expectations) if args.expectations else Expectations()
    scenes = runner.find_scenes(names_of(args.scenes, "--scenes") if args.scenes else None, args.scene_dir)
    started, unavailable = start_backends(names_of(args.backends, "--backends") if args.backends else None)
    cases = runner.plan_cases(scenes, started)
    if shard is not None:
        cases = runner.shard_cases(cases, *shard, seconds)
    settings = runner.Settings(size, expectations)
    start = time.perf_counter()
    judged = _execute(cases, settings, args)
    document = results_module.build_results(
        judged,
        started,
        unavailable,
        {
            "size": size,
            "scenes": [s.key for s in scenes],
            "expectations": args.expectations,
            "shard": None if shard is None else {"index": shard[0], "count": shard[1], "by": _split_by(seconds)},
            "workers": args.workers,
            "lp_num_threads": runner.rasterizer_threads(args.workers) if args.workers > 1 else None,
            "wall_s": time.perf_counter() - start,
        },
    )
    written = results_module.write_run(args.out, document, judged)
    return _report(document, written)


def _split_by(seconds: Any) -> str:
    return "wall_time" if seconds else "count"


def _execute(cases: list[runner.Case], settings: runner.Settings, args: argparse.Namespace) -> list[runner.CaseResult]:
    total = len(cases)
    done = [0]

    def progress(result: runner.CaseResult) -> None:
        done[0] += 1
        record = result.record
        print(f"[{done[0]}/{total}] {record['id']}: {record['verdict']} ({record['wall_s']:.2f} s)", file=sys.stderr)

    if args.dask:
        return runner.run_dask(cases, settings, args.dask, progress)
    if args.workers > 1:
        return runner.run_processes(cases, settings, args.workers, progress)
    return runner.run_serial(cases, settings, progress)


def _report(document: dict[str, Any], written: Path) -> int:
    summary = document["summary"]
    counts = ", ".join(f"{verdict} {count}" for verdict, count in summary["verdicts"].items() if count)
    print(f"{summary['cases']} cases in {document['wall_s']:.1f} s: {counts}")
    for line in summary["unexpected"]:
        print(f"unexpected: {line}")
    print(f"wrote {written} and {written.with_name(results_module.PAGE_FILE)}")
    return 0 if summary["passed"] else 1


def run_merge(args: argparse.Namespace) -> int:
    atomic.check_output_folder(args.merge_out)
    atomic.refuse_foreign_folder(args.merge_out, results_module.OWNED, "a conformance run", label="--out ")
    documents = [(file, results_module.load_results(file)) for file in args.files]
    merged = results_module.merge(documents)
    sources = {}
    for file, document in documents:
        folder = os.path.dirname(os.path.abspath(file))
        sources.update({f"{case['column']}\n{case['id']}": folder for case in document["cases"]})
    written = results_module.write_merged(args.merge_out, merged, sources)
    return _report(merged, written)
