"""The frame plan: made once, holding what every backend used to derive for itself, and checked
before any backend is asked. No GPU: a plan is numpy and bytes."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from wgpu_lighting.errors import RenderError
from wgpu_lighting.frame.plan import SAMPLE_COUNTS, plan_frame
from wgpu_lighting.geometry.topology import window_cull
from wgpu_lighting.scene.library import get_scene, scene_names
from wgpu_lighting.scene.meshes import resolve_mesh
from wgpu_lighting.shaders.variants import ShaderKey
from wgpu_lighting.shading import layout
from wgpu_lighting.shading.transforms import object_matrices


def test_a_scene_is_planned_once_per_size_samples_and_outputs():
    scene = get_scene("multi_object")
    plan = plan_frame(scene, (64, 48))
    assert plan_frame(scene, (64, 48)) is plan
    assert plan_frame(scene, (64, 48), samples=4) is not plan
    assert plan_frame(scene, (64, 48), outputs=("gbuffer",)) is not plan
    assert plan_frame(replace(scene, name="another"), (64, 48)) is not plan  # a new Scene object


@pytest.mark.parametrize("name", scene_names())
def test_the_plan_holds_what_the_backends_derived_themselves(name):
    scene = get_scene(name)
    plan = plan_frame(scene, (80, 60), outputs=("colour", "float", "gbuffer"))
    assert plan.keys["colour"] == ShaderKey.for_scene(scene)
    assert plan.keys["gbuffer"] == ShaderKey.gbuffer() and plan.keys["triangles"] == ShaderKey.triangles()
    assert plan.frame_bytes("zero_to_one") == layout.pack_frame(scene, 80 / 60, "zero_to_one")
    assert plan.frame_bytes("negative_one_to_one") == layout.pack_frame(scene, 80 / 60, "negative_one_to_one")
    assert plan.lights == layout.pack_lights(scene) and plan.toon == layout.pack_toon(scene.lighting)
    assert plan.objects_bytes == layout.pack_objects(scene) and plan.light_ends == layout.light_ends(scene)
    assert plan.draw_order == tuple(range(len(scene.objects)))
    assert plan.clear == {"colour": scene.background, "float": scene.background, "gbuffer": (0.0, 0.0, 0.0, 0.0)}
    for obj, planned in zip(scene.objects, plan.objects, strict=True):
        mesh = resolve_mesh(obj)
        view_from_local, normal_matrix, mirrored = object_matrices(scene, obj)
        assert np.array_equal(planned.view_from_local, view_from_local)
        assert np.array_equal(planned.normal_matrix, normal_matrix) and planned.mirrored == mirrored
        assert planned.cull == window_cull(obj.cull, mesh, view_from_local, mirrored, scene.camera.near)
        normals = mesh.normals if mesh.normals is not None else np.zeros_like(mesh.positions)
        assert np.array_equal(planned.vertices, np.hstack([mesh.positions, normals]).astype(np.float32))
        assert np.array_equal(planned.indices, mesh.indices.reshape(-1).astype(np.uint32))
        assert planned.index_count == planned.indices.size


def test_the_lighting_cull_is_the_window_cull_unswapped_under_a_mirror():
    scene = get_scene("hard_mirror")  # a sphere mirrored by scale (-1, 1, 1)
    plan = plan_frame(scene, (32, 32))
    mirrored = [p for p in plan.objects if p.mirrored and p.cull != "none"]
    assert mirrored, "the scene mirrors a culled object"
    for planned in mirrored:
        assert planned.lighting_cull == {"back": "front", "front": "back"}[planned.cull]
    for planned in plan.objects:
        if not planned.mirrored:
            assert planned.lighting_cull == planned.cull


def test_auto_cull_off_draws_every_face():
    scene = get_scene("default")
    assert plan_frame(scene, (32, 32)).objects[0].cull == "back"
    assert plan_frame(scene, (32, 32), auto_cull=False).objects[0].cull == "none"


def test_the_arrays_are_shared_and_read_only():
    plan = plan_frame(get_scene("default"), (16, 16))
    planned = plan.objects[0]
    assert planned.vertices is plan_frame(get_scene("default"), (32, 32)).objects[0].vertices
    with pytest.raises(ValueError):
        planned.vertices[0, 0] = 1.0
    unindexed = planned.unindexed_vertices
    assert unindexed.shape == (planned.index_count, 6)
    assert np.array_equal(unindexed, planned.vertices[planned.indices])


def test_a_rgba16float_gbuffer_has_no_triangles_pass():
    plan = plan_frame(get_scene("default"), (16, 16), outputs=("gbuffer",), gbuffer_format="rgba16float")
    assert set(plan.keys) == {"gbuffer"}


@pytest.mark.parametrize(
    "arguments, message",
    [
        ({"size": (0, 4)}, "at least 1"),
        ({"size": (4.5, 4)}, "whole numbers"),
        ({"samples": 2}, "msaa 2 is not supported; use " + " or ".join(map(str, SAMPLE_COUNTS))),
        ({"outputs": ("depth",)}, "each must be one of colour, float, gbuffer"),
        ({"outputs": ()}, "each must be one of"),
        ({"float_format": "rgba8unorm"}, "format 'rgba8unorm' is not one of"),
        ({"gbuffer_format": "r32float"}, "format 'r32float' is not one of"),
        ({"approximation": "fast"}, "approximation 'fast' is not one of"),
    ],
)
def test_bad_arguments_name_themselves_before_any_backend(arguments, message):
    arguments = {"size": (16, 16), **arguments}
    with pytest.raises(RenderError, match=message.replace("(", r"\(").replace(")", r"\)")):
        plan_frame(get_scene("default"), **arguments)


def test_a_plan_of_something_else_than_a_scene_is_refused():
    with pytest.raises(RenderError, match="dict is not a Scene"):
        plan_frame({}, (16, 16))  # type: ignore[arg-type]
