"""What the peers benchmark's hand-written workers share (wgpu_lighting/apps/bench/peers.py runs
them, one fresh process per run): the job read from the command line, a look-at camera and a
perspective matrix in numpy, the uniform block's bytes, and the report written back as JSON.

The uniform block (std140 and WGSL alike: 4x4 floats, then vec4s), world space:
clip_from_world, eye, then directional (direction, diffuse, specular), point (position,
attenuation k0 k1 k2, diffuse, specular), spot (position, direction + cos cutoff, attenuation +
exponent, diffuse, specular), material (a_m * a_s, diffuse, specular + shininess).
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable

import numpy as np

START = time.perf_counter()  # the worker's clock starts before wgpu or moderngl is imported


def job() -> dict:
    return json.loads(sys.argv[1])


def user_uv_sphere(rows: int, cols: int) -> tuple[np.ndarray, np.ndarray]:
    """The same seamed sphere as wgpu_lighting.apps.bench.peers.user_uv_sphere, as interleaved
    float32 (position, normal) and uint32 indices."""
    theta = np.linspace(0.0, np.pi, rows + 1)
    phi = np.linspace(0.0, 2.0 * np.pi, cols + 1)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    n = np.stack([np.sin(t) * np.cos(p), np.cos(t), -np.sin(t) * np.sin(p)], axis=-1).reshape(-1, 3)
    corner = (np.arange(rows)[:, None] * (cols + 1) + np.arange(cols)[None, :]).reshape(-1)
    a, b, c, d = corner, corner + cols + 1, corner + cols + 2, corner + 1
    indices = np.concatenate([np.stack([a, b, c], axis=-1), np.stack([a, c, d], axis=-1)]).astype(np.uint32)
    return np.hstack([n, n]).astype(np.float32), indices


def clip_from_world(scene: dict, zero_to_one: bool) -> np.ndarray:
    eye, target, up = (np.array(scene["camera"][k], dtype=np.float64) for k in ("eye", "target", "up"))
    f = target - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    view = np.identity(4)
    view[0, :3], view[1, :3], view[2, :3] = s, u, -f
    view[:3, 3] = -view[:3, :3] @ eye
    near, far, fov = scene["camera"]["near"], scene["camera"]["far"], scene["camera"]["fov_y"]
    g = 1.0 / np.tan(np.radians(fov) / 2.0)
    projection = np.zeros((4, 4))
    projection[0, 0] = g / scene["aspect"]
    projection[1, 1] = g
    projection[3, 2] = -1.0
    if zero_to_one:  # WebGPU: depth in [0, 1]
        projection[2, 2], projection[2, 3] = far / (near - far), near * far / (near - far)
    else:  # OpenGL: depth in [-1, 1]
        projection[2, 2], projection[2, 3] = (far + near) / (near - far), 2.0 * far * near / (near - far)
    return projection @ view


def uniform_bytes(scene: dict, zero_to_one: bool) -> bytes:
    d, p, s, m = scene["directional"], scene["point"], scene["spot"], scene["material"]
    direction = np.array(d["direction"]) / np.linalg.norm(d["direction"])
    spot_axis = np.array(s["spot_direction"]) / np.linalg.norm(s["spot_direction"])
    rows = [
        list(direction) + [0.0], d["diffuse"] + [0.0], d["specular"] + [0.0],
        p["position"] + [1.0], p["attenuation"] + [0.0], p["diffuse"] + [0.0], p["specular"] + [0.0],
        s["position"] + [1.0], list(spot_axis) + [np.cos(np.radians(s["spot_cutoff"]))],
        s["attenuation"] + [s["spot_exponent"]], s["diffuse"] + [0.0], s["specular"] + [0.0],
        [a * g for a, g in zip(m["ambient"], scene["global_ambient"], strict=True)] + [0.0],
        m["diffuse"] + [1.0], m["specular"] + [m["shininess"]],
    ]  # fmt: skip
    matrix = clip_from_world(scene, zero_to_one).T.reshape(-1)  # column-major
    eye = list(scene["camera"]["eye"]) + [1.0]
    return np.concatenate([matrix, eye, np.array(rows).reshape(-1)]).astype(np.float32).tobytes()


def time_frames(frame: Callable[[], np.ndarray], start: float, frames: int) -> tuple[float, list[float], np.ndarray]:
    """(start-up ms to the first image, each later frame's ms, the last image) of a peer's
    ``frame()``: one first frame, then ``frames`` timed ones."""
    image = frame()
    startup_ms = (time.perf_counter() - start) * 1e3
    times = []
    for _ in range(frames):
        t = time.perf_counter()
        image = frame()
        times.append((time.perf_counter() - t) * 1e3)
    return startup_ms, times, image


def report(startup_ms: float, frame_ms: list[float], image: np.ndarray, versions: dict, adapter: str) -> None:
    """The run's figures as one JSON line on stdout; the last image as .npy when asked."""
    if job().get("image"):
        np.save(job()["image"], image)
    print(json.dumps({"startup_ms": startup_ms, "frame_ms": frame_ms, "versions": versions, "adapter": adapter}))
