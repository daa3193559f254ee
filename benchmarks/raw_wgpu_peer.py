"""The peers benchmark's raw wgpu-py worker: a plain hand-written WGSL Blinn-Phong shader (one
directional, one point, one spot light, per pixel, no guards), back faces culled as a user culls
a closed mesh (and as the moderngl worker and the Renderer do), each frame read back into numpy.

With ``"fragment": "normal"`` in the job it is the *floor*: the same vertex stage, culling, depth
and readback, and a fragment stage that only writes the normal. That is what rasterizing and
reading back cost on this adapter without any lighting, so every run shows how far the lit
peers are from the rasterizer's own cost.

Run by wgpu_lighting/apps/bench/peers.py: ``python benchmarks/raw_wgpu_peer.py '<job json>'``.
"""

from __future__ import annotations

import time

import numpy as np
from peer_common import START, job, report, time_frames, uniform_bytes, user_uv_sphere

WGSL = """
struct Uniforms {
    clip_from_world: mat4x4<f32>, eye: vec4<f32>,
    dir_direction: vec4<f32>, dir_diffuse: vec4<f32>, dir_specular: vec4<f32>,
    point_position: vec4<f32>, point_attenuation: vec4<f32>, point_diffuse: vec4<f32>, point_specular: vec4<f32>,
    spot_position: vec4<f32>, spot_direction: vec4<f32>, spot_attenuation: vec4<f32>,
    spot_diffuse: vec4<f32>, spot_specular: vec4<f32>,
    ambient: vec4<f32>, diffuse: vec4<f32>, specular: vec4<f32>,
}
@group(0) @binding(0) var<uniform> u: Uniforms;

struct Varying { @builtin(position) clip: vec4<f32>, @location(0) p: vec3<f32>, @location(1) n: vec3<f32> }

@vertex
fn vs(@location(0) p: vec3<f32>, @location(1) n: vec3<f32>) -> Varying {
    return Varying(u.clip_from_world * vec4<f32>(p, 1.0), p, n);
}

fn blinn_phong(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, diffuse: vec3<f32>, specular: vec3<f32>) -> vec3<f32> {
    let n_dot_l = dot(n, l);
    let h = normalize(l + v);
    let highlight = select(0.0, pow(max(dot(n, h), 0.0), u.specular.w), n_dot_l > 0.0);
    return max(n_dot_l, 0.0) * u.diffuse.rgb * diffuse + highlight * u.specular.rgb * specular;
}

@fragment
fn fs(in: Varying) -> @location(0) vec4<f32> {
    let n = normalize(in.n);
    let v = normalize(u.eye.xyz - in.p);
    var colour = u.ambient.rgb + blinn_phong(n, u.dir_direction.xyz, v, u.dir_diffuse.rgb, u.dir_specular.rgb);
    let to_point = u.point_position.xyz - in.p;
    let d = length(to_point);
    let k = u.point_attenuation.xyz;
    colour += blinn_phong(n, to_point / d, v, u.point_diffuse.rgb, u.point_specular.rgb)
        / (k.x + k.y * d + k.z * d * d);
    let to_spot = u.spot_position.xyz - in.p;
    let ds = length(to_spot);
    let ls = to_spot / ds;
    let cos_angle = dot(-ls, u.spot_direction.xyz);
    let ks = u.spot_attenuation.xyz;
    let spot = select(0.0, pow(max(cos_angle, 0.0), u.spot_attenuation.w), cos_angle >= u.spot_direction.w);
    colour += spot * blinn_phong(n, ls, v, u.spot_diffuse.rgb, u.spot_specular.rgb)
        / (ks.x + ks.y * ds + ks.z * ds * ds);
    return vec4<f32>(colour, u.diffuse.a);
}

@fragment
fn fs_floor(in: Varying) -> @location(0) vec4<f32> {
    return vec4<f32>(normalize(in.n) * 0.5 + 0.5, 1.0);
}
"""
FRAGMENT_ENTRY_POINTS = {"lit": "fs", "normal": "fs_floor"}
"""The job's ``fragment``: the lit peer, or the floor that writes only the normal."""


def main() -> None:
    spec = job()
    vertices, indices = user_uv_sphere(spec["rows"], spec["cols"])
    start = time.perf_counter() if spec.get("startup_from") == "mesh" else START
    import wgpu

    adapter = wgpu.gpu.request_adapter_sync(power_preference="high-performance")
    device = adapter.request_device_sync(required_features=[])
    width = height = spec["size"]
    module = device.create_shader_module(code=WGSL)
    vertex_buffer = device.create_buffer_with_data(data=vertices, usage=wgpu.BufferUsage.VERTEX)
    index_buffer = device.create_buffer_with_data(data=indices, usage=wgpu.BufferUsage.INDEX)
    uniforms = device.create_buffer_with_data(data=uniform_bytes(spec["scene"], True), usage=wgpu.BufferUsage.UNIFORM)
    bind_layout = device.create_bind_group_layout(
        entries=[{"binding": 0, "visibility": wgpu.ShaderStage.VERTEX | wgpu.ShaderStage.FRAGMENT, "buffer": {}}]
    )
    bind_group = device.create_bind_group(
        layout=bind_layout, entries=[{"binding": 0, "resource": {"buffer": uniforms}}]
    )
    pipeline = device.create_render_pipeline(
        layout=device.create_pipeline_layout(bind_group_layouts=[bind_layout]),
        vertex={
            "module": module,
            "entry_point": "vs",
            "buffers": [
                {
                    "array_stride": 24,
                    "attributes": [
                        {"format": "float32x3", "offset": 0, "shader_location": 0},
                        {"format": "float32x3", "offset": 12, "shader_location": 1},
                    ],
                }
            ],
        },
        primitive={"topology": "triangle-list", "front_face": "ccw", "cull_mode": "back"},
        depth_stencil={"format": "depth32float", "depth_write_enabled": True, "depth_compare": "less"},
        fragment={
            "module": module,
            "entry_point": FRAGMENT_ENTRY_POINTS[spec.get("fragment", "lit")],
            "targets": [{"format": "rgba8unorm"}],
        },
    )
    colour = device.create_texture(
        size=(width, height, 1),
        format="rgba8unorm",
        usage=wgpu.TextureUsage.RENDER_ATTACHMENT | wgpu.TextureUsage.COPY_SRC,
    )
    depth = device.create_texture(
        size=(width, height, 1), format="depth32float", usage=wgpu.TextureUsage.RENDER_ATTACHMENT
    )
    colour_view, depth_view = colour.create_view(), depth.create_view()
    pitch = (width * 4 + 255) // 256 * 256
    readback = device.create_buffer(size=pitch * height, usage=wgpu.BufferUsage.MAP_READ | wgpu.BufferUsage.COPY_DST)

    def frame() -> np.ndarray:
        encoder = device.create_command_encoder()
        render_pass = encoder.begin_render_pass(
            color_attachments=[
                {"view": colour_view, "clear_value": (0, 0, 0, 1), "load_op": "clear", "store_op": "store"}
            ],
            depth_stencil_attachment={
                "view": depth_view,
                "depth_clear_value": 1.0,
                "depth_load_op": "clear",
                "depth_store_op": "discard",
            },
        )
        render_pass.set_pipeline(pipeline)
        render_pass.set_bind_group(0, bind_group)
        render_pass.set_vertex_buffer(0, vertex_buffer)
        render_pass.set_index_buffer(index_buffer, "uint32")
        render_pass.draw_indexed(indices.size)
        render_pass.end()
        encoder.copy_texture_to_buffer(
            {"texture": colour},
            {"buffer": readback, "bytes_per_row": pitch, "rows_per_image": height},
            (width, height, 1),
        )
        device.queue.submit([encoder.finish()])
        readback.map_sync(wgpu.MapMode.READ)
        rows = np.frombuffer(readback.read_mapped(copy=False), dtype=np.uint8).reshape(height, pitch)
        image = rows[:, : width * 4].reshape(height, width, 4).copy()
        readback.unmap()
        return image

    startup_ms, times, image = time_frames(frame, start, spec["frames"])
    info = adapter.info
    report(startup_ms, times, image, {"wgpu": wgpu.__version__}, f"{info['device']} ({info['backend_type']})")


if __name__ == "__main__":
    main()
