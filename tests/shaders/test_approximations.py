"""The shader approximations of the benchmark (variants.APPROXIMATIONS): each is a named WGSL
function in its own wgsl/approx_*.wgsl, swapped in behind a dispatch forwarder
(specular_power, normalize_per_light); the exact variant holds none of them and draws what it
drew before the forwarders existed, bit for bit.

Errors against the float64 reference on the G-buffer's pixels (rgba32float, lavapipe; measured
when written, as the largest per-channel error over covered pixels, scenes at shininess 32-128):
schlick_specular 0.14-0.21 (Schlick's x / (n - n x + x) is off by up to ~0.20 of the
highlight's peak at every n), f16 0.004-0.02 (the cosine rounded to 11 bits, raised to n),
inverse_sqrt 1e-5 to 3e-5, like exact (lavapipe's inverseSqrt is exact enough in float32).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import wgpu

from wgpu_lighting.backends.wgpu.renderer import Renderer
from wgpu_lighting.errors import RenderError
from wgpu_lighting.scene import library as scenes
from wgpu_lighting.shaders import variants
from wgpu_lighting.shaders.variants import APPROXIMATIONS, ShaderKey, all_keys, iter_functions, module_text
from wgpu_lighting.shading import reference
from wgpu_lighting.verify import gbuffer_reference

pytestmark = pytest.mark.gpu

SIZE = (128, 96)
APPROXIMATE = APPROXIMATIONS[1:]
FUNCTION = {"schlick_specular": "schlick_power", "f16": "power_f16", "inverse_sqrt": "normalize_inverse_sqrt"}
# Loose sanity bounds on the largest per-channel error (see the module docstring for measurements).
MAX_ERROR = {"exact": 1e-4, "schlick_specular": 0.25, "f16": 0.05, "inverse_sqrt": 1e-4}
SCENES = ("coarse_sphere_per_pixel", "lights_all_kinds", "shininess_sphere", "two_sided")


def with_shininess(scene, shininess):
    return replace(
        scene, objects=tuple(replace(o, material=replace(o.material, shininess=shininess)) for o in scene.objects)
    )


def test_the_hook_the_benchmark_looks_for(renderer):
    from wgpu_lighting.apps.bench import speed_error as bench

    assert APPROXIMATIONS[0] == "exact"
    assert bench.approximations(renderer) == APPROXIMATIONS


def test_every_approximation_variant_compiles(renderer):
    keys = [k for k in all_keys() if k.approximation != "exact"]
    assert {k.approximation for k in keys} == set(APPROXIMATE)
    assert renderer.compile_all(keys) == len(keys)


def test_the_exact_variants_hold_no_approximation_code():
    for key in all_keys():
        source = key.source()
        held = {a for a, f in FUNCTION.items() if f in set(iter_functions(source))}
        assert held == ({key.approximation} - {"exact"}), key.label
        assert not any(f"wgsl/{variants._APPROXIMATION_FILE[a]}.wgsl" in source for a in set(APPROXIMATE) - held), (
            key.label
        )
        assert (variants.F16_DIRECTIVE in source) == (key.approximation == "f16"), key.label
        if key.approximation == "f16":
            assert source.startswith(variants.F16_DIRECTIVE + "\n")


def test_approximations_are_for_lit_colour_variants():
    assert (
        ShaderKey("lambert", "per_pixel", ("point",), False, approximation="schlick_specular").approximation == "exact"
    )
    assert (
        ShaderKey("lambert", "per_pixel", ("point",), False, approximation="inverse_sqrt").approximation
        == "inverse_sqrt"
    )
    assert ShaderKey("toon", "per_pixel", (), False, approximation="f16").approximation == "exact"
    assert ShaderKey("none", "per_pixel", (), False, pass_name="gbuffer", approximation="f16").approximation == "exact"
    with pytest.raises(ValueError):
        ShaderKey("phong", "per_pixel", ("point",), False, approximation="fast_pow")
    with pytest.raises(ValueError):
        ShaderKey("all", "per_pixel", (), True, approximation="f16")
    with pytest.raises(ValueError):
        ShaderKey("phong", "per_vertex", ("point",), False, pass_name="vertices", approximation="f16")
    scene = scenes.get_scene("default")
    assert ShaderKey.for_scene(scene, approximation="f16") == replace(ShaderKey.for_scene(scene), approximation="f16")


def test_an_approximation_is_its_own_pipeline(renderer):
    fresh = Renderer(gpu=renderer.gpu)
    scene = scenes.get_scene("default")
    for name in APPROXIMATIONS:
        fresh.render(scene, (32, 32), approximation=name)
    assert fresh.stats.shader_modules == len(APPROXIMATIONS)
    with pytest.raises(RenderError):
        fresh.render(scene, (32, 32), approximation="f16", all_features=True)
    with pytest.raises(RenderError):
        fresh.render(scene, (32, 32), approximation="fast_pow")


def _before_the_forwarders(key: ShaderKey) -> str:
    """The exact variant's source as it was before specular_power and normalize_per_light
    existed: the forwarders' targets called directly, the forwarders gone."""
    lines = [
        line
        for line in key.source().splitlines()
        if not line.startswith(("fn specular_power(", "fn normalize_per_light("))
    ]
    text = "\n".join(lines) + "\n"
    return text.replace("specular_power(", "safe_pow(").replace("normalize_per_light(", "normalize_or_zero(")


@pytest.mark.parametrize(
    "name", ["default", "lights_all_kinds", "sphere_phong_per_vertex", "two_sided", "coarse_spot_per_vertex"]
)
def test_exact_is_bit_identical_to_before(renderer, name):
    scene = scenes.get_scene(name)
    default = renderer.render(scene, SIZE)
    assert np.array_equal(renderer.render(scene, SIZE, approximation="exact"), default)
    assert np.array_equal(renderer.render_float(scene, SIZE, approximation="exact"), renderer.render_float(scene, SIZE))
    before = Renderer(gpu=renderer.gpu)
    key = ShaderKey.for_scene(scene)
    source = _before_the_forwarders(key)
    assert "specular_power(" not in source and "normalize_per_light(" not in source
    before._modules[key] = before.device.create_shader_module(label="before the forwarders", code=source)
    assert np.array_equal(before.render(scene, SIZE), default)
    assert np.array_equal(before.render_float(scene, SIZE), renderer.render_float(scene, SIZE))


def approximation_errors(renderer, scene) -> dict[str, tuple[float, float]]:
    """(largest, mean) per-channel error of each approximation against the float64 reference,
    on the pixels the G-buffer says were shaded (rgba32float, per pixel)."""
    gbuffer = renderer.render_gbuffer(scene, SIZE)
    want = gbuffer_reference.shade_gbuffer(scene, gbuffer, clamp=False)[gbuffer.covered][:, :3]
    errors = {}
    for name in APPROXIMATIONS:
        got = renderer.render_float(scene, SIZE, approximation=name)[gbuffer.covered][:, :3]
        error = np.abs(got.astype(np.float64) - want)
        errors[name] = (float(error.max()), float(error.mean()))
    return errors


@pytest.mark.parametrize("shininess", [None, 128.0])
@pytest.mark.parametrize("name", SCENES)
def test_error_against_the_reference_is_finite_and_bounded(renderer, name, shininess, record_property):
    scene = scenes.get_scene(name).with_lighting(frequency="per_pixel")
    if shininess is not None:
        scene = with_shininess(scene, shininess)
    errors = approximation_errors(renderer, scene)
    for approximation, (largest, mean) in errors.items():
        record_property(f"{approximation}_max_error", largest)
        record_property(f"{approximation}_mean_error", mean)
        assert np.isfinite(largest) and largest < MAX_ERROR[approximation], (approximation, largest)
    print(name, shininess, {k: f"{v[0]:.2e}" for k, v in errors.items()})
    # the approximations are really active: where the highlight is sharp, the power ones differ
    exact = errors["exact"][0]
    assert errors["schlick_specular"][0] > 0.05 > 100 * exact
    assert errors["f16"][0] > 1e-3 > 10 * exact


def test_schlick_differs_most_where_shininess_is_high(renderer):
    scene = with_shininess(scenes.get_scene("coarse_sphere_per_pixel"), 128.0)
    exact = renderer.render_float(scene, SIZE)
    schlick = renderer.render_float(scene, SIZE, approximation="schlick_specular")
    dull = with_shininess(scene, 1.0)
    # at n = 1 Schlick's formula is x / (1 - x + x) = x: exact up to rounding
    assert (
        np.abs(
            renderer.render_float(dull, SIZE, approximation="schlick_specular") - renderer.render_float(dull, SIZE)
        ).max()
        < 1e-5
    )
    assert np.abs(schlick - exact).max() > 0.05


def run_compute(device, library: str, body: str, inputs: np.ndarray) -> np.ndarray:
    """``fn evaluate(v: vec4<f32>) -> vec4<f32>`` over the rows of ``inputs`` on the device."""
    source = (
        library
        + body
        + """
@group(0) @binding(0) var<storage, read> unit_in: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> unit_out: array<vec4<f32>>;
@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x < arrayLength(&unit_in)) { unit_out[id.x] = evaluate(unit_in[id.x]); }
}
"""
    )
    module = device.create_shader_module(label="approximation unit test", code=source)
    pipeline = device.create_compute_pipeline(
        label="approximation unit test", layout="auto", compute={"module": module, "entry_point": "main"}
    )
    data = np.ascontiguousarray(inputs, dtype=np.float32)
    src = device.create_buffer_with_data(label="unit inputs", data=data.tobytes(), usage=wgpu.BufferUsage.STORAGE)
    dst = device.create_buffer(
        label="unit outputs", size=data.nbytes, usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC
    )
    group = device.create_bind_group(
        label="unit bind group",
        layout=pipeline.get_bind_group_layout(0),
        entries=[
            {"binding": 0, "resource": {"buffer": src, "offset": 0, "size": src.size}},
            {"binding": 1, "resource": {"buffer": dst, "offset": 0, "size": dst.size}},
        ],
    )
    encoder = device.create_command_encoder(label="unit test")
    compute = encoder.begin_compute_pass(label="unit test pass")
    compute.set_pipeline(pipeline)
    compute.set_bind_group(0, group)
    compute.dispatch_workgroups((len(data) + 63) // 64)
    compute.end()
    device.queue.submit([encoder.finish()])
    return np.frombuffer(device.queue.read_buffer(dst), dtype=np.float32).reshape(data.shape)


def _power_cases() -> np.ndarray:
    x = np.concatenate([np.linspace(-0.5, 1.0, 301), [0.0, 1.0, 0.999, 0.99, 0.9]])
    n = np.array([0.0, 1.0, 2.0, 8.0, 32.0, 64.0, 128.0, 1000.0])
    xx, nn = np.meshgrid(x, n)
    return np.stack([xx.ravel(), nn.ravel(), np.zeros(xx.size), np.zeros(xx.size)], axis=1)


def test_schlick_power_matches_numpy(renderer):
    cases = _power_cases()
    got = run_compute(
        renderer.device,
        module_text("approx_schlick"),
        "fn evaluate(v: vec4<f32>) -> vec4<f32> { return vec4<f32>(schlick_power(v.x, v.y), 0.0, 0.0, 0.0); }",
        cases,
    )[:, 0]
    x, n = np.clip(cases[:, 0].astype(np.float64), 0.0, 1.0), cases[:, 1].astype(np.float64)
    with np.errstate(invalid="ignore"):
        want = np.where(n == 0.0, 1.0, x / (n - n * x + x))
    assert np.isfinite(got).all()
    np.testing.assert_allclose(got, want, rtol=2e-6, atol=1e-7)
    # and it is an approximation of safe_pow: equal at x = 0, x = 1 and n = 1, off by ~0.2 at most
    exact = reference.safe_pow(x, n)
    assert np.abs(want - exact).max() < 0.21
    assert np.abs(want - exact)[(x == 0.0) | (x == 1.0) | (n == 1.0)].max() < 1e-6


def test_power_f16_rounds_to_half_precision(renderer):
    cases = _power_cases()
    got = run_compute(
        renderer.device,
        variants.F16_DIRECTIVE + "\n" + module_text("approx_f16"),
        "fn evaluate(v: vec4<f32>) -> vec4<f32> { return vec4<f32>(power_f16(v.x, v.y), 0.0, 0.0, 0.0); }",
        cases,
    )[:, 0]
    x, n = np.clip(cases[:, 0], 0.0, 1.0).astype(np.float16), cases[:, 1].astype(np.float16)
    want = np.where(n == 0.0, 1.0, np.power(x.astype(np.float64), n.astype(np.float64)))
    assert np.isfinite(got).all()
    # half precision: relative error a few ulps of f16 (2^-11) times n's amplification, or underflow
    np.testing.assert_allclose(got, want, rtol=4e-3, atol=2e-4)


def test_normalize_inverse_sqrt_matches_numpy(renderer):
    rng = np.random.default_rng(7)
    v = np.concatenate([rng.normal(size=(200, 3)) * 10.0 ** rng.uniform(-6, 6, size=(200, 1)), np.zeros((1, 3))])
    cases = np.concatenate([v, np.zeros((len(v), 1))], axis=1)
    got = run_compute(
        renderer.device,
        module_text("approx_inverse_sqrt"),
        "fn evaluate(v: vec4<f32>) -> vec4<f32> { return vec4<f32>(normalize_inverse_sqrt(v.xyz), 0.0); }",
        cases,
    )[:, :3]
    want = reference.normalize_or_zero(cases[:, :3].astype(np.float32).astype(np.float64))
    np.testing.assert_allclose(got, want, atol=1e-6)
    assert not got[-1].any()  # the zero vector stays zero, as with normalize_or_zero
