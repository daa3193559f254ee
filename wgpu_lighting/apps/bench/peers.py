"""The peers benchmark (issue 13): one scene through our Renderer, a plain raw wgpu-py shader and
moderngl with a plain GLSL 330 shader, side by side.

The scene is a user's own mesh given as a :class:`~wgpu_lighting.geometry.mesh.Mesh`
(:func:`user_uv_sphere`: a UV sphere with a seam and pole rows, so vertices are duplicated along
the seam, as nearly every mesh with texture coordinates is), one directional, one point and one
spot light, per-pixel Blinn-Phong, read back into numpy every frame.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ...geometry.mesh import Mesh
from ...scene.model import Camera, DirectionalLight, Lighting, Material, PointLight, Scene, SceneObject, SpotLight


def user_uv_sphere(rows: int, cols: int, name: str = "user sphere") -> Mesh:
    """A unit UV sphere as a user writes it in numpy: a (rows + 1) x (cols + 1) grid of
    vertices, so the seam column (phi = 0 and 2 pi, sin(2 pi) = -2.4e-16 against 0) and each pole
    row hold duplicated vertices, and two counter-clockwise triangles per quad (those touching
    a pole are degenerate): 2 rows cols triangles, with analytic normals."""
    theta = np.linspace(0.0, np.pi, rows + 1)
    phi = np.linspace(0.0, 2.0 * np.pi, cols + 1)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    normals = np.stack([np.sin(t) * np.cos(p), np.cos(t), -np.sin(t) * np.sin(p)], axis=-1).reshape(-1, 3)
    corner = (np.arange(rows)[:, None] * (cols + 1) + np.arange(cols)[None, :]).reshape(-1)
    a, b, c, d = corner, corner + cols + 1, corner + cols + 2, corner + 1
    indices = np.concatenate([np.stack([a, b, c], axis=-1), np.stack([a, c, d], axis=-1)])
    return Mesh(normals, indices, normals, name)


MATERIAL = Material(ambient=(0.2, 0.1, 0.05), diffuse=(0.8, 0.35, 0.2), specular=(0.6, 0.6, 0.6), shininess=32.0)
LIGHTS = (
    DirectionalLight(direction=(0.4, 0.7, 0.6), diffuse=(0.6, 0.6, 0.6), specular=(0.5, 0.5, 0.5)),
    PointLight(position=(1.6, 1.2, 2.2), attenuation=(1.0, 0.09, 0.032), diffuse=(0.8, 0.8, 0.7)),
    SpotLight(
        position=(-1.5, 2.0, 2.5),
        spot_direction=(0.5, -0.7, -0.8),
        spot_cutoff=30.0,
        spot_exponent=8.0,
        attenuation=(1.0, 0.05, 0.0),
        diffuse=(0.5, 0.6, 1.0),
    ),
)
CAMERA = Camera(eye=(0.0, 0.0, 3.0), near=0.1, far=20.0)


def peers_scene(mesh: Mesh) -> Scene:
    """The peers scene around a mesh: the numbers the raw wgpu and moderngl shaders repeat."""
    return Scene(
        objects=(SceneObject(mesh, material=MATERIAL, name=mesh.name),),
        lights=LIGHTS,
        camera=CAMERA,
        lighting=Lighting(model="blinn_phong", frequency="per_pixel", local_viewer=True),
        background=(0.0, 0.0, 0.0, 1.0),
        name="peers",
    )


# --- the workers: one fresh process per run ---------------------------------------------------

PEERS = ("moderngl", "raw_wgpu", "floor", "renderer", "renderer_precompiled", "renderer_cull_none")
"""moderngl first: the ratios are against it. Both hand-written peers cull back faces, as their
users would for this closed sphere and as the Renderer's ``cull = "auto"`` does, so the ratios
compare like with like. ``floor`` is raw wgpu with the same vertex stage, culling, depth and
readback and a fragment stage that writes only the normal: the rasterizer's own cost, below which
no lighting can go. ``renderer_cull_none`` is the Renderer with ``cull = "none"`` (every face
shaded, as before cull = "auto"): the before of the same run. ``renderer`` starts as a library
user's program does (the precompiled cffi declarations off, the default since issue 24),
``renderer_precompiled`` as the command line does (switched on: backends/wgpu/precompiled_ffi.py)."""
PRECOMPILED_FFI_SWITCH = "WGPU_LIGHTING_PRECOMPILED_FFI"  # precompiled_ffi.SWITCH, not imported to start
PRECOMPILED_PEERS = frozenset({"renderer_precompiled"})
"""Peers run with the precompiled declarations switched on; every other runs with the switch unset."""
SIZES = {"16k": (64, 128), "250k": (250, 500)}
WORKER_FILES = {"moderngl": "moderngl_peer.py", "raw_wgpu": "raw_wgpu_peer.py", "floor": "raw_wgpu_peer.py"}
WORKER_JOBS = {"floor": {"fragment": "normal"}}
"""What a hand-written worker is told beside the common job: the floor is the raw wgpu worker with
its normal-only fragment stage."""
UNLIT_PEERS = frozenset({"floor"})
"""Peers whose image is not the lit scene: their image is not compared with moderngl's."""
BENCHMARKS = Path(__file__).resolve().parents[3] / "benchmarks"
"""The hand-written peers live beside the package in the source tree, not in it."""


def scene_numbers(scene: Scene) -> dict[str, Any]:
    """The peers scene as the hand-written workers read it (JSON)."""
    directional, point, spot = scene.lights
    m = scene.objects[0].material

    def light(obj: Any) -> dict[str, Any]:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in vars(obj).items()}

    return {
        "camera": {k: (list(v) if isinstance(v, tuple) else v) for k, v in vars(scene.camera).items()},
        "aspect": 1.0,
        "directional": light(directional),
        "point": light(point),
        "spot": light(spot),
        "material": light(m),
        "global_ambient": list(scene.lighting.global_ambient),
    }


def run_renderer_worker(spec: dict[str, Any]) -> dict[str, Any]:
    """The Renderer side of a run, in this (fresh) process: start-up is from before the first
    import of wgpu_lighting (numpy already imported, as in the hand-written workers) to the first
    image, as a user's script would see it."""
    start = float(spec["process_start"])
    from ...backends.wgpu.renderer import Renderer

    mesh = user_uv_sphere(spec["rows"], spec["cols"])
    scene = peers_scene(mesh)
    if spec.get("cull"):
        scene = replace(scene, objects=tuple(replace(obj, cull=spec["cull"]) for obj in scene.objects))
    size = (spec["size"], spec["size"])
    renderer = Renderer()
    image = renderer.render(scene, size)
    startup_ms = (time.perf_counter() - start) * 1e3
    times = []
    for _ in range(spec["frames"]):
        t = time.perf_counter()
        image = renderer.render(scene, size)
        times.append((time.perf_counter() - t) * 1e3)
    if spec.get("image"):
        np.save(spec["image"], image)
    import wgpu

    return {
        "startup_ms": startup_ms,
        "frame_ms": times,
        "versions": {"wgpu": wgpu.__version__},
        "adapter": renderer.description,
    }


BEFORE = "renderer_before"
"""The Renderer of another source tree (``--before``, a ``git archive`` of an earlier commit), in
the same alternating rounds: a before/after pair measured under the same load."""


def worker_environment(bytecode_folder: str, tree: str | None = None, precompiled: bool = False) -> dict[str, str]:
    """A worker's environment: Python's compiled bytecode kept (in ``bytecode_folder``), as for
    any installed package, even where the shell sets PYTHONDONTWRITEBYTECODE (this project's
    machines do: every run then recompiled wgpu_lighting's sources, ~35 ms of its start-up that
    the peers' installed packages never pay); ``tree``: a source tree to import instead;
    ``precompiled``: the precompiled cffi declarations switched on (else the switch is unset)."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONDONTWRITEBYTECODE", PRECOMPILED_FFI_SWITCH)}
    if precompiled:
        env[PRECOMPILED_FFI_SWITCH] = "1"
    env["PYTHONPYCACHEPREFIX"] = bytecode_folder
    if tree:
        env["PYTHONPATH"] = tree
    return env


def _run_once(
    peer: str, spec: dict[str, Any], python: str, before: str | None = None, bytecode_folder: str = ""
) -> dict[str, Any]:
    if peer.startswith("renderer"):
        cull = {"renderer_cull_none": "none"}.get(peer, "")
        command = [python, "-c", _RENDERER_WORKER, json.dumps({**spec, "cull": cull})]
    else:
        command = [python, str(BENCHMARKS / WORKER_FILES[peer]), json.dumps({**spec, **WORKER_JOBS.get(peer, {})})]
    env = worker_environment(
        bytecode_folder or tempfile.gettempdir(), before if peer == BEFORE else None, peer in PRECOMPILED_PEERS
    )
    done = subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=str(BENCHMARKS), env=env)
    if done.returncode != 0:
        raise RuntimeError(f"{peer} worker failed ({done.returncode}): {done.stderr.strip()[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


_RENDERER_WORKER = (
    # the clock starts where the hand-written workers' does: after Python and numpy are up
    "import json, sys, time; import numpy; s = time.perf_counter(); "
    "from wgpu_lighting.apps.bench.peers import run_renderer_worker; "
    "spec = json.loads(sys.argv[1]); spec['process_start'] = s; "
    "print(json.dumps(run_renderer_worker(spec)))"
)


def run(
    meshes: Sequence[str] = ("16k", "250k"),
    rounds: int = 5,
    frames: int = 30,
    size: int = 512,
    sizes: dict[str, tuple[int, int]] | None = None,
    python: str = sys.executable,
    progress=None,
    before: str | None = None,
) -> dict[str, Any]:
    """Every peer on every mesh, a fresh process per run, ``rounds`` alternating rounds (the
    peers' order rotates each round, so load falls on all alike); medians of the frames of every
    run and of the runs' start-ups (bytecode is cached from the first round on, as for installed
    packages: :func:`worker_environment`). The last round's images are compared with moderngl's.
    ``before``: a source tree whose Renderer runs too, as peer :data:`BEFORE`."""
    import statistics  # here, not at the top: the Renderer's worker imports this module inside its timed start-up

    sizes = {**SIZES, **(sizes or {})}
    peers = [p for p in PEERS if p.startswith("renderer") or (BENCHMARKS / WORKER_FILES[p]).exists()]
    peers += [BEFORE] if before else []
    results: dict[str, Any] = {"meshes": {}, "size": size, "rounds": rounds, "frames": frames}
    with tempfile.TemporaryDirectory() as folder:
        for mesh_name in meshes:
            rows, cols = sizes[mesh_name]
            spec: dict[str, Any] = {
                "rows": rows,
                "cols": cols,
                "size": size,
                "frames": frames,
                "scene": scene_numbers(peers_scene(user_uv_sphere(2, 4))),
            }
            runs: dict[str, list[dict[str, Any]]] = {p: [] for p in peers}
            for round_index in range(rounds):
                order = peers[round_index % len(peers) :] + peers[: round_index % len(peers)]
                for peer in order:
                    last = round_index == rounds - 1
                    image = os.path.join(folder, f"{mesh_name}-{peer}.npy") if last else ""
                    job = {**spec, "image": image}
                    runs[peer].append(_run_once(peer, job, python, before, os.path.join(folder, "bytecode")))
                    if progress:
                        progress(f"{mesh_name} round {round_index + 1}/{rounds} {peer}")
            table = {}
            for peer in peers:
                table[peer] = {
                    "frame_ms": statistics.median(t for r in runs[peer] for t in r["frame_ms"]),
                    "startup_ms": statistics.median(r["startup_ms"] for r in runs[peer]),
                    "adapter": runs[peer][-1]["adapter"],
                    "versions": runs[peer][-1]["versions"],
                }
            base = np.load(os.path.join(folder, f"{mesh_name}-moderngl.npy")).astype(int)
            for peer in peers:
                entry = table[peer]
                entry["frame_ratio"] = entry["frame_ms"] / table["moderngl"]["frame_ms"]
                entry["startup_ratio"] = entry["startup_ms"] / table["moderngl"]["startup_ms"]
                if peer in UNLIT_PEERS:
                    continue
                diff = np.abs(np.load(os.path.join(folder, f"{mesh_name}-{peer}.npy")).astype(int) - base).max(axis=-1)
                entry["image_max_diff"] = int(diff.max())
                entry["image_share_diff"] = float((diff > 0).mean())
            results["meshes"][mesh_name] = {"triangles": 2 * rows * cols, "peers": table}
    results["python"] = platform.python_version()
    results["numpy"] = np.__version__
    results["machine"] = f"{platform.machine()}, {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f} at the end"
    return results


def report_lines(results: dict[str, Any]) -> list[str]:
    """The table: per mesh and peer, frame and start-up medians and ratios against moderngl."""
    lines = [
        f"peers benchmark: {results['size']}x{results['size']}, {results['rounds']} alternating rounds of fresh "
        f"processes x {results['frames']} frames, medians; {results['machine']}, Python {results['python']}, "
        f"numpy {results['numpy']}",
        "",
        "| mesh | peer | frame | vs moderngl | start-up | vs moderngl | image vs moderngl |",
        "|---|---|---|---|---|---|---|",
    ]
    adapters = {}
    for mesh_name, mesh in results["meshes"].items():
        for peer, e in mesh["peers"].items():
            adapters[peer] = f"{e['adapter']}; " + ", ".join(f"{k} {v}" for k, v in e["versions"].items())
            image = (
                "(writes the normal)"
                if "image_max_diff" not in e
                else f"max {e['image_max_diff']}/255 on {100 * e['image_share_diff']:.3f}%"
            )
            lines.append(
                f"| {mesh_name} ({mesh['triangles']:,} triangles) | {peer} | {e['frame_ms']:.1f} ms | "
                f"{e['frame_ratio']:.2f}x | {e['startup_ms']:.0f} ms | {e['startup_ratio']:.2f}x | {image} |"
            )
    lines.append("")
    lines.extend(f"- {peer}: {text}" for peer, text in adapters.items())
    return lines


# --- the command ------------------------------------------------------------------------------


def add_command(subparsers) -> None:
    parser = subparsers.add_parser(
        "bench-peers",
        help="time the Renderer against raw wgpu-py and moderngl (both culling back faces) and the floor",
        description="The issue-13 scene (a seamed UV sphere given as a Mesh, one directional + one point + one "
        "spot light, per-pixel Blinn-Phong, read back every frame) through moderngl with a plain GLSL 330 shader, "
        "raw wgpu-py with a plain WGSL shader (benchmarks/; both cull back faces, as the Renderer does), the floor "
        "(raw wgpu writing only the normal: the rasterizer's own cost) and the Renderer, started as a library "
        "user's program starts it (renderer: the precompiled cffi declarations off, the default) and as the "
        "command line does (renderer_precompiled: on): a fresh process per run, "
        "alternating rounds, medians; prints frame and start-up ratios against moderngl.",
    )
    parser.add_argument("--rounds", type=int, default=5, help="alternating rounds of fresh processes (default 5)")
    parser.add_argument("--frames", type=int, default=30, help="timed frames per run (default 30)")
    parser.add_argument("--size", type=int, default=512, help="image side in pixels (default 512)")
    parser.add_argument("--mesh", action="append", choices=list(SIZES), help="only this mesh (repeatable)")
    parser.add_argument(
        "--quick", action="store_true", help="2 rounds of 3 frames at 64x64 on an 8x16 sphere: checks it runs"
    )
    parser.add_argument("--json", metavar="FILE", dest="json_output", help="also write the results as JSON")
    parser.add_argument(
        "--before", metavar="TREE", help=f"also run the Renderer of this source tree (a git archive) as {BEFORE}"
    )
    parser.set_defaults(run=run_command)


def run_command(args) -> int:
    from ... import atomic
    from ...errors import SceneError

    for option in ("rounds", "frames", "size"):
        if getattr(args, option) < 1:  # bad input is exit status 2 with its name, before minutes of timing
            raise SceneError(f"--{option}", f"{getattr(args, option)} must be >= 1")
    if args.json_output is not None:
        atomic.check_output_file(args.json_output)
    if args.quick:
        results = run(["16k"], rounds=2, frames=3, size=64, sizes={"16k": (8, 16)})
    else:
        results = run(
            args.mesh or list(SIZES),
            rounds=args.rounds,
            frames=args.frames,
            size=args.size,
            progress=lambda text: print(text, file=sys.stderr, flush=True),
            before=args.before,
        )
    for line in report_lines(results):
        print(line)
    if args.json_output is not None:
        atomic.write_text(args.json_output, json.dumps(results, indent=2) + "\n")
    return 0
