"""The peers benchmark's moderngl worker: a plain GLSL 330 Blinn-Phong shader (the same lights as
raw_wgpu_peer.py), set up as a moderngl user sets it up for a closed mesh: depth test and back faces
culled (counter-clockwise front faces, as the Renderer's cull = "auto" decides for this sphere), a
headless EGL context on llvmpipe, each frame read back into numpy (bottom row first, as OpenGL reads).

Run by wgpu_lighting/apps/bench/peers.py: ``python benchmarks/moderngl_peer.py '<job json>'``.
"""

from __future__ import annotations

import time

import numpy as np
from peer_common import START, job, report, time_frames, uniform_bytes, user_uv_sphere

UNIFORMS = """layout(std140) uniform U {
    mat4 clip_from_world; vec4 eye;
    vec4 dir_direction; vec4 dir_diffuse; vec4 dir_specular;
    vec4 point_position; vec4 point_attenuation; vec4 point_diffuse; vec4 point_specular;
    vec4 spot_position; vec4 spot_direction; vec4 spot_attenuation; vec4 spot_diffuse; vec4 spot_specular;
    vec4 ambient; vec4 diffuse; vec4 specular;
} u;
"""
"""The one uniform block both stages declare: the layout uniform_bytes packs."""
VERTEX = (
    "#version 330 core\n"
    + UNIFORMS
    + """in vec3 p_in; in vec3 n_in;
out vec3 p; out vec3 n;
void main() { p = p_in; n = n_in; gl_Position = u.clip_from_world * vec4(p_in, 1.0); }
"""
)
FRAGMENT = (
    "#version 330 core\n"
    + UNIFORMS
    + """in vec3 p; in vec3 n;
out vec4 colour_out;
vec3 blinn_phong(vec3 n, vec3 l, vec3 v, vec3 diffuse, vec3 specular) {
    float n_dot_l = dot(n, l);
    vec3 h = normalize(l + v);
    float highlight = n_dot_l > 0.0 ? pow(max(dot(n, h), 0.0), u.specular.w) : 0.0;
    return max(n_dot_l, 0.0) * u.diffuse.rgb * diffuse + highlight * u.specular.rgb * specular;
}
void main() {
    vec3 n = normalize(n);
    vec3 v = normalize(u.eye.xyz - p);
    vec3 colour = u.ambient.rgb + blinn_phong(n, u.dir_direction.xyz, v, u.dir_diffuse.rgb, u.dir_specular.rgb);
    vec3 to_point = u.point_position.xyz - p;
    float d = length(to_point);
    vec3 k = u.point_attenuation.xyz;
    colour += blinn_phong(n, to_point / d, v, u.point_diffuse.rgb, u.point_specular.rgb)
        / (k.x + k.y * d + k.z * d * d);
    vec3 to_spot = u.spot_position.xyz - p;
    float ds = length(to_spot);
    vec3 ls = to_spot / ds;
    float cos_angle = dot(-ls, u.spot_direction.xyz);
    vec3 ks = u.spot_attenuation.xyz;
    float spot = cos_angle >= u.spot_direction.w ? pow(max(cos_angle, 0.0), u.spot_attenuation.w) : 0.0;
    colour += spot * blinn_phong(n, ls, v, u.spot_diffuse.rgb, u.spot_specular.rgb)
        / (ks.x + ks.y * ds + ks.z * ds * ds);
    colour_out = vec4(colour, u.diffuse.a);
}
"""
)


def main() -> None:
    spec = job()
    vertices, indices = user_uv_sphere(spec["rows"], spec["cols"])
    start = time.perf_counter() if spec.get("startup_from") == "mesh" else START
    import moderngl

    ctx = moderngl.create_standalone_context(backend="egl")
    ctx.front_face, ctx.cull_face = "ccw", "back"
    width = height = spec["size"]
    program = ctx.program(vertex_shader=VERTEX, fragment_shader=FRAGMENT)
    uniforms = ctx.buffer(uniform_bytes(spec["scene"], False))
    program["U"].binding = 0
    vao = ctx.vertex_array(
        program, [(ctx.buffer(vertices.tobytes()), "3f 3f", "p_in", "n_in")], index_buffer=ctx.buffer(indices.tobytes())
    )
    fbo = ctx.framebuffer(
        color_attachments=[ctx.texture((width, height), 4)], depth_attachment=ctx.depth_renderbuffer((width, height))
    )

    def frame() -> np.ndarray:
        fbo.use()
        ctx.enable_only(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        fbo.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
        uniforms.bind_to_uniform_block(0)
        vao.render(moderngl.TRIANGLES)
        return np.frombuffer(fbo.read(components=4), dtype=np.uint8).reshape(height, width, 4)[::-1].copy()

    startup_ms, times, image = time_frames(frame, start, spec["frames"])
    info = ctx.info
    report(
        startup_ms,
        times,
        image,
        {"moderngl": moderngl.__version__},
        f"{info['GL_RENDERER']} (OpenGL {info['GL_VERSION']})",
    )


if __name__ == "__main__":
    main()
