"""The one layout declaration: WGSL text, numpy packing and GLSL std140 agree, and a shader
reads the packed bytes field by field as the declaration says."""

from __future__ import annotations

from importlib.resources import files

import numpy as np
import pytest

from wgpu_lighting import layout
from wgpu_lighting.layout import Array, Struct
from wgpu_lighting.scene import MAX_LIGHTS


def test_types_file_is_the_declaration():
    on_disk = files("wgpu_lighting.wgsl").joinpath("types.wgsl").read_text()
    assert on_disk == layout.types_file_text(), "wgsl/types.wgsl is stale: run python -m wgpu_lighting.layout"


def test_sizes_and_offsets_are_pinned():
    assert {s.name: s.size for s in layout.STRUCTS} == {
        "Material": 64, "Light": 96, "Lights": 784, "Frame": 96, "ToonBand": 16, "Toon": 144, "Object": 256}
    assert layout.FRAME.offset_of("global_ambient") == 64
    assert layout.FRAME.offset_of("local_viewer") == 76  # a scalar fills the vec3's last 4 bytes
    assert layout.LIGHTS.offset_of("items") == 16
    assert layout.OBJECT.offset_of("normal_from_local") == 64
    assert layout.OBJECT.offset_of("front") == 112
    assert layout.OBJECT_STRIDE == 256
    for struct in layout.STRUCTS:
        assert struct.size % 16 == 0, "uniform array strides and std140 need sizes rounded to 16"
        assert struct.dtype.itemsize == struct.size


def test_glsl_std140_text_has_every_member():
    text = layout.glsl_std140()
    for _, _, struct, _ in layout.BINDINGS:
        assert f"uniform {struct.name}Block" in text
    for struct in layout.STRUCTS:
        for member in struct.glsl_members():
            assert member in text
    assert "layout(std140, binding = 3) uniform ObjectBlock" in text
    assert f"Light items[{MAX_LIGHTS}];" in text


def _leaves(t, expr: str):
    """(WGSL expression, kind) of every scalar inside a value of type t, in declaration order."""
    if isinstance(t, Struct):
        for f in t.fields:
            yield from _leaves(f.type, f"{expr}.{f.name}")
    elif isinstance(t, Array):
        for i in range(t.count):
            yield from _leaves(t.element, f"{expr}[{i}]")
    elif t in ("f32", "u32", "i32"):
        yield expr, t
    elif t.startswith("vec"):
        n, kind = int(t[3]), t[5:-1]
        for c in "xyzw"[:n]:
            yield f"{expr}.{c}", kind
    elif t.startswith("mat"):
        n = int(t[3])
        for c in range(n):
            for r in range(n):
                yield f"{expr}[{c}][{r}]", "f32"


def _numpy_leaves(t, value):
    if isinstance(t, Struct):
        for f in t.fields:
            yield from _numpy_leaves(f.type, value[f.name])
    elif isinstance(t, Array):
        for i in range(t.count):
            yield from _numpy_leaves(t.element, value[i])
    elif t.startswith("mat"):
        n = int(t[3])
        for c in range(n):
            for r in range(n):
                yield value[c][r]
    else:
        yield from np.atleast_1d(value)


def _fill(struct: Struct, seed: int) -> np.ndarray:
    """A record with a distinct, exactly representable value in every lane (padding too)."""
    rng = np.random.default_rng(seed)
    record = struct.zeros()

    def fill(t, holder, name):
        if isinstance(t, Struct):
            for f in t.fields:
                fill(f.type, holder[name], f.name)
        elif isinstance(t, Array):
            for i in range(t.count):
                if isinstance(t.element, Struct):
                    for f in t.element.fields:
                        fill(f.type, holder[name][i], f.name)
                else:
                    holder[name][i] = rng.integers(1, 2**20, size=np.shape(holder[name][i])) / 8.0
        else:
            shape = np.shape(holder[name])
            values = rng.integers(1, 2**20, size=shape)
            holder[name] = values / 8.0 if "f32" in t else values

    for f in struct.fields:
        fill(f.type, record, f.name)
    return record


@pytest.mark.parametrize("struct", [s for _, _, s, _ in layout.BINDINGS], ids=lambda s: s.name)
def test_shader_reads_packed_fields(renderer, struct):
    import wgpu

    leaves = list(_leaves(struct, "u"))
    body = "\n".join(
        f"    out[{i}u] = {'bitcast<u32>(' + e + ')' if kind != 'u32' else e};" for i, (e, kind) in enumerate(leaves))
    code = (layout.wgsl_types()
            + f"@group(0) @binding(0) var<uniform> u: {struct.name};\n"
            + "@group(0) @binding(1) var<storage, read_write> out: array<u32>;\n"
            + "@compute @workgroup_size(1)\nfn main() {\n" + body + "\n}\n")
    record = _fill(struct, seed=len(struct.name))
    device = renderer.device
    uniform = device.create_buffer_with_data(data=record.tobytes(), usage=wgpu.BufferUsage.UNIFORM)
    out = device.create_buffer(size=4 * len(leaves), usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
    pipeline = device.create_compute_pipeline(layout="auto", compute={
        "module": device.create_shader_module(code=code), "entry_point": "main"})
    group = device.create_bind_group(layout=pipeline.get_bind_group_layout(0), entries=[
        {"binding": 0, "resource": {"buffer": uniform}}, {"binding": 1, "resource": {"buffer": out}}])
    encoder = device.create_command_encoder()
    compute = encoder.begin_compute_pass()
    compute.set_pipeline(pipeline)
    compute.set_bind_group(0, group)
    compute.dispatch_workgroups(1)
    compute.end()
    device.queue.submit([encoder.finish()])
    got = np.frombuffer(device.queue.read_buffer(out), dtype=np.uint32)
    want_values = list(_numpy_leaves(struct, record))
    want = np.array([np.asarray(v).astype(v.dtype).view(np.uint32) if np.asarray(v).dtype.itemsize == 4 else v
                     for v in want_values], dtype=np.uint32)
    assert len(want) == len(got)
    mismatched = [leaves[i][0] for i in np.flatnonzero(want != got)]
    assert not mismatched, f"fields read differently on the GPU: {mismatched[:5]}"


def test_pack_functions_write_the_scene():
    from wgpu_lighting.scene import DirectionalLight, PointLight, SpotLight
    from wgpu_lighting.scenes import get_scene
    from dataclasses import replace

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
