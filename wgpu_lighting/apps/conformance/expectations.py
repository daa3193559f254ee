"""What a conformance run expects where a case does not simply pass: a TOML expectations file.

Each ``[[expectation]]`` names the cases it covers by glob patterns (:mod:`fnmatch`) over the
backend's registry name, its adapter and its driver as ``BackendInfo`` gives them, the scenes and,
optionally, the sample counts; the first entry that matches a case decides it:

- ``status = "fail"``: the case is known to fail, for ``reason``. A failure is then "xfail"; a
  pass is "stale" and fails the run, so that the file shrinks as backends are fixed.
- ``status = "skip"``: the case is not run, for ``reason`` (a driver that hangs, say).
- ``status = "flaky"``: a failing case is run again, up to ``reruns`` more times; a later pass
  is "flaky" (expected), failing every time is a failure.

A bad file is a SceneError naming the file, the entry and the key (the command's exit status 2).
"""

from __future__ import annotations

import fnmatch
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ... import inputs
from ...errors import SceneError

STATUSES = ("fail", "skip", "flaky")
KEYS = frozenset({"backend", "adapter", "driver", "scenes", "samples", "status", "reason", "reruns"})
MAX_FILE_BYTES = 1 << 20
MAX_RERUNS = 10


@dataclass(frozen=True)
class Expectation:
    """One entry: the patterns of the cases it covers and what is expected of them."""

    backend: str
    scenes: tuple[str, ...]
    status: str
    reason: str
    adapter: str = "*"
    driver: str = "*"
    samples: tuple[int, ...] = ()  # empty: every sample count
    reruns: int = 0
    where: str = ""  # "file: expectation[2]", for messages

    def covers(self, backend: str, adapter: str, driver: str, scene: str, samples: int) -> bool:
        return (
            fnmatch.fnmatchcase(backend, self.backend)
            and fnmatch.fnmatchcase(adapter, self.adapter)
            and fnmatch.fnmatchcase(driver, self.driver)
            and any(fnmatch.fnmatchcase(scene, pattern) for pattern in self.scenes)
            and (not self.samples or samples in self.samples)
        )

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"status": self.status, "reason": self.reason, "where": self.where}
        if self.status == "flaky":
            out["reruns"] = self.reruns
        return out


@dataclass(frozen=True)
class Expectations:
    """Every entry of a file, in order (empty: every case is expected to pass)."""

    entries: tuple[Expectation, ...] = ()
    source: str | None = None

    def find(self, backend: str, adapter: str, driver: str, scene: str, samples: int) -> Expectation | None:
        return next((e for e in self.entries if e.covers(backend, adapter, driver, scene, samples)), None)


def load_expectations(path: str | Path) -> Expectations:
    """Read and check an expectations file; a SceneError naming the file, entry and key if it is wrong."""
    file = str(path)
    try:
        raw = inputs.read_regular(file, MAX_FILE_BYTES, "MAX_FILE_BYTES")
    except SceneError as error:
        raise SceneError(file, error.rule) from None
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as error:
        raise SceneError(file, f"is not a TOML file: {error}") from None
    extra = sorted(set(data) - {"expectation"})
    if extra:
        raise SceneError(f"{file}: {extra[0]}", "unknown key; the file holds [[expectation]] entries only")
    entries = data.get("expectation", [])
    if not isinstance(entries, list):
        raise SceneError(f"{file}: expectation", "must be an array of tables ([[expectation]])")
    return Expectations(tuple(_entry(entry, f"{file}: expectation[{i}]") for i, entry in enumerate(entries)), file)


def _entry(entry: Any, where: str) -> Expectation:
    if not isinstance(entry, Mapping):
        raise SceneError(where, "must be a table")
    unknown = sorted(set(entry) - KEYS)
    if unknown:
        raise SceneError(f"{where}.{unknown[0]}", f"unknown key; the keys are {', '.join(sorted(KEYS))}")
    status = _text(entry, "status", where, required=True)
    if status not in STATUSES:
        raise SceneError(f"{where}.status", f"{status!r} is not one of {', '.join(STATUSES)}")
    reruns = entry.get("reruns", 0)
    if status == "flaky":
        if isinstance(reruns, bool) or not isinstance(reruns, int) or not 1 <= reruns <= MAX_RERUNS:
            raise SceneError(f"{where}.reruns", f"a flaky case needs reruns, an integer 1 to {MAX_RERUNS}")
    elif "reruns" in entry:
        raise SceneError(f"{where}.reruns", "only a flaky case is rerun")
    return Expectation(
        backend=_text(entry, "backend", where, required=True),
        scenes=_patterns(entry, where),
        status=status,
        reason=_text(entry, "reason", where, required=True),
        adapter=_text(entry, "adapter", where) or "*",
        driver=_text(entry, "driver", where) or "*",
        samples=_samples(entry, where),
        reruns=int(reruns),
        where=where,
    )


def _text(entry: Mapping[str, Any], key: str, where: str, required: bool = False) -> str:
    value = entry.get(key)
    if value is None and not required:
        return ""
    if not isinstance(value, str) or not value.strip():
        raise SceneError(f"{where}.{key}", "must be a non-empty string" + (" (required)" if value is None else ""))
    return value


def _patterns(entry: Mapping[str, Any], where: str) -> tuple[str, ...]:
    value = entry.get("scenes")
    if not isinstance(value, list) or not value or not all(isinstance(v, str) and v for v in value):
        raise SceneError(f"{where}.scenes", 'must be a non-empty list of scene-name patterns, say ["hard_*"]')
    return tuple(value)


def _samples(entry: Mapping[str, Any], where: str) -> tuple[int, ...]:
    value: Sequence[Any] = entry.get("samples", [])
    if not isinstance(value, list) or not all(isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in value):
        raise SceneError(f"{where}.samples", "must be a list of sample counts, say [4]")
    return tuple(value)
