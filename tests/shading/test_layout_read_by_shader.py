"""The layout as the GPU reads it: a compute shader reads every field of every bound struct from
bytes packed on the CPU, and each reads back as the declaration says."""

from __future__ import annotations

import numpy as np
import pytest

from wgpu_lighting.shading import layout
from wgpu_lighting.shading.layout import Array, Struct

pytestmark = pytest.mark.gpu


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
        f"    out[{i}u] = {'bitcast<u32>(' + e + ')' if kind != 'u32' else e};" for i, (e, kind) in enumerate(leaves)
    )
    code = (
        layout.wgsl_types()
        + f"@group(0) @binding(0) var<uniform> u: {struct.name};\n"
        + "@group(0) @binding(1) var<storage, read_write> out: array<u32>;\n"
        + "@compute @workgroup_size(1)\nfn main() {\n"
        + body
        + "\n}\n"
    )
    record = _fill(struct, seed=len(struct.name))
    device = renderer.device
    uniform = device.create_buffer_with_data(data=record.tobytes(), usage=wgpu.BufferUsage.UNIFORM)
    out = device.create_buffer(size=4 * len(leaves), usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
    pipeline = device.create_compute_pipeline(
        layout="auto", compute={"module": device.create_shader_module(code=code), "entry_point": "main"}
    )
    group = device.create_bind_group(
        layout=pipeline.get_bind_group_layout(0),
        entries=[{"binding": 0, "resource": {"buffer": uniform}}, {"binding": 1, "resource": {"buffer": out}}],
    )
    encoder = device.create_command_encoder()
    compute = encoder.begin_compute_pass()
    compute.set_pipeline(pipeline)
    compute.set_bind_group(0, group)
    compute.dispatch_workgroups(1)
    compute.end()
    device.queue.submit([encoder.finish()])
    got = np.frombuffer(device.queue.read_buffer(out), dtype=np.uint32)
    want_values = list(_numpy_leaves(struct, record))
    want = np.array(
        [
            np.asarray(v).astype(v.dtype).view(np.uint32) if np.asarray(v).dtype.itemsize == 4 else v
            for v in want_values
        ],
        dtype=np.uint32,
    )
    assert len(want) == len(got)
    mismatched = [leaves[i][0] for i in np.flatnonzero(want != got)]
    assert not mismatched, f"fields read differently on the GPU: {mismatched[:5]}"
