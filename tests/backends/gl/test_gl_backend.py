"""The moderngl renderer: it builds every variant, draws what the wgpu renderer draws, and each
OpenGL-versus-WebGPU difference listed in docs/api-differences.md is pinned by a test here."""

from __future__ import annotations

import re
import struct
from dataclasses import replace

import numpy as np
import pytest

from wgpu_lighting.backends import get_renderer
from wgpu_lighting.backends import gl as gl_backend
from wgpu_lighting.errors import BackendUnavailable, RenderError
from wgpu_lighting.geometry.mesh import Mesh
from wgpu_lighting.scene.library import get_scene
from wgpu_lighting.scene.model import Camera, DirectionalLight, Material, Scene, SceneObject
from wgpu_lighting.shaders import glsl_stage, shader_text
from wgpu_lighting.shaders.variants import FILE_ORDER, all_keys, iter_functions
from wgpu_lighting.shaders.variants import module_text as wgsl_text
from wgpu_lighting.shading import layout
from wgpu_lighting.verify.metrics import assert_images_match, compare

pytestmark = pytest.mark.gpu

SIZE = (96, 80)  # not square and not a power of two: catches swapped axes and row pitch


@pytest.fixture(scope="module")
def gl():
    return get_renderer("moderngl")


@pytest.fixture(scope="module")
def wgpu_renderer():
    return get_renderer("wgpu")


# --- the GLSL mirrors the WGSL ------------------------------------------------------------------


def _glsl_functions(text: str) -> list[str]:
    names = re.findall(r"^(?:[A-Za-z_][A-Za-z0-9_]*)\s+([A-Za-z_][A-Za-z0-9_]*)\s*\([^;{]*\)\s*\{", text, re.M)
    return [n for n in names if n != "main"]


# The benchmark's shader approximations (approx_*.wgsl) are wgpu only: the GLSL port is the exact
# cross-check (its dispatch's specular_power and normalize_per_light forward to safe_pow and
# normalize_or_zero). The deferred and tiled paths (light_list, tile_list, deferred, tiled: compute passes over the
# G-buffer, wgpu_lighting/backends/wgpu/light_paths.py) are wgpu only too: the OpenGL port has no compute path. So is
# forward_list (light_span, light_list, forward_list: the forward pass reading that storage
# list; the OpenGL port keeps the uniform, at most MAX_LIGHTS).
WGPU_ONLY_FILES = (
    "<dispatch>",
    "vertex_check",
    "light_span",
    "light_list",
    "tile_list",
    "forward_list",
    "deferred",
    "tiled",
)
MIRRORED = [name for name in FILE_ORDER if name not in WGPU_ONLY_FILES and not name.startswith("approx_")]


def _gl_keys() -> list:
    """The variants the OpenGL port draws: exact, render passes, lights from the uniform."""
    return [
        k
        for k in all_keys()
        if k.pass_name in ("colour", "gbuffer", "triangles") and k.lights != "list" and k.approximation == "exact"
    ]


@pytest.mark.parametrize("name", MIRRORED)
def test_every_wgsl_file_has_a_glsl_twin_with_the_same_functions(name):
    glsl = shader_text("glsl", name)
    wgsl_functions = list(iter_functions(wgsl_text(name)))
    assert _glsl_functions(glsl) == wgsl_functions


def test_dispatch_mirrors_the_wgsl_dispatch():
    # One table writes both (variants.dispatch); the forwarders included: the GLSL files call them too.
    from wgpu_lighting.shaders.variants import dispatch_glsl, dispatch_wgsl

    for key in _gl_keys():
        wgsl = list(iter_functions(dispatch_wgsl(key)))
        assert _glsl_functions(dispatch_glsl(key)) == wgsl, key.label
        assert (dispatch_glsl(key) in glsl_stage.stage_source(key, "fragment")) == ("<dispatch>" in key.modules)
    phong = next(k for k in _gl_keys() if k.model == "phong")
    assert {"specular_power", "normalize_per_light"} <= set(_glsl_functions(dispatch_glsl(phong)))


def test_every_variant_compiles_and_links():
    renderer = gl_backend.GLRenderer()  # its own: counts programs from zero
    keys = _gl_keys()  # approximations, compute passes and the storage light list: wgpu only
    try:
        for key in keys:
            renderer.program(key)
        assert renderer.programs_built == len(keys)
        renderer.program(keys[0])
        assert renderer.programs_built == len(keys), "programs are cached by ShaderKey"
    finally:
        renderer.close()


def test_compute_variants_are_refused_clearly():
    for pass_name in ("vertices", "deferred", "tiled"):
        key = next(k for k in all_keys() if k.pass_name == pass_name)
        with pytest.raises(RenderError, match="no compute shaders"):
            glsl_stage.stage_source(key, "vertex")
    for key in (
        next(k for k in all_keys() if k.lights == "list" and k.pass_name == "colour"),
        next(k for k in all_keys() if k.approximation != "exact"),
    ):
        with pytest.raises(RenderError, match="wgpu only"):
            glsl_stage.stage_source(key, "vertex")


# --- images -------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["default", "multi_object", "two_sided", "teapot_toon", "coarse_sphere_per_vertex"])
def test_images_match_wgpu(gl, wgpu_renderer, name, tmp_path):
    scene = get_scene(name)
    a, b = wgpu_renderer.render(scene, SIZE), gl.render(scene, SIZE)
    assert b.shape == (SIZE[1], SIZE[0], 4) and b.dtype == np.uint8
    ga, gb = wgpu_renderer.render_gbuffer(scene, SIZE), gl.render_gbuffer(scene, SIZE)
    assert_images_match(a, b, name, tmp_path, mask_a=ga.covered, mask_b=gb.covered, labels=("wgpu", "moderngl"))


def test_gbuffer_matches_wgpu(gl, wgpu_renderer):
    scene = get_scene("multi_object")
    ga, gb = wgpu_renderer.render_gbuffer(scene, SIZE), gl.render_gbuffer(scene, SIZE)
    assert np.array_equal(ga.covered, gb.covered)
    assert np.array_equal(ga.object_index, gb.object_index)
    assert np.array_equal(ga.facing, gb.facing)
    both = ga.covered
    assert np.abs(ga.position[both] - gb.position[both]).max() < 1e-5
    # two compilers, two roundings: measured 2.7e-5 at most (unit normals)
    assert np.abs(ga.normal[both] - gb.normal[both]).max() < 1e-4
    assert (gb.triangle[both] >= 0).all() and (gb.triangle[~both] == -1).all()
    # wgpu's triangles come from the unindexed pass (ShaderKey.triangles()), moderngl's from
    # gl_PrimitiveID: one Mesa rasterizer, so the same triangle at every pixel
    assert np.array_equal(ga.triangle, gb.triangle)


def test_float_output_is_unclamped_and_matches_wgpu(gl, wgpu_renderer):
    bright = replace(
        get_scene("default"), lights=(DirectionalLight(direction=(0.2, 0.3, 1.0), diffuse=(3.0, 3.0, 3.0)),)
    )
    a, b = wgpu_renderer.render_float(bright, SIZE), gl.render_float(bright, SIZE)
    assert b.dtype == np.float32 and b.max() > 1.5
    assert np.abs(a - b).max() < 1e-5 * max(1.0, float(a.max()))


def test_msaa_edge_pixels_resolve_differently_between_the_apis(gl, wgpu_renderer):
    # Measured, not specified: edge pixels differ (up to 66/255), interiors agree. Consistent with
    # each API placing the 4x pattern in its own, y-flipped, framebuffer coordinates.
    scene = get_scene("multi_object")
    a, b = wgpu_renderer.render(scene, SIZE, msaa=4), gl.render(scene, SIZE, msaa=4)
    interior = np.all(wgpu_renderer.render(scene, SIZE) == a, axis=2) & np.all(gl.render(scene, SIZE) == b, axis=2)
    assert compare(a, b, mask_a=interior, mask_b=interior).passed
    edges = compare(a, b, mask_a=~interior, mask_b=~interior)
    assert edges.above_small > 50, edges.summary()  # measured: 186 of 7680 pixels, up to 66/255
    with pytest.raises(RenderError, match="msaa"):
        gl.render(scene, SIZE, msaa=3)


def test_bad_input_is_a_clear_error(gl):
    with pytest.raises(RenderError, match="width and height"):
        gl.render(get_scene("default"), (0, 10))
    with pytest.raises(RenderError, match="not a Scene"):
        gl.render("default", SIZE)
    with pytest.raises(RenderError, match="exceeds"):
        gl.render(get_scene("default"), (gl.capabilities.max_size + 1, 8))
    with pytest.raises(RenderError, match="rgba16float"):
        gl.render_gbuffer(get_scene("default"), SIZE, format="rgba16float")


def test_capabilities_and_info_say_what_it_draws_and_where(gl):
    caps, info = gl.capabilities, gl.info()
    assert caps.outputs == {"colour", "float", "gbuffer"} and caps.judged_gbuffer and caps.triangles
    assert caps.shader_language == "glsl" and caps.sample_counts == (1, 4)
    assert info.name == "moderngl" and f"{info.adapter} ({info.driver})" == gl.description
    assert info.versions["moderngl"]


def test_one_plan_draws_every_output_as_the_single_output_calls_do(gl):
    scene = get_scene("multi_object")
    frame = gl.render(gl.plan(scene, SIZE, outputs=("colour", "float", "gbuffer"), samples=4))
    assert gl.last_timing is frame.timing and frame.timing.wall_ms > 0
    assert np.array_equal(frame.image, gl.render(scene, SIZE, msaa=4))
    assert np.array_equal(frame.float_image, gl.render_float(scene, SIZE, msaa=4))
    single = gl.render_gbuffer(scene, SIZE)  # the G-buffer is single-sampled whatever the plan's samples
    for field in ("position", "normal", "facing", "covered", "object_index", "triangle"):
        assert np.array_equal(getattr(frame.gbuffer, field), getattr(single, field)), field


# --- the API differences, one test each (docs/api-differences.md) ---------------------------------


def _asymmetric_scene() -> Scene:
    """A small sphere in the upper left: wrong row order or a wrong projection moves it."""
    from wgpu_lighting.scene.library import KEY_LIGHT, RED_PLASTIC, SPHERE, compose, scale, translate

    model = compose(translate(-0.9, 0.7, 0.0), scale(0.4, 0.4, 0.4))
    return Scene(
        objects=(SceneObject(SPHERE, model=model, material=RED_PLASTIC),),
        lights=(KEY_LIGHT,),
        camera=Camera(eye=(0.0137, 0.0093, 4.0), target=(0.0137, 0.0093, 0.0)),
        background=(0.05, 0.05, 0.08, 1.0),
    )


def test_row_order_opengl_reads_bottom_row_first(gl, wgpu_renderer):
    scene = _asymmetric_scene()
    a, b = wgpu_renderer.render(scene, SIZE), gl.render(scene, SIZE)
    covered = b[..., 0] > 30
    rows = np.nonzero(covered.any(axis=1))[0]
    assert rows.max() < SIZE[1] // 2, "the sphere is in the upper half: row 0 is the top"
    assert compare(a, b).passed
    assert not compare(a, b[::-1]).passed, "without the flip the images disagree"


class _WebGPUDepthGL(gl_backend.GLRenderer):
    """Test only: the OpenGL renderer fed WebGPU's [0, 1] projection."""

    DEPTH_RANGE = "zero_to_one"


def test_depth_range_each_api_needs_its_own_projection(wgpu_renderer):
    # A near plane that cuts the sphere: with WebGPU's matrix OpenGL clips at the wrong depth.
    scene = replace(get_scene("default"), camera=replace(get_scene("default").camera, near=3.3, far=10.0))
    a = wgpu_renderer.render(scene, SIZE)
    gl = get_renderer("moderngl")
    assert compare(a, gl.render(scene, SIZE), background=scene.background).passed
    wrong = _WebGPUDepthGL()
    try:
        result = compare(a, wrong.render(scene, SIZE), background=scene.background)
    finally:
        wrong.close()
    assert not result.passed and result.above_small > 100, result.summary()  # the cut moves: other pixels see inside


def _square(y_edges: tuple[float, float]) -> Scene:
    x0, x1 = -0.375, 0.375
    y0, y1 = y_edges
    positions = np.array([[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]])
    mesh = Mesh(positions, np.array([[0, 1, 2], [0, 2, 3]]), np.tile([0.0, 0.0, 1.0], (4, 1)), "square")
    return Scene(
        objects=(SceneObject(mesh, material=Material(emission=(1.0, 1.0, 1.0))),),
        lights=(DirectionalLight(),),
        camera=Camera(eye=(0.0, 0.0, 2.0), projection="orthographic", ortho_height=2.0),
        background=(0.0, 0.0, 0.0, 1.0),
    )


def test_fill_rule_horizontal_edges_on_pixel_centres_go_to_opposite_sides(gl, wgpu_renderer):
    # 8x8 pixels over [-1, 1]^2: pixel centres at -0.875 + 0.25 k, so y = +-0.375 are centre rows.
    on_centres = _square((-0.375, 0.375))
    a = wgpu_renderer.render(on_centres, (8, 8))[..., 0] > 0
    b = gl.render(on_centres, (8, 8))[..., 0] > 0
    assert np.nonzero(a.any(axis=1))[0].tolist() == [2, 3, 4]  # WebGPU keeps the top edge's row
    assert np.nonzero(b.any(axis=1))[0].tolist() == [3, 4, 5]  # OpenGL the bottom one (its y is up)
    assert (a.any(axis=0) == b.any(axis=0)).all()  # vertical edges: both keep the left one
    # the harness counts such pixels as one-sided coverage, apart from colour differences
    result = compare(
        a[..., None].repeat(4, 2).astype(np.uint8) * 255,
        b[..., None].repeat(4, 2).astype(np.uint8) * 255,
        background=(0, 0, 0, 0),
    )
    assert result.only_a == 3 and result.only_b == 3 and result.max_abs == 0.0
    # off the pixel centres (as every built-in scene's camera offset ensures) they agree
    off = _square((-0.37, 0.38))
    assert np.array_equal(wgpu_renderer.render(off, (8, 8)), gl.render(off, (8, 8)))


def test_fill_rule_in_the_browser_follows_the_api_not_the_rasterizer():
    """One SwiftShader under both browser APIs, and still each API's own rule: Dawn's WebGPU keeps
    the top edge's row as wgpu does, ANGLE's WebGL2 the bottom one as Mesa's OpenGL does (ANGLE
    draws GL's y-up framebuffer on Vulkan and keeps GL's convention)."""
    from wgpu_lighting.backends import get_renderer

    on_centres = _square((-0.375, 0.375))
    rows = {}
    for name in ("browser-webgpu", "browser-webgl2"):
        covered = get_renderer(name).render(on_centres, (8, 8))[..., 0] > 0
        rows[name] = np.nonzero(covered.any(axis=1))[0].tolist()
        assert np.nonzero(covered.any(axis=0))[0].tolist() == [2, 3, 4], name  # the left edge, in both
    assert rows == {"browser-webgpu": [2, 3, 4], "browser-webgl2": [3, 4, 5]}


_FLAT_VS = """#version 330 core
layout(location = 0) in vec2 p;
layout(location = 1) in vec3 c;
flat out vec3 colour;
void main() { gl_Position = vec4(p, 0.0, 1.0); colour = c; }
"""
_FLAT_FS = """#version 330 core
flat in vec3 colour;
out vec4 f;
void main() { f = vec4(colour, 1.0); }
"""


def _flat_triangle_colour(ctx, convention=None) -> tuple[int, int, int]:
    import moderngl

    if convention is not None:
        ctx.provoking_vertex = convention
    program = ctx.program(vertex_shader=_FLAT_VS, fragment_shader=_FLAT_FS)
    data = np.array([[-1, -1, 1, 0, 0], [3, -1, 0, 1, 0], [-1, 3, 0, 0, 1]], dtype="f4")
    vao = ctx.vertex_array(program, [(ctx.buffer(data.tobytes()), "2f 3f", "p", "c")])
    fbo = ctx.framebuffer(color_attachments=[ctx.texture((4, 4), 4)])
    fbo.use()
    ctx.viewport = (0, 0, 4, 4)
    ctx.disable(moderngl.DEPTH_TEST)
    vao.render(moderngl.TRIANGLES)
    return tuple(int(c) for c in np.frombuffer(fbo.read(components=3), np.uint8)[:3])


def test_provoking_vertex_opengl_defaults_to_the_last(gl):
    import moderngl

    fresh = moderngl.create_standalone_context(backend="egl", require=330)
    try:
        with fresh:
            assert _flat_triangle_colour(fresh) == (0, 0, 255), "OpenGL's default: the last vertex"
    finally:
        fresh.release()
    with gl._current() as ctx:  # the renderer switched to WebGPU's convention
        assert _flat_triangle_colour(ctx) == (255, 0, 0)


def test_another_egl_user_leaves_its_context_current():
    import wgpu

    renderer = gl_backend.GLRenderer()
    try:
        wgpu.gpu.enumerate_adapters_sync()  # wgpu's OpenGL adapter makes its own EGL context current
        image = renderer.render(get_scene("default"), (32, 32))  # re-made current before every draw
        assert image[16, 16, 0] > 0
    finally:
        renderer.close()


# --- built-in functions: one expression in GLSL and in WGSL --------------------------------------

_EVAL_VS = (
    "#version 330 core\nvoid main() { vec2 p = vec2((gl_VertexID & 1) * 4 - 1, (gl_VertexID & 2) * 2 - 1);"
    " gl_Position = vec4(p, 0.0, 1.0); }\n"
)
_EVAL_FS = (
    "#version 330 core\nuniform vec4 u;\nout vec4 result;\n{library}\n"
    "void main() {{ result = vec4({expr}, 0.0, 0.0, 0.0); }}\n"
)


def glsl_eval(gl, expr: str, a: float, b: float, library: str = "") -> float:
    """``expr`` of uniforms u.x = a, u.y = b in a fragment shader (no constant folding)."""
    with gl._current() as ctx:
        program = ctx.program(vertex_shader=_EVAL_VS, fragment_shader=_EVAL_FS.format(expr=expr, library=library))
        program["u"].value = (a, b, 0.0, 0.0)
        fbo = ctx.framebuffer(color_attachments=[ctx.texture((1, 1), 4, dtype="f4")])
        fbo.use()
        ctx.viewport = (0, 0, 1, 1)
        ctx.vertex_array(program, []).render(vertices=3)
        return float(np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32)[0])


def wgsl_eval(expr: str, a: float, b: float, library: str = "") -> float:
    """``expr`` of storage values u.x = a, u.y = b in a compute shader on lavapipe."""
    import wgpu

    from wgpu_lighting.backends.wgpu.device import open_gpu

    device = open_gpu().device
    source = (
        f"@group(0) @binding(0) var<storage, read_write> io: array<vec4<f32>, 2>;\n{library}\n"
        f"@compute @workgroup_size(1) fn main() {{ let u = io[0]; io[1] = vec4<f32>({expr}, 0.0, 0.0, 0.0); }}\n"
    )
    pipeline = device.create_compute_pipeline(
        layout="auto", compute={"module": device.create_shader_module(code=source), "entry_point": "main"}
    )
    data = np.array([a, b, 0, 0, 0, 0, 0, 0], dtype=np.float32)
    buffer = device.create_buffer_with_data(data=data, usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
    group = device.create_bind_group(
        layout=pipeline.get_bind_group_layout(0), entries=[{"binding": 0, "resource": {"buffer": buffer}}]
    )
    encoder = device.create_command_encoder()
    compute = encoder.begin_compute_pass()
    compute.set_pipeline(pipeline)
    compute.set_bind_group(0, group)
    compute.dispatch_workgroups(1)
    compute.end()
    device.queue.submit([encoder.finish()])
    return float(np.frombuffer(device.queue.read_buffer(buffer), np.float32)[4])


def test_pow_zero_zero_is_zero_in_both_and_safe_pow_fixes_it(gl):
    assert glsl_eval(gl, "pow(u.x, u.y)", 0.0, 0.0) == 0.0
    assert wgsl_eval("pow(u.x, u.y)", 0.0, 0.0) == 0.0
    glsl_lib, wgsl_lib = glsl_stage.module_text("math"), wgsl_text("math")
    assert glsl_eval(gl, "safe_pow(u.x, u.y)", 0.0, 0.0, glsl_lib) == 1.0
    assert wgsl_eval("safe_pow(u.x, u.y)", 0.0, 0.0, wgsl_lib) == 1.0
    assert np.isnan(glsl_eval(gl, "pow(u.x, u.y)", -0.5, 2.0))
    assert np.isnan(wgsl_eval("pow(u.x, u.y)", -0.5, 2.0))
    assert glsl_eval(gl, "safe_pow(u.x, u.y)", -0.5, 2.0, glsl_lib) == 0.0


def test_glsl_mod_floors_and_wgsl_remainder_truncates(gl):
    assert glsl_eval(gl, "mod(u.x, u.y)", -1.0, 3.0) == 2.0
    assert wgsl_eval("u.x % u.y", -1.0, 3.0) == -1.0
    shaders = [glsl_stage.module_text(n) for n in MIRRORED] + [wgsl_text(n) for n in MIRRORED]
    assert not any(re.search(r"\bmod\s*\(|[^/]%", s) for s in shaders), "no port relies on either"


def test_select_and_the_conditional_operator_take_their_operands_in_opposite_order(gl):
    assert wgsl_eval("select(u.x, u.y, u.x < u.y)", 1.0, 2.0) == 2.0  # select(false_value, true_value, condition)
    assert glsl_eval(gl, "u.x < u.y ? u.y : u.x", 1.0, 2.0) == 2.0


def test_normalize_of_zero_is_nan_in_both(gl):
    assert np.isnan(glsl_eval(gl, "normalize(vec3(u.x, u.y, 0.0)).x", 0.0, 0.0))
    assert np.isnan(wgsl_eval("normalize(vec3<f32>(u.x, u.y, 0.0)).x", 0.0, 0.0))
    lib = glsl_stage.module_text("math")
    assert glsl_eval(gl, "normalize_or_zero(vec3(u.x, u.y, 0.0)).x", 0.0, 0.0, lib) == 0.0


def test_uniform_bytes_are_the_layouts(gl):
    scene = get_scene("lights_all_kinds")
    gl.render(scene, (16, 16))
    with gl._current():
        assert gl._frame.read() == layout.pack_frame(scene, 1.0, "negative_one_to_one")
        assert gl._lights.read() == layout.pack_lights(scene)
        assert gl._objects.read()[: layout.OBJECT.size] == layout.pack_object(scene, scene.objects[0], 0)
    clip = struct.unpack_from("16f", layout.pack_frame(scene, 1.0, "negative_one_to_one"))
    # column 2, row 2 of the projection: (f + n) / (n - f) for OpenGL, f / (n - f) for WebGPU
    n, f = scene.camera.near, scene.camera.far
    assert clip[10] == pytest.approx((f + n) / (n - f), rel=1e-6)


# --- when OpenGL is missing ---------------------------------------------------------------------


def test_missing_egl_says_what_to_install(monkeypatch):
    import moderngl

    def fail(*args, **kwargs):
        raise Exception("eglGetDisplay failed")

    monkeypatch.setattr(moderngl, "create_standalone_context", fail)
    with pytest.raises(BackendUnavailable, match=re.escape(gl_backend.INSTALL_EGL)):
        gl_backend.GLRenderer()


def test_missing_moderngl_says_what_to_install(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "moderngl", None)
    with pytest.raises(BackendUnavailable, match=r"pip install 'wgpu-lighting\[gl\]'"):
        gl_backend.GLRenderer()


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 2**20


def test_dropped_renderers_free_their_contexts():
    # Each context held about 5 MB of driver memory until close(); 40 dropped ones grew RSS by
    # about 200 MB. Now each is freed when the renderer is collected.
    scene = get_scene("default")
    for _ in range(3):
        gl_backend.GLRenderer().render(scene, (32, 32))
    start = _rss_mb()
    for _ in range(40):
        gl_backend.GLRenderer().render(scene, (32, 32))  # never closed
    assert _rss_mb() - start < 40, "measured: 3 MB after the fix, 195 MB before"


def test_with_closes_the_gl_renderer():
    import weakref

    with gl_backend.GLRenderer() as renderer:
        renderer.render(get_scene("default"), (16, 16))
    assert renderer.ctx is None
    with pytest.raises(RenderError, match="closed"):
        renderer.render(get_scene("default"), (16, 16))
    renderer.close()  # twice is fine
    dropped = gl_backend.GLRenderer()
    release, ref = dropped._release, weakref.ref(dropped)
    del dropped
    assert ref() is None and not release.alive, "collected renderers free their context"
