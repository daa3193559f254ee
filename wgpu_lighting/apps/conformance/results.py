"""The results of a conformance run: one versioned JSON document (results.schema.json beside
this module; docs/conformance.md reads it field by field), how it is built from judged cases,
checked, loaded, merged from several runs, and written with its images and its HTML matrix.

A column of the matrix is one backend on one adapter and driver (:func:`column_key`), so runs
from different machines or GPUs merge side by side, and shards of one run join into one column.
"""

from __future__ import annotations

import datetime
import hashlib
import json
import math
import os
import platform
from collections import Counter
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

from ... import __version__, atomic
from ...errors import SceneError
from ...verify.crosscheck import file_stem
from .run import CaseResult

FORMAT = "wgpu-lighting-conformance"
SCHEMA_VERSION = 1
RESULTS_FILE, PAGE_FILE, IMAGES = "results.json", "index.html", "images"
OWNED = frozenset({RESULTS_FILE, PAGE_FILE, IMAGES})
VERDICTS = ("pass", "fail", "error", "stale", "xfail", "flaky", "skip", "refused")
MAX_RESULTS_BYTES = 256 << 20


def schema() -> dict[str, Any]:
    """The JSON Schema of a results file (shipped in the package)."""
    text = resources.files(__package__).joinpath("results.schema.json").read_text(encoding="utf-8")
    return json.loads(text)


def column_key(backend: str, adapter: str, driver: str) -> str:
    return f"{backend} | {adapter} | {driver}"


def column_folder(key: str) -> str:
    """A folder name for a column's images: the backend's name and a digest of the whole key (two
    machines' columns of one backend apart); never a path the adapter's name could steer."""
    return f"{file_stem(key.split(' | ', 1)[0])}-{hashlib.sha256(key.encode()).hexdigest()[:8]}"


# --- building -------------------------------------------------------------------------------------


def build_results(
    judged: Sequence[CaseResult],
    started: Mapping[str, Any],
    unavailable: Mapping[str, Any],
    run: Mapping[str, Any],
) -> dict[str, Any]:
    """The results document of one run: ``started`` maps backend names to their Availability,
    ``unavailable`` to theirs; ``run`` holds size, scenes, shard, workers and wall time."""
    columns: dict[str, dict[str, Any]] = {}
    cases = []
    for result in judged:
        record = dict(result.record)
        info = record.pop("info") or {"adapter": "", "driver": "", "versions": {}}
        key = column_key(record["backend"], info["adapter"], info["driver"])
        if key not in columns:
            found = started.get(record["backend"])
            columns[key] = {
                "key": key,
                "backend": record["backend"],
                "adapter": info["adapter"],
                "driver": info["driver"],
                "versions": dict(info.get("versions", {})),
                "capabilities": None if found is None else found.capabilities.to_dict(),
                "host": platform.node(),
            }
        record["column"] = key
        record["images"] = {role: f"{IMAGES}/{column_folder(key)}/{image_name(record, role)}" for role in result.images}
        cases.append(record)
    return {
        "format": FORMAT,
        "schema_version": SCHEMA_VERSION,
        "created": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "tool": {"wgpu_lighting": __version__, "python": platform.python_version(), "host": platform.node()},
        "size": list(run["size"]),
        "scenes": list(run["scenes"]),
        "expectations": run.get("expectations"),
        "shard": run.get("shard"),
        "workers": run.get("workers", 1),
        "lp_num_threads": run.get("lp_num_threads"),
        "wall_s": round(run.get("wall_s", 0.0), 3),
        "merged_from": [],
        "columns": sorted(columns.values(), key=lambda c: c["key"]),
        "unavailable": [
            {"backend": name, "why": found.why, "install": found.install} for name, found in unavailable.items()
        ],
        "cases": sorted(cases, key=lambda c: (c["column"], c["scene"], c["samples"])),
        "summary": summarize(cases),
    }


def image_name(record: Mapping[str, Any], role: str) -> str:
    return f"{file_stem(record['scene'])}-msaa{record['samples']}-{role}.png"


def summarize(cases: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    counts = Counter(case["verdict"] for case in cases)
    unexpected = sorted(case["id"] + f" [{case['column']}]" for case in cases if case["unexpected"])
    return {
        "cases": len(cases),
        "verdicts": {verdict: counts.get(verdict, 0) for verdict in VERDICTS},
        "unexpected": unexpected,
        "passed": not unexpected,
    }


# --- checking and loading -------------------------------------------------------------------------


def problems(document: Any) -> list[str]:
    """What makes ``document`` not a results file of this schema version (empty: it is one).
    jsonschema checks it where it is installed; else the checks of :func:`own_problems`."""
    try:
        import jsonschema
    except ImportError:
        return own_problems(document)
    validator = jsonschema.Draft202012Validator(schema())
    return [
        f"{'/'.join(map(str, error.absolute_path)) or '(top)'}: {error.message}"
        for error in sorted(validator.iter_errors(document), key=lambda e: list(map(str, e.absolute_path)))
    ]


def own_problems(document: Any) -> list[str]:
    """The schema's required keys and types, checked by hand (no jsonschema here)."""
    spec = schema()
    if not isinstance(document, dict):
        return ["(top): is not an object"]
    out = [f"(top): lacks {key!r}" for key in spec["required"] if key not in document]
    if document.get("format") != FORMAT or document.get("schema_version") != SCHEMA_VERSION:
        out.append(f"(top): is not a {FORMAT} file of schema version {SCHEMA_VERSION}")
    case_spec = spec["$defs"]["case"]
    for i, case in enumerate(document.get("cases", [])):
        if not isinstance(case, dict):
            out.append(f"cases/{i}: is not an object")
            continue
        out += [f"cases/{i}: lacks {key!r}" for key in case_spec["required"] if key not in case]
        if case.get("verdict") not in VERDICTS:
            out.append(f"cases/{i}/verdict: {case.get('verdict')!r} is not one of {', '.join(VERDICTS)}")
    return out


def load_results(path: str | Path) -> dict[str, Any]:
    """A results file, checked; a SceneError naming the file and what is wrong (exit status 2)."""
    from ... import inputs

    file = str(path)
    try:
        raw = inputs.read_regular(file, MAX_RESULTS_BYTES, "MAX_RESULTS_BYTES")
    except SceneError as error:
        raise SceneError(file, error.rule) from None
    try:
        document = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise SceneError(file, f"is not JSON: {error}") from None
    found = problems(document)
    if found:
        more = f" (and {len(found) - 3} more)" if len(found) > 3 else ""
        raise SceneError(file, f"is not a conformance results file: {'; '.join(found[:3])}{more}")
    return document


def recorded_seconds(document: Mapping[str, Any]) -> dict[str, float]:
    """Each case's wall time by case id, for --shard (the longest where a case ran in several columns)."""
    out: dict[str, float] = {}
    for case in document["cases"]:
        out[case["id"]] = max(out.get(case["id"], 0.0), float(case["wall_s"]))
    return out


# --- merging --------------------------------------------------------------------------------------


def merge(documents: Sequence[tuple[str, Mapping[str, Any]]]) -> dict[str, Any]:
    """Several results (shards of one run, runs of other machines) as one: the columns of all,
    the cases of all; one case twice in one column is a SceneError naming both files. The image
    paths stay as each file gave them (:func:`write_merged` copies the files)."""
    if not documents:
        raise SceneError("merge", "give at least one results file")
    first_file, first = documents[0]
    columns: dict[str, Any] = {}
    cases: dict[tuple[str, str], tuple[str, dict[str, Any]]] = {}
    unavailable: dict[str, Any] = {}
    for file, document in documents:
        if document["size"] != first["size"]:
            raise SceneError(file, f"was run at {document['size']}, {first_file} at {first['size']}: not one matrix")
        for column in document["columns"]:
            columns.setdefault(column["key"], column)
        for entry in document["unavailable"]:
            unavailable.setdefault(entry["backend"], entry)
        for case in document["cases"]:
            where = (case["column"], case["id"])
            if where in cases:
                raise SceneError(file, f"case {case['id']} on {case['column']} is also in {cases[where][0]}")
            cases[where] = (file, dict(case))
    ran = {column["backend"] for column in columns.values()}
    merged_cases = [case for _, case in cases.values()]
    return {
        **{key: first[key] for key in ("format", "schema_version", "tool", "size", "expectations")},
        "created": max(str(d["created"]) for _, d in documents),
        "scenes": list(dict.fromkeys(s for _, d in documents for s in d["scenes"])),
        "shard": None,
        "workers": max(int(d["workers"]) for _, d in documents),
        "lp_num_threads": first["lp_num_threads"],
        "wall_s": round(sum(float(d["wall_s"]) for _, d in documents), 3),
        "merged_from": [os.path.basename(file) for file, _ in documents],
        "columns": sorted(columns.values(), key=lambda c: c["key"]),
        "unavailable": [entry for name, entry in unavailable.items() if name not in ran],
        "cases": sorted(merged_cases, key=lambda c: (c["column"], c["scene"], c["samples"])),
        "summary": summarize(merged_cases),
    }


# --- writing --------------------------------------------------------------------------------------


def write_run(out: str | Path, document: Mapping[str, Any], judged: Sequence[CaseResult]) -> Path:
    """The run's folder, replaced whole (atomic.replace_folder): results.json, index.html and the
    images of every case."""
    by_id = {(r["column"], r["id"]): r for r in document["cases"]}
    images = []
    for result in judged:
        info = result.record["info"] or {"adapter": "", "driver": ""}
        record = by_id[(column_key(result.record["backend"], info["adapter"], info["driver"]), result.record["id"])]
        images += [(record["images"][role], data) for role, data in result.images.items()]

    def build(folder: Path) -> Path:
        for relative, data in images:
            target = folder / relative
            target.parent.mkdir(parents=True, exist_ok=True)
            atomic.write_bytes(target, data)
        return _write_documents(folder, document)

    return _replace(out, build)


def write_merged(out: str | Path, document: dict[str, Any], sources: Mapping[str, str]) -> Path:
    """The merged folder: each case's images copied from the folder of the results file it came
    from (``sources``: case column and id -> that folder), under this folder's own names."""
    copies = []
    for case in document["cases"]:
        origin = Path(sources[f"{case['column']}\n{case['id']}"])
        renamed = {}
        for role, relative in case["images"].items():
            source = (origin / relative).resolve()
            if not source.is_relative_to(origin.resolve()) or not source.is_file():
                continue  # a path that leaves its run's folder, or an image not there: listed no more
            renamed[role] = f"{IMAGES}/{column_folder(case['column'])}/{image_name(case, role)}"
            copies.append((source, renamed[role]))
        case["images"] = renamed

    def build(folder: Path) -> Path:
        for source, relative in copies:
            target = folder / relative
            target.parent.mkdir(parents=True, exist_ok=True)
            atomic.write_bytes(target, source.read_bytes())
        return _write_documents(folder, document)

    return _replace(out, build)


def finite(value: Any) -> Any:
    """``value`` with every NaN and infinity as None: JSON has neither (a PSNR of equal images)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {key: finite(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [finite(item) for item in value]
    return value


def _replace(out: str | Path, build: Any) -> Path:
    atomic.refuse_foreign_folder(out, OWNED, "a conformance run", label="--out ")
    atomic.replace_folder(out, build)
    return Path(out) / RESULTS_FILE


def _write_documents(folder: Path, document: Mapping[str, Any]) -> Path:
    from .page import matrix_page

    atomic.write_text(folder / RESULTS_FILE, json.dumps(finite(document), indent=1, allow_nan=False) + "\n")
    atomic.write_text(folder / PAGE_FILE, matrix_page(document))
    return folder / RESULTS_FILE
