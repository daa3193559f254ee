"""The judge's rules that need two sub-pixel grids (SwiftShader's 1/16 pixel against Mesa's
1/256), each on the case it exists for: it passes with the rule, fails without it, and fails
with no rule at all (--strict). tests/verify/test_rules.py has the others."""

from __future__ import annotations

import pytest
from doubles import WithoutTriangles

from wgpu_lighting.backends import get_renderer
from wgpu_lighting.scene.library import get_scene
from wgpu_lighting.verify import crosscheck as cc
from wgpu_lighting.verify.rules import RULES, chosen_rules

pytestmark = pytest.mark.browser

SIZE = (128, 96)
PAIR = ("wgpu", "browser-webgpu")


def case(name):
    if name == "snapped-edges":  # 7 one-sided silhouette pixels within 0.0104 px of an edge
        return get_scene("faceted_teapot"), {}
    if name == "moved-inputs":  # the spot cone's edge moves with the point the two grids put at a pixel
        return get_scene("light_spot"), {}
    # unsure-triangle: judged on wgpu's triangle index, borrowed where it has none of its own
    planted = {"browser-webgpu": WithoutTriangles(get_renderer("browser-webgpu"))}
    return get_scene("hard_nonuniform_scale").with_lighting(frequency="per_vertex"), {"renderers": planted}


NAMES = ["snapped-edges", "moved-inputs", "unsure-triangle"]


@pytest.mark.parametrize("name", NAMES)
def test_each_two_grid_rule_passes_its_case_and_fails_it_when_switched_off(name):
    scene, options = case(name)
    with_rule = cc.crosscheck(scene, backends=PAIR, size=SIZE, **options)
    assert with_rule.passed, with_rule.table()
    assert with_rule.accounts[PAIR].excused[name] > 0, with_rule.rules_text()
    without = cc.crosscheck(scene, backends=PAIR, size=SIZE, rules=chosen_rules([name]), **options)
    assert not without.passed, without.table()
    strict = cc.crosscheck(scene, backends=PAIR, size=SIZE, rules=chosen_rules(strict=True), **options)
    assert not strict.passed, strict.table()


def test_moved_inputs_judge_the_images_as_rendered_within_what_the_reference_moved():
    scene, _ = case("moved-inputs")
    report = cc.crosscheck(scene, backends=PAIR, size=SIZE, rules=RULES)
    pair = report.pairs[PAIR]
    # the comparison measures the images as drawn: no pixel left in it was brought toward the other
    assert pair.max_abs_255 <= 2 and report.splits[PAIR] == report.accounts[PAIR].excused["moved-inputs"]
    needed = report.needed()["moved-inputs"]
    assert 0 < needed["degrees"] < 8.0 and 0 < needed["relative"] < 1e-2
    # the 8-degree bound is far looser than anything this scene needed: reported stale
    assert any("MOVED_DEGREES" in line for line in report.stale_bounds()) == (needed["degrees"] < 2.0), report.table()
