"""Each numerical guard of the shaders against its naive twin (docs/spec.md sections 7 and 8).

A compute shader holds the renderer's own WGSL modules (joined as variants.py joins them, from
the same files) and, written here, the naive formula each guard replaces. Both run on the same
inputs on lavapipe and are compared with numpy's float64 reference: ours must match, the naive
one must fail (NaN, Inf or a wrong value) - so deleting a guard makes its test fail.
The CPU-side guards (normal matrix, float64 model-view) are tested the same way in numpy.
"""

from __future__ import annotations

import numpy as np
import pytest
import wgpu

from wgpu_lighting import geometry
from wgpu_lighting.errors import SceneError
from wgpu_lighting.scene import library as scenes
from wgpu_lighting.shaders.variants import module_text
from wgpu_lighting.shading import reference

pytestmark = pytest.mark.gpu

MODULES = (
    "types",
    "bindings",
    "math",
    "surface",
    "lights",
    "attenuation",
    "light_spot",
    "reflection",
    "specular",
    "phong",
    "blinn_phong",
)

PRELUDE = """
// light_spot's loop calls the dispatch's light_contribution; the tests only call spot_effect
fn light_contribution(light: Light, incident: Incident, s: Surface, m: Material) -> vec3<f32> { return vec3<f32>(0.0); }
// and phong, blinn_phong and lights call the dispatch's forwarders; these are the exact variant's
fn specular_power(x: f32, n: f32) -> f32 { return safe_pow(x, n); }
fn normalize_per_light(v: vec3<f32>) -> vec3<f32> { return normalize_or_zero(v); }
// light_spot's loop bounds (the all-features variant's forwarders: the uniform's fields)
fn point_end() -> u32 { return lights.point_end; }
fn spot_end() -> u32 { return lights.spot_end; }

@group(0) @binding(8) var<storage, read> guard_in: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read_write> guard_out: array<vec4<f32>>;

fn spot(axis: vec3<f32>, cos_cutoff: f32, exponent: f32) -> Light {
    let zero = vec3<f32>(0.0);
    return Light(
        vec4<f32>(zero, 1.0), axis, cos_cutoff, vec3<f32>(1.0, 0.0, 0.0), exponent,
        zero, LIGHT_SPOT, zero, 0.0, zero, 0.0
    );
}
"""

ENTRY = """
@compute @workgroup_size(1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) { evaluate(id.x); }
"""


def run_kernel(device, body: str, inputs: np.ndarray, rows_in: int, rows_out: int) -> np.ndarray:
    """Run ``fn evaluate(i: u32)`` over the cases; each reads rows_in vec4s at guard_in[i * rows_in]
    and writes rows_out vec4s at guard_out[i * rows_out]."""
    source = "\n".join(f"// ---- wgsl/{m}.wgsl\n" + module_text(m) for m in MODULES) + PRELUDE + body + ENTRY
    module = device.create_shader_module(label="guard test", code=source)
    pipeline = device.create_compute_pipeline(
        label="guard test", layout="auto", compute={"module": module, "entry_point": "main"}
    )
    data = np.ascontiguousarray(inputs, dtype=np.float32).reshape(-1, rows_in, 4)
    count = len(data)
    out_size = count * rows_out * 16
    src = device.create_buffer_with_data(label="guard inputs", data=data.tobytes(), usage=wgpu.BufferUsage.STORAGE)
    dst = device.create_buffer(
        label="guard outputs", size=out_size, usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC
    )
    down = device.create_buffer(
        label="guard readback", size=out_size, usage=wgpu.BufferUsage.MAP_READ | wgpu.BufferUsage.COPY_DST
    )
    group = device.create_bind_group(
        layout=pipeline.get_bind_group_layout(0),
        entries=[
            {"binding": 8, "resource": {"buffer": src, "offset": 0, "size": src.size}},
            {"binding": 9, "resource": {"buffer": dst, "offset": 0, "size": out_size}},
        ],
    )
    encoder = device.create_command_encoder()
    compute = encoder.begin_compute_pass()
    compute.set_pipeline(pipeline)
    compute.set_bind_group(0, group)
    compute.dispatch_workgroups(count)
    compute.end()
    encoder.copy_buffer_to_buffer(dst, 0, down, 0, out_size)
    device.queue.submit([encoder.finish()])
    down.map_sync(wgpu.MapMode.READ)
    result = np.frombuffer(down.read_mapped(), dtype=np.float32).reshape(count, rows_out, 4).copy()
    down.unmap()
    return result


@pytest.fixture(scope="module")
def device(renderer):
    return renderer.device


def close(got, want, tol=1e-6):
    got, want = np.asarray(got, np.float64), np.asarray(want, np.float64)
    return np.isfinite(got).all() and np.allclose(got, want, rtol=tol, atol=tol)


# --- safe_pow -----------------------------------------------------------------------------------


def test_safe_pow_against_pow(device):
    cases = np.array([[0.0, 0.0], [0.5, 0.0], [0.0, 2.0], [-0.5, 2.0], [-0.5, 0.0], [0.25, 0.5], [0.9, 128.0]])
    inputs = np.zeros((len(cases), 4))
    inputs[:, :2] = cases
    body = """
fn evaluate(i: u32) {
    let x = guard_in[i];
    guard_out[i] = vec4<f32>(safe_pow(x.x, x.y), pow(x.x, x.y), 0.0, 0.0);
}"""
    out = run_kernel(device, body, inputs, 1, 1)[:, 0]
    want = reference.safe_pow(cases[:, 0], cases[:, 1])
    assert close(out[:, 0], want, 1e-5)
    naive = out[:, 1]
    assert naive[0] != 1.0, "naive pow(0, 0) is 1 here: the guard is untested on this platform"
    assert not np.isfinite(naive[3]) or naive[3] != want[3], "naive pow of a negative base"


# --- normalize_or_zero --------------------------------------------------------------------------


def test_normalize_or_zero_against_normalize(device):
    vectors = np.array([[0.0, 0.0, 0.0], [3.0, 4.0, 0.0], [1e-20, 0.0, 0.0], [1e-30, -2e-30, 2e-30], [1e30, 1e30, 0.0]])
    inputs = np.zeros((len(vectors), 4))
    inputs[:, :3] = vectors
    body = """
fn evaluate(i: u32) {
    let v = guard_in[i].xyz;
    guard_out[2u * i] = vec4<f32>(normalize_or_zero(v), 0.0);
    guard_out[2u * i + 1u] = vec4<f32>(normalize(v), 0.0);
}"""
    out = run_kernel(device, body, inputs, 1, 2)
    ours, naive = out[:, 0, :3], out[:, 1, :3]
    assert close(ours, reference.normalize_or_zero(vectors), 1e-6)
    assert not np.isfinite(naive[0]).all(), "normalize(0) is NaN"
    assert not close(naive[2:4], reference.normalize_or_zero(vectors[2:4])), "tiny vectors: |v|^2 flushes to 0"


# --- half vector (V = -L) and d = 0 ------------------------------------------------------------


def test_half_vector_of_opposite_vectors(device):
    pairs = np.array([[[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]], [[0.6, 0.0, 0.8], [0.0, 0.0, 1.0]]])
    inputs = np.zeros((len(pairs), 2, 4))
    inputs[:, :, :3] = pairs
    body = """
fn evaluate(i: u32) {
    let l = guard_in[2u * i].xyz;
    let v = guard_in[2u * i + 1u].xyz;
    let n = vec3<f32>(0.0, 0.0, 1.0);
    guard_out[2u * i] = vec4<f32>(half_vector(l, v), specular_blinn_phong(n, l, v, 8.0));
    guard_out[2u * i + 1u] = vec4<f32>(normalize(l + v), 0.0);
}"""
    out = run_kernel(device, body, inputs, 2, 2)
    want = reference.half_vector(pairs[:, 0], pairs[:, 1])
    assert close(out[:, 0, :3], want)
    assert close(
        out[:, 0, 3], reference.specular_blinn_phong(np.array([0.0, 0.0, 1.0]), pairs[:, 0], pairs[:, 1], 8.0), 1e-5
    )
    assert not np.isfinite(out[0, 1, :3]).all(), "naive H for V = -L is NaN"


def test_towards_light_at_the_surface_point(device):
    # (p, n, light position) per case; the first has the light exactly at p
    cases = np.array(
        [
            [[0.5, -0.25, -3.0], [0.0, 0.6, 0.8], [0.5, -0.25, -3.0]],
            [[0.5, -0.25, -3.0], [0.0, 0.6, 0.8], [1.5, 0.75, -2.0]],
        ]
    )
    inputs = np.zeros((len(cases), 3, 4))
    inputs[:, :, :3] = cases
    body = """
fn evaluate(i: u32) {
    let p = guard_in[3u * i].xyz;
    let n = guard_in[3u * i + 1u].xyz;
    let light = guard_in[3u * i + 2u].xyz;
    let towards = towards_light(light, Surface(p, n, vec3<f32>(0.0, 0.0, 1.0)));
    guard_out[2u * i] = vec4<f32>(towards.l_view, towards.distance);
    guard_out[2u * i + 1u] = vec4<f32>(normalize(light - p), length(light - p));
}"""
    out = run_kernel(device, body, inputs, 3, 2)
    want = np.where(
        np.linalg.norm(cases[:, 2] - cases[:, 0], axis=1)[:, None] > 0,
        reference.normalize_or_zero(cases[:, 2] - cases[:, 0]),
        cases[:, 1],
    )
    assert close(out[:, 0, :3], want)
    assert out[0, 0, 3] == 0.0
    assert not np.isfinite(out[0, 1, :3]).all(), "naive L at d = 0 is NaN"


# --- attenuation ---------------------------------------------------------------------------------


def test_attenuation_floor(device):
    cases = np.array([[0.0, 0.0, 0.0, 1.0], [1e-20, 0.0, 0.0, 1.0], [3.0, 0.0, 0.0, 1e-12], [2.0, 1.0, 0.1, 0.05]])
    body = """
fn evaluate(i: u32) {
    let x = guard_in[i];
    let k = x.yzw;
    guard_out[i] = vec4<f32>(attenuation(x.x, k), 1.0 / (k.x + k.y * x.x + k.z * x.x * x.x), 0.0, 0.0);
}"""
    out = run_kernel(device, body, cases, 1, 1)[:, 0]
    want = np.array([reference.attenuation(d, k) for d, *k in cases])
    assert close(out[:, 0], want, 1e-6)
    assert not np.isfinite(out[:2, 1]).any(), "naive attenuation at d = 0 (and d^2 underflowing) is Inf"


# --- the specular gate ---------------------------------------------------------------------------


def test_specular_gate_stops_a_leak_from_behind(device):
    n = np.array([0.0, 0.0, 1.0])
    l_dir = reference.normalize_or_zero(np.array([0.99, 0.0, -0.14]))  # behind the surface
    v = reference.normalize_or_zero(np.array([-0.99, 0.0, 0.14]))  # in front, opposite side
    inputs = np.zeros((1, 3, 4))
    inputs[0, :, :3] = (n, l_dir, v)
    body = """
fn evaluate(i: u32) {
    let n = guard_in[0].xyz;
    let l = guard_in[1].xyz;
    let v = guard_in[2].xyz;
    guard_out[0] = vec4<f32>(specular_phong(n, l, v, 16.0), safe_pow(dot(reflect_vector(n, l), v), 16.0), 0.0, 0.0);
}"""
    out = run_kernel(device, body, inputs, 3, 1)[0, 0]
    assert out[0] == reference.specular_phong(n, l_dir, v, 16.0) == 0.0
    assert out[1] > 0.3, "without the gate the light behind leaks a highlight"


# --- the spot cone's edge ------------------------------------------------------------------------


def test_spot_edge_is_inside(device):
    # (l_view, cos_cutoff, exponent); dot(-l, axis) equals cos_cutoff exactly in float32
    cases = np.array([[0.6, 0.0, 0.8, 0.8, 0.0], [1.0, 0.0, 0.0, 0.0, 0.0], [0.6, 0.0, 0.8, 0.8, 2.0]])
    inputs = np.zeros((len(cases), 4 * 2))
    inputs[:, :3] = cases[:, :3]
    inputs[:, 4:6] = cases[:, 3:5]
    body = """
fn evaluate(i: u32) {
    let l = guard_in[2u * i].xyz;
    let c = guard_in[2u * i + 1u];
    let light = spot(vec3<f32>(0.0, 0.0, -1.0), c.x, c.y);
    let cos_angle = dot(-l, light.spot_direction);
    let naive = select(0.0, pow(max(cos_angle, 0.0), c.y), cos_angle > c.x);
    guard_out[i] = vec4<f32>(spot_effect(l, light), naive, cos_angle, 0.0);
}"""
    out = run_kernel(device, body, inputs.reshape(len(cases), 2, 4), 2, 1)[:, 0]
    assert np.array_equal(out[:, 2], cases[:, 3].astype(np.float32)), "the inputs are not exactly on the edge"
    want = [0.8**0 if e == 0 else 0.8**e for e in cases[:, 4]]
    assert close(out[:, 0], [1.0, 1.0, 0.64], 1e-6) and want[0] == 1.0
    assert (out[:, 1] == 0.0).all(), "`>` puts the edge outside (and pow(0, 0) = 0 at 90 degrees)"


# --- CPU-side guards ----------------------------------------------------------------------------


def test_singular_normal_matrix():
    m = np.diag([1.0, 0.0, 1.0])
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.inv(m)  # the naive inverse transpose fails at the inverse
    with pytest.raises(SceneError, match="singular"):
        geometry.inverse_transpose(m)
    n = geometry.normal_matrix(m)
    assert np.isfinite(n).all()
    assert np.allclose(reference.normalize_or_zero(n @ np.array([0.3, 0.8, 0.1])), [0.0, 1.0, 0.0])


def test_mirrored_normal_matrix_points_outwards():
    m = np.diag([-1.0, 1.0, 1.0])
    n_local = np.array([0.6, 0.0, 0.8])
    want = reference.normalize_or_zero(np.linalg.inv(m).T @ n_local)
    assert np.allclose(reference.normalize_or_zero(geometry.normal_matrix(m) @ n_local), want)
    assert np.allclose(reference.normalize_or_zero(geometry.cofactor(m) @ n_local), -want), (
        "the unsigned cofactor points inwards"
    )


@pytest.mark.parametrize("s", [1e-10, 1e10])
def test_normal_matrix_scale_stays_in_float32(s):
    """The unscaled cofactor's entries grow as s^2; at the hard cases' 1e-4 and 1e4 float32 still
    copes (|n|^2 ~ 1e-12, 1e20), at 1e-10 and 1e10 it does not, and the rescaled matrix does."""
    m = np.diag([s, 0.01 * s, 100.0 * s])
    naive = geometry.cofactor(m).astype(np.float32)  # entries s^2: squared again by |n|^2 in the shader
    ours = geometry.normal_matrix(m).astype(np.float32)
    n = np.float32([1.0, 0.0, 0.0])
    assert np.isfinite(ours).all() and 1.0 / np.sqrt(3) <= np.abs(ours).max() <= np.sqrt(3)
    naive_n = naive @ n
    with np.errstate(over="ignore", under="ignore"):  # the naive square is meant to leave float32
        squared = np.float32((naive_n * naive_n).sum())
    denormal = squared < np.finfo(np.float32).tiny  # llvmpipe flushes these to 0 (docs/spec.md section 7)
    assert denormal or not np.isfinite(squared), "naive |n|^2 under- or overflows float32"
    ours_n = ours @ n
    assert 1e-6 < np.float32((ours_n * ours_n).sum()) < 10.0  # far from both ends of float32


def test_model_view_in_float64_beats_float32():
    """Far from the origin, view_from_local multiplied in float32 loses the object's digits."""
    from wgpu_lighting.shading.layout import object_matrices

    scene = scenes.get_scene("hard_far_from_origin")
    obj = scene.objects[0]
    view_from_local, _, _ = object_matrices(scene, obj)
    from wgpu_lighting.shading.transforms import view_from_world

    naive = view_from_world(scene.camera).astype(np.float32) @ np.array(obj.model, dtype=np.float32)
    p_local = np.array([0.3, 0.5, 0.81])
    exact = view_from_local @ np.append(p_local, 1.0)
    ours = view_from_local.astype(np.float32) @ np.append(p_local, 1.0).astype(np.float32)
    naive_p = naive @ np.append(p_local, 1.0).astype(np.float32)
    assert np.abs(ours - exact).max() < 1e-6
    assert np.abs(naive_p - exact).max() > 1e-4
