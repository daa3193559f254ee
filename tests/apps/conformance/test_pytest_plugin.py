"""The pytest plugin (issue 26), used exactly as a user would: a test file of theirs in a fresh
folder, run by pytest in a subprocess, with the plugin found through its pytest11 entry point.

The user's file tests each registered backend asked for with ``lighting_backend``, judges an
image with its own G-buffer, and judges "their renderer": wgpu with the specular gate removed
(the planted bug of tests/backends/plugins), which must fail with the rule counts and the term.
Under pytest-xdist (``-n 2``) the verdicts are the same and the summary is one, merged.
"""

from __future__ import annotations

import json

import pytest

from wgpu_lighting.apps.conformance import results

pytest_plugins = ["pytester"]

USER_TESTS = """
from wgpu_lighting.backends import get_renderer, make_renderer
from wgpu_lighting.frame.plan import plan_frame
from wgpu_lighting.scene.library import get_scene
from wgpu_lighting.shaders import shader_text

SCENE = get_scene("hard_light_behind")
GATE = "return select(0.0, 1.0, n_dot_l > 0.0);"


def test_each_backend_lights_it_like_the_reference(lighting_backend, assert_lit_like):
    assert_lit_like(lighting_backend.render(plan_frame(SCENE, (64, 64))), SCENE)


def test_an_image_with_its_own_gbuffer(assert_lit_like):
    frame = get_renderer("wgpu").render(plan_frame(SCENE, (64, 64), outputs=("colour", "gbuffer")))
    assert_lit_like(frame.image, "hard_light_behind", gbuffer=frame.gbuffer, backend="with-gbuffer")


def test_my_renderer():
    from wgpu_lighting.apps.conformance.pytest_plugin import assert_lit_like

    mine = make_renderer("wgpu", overrides={"specular": shader_text("wgsl", "specular").replace(GATE, "return 1.0;")})
    assert_lit_like(mine.render(SCENE, (64, 64)), SCENE, backend="my-renderer")
"""


def run_user_tests(pytester: pytest.Pytester, *extra: str) -> tuple[pytest.RunResult, dict]:
    pytester.makepyfile(test_user=USER_TESTS)
    done = pytester.runpytest_subprocess(
        *("-p", "no:cacheprovider", "--lighting-backends", "wgpu,moderngl", "--lighting-summary", "html,json"),
        *("--lighting-out", "out", *extra),
        timeout=600,
    )
    summary = pytester.path / "out" / "summary"
    document = json.loads((summary / "results.json").read_text())
    assert results.problems(document) == []
    assert (summary / "index.html").is_file()
    return done, document


def verdicts(document: dict) -> dict[str, str]:
    return {case["id"]: case["verdict"] for case in document["cases"]}


@pytest.mark.slow
@pytest.mark.gpu
def test_the_plugin_judges_a_users_images_and_names_the_rules_and_the_term(pytester):
    done, document = run_user_tests(pytester)
    done.assert_outcomes(passed=3, failed=1)
    failure = "\n".join(done.outlines)
    assert "hard_light_behind (phong, per_pixel, 64x64, 1 sample(s)) by my-renderer: FAIL" in failure
    assert "pixels judged: 1289; excused by rule: toon-band-threshold 0, unsure-triangle 0, msaa-edges 0" in failure
    assert "best explained by specular" in failure
    images = sorted(p.name for p in (pytester.path / "out" / "failures").iterdir())
    assert images == [
        f"test_user.py_test_my_renderer-my-renderer-msaa1-{r}.png" for r in ("difference", "image", "reference")
    ]
    assert verdicts(document) == {
        "hard_light_behind/wgpu/msaa1": "pass",
        "hard_light_behind/moderngl/msaa1": "pass",
        "hard_light_behind/with-gbuffer/msaa1": "pass",
        "hard_light_behind/my-renderer/msaa1": "fail",
    }
    mine = next(case for case in document["cases"] if case["backend"] == "my-renderer")
    assert mine["attribution"]["term"] == "specular" and mine["gbuffer_source"] == "wgpu"
    own = next(case for case in document["cases"] if case["backend"] == "with-gbuffer")
    assert own["gbuffer_source"] == "with-gbuffer"
    # under pytest-xdist: the same verdicts, one summary merged from both workers
    done, merged = run_user_tests(pytester, "-n", "2")
    done.assert_outcomes(passed=3, failed=1)
    assert "2 workers" in "\n".join(done.outlines)
    assert verdicts(merged) == verdicts(document)
    assert sorted(p.name for p in (pytester.path / "out").iterdir()) == ["failures", "summary"]


def test_an_unknown_backend_is_a_usage_error(pytester):
    pytester.makepyfile(test_user="def test_it(lighting_backend):\n    pass\n")
    done = pytester.runpytest_subprocess("-p", "no:cacheprovider", "--lighting-backends", "no-such")
    assert done.ret == pytest.ExitCode.USAGE_ERROR
    assert "--lighting-backends: 'no-such' is not one of" in "\n".join(done.errlines)
