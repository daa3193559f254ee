"""The benchmark's outputs: `bench --quick` writes every file, well formed and consistent.

No timing is ever asserted: times on a shared two-core machine are whatever they are; the
tests check that each point has one, not what it is."""

from __future__ import annotations

import csv
import json
import math
from dataclasses import replace

import pytest
from PIL import Image

from wgpu_lighting.apps import cli
from wgpu_lighting.apps.bench import speed_error as bench

pytestmark = pytest.mark.xdist_group("bench")


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    doc = out / "doc.md"
    doc.write_text(f"# Title\n\nprose before\n\n{bench.DOC_BEGIN}\nold numbers\n{bench.DOC_END}\n\nprose after\n")
    status = cli.main(["bench", "--quick", "--out", str(out), "--doc", str(doc), "--no-progress"])
    assert status == 0
    return out, json.loads((out / "results.json").read_text()), doc


@pytest.mark.gpu
def test_every_output_is_written(quick_run):
    out, report, _ = quick_run
    for name in bench.RESULT_FILES:
        assert (out / name).stat().st_size > 0
    for scene in report["pareto"]:
        with Image.open(out / f"error_vs_time_{scene}.png") as image:
            image.verify()
        with Image.open(out / f"error_vs_time_{scene}.png") as image:
            assert image.format == "PNG" and image.size[0] > 300 and image.size[1] > 200
    assert set(report["pareto"]) == set(bench.SCENES)
    assert not [p for p in out.iterdir() if p.name.startswith(".")], "temporary files were left behind"


@pytest.mark.gpu
def test_the_machine_and_versions_are_recorded(quick_run):
    meta = quick_run[1]["machine"]
    assert meta["adapter"] and meta["platform"] and meta["cpu_count"] >= 1
    assert meta["packages"]["wgpu"] and meta["packages"]["numpy"]
    assert isinstance(meta["timestamps"], bool)


@pytest.mark.gpu
def test_every_point_has_a_time_and_an_error(quick_run):
    report = quick_run[1]
    points = report["points"]
    assert len(points) == len(bench.plan(quick=True, approximation_names=report["config"]["approximations"]))
    assert len({p["id"] for p in points}) == len(points)
    for p in points:
        assert p["frames"] >= 1 and p["wall_ms"] > 0
        if report["machine"]["timestamps"]:
            assert p["gpu_ms"] is not None and p["gpu_ms"] >= 0
        for key in ("rmse_255", "max_255", "share_above_1_255", "flip", "coverage_mismatch", "rmse_all_255"):
            assert p[key] is not None and math.isfinite(p[key]) and p[key] >= 0, (p["id"], key)
        assert p["compared_px"] > 0
        assert p["psnr_db"] is None or p["psnr_db"] > 0
        assert p["rmse_255"] <= p["max_255"] + 1e-9
        assert 0.0 <= p["share_above_1_255"] <= 1.0
        assert p["triangles"] > 0 and p["vertices"] > 0
    scenes = {p["scene"] for p in points}
    assert scenes == set(bench.SCENES)
    assert {p["frequency"] for p in points} == set(bench.FREQUENCIES)


@pytest.mark.gpu
def test_csv_json_and_markdown_agree(quick_run):
    out, report, _ = quick_run
    with open(out / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == list(bench.CSV_COLUMNS)
    assert [r["id"] for r in rows] == [p["id"] for p in report["points"]]
    for row, point in zip(rows, report["points"], strict=True):
        assert float(row["rmse_255"]) == pytest.approx(point["rmse_255"])
        assert float(row["wall_ms"]) == pytest.approx(point["wall_ms"])
        assert row["pareto"] == str(point["pareto"])
    md = (out / "results.md").read_text()
    table = [line for line in md.splitlines() if line.startswith("| ") and line.split("|")[1].strip() in bench.SCENES]
    assert len(table) == len(report["points"])


def _dominates(a, b) -> bool:
    return (
        bench.cost(a) <= bench.cost(b)
        and a["rmse_255"] <= b["rmse_255"]
        and (bench.cost(a) < bench.cost(b) or a["rmse_255"] < b["rmse_255"])
    )


@pytest.mark.gpu
def test_the_pareto_front_is_a_non_dominated_subset(quick_run):
    report = quick_run[1]
    by_id = {p["id"]: p for p in report["points"]}
    for scene, front in report["pareto"].items():
        assert front and set(front) <= set(by_id)
        group = [
            p
            for p in report["points"]
            if p["scene"] == scene and bench._picture(p) == bench.base_picture(scene, quick=True)
        ]
        assert {by_id[i]["scene"] for i in front} == {scene}
        for i in front:
            assert not any(_dominates(other, by_id[i]) for other in group), i
        for p in group:  # and it is complete: everything off the front is beaten by something on it
            if p["id"] not in front:
                assert any(
                    _dominates(by_id[i], p)
                    or (bench.cost(by_id[i]), by_id[i]["rmse_255"]) == (bench.cost(p), p["rmse_255"])
                    for i in front
                ), p["id"]
    flagged = {p["id"] for p in report["points"] if p["pareto"]}
    assert flagged == {i for front in report["pareto"].values() for i in front}


@pytest.mark.gpu
def test_side_by_side_and_findings_are_reported(quick_run):
    report = quick_run[1]
    sbs = report["side_by_side"]
    if "error" in sbs:
        pytest.skip(sbs["error"])
    for name in ("wgpu", "moderngl"):
        assert math.isfinite(sbs["frame_ms"][name]) and sbs["frame_ms"][name] > 0
    assert math.isfinite(sbs["frame_ratio"])
    if "startup_error" not in sbs:
        assert math.isfinite(sbs["startup_ratio"])
    crossover = {c["scene"]: c for c in report["findings"]["crossover"]}
    assert "sphere" in crossover and crossover["sphere"]["per_pixel_rmse_255"] > 0


@pytest.mark.gpu
def test_the_doc_section_is_replaced_and_the_prose_kept(quick_run):
    _, report, doc = quick_run
    text = doc.read_text()
    assert text.startswith("# Title\n\nprose before\n") and text.rstrip().endswith("prose after")
    assert "old numbers" not in text and text.count(bench.DOC_BEGIN) == 1
    assert report["points"][0]["scene"] in text.split(bench.DOC_BEGIN)[1]


def test_update_doc_refuses_a_file_without_markers(tmp_path):
    doc = tmp_path / "plain.md"
    doc.write_text("no markers\n")
    with pytest.raises(ValueError, match="generated section"):
        bench.update_doc(doc, {})


def test_pareto_front_by_hand():
    rows = [
        {"id": "a", "gpu_ms": 1.0, "wall_ms": 2.0, "rmse_255": 5.0},
        {"id": "b", "gpu_ms": 2.0, "wall_ms": 3.0, "rmse_255": 5.0},  # slower, no better: off
        {"id": "c", "gpu_ms": 2.0, "wall_ms": 3.0, "rmse_255": 1.0},
        {"id": "d", "gpu_ms": 3.0, "wall_ms": 9.0, "rmse_255": 2.0},  # beaten by c: off
        {"id": "e", "gpu_ms": 0.5, "wall_ms": 1.0, "rmse_255": 9.0},
        {"id": "f", "gpu_ms": None, "wall_ms": 4.0, "rmse_255": 0.5},
    ]  # wall time stands in
    assert bench.pareto_front(rows) == ["e", "a", "c", "f"]


def test_the_full_plan_covers_every_axis_around_the_base_point():
    points = [p for p, _ in bench.plan(quick=False)]
    assert len(set(points)) == len(points)
    assert 40 <= len(points) <= 120  # the full product would be thousands
    base = [p for p in points if p.scene == "sphere" and p.tessellation == bench.BASE.tessellation]
    assert {p.lights for p in base} == set(bench.LIGHT_SETS)
    assert {p.model for p in base} == set(bench.MODELS)
    assert {p.resolution for p in base} == set(bench.RESOLUTIONS)
    assert {p.msaa for p in base} == set(bench.SAMPLE_COUNTS)
    assert {p.variant for p in base} >= set(bench.VARIANTS)
    for scene in bench.SCENES:
        grid = [p for p in points if p.scene == scene and p.picture == bench.base_picture(scene)]
        assert {(p.frequency, p.tessellation) for p in grid} >= {
            (f, t) for f in bench.FREQUENCIES for t in bench.tessellations(scene)
        }
    triangles = [bench.triangle_count(replace(bench.BASE, tessellation=t))[0] for t in bench.tessellations("sphere")]
    assert triangles[0] <= 120 and triangles[-1] >= 900_000
    # every point off the grid differs from the base point in one axis only (besides frequency)
    for p in base:
        differs = [
            f for f in ("lights", "model", "resolution", "msaa", "variant") if getattr(p, f) != getattr(bench.BASE, f)
        ]
        assert len(differs) <= 1, p
