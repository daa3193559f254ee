"""The contract's own rules, on a backend that draws nothing: what plan_problem refuses and
what PlanRenderer does around draw_plan (check once per plan, refusals first, timing)."""

from __future__ import annotations

import numpy as np
import pytest

from wgpu_lighting.backends.contract import (
    Backend,
    BackendInfo,
    Capabilities,
    PlanRenderer,
    lighting_refusal,
    plan_problem,
)
from wgpu_lighting.errors import RenderError, SceneError
from wgpu_lighting.frame.plan import plan_frame
from wgpu_lighting.frame.result import Frame, GBuffer, Timing
from wgpu_lighting.scene.library import get_scene

COLOUR_ONLY = Capabilities(outputs=frozenset({"colour"}), sample_counts=(1,), max_size=64)


class Blank(PlanRenderer):
    """Fills every output with zeros and counts its refusal checks."""

    name = "blank"

    def __init__(self, capabilities: Capabilities = COLOUR_ONLY):
        self.capabilities = capabilities
        self.refusals_checked = 0

    def refusal(self, scene, base_dir=None):
        self.refusals_checked += 1
        return lighting_refusal(self.capabilities, scene)

    def draw_plan(self, plan):
        width, height = plan.size
        image = np.zeros((height, width, 4), np.uint8) if plan.wants("colour") else None
        return Frame(plan, Timing(0.0), image=image)


def test_a_plan_renderer_meets_the_protocol():
    backend = Blank()
    assert isinstance(backend, Backend)
    assert backend.info() == BackendInfo("blank", "")
    with backend as same:
        assert same is backend


def test_a_plan_is_checked_once_and_its_frame_timed():
    backend, scene = Blank(), get_scene("default")
    plan = plan_frame(scene, (16, 8))
    for _ in range(3):
        frame = backend.render(plan)
    assert backend.refusals_checked == 1
    assert frame.image.shape == (8, 16, 4) and frame.plan is plan
    assert backend.last_timing is frame.timing and frame.timing.wall_ms >= 0.0
    image = backend.render(scene, (16, 8))  # the convenience form: the image itself
    assert isinstance(image, np.ndarray) and image.shape == (8, 16, 4)


@pytest.mark.parametrize(
    "plan_arguments, message",
    [
        ({"outputs": ("gbuffer",)}, "blank: it cannot produce gbuffer (it produces colour)"),
        ({"samples": 4}, "blank: msaa 4 is not supported; use 1"),
        ({"size": (65, 8)}, "blank: size 65x8 exceeds this adapter's largest image side (64)"),
    ],
)
def test_what_the_capabilities_do_not_cover_is_refused_by_name(plan_arguments, message):
    plan = plan_frame(get_scene("default"), **{"size": (16, 8), **plan_arguments})
    with pytest.raises(RenderError) as caught:
        Blank().render(plan)
    assert str(caught.value) == message


def test_formats_and_multisampling_follow_the_capabilities():
    floats = Capabilities(
        outputs=frozenset({"colour", "float", "gbuffer"}),
        float_formats=("rgba32float", "rgba16float"),
        gbuffer_formats=("rgba16float",),
        sample_counts=(1, 4),
        multisampled_formats=frozenset({"rgba8unorm", "rgba16float"}),
    )
    scene = get_scene("default")
    assert plan_problem(floats, plan_frame(scene, (8, 8), outputs=("float",), samples=4)) == (
        "rgba32float cannot be multisampled here; use msaa=1 or rgba16float"
    )
    assert (
        plan_problem(floats, plan_frame(scene, (8, 8), outputs=("float",), float_format="rgba16float", samples=4))
        is None
    )
    assert plan_problem(floats, plan_frame(scene, (8, 8), outputs=("gbuffer",))) == (
        "it cannot render a G-buffer into rgba32float; use rgba16float"
    )
    assert not floats.judged_gbuffer  # an rgba16float G-buffer tells surfaces apart, no more


def test_a_refusal_names_the_field_and_nothing_is_drawn():
    per_vertex_only = Capabilities(outputs=frozenset({"colour"}), frequencies=frozenset({"per_vertex"}))
    backend = Blank(per_vertex_only)
    scene = get_scene("default").with_lighting(frequency="per_pixel")
    with pytest.raises(SceneError) as caught:
        backend.render(plan_frame(scene, (8, 8)))
    assert caught.value.path == "lighting.frequency"
    assert backend.last_timing is None


def test_a_gbuffer_decodes_object_and_facing_from_its_targets():
    position_object = np.zeros((2, 2, 4), np.float32)
    position_object[0, 0] = (1.0, 2.0, -3.0, 2.0)  # object 1 (stored as index + 1)
    normal_facing = np.zeros((2, 2, 4), np.float32)
    normal_facing[0, 0] = (0.0, 0.0, 1.0, 1.0)
    gbuffer = GBuffer.from_targets(position_object, normal_facing)
    assert gbuffer.covered.tolist() == [[True, False], [False, False]]
    assert gbuffer.object_index.tolist() == [[1, -1], [-1, -1]]
    assert gbuffer.facing[0, 0] and not gbuffer.facing[0, 1]
    assert gbuffer.position[0, 0].tolist() == [1.0, 2.0, -3.0] and gbuffer.triangle is None
