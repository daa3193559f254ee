"""The judge's rules, each on the case it exists for: the case passes with the rule and fails
without it (``rules=`` without that one), and ``--strict`` (no rule at all) fails it too. The
rules that need two sub-pixel grids (SwiftShader's) are tested in tests/backends/browser/test_browser_rules.py."""

from __future__ import annotations

from dataclasses import replace

import pytest

from wgpu_lighting.scene.library import get_scene
from wgpu_lighting.verify import crosscheck as cc
from wgpu_lighting.verify.rules import RULES, chosen_rules

pytestmark = pytest.mark.gpu


def flattened_sphere_unculled():
    """hard_singular_matrix without its culling: the sphere's halves coincide on the disc (depth ties)."""
    scene = get_scene("hard_singular_matrix")
    return replace(scene, objects=tuple(replace(obj, cull="none") for obj in scene.objects))


CASES = {
    # one pixel within 1e-7 of the 0.5 threshold that the two compilers put in different bands
    "toon-band-threshold": lambda: (get_scene("sphere_toon_per_vertex"), {"size": (512, 512)}),
    # 4x MSAA edge pixels resolve blends the reference (one surface per pixel) cannot light
    "msaa-edges": lambda: (get_scene("default"), {"size": (128, 96), "msaa": 4}),
    # the disc's two halves at one depth: each API breaks the tie its own way
    "different-surfaces": lambda: (flattened_sphere_unculled(), {"size": (128, 96)}),
}


def judge(rule_table, name):
    scene, options = CASES[name]()
    return cc.crosscheck(scene, backends=("wgpu", "moderngl"), rules=rule_table, **options)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(CASES))
def test_each_rule_passes_its_case_and_fails_it_when_switched_off(name):
    with_rule = judge(RULES, name)
    assert with_rule.passed, with_rule.table()
    excused = sum(account.excused[name] for account in with_rule.all_accounts().values())
    assert excused > 0, f"{name} excused nothing\n{with_rule.rules_text()}"
    without = judge(chosen_rules([name]), name)
    assert not without.passed, without.table()
    assert name not in without.rules and all(name not in a.excused for a in without.all_accounts().values())


@pytest.mark.parametrize("name", list(CASES))
def test_strict_fails_every_rules_case(name):
    report = judge(chosen_rules(strict=True), name)
    assert not report.passed and report.rules == (), report.table()


def test_every_comparison_says_what_it_judged_and_each_rule_excused():
    report = judge(RULES, "different-surfaces")
    pair = report.accounts[("wgpu", "moderngl")]
    assert set(pair.excused) == {rule.name for rule in RULES}
    # the lighting comparison runs on what the rules left: no pixel is both judged and excused
    assert pair.judged == report.pairs[("wgpu", "moderngl")].compared + report.pairs[("wgpu", "moderngl")].only_a + (
        report.pairs[("wgpu", "moderngl")].only_b
    )
    assert pair.excused["different-surfaces"] == report.visibility[("wgpu", "moderngl")].pixels
    data = report.to_dict()
    assert data["accounts"]["wgpu vs moderngl"]["excused"]["different-surfaces"] > 0
    assert data["accounts"]["wgpu vs reference"]["judged"] == report.runs["wgpu"].vs_reference.compared
    for account in data["accounts"].values():  # the worst pixels left, with where they are
        for worst in account["worst"]:
            assert 0 <= worst["x"] < 128 and 0 <= worst["y"] < 96 and worst["difference_255"] > 0
    assert "excused: different-surfaces" in report.table()


def test_no_rule_changes_an_image():
    scene, options = CASES["msaa-edges"]()
    report = cc.crosscheck(scene, backends=("wgpu", "moderngl"), **options)
    strict = cc.crosscheck(scene, backends=("wgpu", "moderngl"), rules=(), **options)
    for name in ("wgpu", "moderngl"):
        assert (report.runs[name].image == strict.runs[name].image).all()


def test_an_unknown_rule_is_refused_naming_the_known_ones():
    with pytest.raises(ValueError, match="unknown rule 'edges'; the rules are toon-band-threshold"):
        chosen_rules(["edges"])


def test_the_cli_lists_switches_off_and_refuses_rules(tmp_path, capsys):
    from wgpu_lighting.apps.cli import main

    with pytest.raises(SystemExit) as printed:
        main(["compare", "--rules"])
    assert printed.value.code == 0
    listed = capsys.readouterr().out
    assert all(rule.name in listed and rule.excuses in listed for rule in RULES)
    with pytest.raises(SystemExit) as refused:
        main(["compare", "default", "--without", "edges"])
    assert refused.value.code == 2
    assert "unknown rule 'edges'; the rules are toon-band-threshold" in capsys.readouterr().err
    common = ["compare", "default", "--backends", "wgpu,moderngl", "--size", "128x96", "--msaa", "4"]
    assert main(common) == 0
    assert main([*common, "--without", "msaa-edges"]) == 1
    assert main([*common, "--strict", "--out", str(tmp_path)]) == 1
    page = next(tmp_path.glob("*-report.html")).read_text()
    assert "wgpu vs reference" in page and "msaa-edges" in page and "<img src='default-wgpu.png'" in page


def test_attribution_counts_only_the_pixels_the_verdict_measured():
    """At 4x MSAA the edge pixels are excused (msaa-edges): a backend 8/255 too bright fails on the
    pixels left, and the attribution names as many failing pixels as the verdict measured over its
    small bound, not the excused edge pixels too (it once counted 1314 where 2 failed)."""
    from doubles import Brightened

    from wgpu_lighting.backends import make_renderer

    with make_renderer("wgpu") as inner:
        report = cc.crosscheck(
            get_scene("lambert_wall"),
            backends=("wgpu",),
            size=(192, 192),
            msaa=4,
            renderers={"wgpu": Brightened(inner)},
        )
    run = report.runs["wgpu"]
    assert not report.passed and run.account is not None and run.account.excused.get("msaa-edges", 0) > 0
    found = report.attributions["wgpu"]
    assert found.pixels == run.vs_reference.above_small > 0, (found.pixels, run.vs_reference.above_small)
