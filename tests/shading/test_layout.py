"""The one layout declaration: WGSL text, numpy packing and GLSL std140 agree, and a shader
reads the packed bytes field by field as the declaration says."""

from __future__ import annotations

import re

import numpy as np
import pytest

from wgpu_lighting.shaders import generated, shader_text
from wgpu_lighting.shading import layout


def test_the_normals_shader_declares_its_params_once():
    on_disk = shader_text("wgsl", "normals")
    assert on_disk.count(generated.BLOCK_BEGIN) == on_disk.count(generated.BLOCK_END) == 1
    assert layout.normals_wgsl() in on_disk
    assert "struct NormalsParams" not in on_disk.replace(layout.normals_wgsl(), "")  # declared once


def test_the_compute_passes_take_their_sizes_from_the_layout():
    # No shader spells a workgroup size: each names the constant layout generates.
    for stem, size in (
        ("deferred", "TILE_SIZE, TILE_SIZE"),
        ("tiled", "TILE_SIZE, TILE_SIZE"),
        ("vertex_check", "VERTEX_CHECK_WORKGROUP_SIZE"),
        ("normals", "NORMALS_WORKGROUP_SIZE"),
    ):
        sizes = re.findall(r"@workgroup_size\(([^)]*)\)", shader_text("wgsl", stem))
        assert sizes and set(sizes) == {size}, stem
    for name in ("TILE_SIZE", "VERTEX_CHECK_WORKGROUP_SIZE"):
        assert f"const {name}: u32 = {getattr(layout, name)}u;" in layout.wgsl_types()
    for stem in ("deferred", "tiled", "vertex_check"):
        assert "const TILE_SIZE" not in shader_text("wgsl", stem) and "struct Deferred" not in shader_text("wgsl", stem)


def test_sizes_and_offsets_are_pinned():
    assert {s.name: s.size for s in layout.STRUCTS + layout.COMPUTE_STRUCTS + (layout.NORMALS_PARAMS,)} == {
        "Material": 64,
        "Light": 96,
        "Lights": 784,
        "Frame": 96,
        "ToonBand": 16,
        "Toon": 144,
        "Object": 256,
        "Deferred": 48,
        "NormalsParams": 48,
    }
    assert layout.FRAME.offset_of("global_ambient") == 64
    assert layout.FRAME.offset_of("local_viewer") == 76  # a scalar fills the vec3's last 4 bytes
    assert layout.LIGHTS.offset_of("items") == 16
    assert layout.OBJECT.offset_of("normal_matrix") == 64
    assert layout.OBJECT.offset_of("front") == 112
    assert layout.OBJECT_STRIDE == 256
    assert layout.NORMALS_PARAMS.offset_of("degenerate_flatness") == 32
    for struct in layout.STRUCTS + layout.COMPUTE_STRUCTS + (layout.NORMALS_PARAMS,):
        assert struct.size % 16 == 0, "uniform array strides and std140 need sizes rounded to 16"
        assert struct.dtype.itemsize == struct.size


def test_pack_functions_write_the_scene():
    from dataclasses import replace

    from wgpu_lighting.scene.library import get_scene
    from wgpu_lighting.scene.model import DirectionalLight, PointLight, SpotLight

    scene = get_scene("lights_all_kinds")
    scene = replace(scene, lights=(SpotLight(position=(1, 2, 3)), DirectionalLight(), PointLight()))
    lights = layout.read_record(layout.LIGHTS, layout.pack_lights(scene))
    assert (lights["directional_end"], lights["point_end"], lights["spot_end"]) == (1, 2, 3)
    assert lights["toon_light"] == 2  # the scene's first light (the spot) is stored last
    assert list(lights["items"]["kind"][:3]) == [0, 1, 2]
    frame = layout.read_record(layout.FRAME, layout.pack_frame(scene, 1.5, "zero_to_one"))
    gl = layout.read_record(layout.FRAME, layout.pack_frame(scene, 1.5, "negative_one_to_one"))
    assert not np.array_equal(frame["clip_from_view"], gl["clip_from_view"])
    assert frame["clip_from_view"][2][3] == -1.0  # column 2, row 3 of a perspective: w = -z
    obj = layout.read_record(layout.OBJECT, layout.pack_object(scene, scene.objects[0], 0))
    assert obj["front"]["diffuse"] == pytest.approx(scene.objects[0].material.diffuse)
    assert len(layout.pack_objects(scene)) == layout.OBJECT_STRIDE * len(scene.objects)
