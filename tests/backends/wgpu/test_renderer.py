"""The Renderer as a lasting object: shapes, caching, reuse, MSAA, odd sizes, errors, memory."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from wgpu_lighting.backends.wgpu import readback
from wgpu_lighting.backends.wgpu.renderer import Renderer
from wgpu_lighting.errors import RenderError
from wgpu_lighting.scene import library as scenes
from wgpu_lighting.scene.model import BuiltinMesh, Lighting, Material, Scene, SceneObject

pytestmark = pytest.mark.gpu

SIZE = (96, 80)


def test_image_shape_background_and_top_row_first(renderer):
    scene = replace(scenes.get_scene("default"), background=(0.2, 0.4, 0.6, 1.0))
    image = renderer.render(scene, SIZE)
    assert image.shape == (80, 96, 4) and image.dtype == np.uint8
    assert tuple(image[0, 0]) == (51, 102, 153, 255)
    gbuffer = renderer.render_gbuffer(scene, SIZE)
    assert gbuffer.covered.any() and not gbuffer.covered[0, 0]
    # top row first: view-space y decreases down the rows of covered pixels
    ys = gbuffer.position[..., 1][gbuffer.covered]
    rows = np.nonzero(gbuffer.covered)[0]
    assert np.corrcoef(rows, ys)[0, 1] < -0.9


@pytest.mark.parametrize("size", [(97, 61), (1, 1), (3, 200), (255, 7)])
def test_any_width(renderer, size):
    scene = scenes.get_scene("default")
    image = renderer.render(scene, size)
    assert image.shape == (size[1], size[0], 4)
    gbuffer = renderer.render_gbuffer(scene, size)
    background = np.round(np.array(scene.background) * 255).astype(np.uint8)
    assert (image[~gbuffer.covered] == background).all()
    if size[0] > 8 and size[1] > 8:
        assert gbuffer.covered.any()


def test_readback_padding_is_stripped():
    assert readback.padded_row_bytes(97, 4) == 512
    assert readback.padded_row_bytes(64, 4) == 256
    rows = np.arange(2 * 512, dtype=np.uint8).tobytes()
    image = readback.strip_rows(rows, 97, 2, "rgba8unorm")
    assert image.shape == (2, 97, 4) and image[1, 0, 0] == (512 % 256)


def test_repeated_renders_are_bit_identical(renderer):
    scene = scenes.get_scene("lights_all_kinds")
    first = renderer.render(scene, SIZE)
    for _ in range(3):
        assert np.array_equal(renderer.render(scene, SIZE), first)
    assert np.array_equal(renderer.render(scenes.get_scene("lights_all_kinds"), SIZE), first)


def test_steady_frames_create_nothing(renderer):
    scene = scenes.get_scene("multi_object")
    renderer.render(scene, SIZE)
    before = replace(renderer.stats)
    for _ in range(5):
        renderer.render(scene, SIZE)
    renderer.render(scenes.get_scene("multi_object"), SIZE)  # a rebuilt scene: same meshes, same bytes
    after = renderer.stats
    assert (after.pipelines, after.shader_modules, after.mesh_uploads, after.targets, after.uniform_writes) == (
        before.pipelines,
        before.shader_modules,
        before.mesh_uploads,
        before.targets,
        before.uniform_writes,
    )
    # a change of one light re-writes the lights only
    moved = replace(scene, lights=(replace(scene.lights[0], diffuse=(0.5, 0.5, 0.5)),) + scene.lights[1:])
    renderer.render(moved, SIZE)
    assert renderer.stats.uniform_writes == before.uniform_writes + 1


def test_timing_has_gpu_and_wall_time(renderer):
    renderer.render(scenes.get_scene("default"), SIZE)
    timing = renderer.last_timing
    assert timing.wall_ms > 0
    if renderer.gpu.has_timestamps:
        assert timing.gpu_ms is not None and 0 < timing.gpu_ms < timing.wall_ms * 10


def test_msaa_differs_only_along_edges(renderer):
    scene = scenes.get_scene("multi_object").with_lighting(frequency="per_pixel")
    one = renderer.render(scene, SIZE).astype(int)
    four = renderer.render(scene, SIZE, msaa=4).astype(int)
    difference = np.abs(one - four).max(-1)
    differs = difference > 4
    gbuffer = renderer.render_gbuffer(scene, SIZE)
    index = gbuffer.object_index
    edge = np.zeros_like(differs)
    for axis in (0, 1):
        for shift in (1, -1):
            edge |= np.roll(index, shift, axis=axis) != index
    # inside one object: depth steps (a torus in front of itself) and creases (a flat-shaded cube)
    depth, normal = gbuffer.position[..., 2], gbuffer.normal
    for axis in (0, 1):
        for shift in (1, -1):
            edge |= np.abs(np.roll(depth, shift, axis=axis) - depth) > 0.05
            edge |= np.sum(np.roll(normal, shift, axis=axis) * normal, axis=-1) < 0.95
    # Silhouettes and occlusion edges are smoothed; inside a mesh only pixels on an inner
    # triangle edge change, by a few levels where the colour is steep (two fragments, each lit at the pixel centre).
    assert (differs & edge).sum() > 20
    assert not (differs & ~edge).any()
    assert (difference[~edge] > 0).mean() < 0.25


def test_float_output_is_unclamped(renderer):
    bright = replace(
        scenes.get_scene("default"), lights=(replace(scenes.get_scene("default").lights[0], diffuse=(3.0, 3.0, 3.0)),)
    )
    f32 = renderer.render_float(bright, SIZE)
    f16 = renderer.render_float(bright, SIZE, format="rgba16float")
    assert f32.dtype == np.float32 and f32.shape == (80, 96, 4)
    assert f32[..., :3].max() > 1.5
    assert np.allclose(f16, f32, rtol=2e-3, atol=2e-3)
    assert renderer.render_float(bright, SIZE, format="rgba16float", msaa=4).shape == (80, 96, 4)


def test_mirrored_object_keeps_its_faces(renderer):
    back = Material(ambient=(0.0, 0.0, 0.0), diffuse=(0.0, 0.0, 1.0))
    sphere = SceneObject(
        BuiltinMesh.of("uv_sphere", segments=24, rings=12),
        model=((-1.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0)),
        material=Material(ambient=(0.0, 0.0, 0.0), diffuse=(1.0, 0.0, 0.0)),
        back_material=back,
    )
    scene = Scene(objects=(sphere,), lighting=Lighting(two_sided=True))
    gbuffer = renderer.render_gbuffer(scene, SIZE)
    assert gbuffer.facing[gbuffer.covered].all()
    for frequency in ("per_pixel", "per_vertex"):
        image = renderer.render(scene.with_lighting(frequency=frequency), SIZE)
        assert image[gbuffer.covered][:, 2].max() == 0  # no back material anywhere


@pytest.mark.parametrize("size", [(0, 10), (10, -1), (10.5, 10), "12x", (100000, 10)])
def test_bad_sizes_are_refused(renderer, size):
    with pytest.raises(RenderError):
        renderer.render(scenes.get_scene("default"), size)


def test_bad_options_are_refused(renderer):
    scene = scenes.get_scene("default")
    with pytest.raises(RenderError, match="msaa"):
        renderer.render(scene, SIZE, msaa=2)
    with pytest.raises(RenderError, match="format"):
        renderer.render_float(scene, SIZE, format="rgba8unorm")
    with pytest.raises(RenderError, match="multisampled"):
        renderer.render_float(scene, SIZE, msaa=4)
    limit = renderer.max_texture_dimension
    with pytest.raises(RenderError, match=str(limit)):
        renderer.render(scene, (limit + 1, 4))


def test_a_destroyed_device_raises_instead_of_hanging(renderer):
    from wgpu_lighting.backends.wgpu.device import Gpu

    adapter = renderer.gpu.adapter
    device = adapter.request_device_sync(label="doomed device")
    gpu = Gpu(adapter, device, renderer.gpu.description, renderer.gpu.backend, frozenset())
    doomed = Renderer(gpu=gpu)
    doomed.render(scenes.get_scene("default"), (32, 32))
    device.destroy()
    with pytest.raises(RenderError):
        doomed.render(scenes.get_scene("default"), (32, 32))
    with pytest.raises(RenderError, match="closed"):
        doomed.render(scenes.get_scene("default"), (32, 32))


def _rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096


def test_a_thousand_renders_do_not_grow_memory(renderer):
    scene = scenes.get_scene("default")
    for _ in range(50):
        renderer.render(scene, (64, 64))
    start = _rss_bytes()
    for _ in range(1000):
        renderer.render(scene, (64, 64))
    assert _rss_bytes() - start < 50 * 2**20


# --- a bad scene, closing, sharing (issue 12, items 3, 11 and 12) -----------------------------


def _with_mesh_file(path) -> Scene:
    from wgpu_lighting.scene.model import MeshFile

    base = scenes.get_scene("default")
    return replace(base, objects=(replace(base.objects[0], mesh=MeshFile(str(path))),))


def test_a_bad_mesh_raises_scene_error_and_the_renderer_goes_on(tmp_path):
    # SceneError comes from wgpu_lighting, whose name starts with "wgpu": it is not a GPU failure.
    from wgpu_lighting.errors import SceneError

    nan_obj = tmp_path / "nan.obj"
    nan_obj.write_text("v 0 0 0\nv nan 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n")
    missing, nan = _with_mesh_file(tmp_path / "missing.obj"), _with_mesh_file(nan_obj)
    good = scenes.get_scene("default")
    with Renderer() as fresh:
        expected = fresh.render(good, (32, 32))
        calls = [
            lambda scene: fresh.render(scene, (32, 32)),
            lambda scene: fresh.render_float(scene, (32, 32)),
            lambda scene: fresh.render_gbuffer(scene, (32, 32)),
            lambda scene: fresh.vertex_values(scene),
        ]
        for call in calls:
            with pytest.raises(SceneError, match="missing.obj' does not exist"):
                call(missing)
            assert np.array_equal(fresh.render(good, (32, 32)), expected)
        with pytest.raises(SceneError, match="nan.obj': vertex 2 is NaN"):
            fresh.render(nan, (32, 32))
        assert np.array_equal(fresh.render(good, (32, 32)), expected)


def test_with_closes_the_renderer():
    with Renderer() as fresh:
        fresh.render(scenes.get_scene("default"), (16, 16))
    with pytest.raises(RenderError, match="closed"):
        fresh.render(scenes.get_scene("default"), (16, 16))
    fresh.close()  # twice is fine


def test_an_rgba16float_gbuffer_where_rgba32float_cannot_be_rendered(renderer):
    scene = scenes.get_scene("multi_object")
    full = renderer.render_gbuffer(scene, SIZE)
    half = renderer.render_gbuffer(scene, SIZE, format="rgba16float")
    assert np.array_equal(full.covered, half.covered) and np.array_equal(full.object_index, half.object_index)
    assert np.array_equal(full.facing, half.facing)
    assert np.abs(full.position - half.position)[full.covered].max() < 1e-2
    assert renderer.can_render("rgba32float") and renderer.can_render("rgba16float")
    with pytest.raises(RenderError, match="format"):
        renderer.render_gbuffer(scene, SIZE, format="rgba8unorm")
