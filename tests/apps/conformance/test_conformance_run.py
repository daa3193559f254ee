"""`wgpu-lighting conformance` (issue 26): the run, its results file against the schema, the HTML
matrix, expectations both ways, shards and their merge, worker processes and a Dask cluster.

Small on purpose (2-3 scenes at 64x64 on the native backends): the full run is measured, not
tested, and docs/conformance.md gives its figures. A planted-bug backend registered by a test
distribution (tests/backends/plugins/planted_bug_backend) shows up as failures naming the term.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from doubles import Brightened

from wgpu_lighting.apps.cli import main
from wgpu_lighting.apps.conformance import results, run
from wgpu_lighting.apps.conformance.expectations import load_expectations
from wgpu_lighting.backends import get_renderer
from wgpu_lighting.scene.files import save_scene
from wgpu_lighting.scene.library import get_scene

pytestmark = pytest.mark.xdist_group("conformance_run")

REPO = Path(__file__).resolve().parents[3]
PLANTED = REPO / "tests" / "backends" / "plugins" / "planted_bug_backend"
SMALL = ["--size", "64x64"]


def conformance(*args: str) -> int:
    return main(["conformance", *args])


def loaded(folder: Path) -> dict:
    document = json.loads((folder / "results.json").read_text())
    assert results.problems(document) == [], results.problems(document)[:5]
    return document


def without_times(document: dict) -> list[dict]:
    """The cases as a run's verdicts: everything but how long each took."""
    return [{k: v for k, v in case.items() if k != "wall_s"} for case in document["cases"]]


@pytest.mark.gpu
def test_a_run_writes_schema_valid_results_and_a_matrix_that_opens_from_disk(tmp_path):
    out = tmp_path / "run"
    scenes = "default,sphere_blinn_phong_per_vertex"
    assert conformance("--scenes", scenes, "--backends", "wgpu,fixed-function,wgpu-gl", *SMALL, "--out", str(out)) == 0
    document = loaded(out)
    assert results.own_problems(document) == []  # the checker used where jsonschema is not installed agrees
    assert {c["backend"] for c in document["columns"]} == {"wgpu", "fixed-function", "wgpu-gl"}
    for column in document["columns"]:
        assert column["adapter"] and column["driver"] and column["versions"], column
    cases = {case["id"]: case for case in document["cases"]}
    assert len(cases) == 2 * 3 * 2  # scenes x backends x sample counts 1 and 4
    # the fixed function lights per vertex only: it refuses the per-pixel scene naming the field ...
    assert cases["default/fixed-function/msaa1"]["verdict"] == "refused"
    assert cases["default/fixed-function/msaa1"]["reason"].startswith("lighting.frequency")
    # ... and is judged on the per-vertex one, on a lender's G-buffer (it has none of its own)
    drawn = cases["sphere_blinn_phong_per_vertex/fixed-function/msaa1"]
    assert drawn["verdict"] == "pass" and drawn["gbuffer_source"] == "wgpu" and drawn["judged"] > 500
    assert set(drawn["excused"]) >= {"msaa-edges", "different-surfaces"} and drawn["metrics"]["max_abs_255"] < 3
    assert cases["default/wgpu/msaa4"]["excused"]["msaa-edges"] > 0
    page = (out / "index.html").read_text()
    assert not re.search(r"(src|href)=['\"](https?:|//)", page)  # nothing fetched: it opens from disk
    linked = re.findall(r"src='([^']+)'", page)
    assert len(linked) == 3 * sum(1 for c in cases.values() if c["verdict"] != "refused")
    assert all((out / path).is_file() for path in linked)
    for number in range(len(document["cases"])):  # every cell opens its case's panel
        assert f"href='#case{number}'" in page and f"id='case{number}'" in page


@pytest.mark.gpu
def test_a_folder_of_scene_files_is_a_run_of_its_own(tmp_path, capsys):
    scenes = tmp_path / "scenes"
    scenes.mkdir()
    save_scene(get_scene("two_sided"), scenes / "mine.toml")
    save_scene(get_scene("coarse_sphere_per_vertex").with_lighting(model="lambert"), scenes / "dull.toml")
    args = ["--scene-dir", str(scenes), "--backends", "wgpu", *SMALL, "--out", str(tmp_path / "run")]
    assert conformance(*args) == 0
    document = loaded(tmp_path / "run")
    assert document["scenes"] == ["dull", "mine"]
    assert {(c["scene"], c["samples"], c["verdict"]) for c in document["cases"]} == {
        (scene, samples, "pass") for scene in ("dull", "mine") for samples in (1, 4)
    }
    (scenes / "broken.toml").write_text("[camera]\nfov = 'wide'\n")  # a broken file is bad input before any case
    assert conformance(*args[:-1], str(tmp_path / "again")) == 2
    assert "broken.toml" in capsys.readouterr().err and not (tmp_path / "again").exists()


def with_planted(*args: str) -> subprocess.CompletedProcess:
    existing = os.environ.get("PYTHONPATH")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(PLANTED)] + ([existing] if existing else []))}
    command = [sys.executable, "-m", "wgpu_lighting", "conformance", *args]
    return subprocess.run(command, cwd=REPO, env=env, capture_output=True, text=True, timeout=600)


@pytest.mark.gpu
def test_the_planted_bug_shows_as_failures_naming_the_term_and_expectations_decide_the_status(tmp_path):
    scenes = ["--scenes", "hard_light_behind,default", "--backends", "wgpu,planted-bug", "--size", "96x96"]
    done = with_planted(*scenes, "--out", str(tmp_path / "plain"))
    assert done.returncode == 1, done.stderr[-2000:]
    document = loaded(tmp_path / "plain")
    failed = {c["id"]: c for c in document["cases"] if c["verdict"] == "fail"}
    # at 4 samples the highlight lies within a pixel of triangle edges only, which are left out
    assert set(failed) == {"hard_light_behind/planted-bug/msaa1"}
    for case in failed.values():
        assert case["unexpected"] and case["attribution"]["term"] == "specular", case["attribution"]
    assert "unexpected: hard_light_behind/planted-bug/msaa1" in done.stdout
    page = (tmp_path / "plain" / "index.html").read_text()
    assert "class='fail'" in page and "specular without its gate" in page  # the cell's panel names the term
    # expected, the failure holds; a case expected to fail that passes is stale and fails the run
    expectations = tmp_path / "expect.toml"
    entry = '[[expectation]]\nbackend = "planted-*"\nadapter = "llvmpipe*"\nscenes = [{}]\n'
    entry += 'samples = [1]\nstatus = "fail"\n'
    expectations.write_text(entry.format('"hard_light_*"') + 'reason = "the planted bug: no specular gate"\n')
    done = with_planted(*scenes, "--expectations", str(expectations), "--out", str(tmp_path / "expected"))
    assert done.returncode == 0, done.stdout[-2000:]
    verdicts = {c["id"]: c["verdict"] for c in loaded(tmp_path / "expected")["cases"]}
    assert verdicts["hard_light_behind/planted-bug/msaa1"] == "xfail"
    expectations.write_text(expectations.read_text() + entry.format('"default"') + 'reason = "long fixed"\n')
    done = with_planted(*scenes, "--expectations", str(expectations), "--out", str(tmp_path / "stale"))
    assert done.returncode == 1, done.stdout[-2000:]
    stale = [c["id"] for c in loaded(tmp_path / "stale")["cases"] if c["verdict"] == "stale"]
    assert stale == ["default/planted-bug/msaa1"]


class FailsOnce(Brightened):
    """Brightened for its first colour frame only: a flaky backend."""

    drawn = 0

    def change(self, frame):
        if frame.image is None:
            return frame
        type(self).drawn += 1
        return super().change(frame) if type(self).drawn == 1 else frame


@pytest.mark.gpu
def test_a_flaky_case_is_retried_as_declared(tmp_path, monkeypatch):
    flaky = FailsOnce(get_renderer("wgpu"))
    real = run.get_renderer
    monkeypatch.setattr(run, "get_renderer", lambda name: flaky if name == "wgpu" else real(name))
    case = run.Case(run.SceneSource("default"), "wgpu", 1)
    assert run.judge_case(case, run.Settings((64, 64))).record["verdict"] == "fail"  # its one try failed
    path = tmp_path / "flaky.toml"
    path.write_text('[[expectation]]\nbackend = "wgpu"\nscenes = ["*"]\nstatus = "flaky"\nreruns = 2\nreason = "x"\n')
    FailsOnce.drawn = 0
    record = run.judge_case(case, run.Settings((64, 64), load_expectations(path))).record
    assert (record["verdict"], record["attempts"], record["unexpected"]) == ("flaky", 2, False)


@pytest.mark.gpu
def test_a_skipped_case_is_not_drawn(tmp_path):
    path = tmp_path / "skip.toml"
    path.write_text('[[expectation]]\nbackend = "wg*"\nscenes = ["def*"]\nstatus = "skip"\nreason = "hangs"\n')
    result = run.judge_case(
        run.Case(run.SceneSource("default"), "wgpu", 4), run.Settings((64, 64), load_expectations(path))
    )
    record = result.record
    assert (record["verdict"], record["attempts"], record["reason"], result.images) == ("skip", 0, "hangs", {})
    assert record["expectation"]["where"] == f"{path}: expectation[0]"


SUBSET = ["--scenes", "default,hard_light_behind,sphere_phong_per_vertex", "--backends", "wgpu,wgpu-gl", *SMALL]
"""wgpu-gl has no G-buffer of its own: each of its cases borrows wgpu's, in whichever process runs it."""


@pytest.fixture(scope="module")
def unsharded(tmp_path_factory):
    out = tmp_path_factory.mktemp("unsharded") / "run"
    assert conformance(*SUBSET, "--out", str(out)) == 0
    return out


@pytest.mark.gpu
@pytest.mark.parametrize("timed", [False, True], ids=["by-count", "by-wall-time"])
def test_two_shards_merged_equal_the_unsharded_run(tmp_path, unsharded, timed):
    timings = ["--timings", str(unsharded / "results.json")] if timed else []
    for index in (1, 2):
        assert conformance(*SUBSET, "--shard", f"{index}/2", *timings, "--out", str(tmp_path / f"shard{index}")) == 0
    shards = [loaded(tmp_path / f"shard{index}") for index in (1, 2)]
    assert all(shard["shard"]["by"] == ("wall_time" if timed else "count") for shard in shards)
    sizes = sorted(len(shard["cases"]) for shard in shards)
    assert sizes[0] > 0 and sizes[1] - sizes[0] <= (6 if timed else 1)
    files = [str(tmp_path / f"shard{index}" / "results.json") for index in (1, 2)]
    assert main(["conformance", "merge", *files, "--out", str(tmp_path / "merged")]) == 0
    merged, whole = loaded(tmp_path / "merged"), loaded(unsharded)
    assert without_times(merged) == without_times(whole)
    assert merged["columns"] == whole["columns"] and merged["summary"] == whole["summary"]
    assert all((tmp_path / "merged" / p).is_file() for case in merged["cases"] for p in case["images"].values())
    # the same case twice in one column is bad input, naming both files
    assert main(["conformance", "merge", files[0], files[0], "--out", str(tmp_path / "twice")]) == 2


@pytest.mark.gpu
def test_runs_of_two_machines_merge_into_a_column_each(tmp_path, unsharded):
    """Another machine's run of wgpu, as its results file says it: the same backend on another adapter."""
    other = json.loads((unsharded / "results.json").read_text())
    other["columns"] = [column for column in other["columns"] if column["backend"] == "wgpu"]
    other["cases"] = [case for case in other["cases"] if case["backend"] == "wgpu"]
    renamed = {}
    for column in other["columns"]:
        if column["backend"] == "wgpu":
            column["adapter"] = "Another GPU (Vulkan)"
            renamed[column["key"]] = column["key"] = results.column_key("wgpu", column["adapter"], column["driver"])
    for case in other["cases"]:
        case["column"] = renamed.get(case["column"], case["column"])
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "results.json").write_text(json.dumps(other))  # its images stayed on that machine
    files = [str(unsharded / "results.json"), str(tmp_path / "other" / "results.json")]
    assert main(["conformance", "merge", *files, "--out", str(tmp_path / "merged")]) == 0
    merged = loaded(tmp_path / "merged")
    wgpu_columns = [c["adapter"] for c in merged["columns"] if c["backend"] == "wgpu"]
    assert len(wgpu_columns) == 2 and "Another GPU (Vulkan)" in wgpu_columns
    assert len(merged["cases"]) == len(loaded(unsharded)["cases"]) + len(other["cases"])
    page = (tmp_path / "merged" / "index.html").read_text()
    assert "Another GPU (Vulkan)" in page and page.count("<b>wgpu</b>") == 2


@pytest.mark.gpu
def test_runs_at_two_sizes_do_not_merge(tmp_path, unsharded, capsys):
    other = json.loads((unsharded / "results.json").read_text())
    other["size"] = [128, 128]
    (tmp_path / "other.json").write_text(json.dumps(other))
    files = [str(unsharded / "results.json"), str(tmp_path / "other.json")]
    assert main(["conformance", "merge", *files, "--out", str(tmp_path / "merged")]) == 2
    assert "was run at [128, 128]" in capsys.readouterr().err and not (tmp_path / "merged").exists()


@pytest.mark.gpu
def test_worker_processes_give_the_serial_results(tmp_path, unsharded):
    assert conformance(*SUBSET, "--workers", "2", "--out", str(tmp_path / "workers")) == 0
    parallel = loaded(tmp_path / "workers")
    assert parallel["workers"] == 2 and parallel["lp_num_threads"] == max(1, (os.cpu_count() or 1) // 2)
    assert without_times(parallel) == without_times(loaded(unsharded))


@pytest.mark.gpu
def test_a_dask_local_cluster_gives_the_serial_results(tmp_path, unsharded):
    import distributed  # the dask extra, a test dependency too

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        assert conformance(*SUBSET, "--dask", cluster.scheduler_address, "--out", str(tmp_path / "dask")) == 0
    assert without_times(loaded(tmp_path / "dask")) == without_times(loaded(unsharded))


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (["--scenes", "no_such_scene"], "no_such_scene"),
        (["--backends", "no-such-backend"], "--backends"),
        (["--shard", "3/2"], "--shard"),
        (["--timings", "x.json"], "--timings"),
        (["--size", "0x4"], "--size"),
        (["--workers", "0"], "--workers"),
    ],
)
def test_bad_input_is_exit_status_2_naming_it(tmp_path, capsys, args, named):
    assert conformance(*args, "--out", str(tmp_path / "out")) == 2
    assert named in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("text", "named"),
    [
        ('[[expectation]]\nbackend = "wgpu"\nscenes = ["*"]\nstatus = "fial"\nreason = "x"\n', "expectation[0].status"),
        (
            '[[expectation]]\nbackend = "wgpu"\nscenes = ["*"]\nstatus = "flaky"\nreason = "x"\n',
            "expectation[0].reruns",
        ),
        ('[[expectation]]\nbackend = "wgpu"\nstatus = "skip"\nreason = "x"\n', "expectation[0].scenes"),
        ('[[expectation]]\nbackend = "wgpu"\nscenes = ["*"]\nstatus = "skip"\n', "expectation[0].reason"),
        ("[[expectation]]\nbackend = 'wgpu'\nscene = ['*']\n", "expectation[0].scene"),
        ("not toml = = 1", "is not a TOML file"),
    ],
)
def test_a_bad_expectations_file_names_the_entry_and_key(tmp_path, capsys, text, named):
    path = tmp_path / "expect.toml"
    path.write_text(text)
    assert conformance("--expectations", str(path), "--out", str(tmp_path / "out")) == 2
    assert f"{path}: {named}" in capsys.readouterr().err


def test_a_file_that_is_not_a_results_file_is_refused_by_merge(tmp_path, capsys):
    path = tmp_path / "results.json"
    path.write_text(json.dumps({"format": "something else"}))
    assert main(["conformance", "merge", str(path), "--out", str(tmp_path / "merged")]) == 2
    assert "is not a conformance results file" in capsys.readouterr().err
    assert "(top): lacks 'cases'" in results.own_problems({"format": "something else"})  # without jsonschema too


def test_the_repository_expectations_file_is_valid():
    entries = load_expectations(REPO / "ci" / "conformance-expectations.toml").entries
    assert entries and all(entry.reason for entry in entries)


def test_the_docs_describe_every_field_of_the_schema():
    text = (REPO / "docs" / "conformance.md").read_text()
    spec = results.schema()
    fields = [*spec["required"], *spec["$defs"]["case"]["required"], *spec["$defs"]["column"]["required"]]
    missing = [name for name in fields if f"`{name}`" not in text]
    assert not missing, f"docs/conformance.md does not describe {missing}"
