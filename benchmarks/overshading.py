"""Overshading on this adapter, and whether shading each pixel once would pay (issue 27).

The peers' seamed sphere (benchmarks/peer_common.py) covers the same ~150k pixels of a 512x512
image at every tessellation, so what changes from row to row is only the triangles' size. For each
tessellation this prints, in raw wgpu with the peers' own hand-written shaders:

- the fragment-shader invocations the lit pass runs (a pipeline-statistics query, wgpu-native's
  ``pipeline-statistics-query`` feature) per covered pixel (pixels the image shows lit), with the
  covered pixels per camera-facing triangle beside it;
- the steady frame (median of alternating rounds) of ``forward`` (the raw peer's lit pass),
  ``floor`` (its normal-only fragment stage: rasterizing and reading back, no lighting), and three
  ways of lighting each covered pixel once. Each starts with a visibility pass writing only the
  triangle + 1 (r32uint, flat, no other varyings): ``visibility`` from
  ``@builtin(primitive_index)``, ``visibility_unindexed`` and ``visibility_fragment`` from the mesh
  drawn unindexed (the vertex index over three, as wgsl/triangle_index.wgsl does). Then a resolve
  rebuilds P and N from the triangle's three vertices (barycentrics from the pixel's ray,
  perspective-correct by construction) and lights the pixel with the same Blinn-Phong function:
  a compute pass into an rgba8unorm storage texture (the first two), or a fragment stage over one
  triangle covering the image, writing the colour attachment (``visibility_fragment``); every
  image is read back the same way;
- the largest difference of the visibility images from the forward one (8-bit levels), so the
  prototypes are known to draw the same picture.

Lighting here is in world space as in the raw peer (the Renderer lights in view space); the
prototype answers the cost question only. ``--renderer`` adds the Renderer's lit frame and its
own floor (``per_pixel.wgsl`` overridden to write the normal) on the same sphere.

Run: ``.venv/bin/python benchmarks/overshading.py [--renderer]`` (``--sizes 16,32 250,500`` to
choose the tessellations, rows,cols).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import statistics
import time

import numpy as np
from peer_common import uniform_bytes, user_uv_sphere
from raw_wgpu_peer import WGSL as PEER_WGSL

from wgpu_lighting.apps.bench.peers import peers_scene, scene_numbers
from wgpu_lighting.apps.bench.peers import user_uv_sphere as mesh_sphere

VISIBILITY_WGSL = """
@vertex
fn vs_visibility(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> {
    return u.clip_from_world * vec4<f32>(p, 1.0);
}

@fragment
fn fs_visibility(@builtin(primitive_index) triangle: u32) -> @location(0) u32 {
    return triangle + 1u;
}
"""

UNINDEXED_VISIBILITY_WGSL = """
// Without primitive_index: the mesh drawn unindexed (three vertices a triangle, in index order),
// so the vertex index over three is the triangle, passed flat (as wgsl/triangle_index.wgsl does).
struct TriangleVarying { @builtin(position) clip: vec4<f32>, @location(0) @interpolate(flat) triangle: u32 }

@vertex
fn vs_visibility(@location(0) p: vec3<f32>, @builtin(vertex_index) vertex: u32) -> TriangleVarying {
    return TriangleVarying(u.clip_from_world * vec4<f32>(p, 1.0), vertex / 3u);
}

@fragment
fn fs_visibility(in: TriangleVarying) -> @location(0) u32 {
    return in.triangle + 1u;
}
"""

RESOLVE_WGSL = """
struct Resolve { world_from_clip: mat4x4<f32>, width: u32, height: u32 }
@group(1) @binding(0) var visibility: texture_2d<u32>;
@group(1) @binding(1) var<storage, read> vertices: array<f32>;   // 6 floats a vertex: p, n
@group(1) @binding(2) var<storage, read> indices: array<u32>;
@group(1) @binding(3) var<uniform> resolve: Resolve;
@group(1) @binding(4) var output: texture_storage_2d<rgba8unorm, write>;

fn vertex_p(i: u32) -> vec3<f32> {
    return vec3<f32>(vertices[6u * i], vertices[6u * i + 1u], vertices[6u * i + 2u]);
}
fn vertex_n(i: u32) -> vec3<f32> {
    return vec3<f32>(vertices[6u * i + 3u], vertices[6u * i + 4u], vertices[6u * i + 5u]);
}

fn unproject(ndc: vec3<f32>) -> vec3<f32> {
    let h = resolve.world_from_clip * vec4<f32>(ndc, 1.0);
    return h.xyz / h.w;
}

// The colour of one pixel from the visibility image: background where no triangle won.
fn resolve_pixel(pixel: vec2<u32>) -> vec4<f32> {
    let stored = textureLoad(visibility, pixel, 0).r;
    if (stored == 0u) {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    let t = stored - 1u;
    let i0 = indices[3u * t]; let i1 = indices[3u * t + 1u]; let i2 = indices[3u * t + 2u];
    let a = vertex_p(i0); let b = vertex_p(i1); let c = vertex_p(i2);
    // The pixel centre's ray, from the near plane to the far plane (WebGPU NDC: y up, z in [0, 1]).
    let ndc_xy = vec2<f32>((f32(pixel.x) + 0.5) / f32(resolve.width) * 2.0 - 1.0,
                           1.0 - (f32(pixel.y) + 0.5) / f32(resolve.height) * 2.0);
    let origin = unproject(vec3<f32>(ndc_xy, 0.0));
    let direction = unproject(vec3<f32>(ndc_xy, 1.0)) - origin;
    // Moller-Trumbore: the ray's barycentrics on the triangle's plane.
    let e1 = b - a; let e2 = c - a;
    let q = cross(direction, e2);
    let det = dot(e1, q);
    let s = origin - a;
    let w1 = dot(s, q) / det;
    let r = cross(s, e1);
    let w2 = dot(direction, r) / det;
    let w0 = 1.0 - w1 - w2;
    let p = w0 * a + w1 * b + w2 * c;
    let n_sum = w0 * vertex_n(i0) + w1 * vertex_n(i1) + w2 * vertex_n(i2);
    return clamp(lit(p, n_sum), vec4<f32>(0.0), vec4<f32>(1.0));
}

@compute @workgroup_size(8, 8)
fn cs_resolve(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x < resolve.width && id.y < resolve.height) {
        textureStore(output, id.xy, resolve_pixel(id.xy));
    }
}

// The same resolve as a fragment stage over one triangle covering the image: llvmpipe's
// fragment path (whole 4x4 blocks, the colour attachment written directly) instead of compute.
@vertex
fn vs_full_screen(@builtin(vertex_index) vertex: u32) -> @builtin(position) vec4<f32> {
    let corner = vec2<f32>(f32((vertex << 1u) & 2u), f32(vertex & 2u));
    return vec4<f32>(corner * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs_resolve(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    return resolve_pixel(vec2<u32>(position.xy));
}
"""


def lit_function(peer_wgsl: str) -> str:
    """The peer's fragment lighting as a function of (P, N): the same statements as its ``fs``."""
    body = peer_wgsl.split("fn fs(in: Varying) -> @location(0) vec4<f32> {", 1)[1].split("\n}\n", 1)[0]
    body = body.replace("in.n", "n_in").replace("in.p", "p_in")
    return f"fn lit(p_in: vec3<f32>, n_in: vec3<f32>) -> vec4<f32> {{{body}\n}}\n"


class Bench:
    def __init__(self, rows: int, cols: int, size: int):
        import wgpu
        from wgpu.backends.wgpu_native import extras

        self.wgpu, self.extras = wgpu, extras
        self.size = size
        self.vertices, self.indices = user_uv_sphere(rows, cols)
        numbers = scene_numbers(peers_scene(mesh_sphere(2, 4)))  # the lights, material and camera only
        adapter = wgpu.gpu.request_adapter_sync(power_preference="high-performance")
        self.device = device = adapter.request_device_sync(
            required_features=["primitive-index", "pipeline-statistics-query"]
        )
        uniform_data = uniform_bytes(numbers, True)
        clip_from_world = np.frombuffer(uniform_data[:64], dtype=np.float32).reshape(4, 4).T.astype(np.float64)
        usage = wgpu.BufferUsage
        self.vertex_buffer = device.create_buffer_with_data(data=self.vertices, usage=usage.VERTEX | usage.STORAGE)
        self.index_buffer = device.create_buffer_with_data(data=self.indices, usage=usage.INDEX | usage.STORAGE)
        uniforms = device.create_buffer_with_data(data=uniform_data, usage=usage.UNIFORM)
        resolve_record = np.zeros(20, dtype=np.float32)
        resolve_record[:16] = np.linalg.inv(clip_from_world).T.reshape(-1)
        resolve_record[16:18].view(np.uint32)[:] = (size, size)
        resolve_uniform = device.create_buffer_with_data(data=resolve_record.tobytes(), usage=usage.UNIFORM)

        both = wgpu.ShaderStage.VERTEX | wgpu.ShaderStage.FRAGMENT | wgpu.ShaderStage.COMPUTE
        self.group0_layout = device.create_bind_group_layout(entries=[{"binding": 0, "visibility": both, "buffer": {}}])
        self.group0 = device.create_bind_group(
            layout=self.group0_layout, entries=[{"binding": 0, "resource": {"buffer": uniforms}}]
        )
        peer = device.create_shader_module(code=PEER_WGSL)
        visibility = device.create_shader_module(
            code="enable primitive_index;\n" + PEER_WGSL.split("struct Varying")[0] + VISIBILITY_WGSL
        )
        resolve = device.create_shader_module(
            code=PEER_WGSL.split("struct Varying")[0]  # the uniform block and its binding
            + "fn blinn_phong"
            + PEER_WGSL.split("fn blinn_phong", 1)[1].split("@fragment")[0]
            + lit_function(PEER_WGSL)
            + RESOLVE_WGSL
        )
        layout0 = device.create_pipeline_layout(bind_group_layouts=[self.group0_layout])
        self.forward = self._render_pipeline(layout0, peer, "vs", "fs", "rgba8unorm", with_normal=True)
        self.floor = self._render_pipeline(layout0, peer, "vs", "fs_floor", "rgba8unorm", with_normal=True)
        self.visibility = self._render_pipeline(
            layout0, visibility, "vs_visibility", "fs_visibility", "r32uint", with_normal=False
        )
        unindexed = device.create_shader_module(code=PEER_WGSL.split("struct Varying")[0] + UNINDEXED_VISIBILITY_WGSL)
        self.unindexed_visibility = self._render_pipeline(
            layout0, unindexed, "vs_visibility", "fs_visibility", "r32uint", with_normal=False
        )
        self.unindexed_vertices = device.create_buffer_with_data(
            data=np.ascontiguousarray(self.vertices[self.indices.reshape(-1)]), usage=usage.VERTEX
        )

        texture_usage = wgpu.TextureUsage
        self.colour = device.create_texture(
            size=(size, size, 1),
            format="rgba8unorm",
            usage=texture_usage.RENDER_ATTACHMENT | texture_usage.COPY_SRC | texture_usage.STORAGE_BINDING,
        )
        self.ids = device.create_texture(
            size=(size, size, 1),
            format="r32uint",
            usage=texture_usage.RENDER_ATTACHMENT | texture_usage.TEXTURE_BINDING,
        )
        self.depth = device.create_texture(
            size=(size, size, 1), format="depth32float", usage=texture_usage.RENDER_ATTACHMENT
        )
        group1_layout = device.create_bind_group_layout(
            entries=[
                {"binding": 0, "visibility": wgpu.ShaderStage.COMPUTE, "texture": {"sample_type": "uint"}},
                {"binding": 1, "visibility": wgpu.ShaderStage.COMPUTE, "buffer": {"type": "read-only-storage"}},
                {"binding": 2, "visibility": wgpu.ShaderStage.COMPUTE, "buffer": {"type": "read-only-storage"}},
                {"binding": 3, "visibility": wgpu.ShaderStage.COMPUTE, "buffer": {}},
                {
                    "binding": 4,
                    "visibility": wgpu.ShaderStage.COMPUTE,
                    "storage_texture": {"access": "write-only", "format": "rgba8unorm"},
                },
            ]
        )
        self.group1 = device.create_bind_group(
            layout=group1_layout,
            entries=[
                {"binding": 0, "resource": self.ids.create_view()},
                {"binding": 1, "resource": {"buffer": self.vertex_buffer}},
                {"binding": 2, "resource": {"buffer": self.index_buffer}},
                {"binding": 3, "resource": {"buffer": resolve_uniform}},
                {"binding": 4, "resource": self.colour.create_view()},
            ],
        )
        fragment_layout = device.create_bind_group_layout(
            entries=[
                {"binding": 0, "visibility": wgpu.ShaderStage.FRAGMENT, "texture": {"sample_type": "uint"}},
                {"binding": 1, "visibility": wgpu.ShaderStage.FRAGMENT, "buffer": {"type": "read-only-storage"}},
                {"binding": 2, "visibility": wgpu.ShaderStage.FRAGMENT, "buffer": {"type": "read-only-storage"}},
                {"binding": 3, "visibility": wgpu.ShaderStage.FRAGMENT, "buffer": {}},
            ]
        )  # no storage texture: the colour attachment is the output
        self.fragment_group = device.create_bind_group(
            layout=fragment_layout,
            entries=[
                {"binding": 0, "resource": self.ids.create_view()},
                {"binding": 1, "resource": {"buffer": self.vertex_buffer}},
                {"binding": 2, "resource": {"buffer": self.index_buffer}},
                {"binding": 3, "resource": {"buffer": resolve_uniform}},
            ],
        )
        self.fragment_resolve = device.create_render_pipeline(
            layout=device.create_pipeline_layout(bind_group_layouts=[self.group0_layout, fragment_layout]),
            vertex={"module": resolve, "entry_point": "vs_full_screen", "buffers": []},
            primitive={"topology": "triangle-list"},
            fragment={"module": resolve, "entry_point": "fs_resolve", "targets": [{"format": "rgba8unorm"}]},
        )
        self.resolve = device.create_compute_pipeline(
            layout=device.create_pipeline_layout(bind_group_layouts=[self.group0_layout, group1_layout]),
            compute={"module": resolve, "entry_point": "cs_resolve"},
        )
        self.pitch = (size * 4 + 255) // 256 * 256
        self.readback = device.create_buffer(size=self.pitch * size, usage=usage.MAP_READ | usage.COPY_DST)
        self.statistics = extras.create_statistics_query_set(
            device, count=1, statistics=["fragment-shader-invocations"]
        )
        self.statistics_buffer = device.create_buffer(size=256, usage=usage.QUERY_RESOLVE | usage.COPY_SRC)

    def _render_pipeline(self, layout, module, vs: str, fs: str, fmt: str, with_normal: bool):
        attributes = [{"format": "float32x3", "offset": 0, "shader_location": 0}]
        if with_normal:
            attributes.append({"format": "float32x3", "offset": 12, "shader_location": 1})
        return self.device.create_render_pipeline(
            layout=layout,
            vertex={"module": module, "entry_point": vs, "buffers": [{"array_stride": 24, "attributes": attributes}]},
            primitive={"topology": "triangle-list", "front_face": "ccw", "cull_mode": "back"},
            depth_stencil={"format": "depth32float", "depth_write_enabled": True, "depth_compare": "less"},
            fragment={"module": module, "entry_point": fs, "targets": [{"format": fmt}]},
        )

    def _raster(self, encoder, pipeline, target, count_invocations: bool, indexed: bool = True) -> None:
        render_pass = encoder.begin_render_pass(
            color_attachments=[
                {"view": target.create_view(), "clear_value": (0, 0, 0, 1), "load_op": "clear", "store_op": "store"}
            ],
            depth_stencil_attachment={
                "view": self.depth.create_view(),
                "depth_clear_value": 1.0,
                "depth_load_op": "clear",
                "depth_store_op": "discard",
            },
        )
        if count_invocations:
            with contextlib.redirect_stdout(io.StringIO()):  # extras' begin prints its argument
                self.extras.begin_pipeline_statistics_query(render_pass, self.statistics, 0)
        render_pass.set_pipeline(pipeline)
        render_pass.set_bind_group(0, self.group0)
        if indexed:
            render_pass.set_vertex_buffer(0, self.vertex_buffer)
            render_pass.set_index_buffer(self.index_buffer, "uint32")
            render_pass.draw_indexed(self.indices.size)
        else:
            render_pass.set_vertex_buffer(0, self.unindexed_vertices)
            render_pass.draw(self.indices.size)
        if count_invocations:
            self.extras.end_pipeline_statistics_query(render_pass)
        render_pass.end()

    def frame(self, mode: str, count_invocations: bool = False) -> tuple[np.ndarray, int]:
        encoder = self.device.create_command_encoder()
        if mode == "visibility_fragment":
            self._raster(encoder, self.unindexed_visibility, self.ids, count_invocations, indexed=False)
            render_pass = encoder.begin_render_pass(
                color_attachments=[
                    {
                        "view": self.colour.create_view(),
                        "clear_value": (0, 0, 0, 1),
                        "load_op": "clear",
                        "store_op": "store",
                    }
                ]
            )
            render_pass.set_pipeline(self.fragment_resolve)
            render_pass.set_bind_group(0, self.group0)
            render_pass.set_bind_group(1, self.fragment_group)
            render_pass.draw(3)
            render_pass.end()
        elif mode in ("visibility", "visibility_unindexed"):
            if mode == "visibility":
                self._raster(encoder, self.visibility, self.ids, count_invocations)
            else:
                self._raster(encoder, self.unindexed_visibility, self.ids, count_invocations, indexed=False)
            compute = encoder.begin_compute_pass()
            compute.set_pipeline(self.resolve)
            compute.set_bind_group(0, self.group0)
            compute.set_bind_group(1, self.group1)
            compute.dispatch_workgroups(-(-self.size // 8), -(-self.size // 8))
            compute.end()
        else:
            self._raster(encoder, self.forward if mode == "forward" else self.floor, self.colour, count_invocations)
        encoder.copy_texture_to_buffer(
            {"texture": self.colour},
            {"buffer": self.readback, "bytes_per_row": self.pitch, "rows_per_image": self.size},
            (self.size, self.size, 1),
        )
        if count_invocations:
            encoder.resolve_query_set(self.statistics, 0, 1, self.statistics_buffer, 0)
        self.device.queue.submit([encoder.finish()])
        self.readback.map_sync(self.wgpu.MapMode.READ)
        rows = np.frombuffer(self.readback.read_mapped(copy=False), dtype=np.uint8).reshape(self.size, self.pitch)
        image = rows[:, : self.size * 4].reshape(self.size, self.size, 4).copy()
        self.readback.unmap()
        invocations = 0
        if count_invocations:
            invocations = int(np.frombuffer(self.device.queue.read_buffer(self.statistics_buffer, 0, 8), np.uint64)[0])
        return image, invocations


RENDERER_FLOOR_WGSL = """
@fragment
fn fs_per_pixel(in: PixelVarying) -> @location(0) vec4<f32> {
    return vec4<f32>(normalize(in.n_view) * 0.5 + 0.5, 1.0);
}
"""
"""per_pixel.wgsl for the Renderer's own floor: its vertex stage, culling, targets and readback,
a fragment stage that writes only the normal."""


class RendererSides:
    """The Renderer on the same sphere (``--renderer``): its lit frame and its own floor, so the
    lighting's cost over the rasterizer's can be read against the triangles' size for our
    pipeline too (the full GL equation with its guards, lit in view space)."""

    def __init__(self, rows: int, cols: int, size: int):
        from wgpu_lighting.backends.wgpu.renderer import Renderer

        self.scene = peers_scene(mesh_sphere(rows, cols))
        self.size = (size, size)
        self.lit = Renderer()
        self.floor = Renderer(overrides={"per_pixel": RENDERER_FLOOR_WGSL})

    def frame(self, mode: str) -> np.ndarray:
        return (self.lit if mode == "renderer" else self.floor).render(self.scene, self.size)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", nargs="+", default=["16,32", "64,128", "125,250", "250,500", "500,1000"])
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--rounds", type=int, default=12)
    parser.add_argument("--renderer", action="store_true", help="also time the Renderer, lit and its own floor")
    args = parser.parse_args()
    modes: tuple[str, ...] = ("forward", "floor", "visibility", "visibility_unindexed", "visibility_fragment")
    if args.renderer:
        modes += ("renderer", "renderer_floor")
    print(
        f"{'triangles':>10} {'px/tri':>7} {'fs/px':>6} | " + " ".join(f"{m:>10}" for m in modes) + " | vis-fwd max diff"
    )
    for text in args.sizes:
        rows, cols = (int(v) for v in text.split(","))
        bench = Bench(rows, cols, args.size)
        forward_image, invocations = bench.frame("forward", count_invocations=True)
        covered = int((forward_image[..., :3].max(axis=-1) > 0).sum())
        visibility_image, _ = bench.frame("visibility")
        others = [bench.frame(mode)[0] for mode in ("visibility_unindexed", "visibility_fragment")]
        diff = max(
            int(np.abs(forward_image.astype(int) - image.astype(int)).max()) for image in [visibility_image, *others]
        )
        sides = RendererSides(rows, cols, args.size) if args.renderer else None
        draws = {mode: (sides if mode.startswith("renderer") else bench) for mode in modes}

        def draw(mode: str, draws=draws) -> None:
            draws[mode].frame(mode)

        times: dict[str, list[float]] = {m: [] for m in modes}
        for mode in modes:
            draw(mode)
        for _ in range(args.rounds):
            for mode in modes:
                start = time.perf_counter()
                draw(mode)
                times[mode].append((time.perf_counter() - start) * 1e3)
        front_triangles = bench.indices.shape[0] / 2  # about half the sphere faces the camera
        print(
            f"{bench.indices.shape[0]:>10} {covered / front_triangles:>7.2f} {invocations / covered:>6.2f} | "
            + " ".join(f"{statistics.median(times[m]):>8.1f}ms" for m in modes)
            + f" | {diff}",
            flush=True,
        )


if __name__ == "__main__":
    main()
