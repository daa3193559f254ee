"""First frame of a big mesh read from a file (issue 13): the Renderer against moderngl, each in
a fresh process that reads the same binary PLY, uploads it, draws the peers scene once and
reads the image back into numpy.

Run: .venv/bin/python benchmarks/file_first_frame.py [--rounds N] [--rows R --cols C]

The file is the peers benchmark's seamed UV sphere (wgpu_lighting.apps.bench.peers) at 525 x
1050 quads (1,102,500 triangles, 552,476 vertices with normals), written once to build/. Peers,
in alternating rounds: the Renderer given a ``MeshFile`` (trimesh reads it, as for any scene
file; ``renderer`` with the precompiled cffi declarations off, as a library user's program starts,
``renderer_precompiled`` with them on, as the command line starts), moderngl with trimesh
(``trimesh.load``, a user's usual call) and moderngl with plain
numpy (the PLY header parsed by hand, the body one ``np.fromfile``), both drawing every face
(OpenGL's default). Printed: medians of the whole-process wall time (spawn to exit, as a user
times ``python script.py``) and of the in-process time to the first image, with ratios against
each moderngl peer; the machine, its load and the versions. ``--profile`` instead runs the
Renderer's side once under cProfile and prints where its time goes.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROWS, COLS = 525, 1050


def write_ply(path: Path, rows: int, cols: int) -> None:
    """The seamed sphere as binary little-endian PLY: float positions and normals, int triangles."""
    import numpy as np

    from wgpu_lighting.apps.bench.peers import user_uv_sphere

    mesh = user_uv_sphere(rows, cols)
    vertex = np.empty(mesh.vertex_count, dtype=[(k, "<f4") for k in ("x", "y", "z", "nx", "ny", "nz")])
    for i, k in enumerate("xyz"):
        vertex[k] = mesh.positions[:, i]
        vertex["n" + k] = mesh.normals[:, i]
    face = np.empty(mesh.triangle_count, dtype=[("n", "u1"), ("i", "<i4", (3,))])
    face["n"], face["i"] = 3, mesh.indices
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        f"element vertex {mesh.vertex_count}\n"
        + "".join(f"property float {k}\n" for k in ("x", "y", "z", "nx", "ny", "nz"))
        + f"element face {mesh.triangle_count}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_suffix(".tmp")
    with temporary.open("wb") as file:
        file.write(header.encode("ascii"))
        file.write(vertex.tobytes())
        file.write(face.tobytes())
    os.replace(temporary, path)


# --- the workers (each in its own process; the clock starts after numpy is imported) -----------


def renderer_worker(path: str, size: int) -> dict:
    start = time.perf_counter()
    from wgpu_lighting.apps.bench.peers import peers_scene, user_uv_sphere
    from wgpu_lighting.backends.wgpu.renderer import Renderer
    from wgpu_lighting.scene.model import MeshFile

    scene = peers_scene(user_uv_sphere(2, 4))
    scene = replace(scene, objects=(replace(scene.objects[0], mesh=MeshFile(path), name="file"),))
    image = Renderer().render(scene, (size, size))
    return {"first_image_ms": (time.perf_counter() - start) * 1e3, "image": image}


def _moderngl_draw(positions, normals, indices, size: int):
    import moderngl
    import numpy as np
    from moderngl_peer import FRAGMENT, VERTEX
    from peer_common import uniform_bytes

    from wgpu_lighting.apps.bench.peers import peers_scene, scene_numbers, user_uv_sphere

    ctx = moderngl.create_standalone_context(backend="egl")
    program = ctx.program(vertex_shader=VERTEX, fragment_shader=FRAGMENT)
    uniforms = ctx.buffer(uniform_bytes(scene_numbers(peers_scene(user_uv_sphere(2, 4))), False))
    program["U"].binding = 0
    vertices = np.hstack([positions, normals]).astype(np.float32)
    vao = ctx.vertex_array(
        program,
        [(ctx.buffer(vertices.tobytes()), "3f 3f", "p_in", "n_in")],
        index_buffer=ctx.buffer(np.ascontiguousarray(indices, dtype=np.uint32).tobytes()),
    )
    fbo = ctx.framebuffer(
        color_attachments=[ctx.texture((size, size), 4)], depth_attachment=ctx.depth_renderbuffer((size, size))
    )
    fbo.use()
    ctx.enable_only(moderngl.DEPTH_TEST)
    fbo.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
    uniforms.bind_to_uniform_block(0)
    vao.render(moderngl.TRIANGLES)
    return np.frombuffer(fbo.read(components=4), dtype=np.uint8).reshape(size, size, 4)[::-1].copy()


def moderngl_trimesh_worker(path: str, size: int) -> dict:
    start = time.perf_counter()
    import numpy as np
    import trimesh

    tm = trimesh.load(path)
    image = _moderngl_draw(tm.vertices, np.asarray(tm.vertex_normals), tm.faces, size)
    return {"first_image_ms": (time.perf_counter() - start) * 1e3, "image": image}


def moderngl_numpy_worker(path: str, size: int) -> dict:
    start = time.perf_counter()
    import numpy as np

    with open(path, "rb") as file:
        header = []
        while not header or header[-1] != "end_header":
            header.append(file.readline().decode("ascii").strip())
        counts = {w[1]: int(w[2]) for w in (line.split() for line in header) if w[0] == "element"}
        vertex = np.fromfile(file, dtype="<f4", count=6 * counts["vertex"]).reshape(-1, 6)
        face = np.fromfile(file, dtype=[("n", "u1"), ("i", "<i4", (3,))], count=counts["face"])
    image = _moderngl_draw(vertex[:, :3], vertex[:, 3:], face["i"], size)
    return {"first_image_ms": (time.perf_counter() - start) * 1e3, "image": image}


WORKERS = {
    "moderngl_trimesh": moderngl_trimesh_worker,
    "moderngl_numpy": moderngl_numpy_worker,
    "renderer": renderer_worker,
}


def _worker_main(name: str, path: str, size: int, image_out: str) -> None:
    import numpy as np

    result = WORKERS[name](path, size)
    if image_out:
        np.save(image_out, result["image"])
    print(json.dumps({"first_image_ms": result["first_image_ms"]}))


def run_once(
    name: str, path: Path, size: int, bytecode: str, image_out: str = "", tree: str = "", precompiled: bool = False
) -> dict:
    """One worker in a fresh process, bytecode cached in ``bytecode`` as for installed packages
    (peers.worker_environment); ``tree``: a source tree whose wgpu_lighting it imports;
    ``precompiled``: the precompiled cffi declarations switched on, as the command line does."""
    from wgpu_lighting.apps.bench.peers import worker_environment

    command = [sys.executable, "-c", _WORKER, name, str(path), str(size), image_out]
    env = worker_environment(bytecode, tree, precompiled)
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, timeout=900, cwd=str(HERE), env=env)
    process_ms = (time.perf_counter() - start) * 1e3
    if done.returncode != 0:
        raise RuntimeError(f"{name} failed ({done.returncode}): {done.stderr.strip()[-2000:]}")
    return {**json.loads(done.stdout.strip().splitlines()[-1]), "process_ms": process_ms}


_WORKER = (
    "import sys; import numpy; sys.path.insert(0, '.'); "
    "from file_first_frame import _worker_main; _worker_main(sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4])"
)


def profile(path: Path, size: int) -> None:
    import cProfile
    import pstats

    profiler = cProfile.Profile()
    profiler.enable()
    renderer_worker(str(path), size)
    profiler.disable()
    stats = pstats.Stats(profiler)
    stats.sort_stats("cumulative").print_stats(45)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--rows", type=int, default=ROWS)
    parser.add_argument("--cols", type=int, default=COLS)
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--profile", action="store_true", help="profile the Renderer's first frame instead")
    parser.add_argument("--before", metavar="TREE", help="also run the Renderer from this source tree (git archive)")
    args = parser.parse_args()
    path = HERE.parent / "build" / f"seamed_sphere_{args.rows}x{args.cols}.ply"
    if not path.exists():
        write_ply(path, args.rows, args.cols)
    if args.profile:
        profile(path, args.size)
        return
    import numpy as np
    import wgpu

    # renderer: as a library user's program starts (the precompiled cffi declarations off, the
    # default since issue 24); renderer_precompiled: as the command line starts (switched on)
    names = list(WORKERS) + ["renderer_precompiled"] + (["renderer_before"] if args.before else [])
    runs: dict[str, list[dict]] = {name: [] for name in names}
    loads = [os.getloadavg()[0]]
    with tempfile.TemporaryDirectory() as bytecode:
        for round_index in range(args.rounds):
            order = names[round_index % len(names) :] + names[: round_index % len(names)]
            for name in order:
                last = round_index == args.rounds - 1
                image = str(HERE.parent / "build" / f"first_frame_{name}.npy") if last else ""
                worker = "renderer" if name.startswith("renderer") else name
                tree = args.before if name == "renderer_before" else ""
                runs[name].append(
                    run_once(worker, path, args.size, bytecode, image, tree, name == "renderer_precompiled")
                )
                print(f"round {round_index + 1}/{args.rounds} {name}: {runs[name][-1]}", file=sys.stderr, flush=True)
            loads.append(os.getloadavg()[0])
    triangles = args.rows * args.cols * 2
    print(
        f"first frame of {path.name} ({triangles:,} triangles, {path.stat().st_size / 1e6:.0f} MB), {args.size}^2; "
        f"{args.rounds} alternating rounds of fresh processes, medians; {platform.machine()}, {os.cpu_count()} CPUs, "
        f"1-minute load {min(loads):.1f}-{max(loads):.1f}; Python {platform.python_version()}, numpy {np.__version__}, "
        f"wgpu {wgpu.__version__}"
    )
    print()
    print("| peer | whole process | vs moderngl+trimesh | vs moderngl+numpy | in-process to first image |")
    print("|---|---|---|---|---|")
    medians = {
        n: {k: statistics.median(r[k] for r in runs[n]) for k in ("process_ms", "first_image_ms")} for n in names
    }
    trimesh_ms, numpy_ms = (medians[n]["process_ms"] for n in ("moderngl_trimesh", "moderngl_numpy"))
    for name in names:
        m = medians[name]
        print(
            f"| {name} | {m['process_ms']:.0f} ms | {m['process_ms'] / trimesh_ms:.2f}x | "
            f"{m['process_ms'] / numpy_ms:.2f}x | {m['first_image_ms']:.0f} ms |"
        )
    base = np.load(HERE.parent / "build" / "first_frame_moderngl_numpy.npy").astype(int)
    for name in names:
        diff = np.abs(np.load(HERE.parent / "build" / f"first_frame_{name}.npy").astype(int) - base).max(axis=-1)
        print(f"- {name} image vs moderngl+numpy: max {diff.max()}/255 on {100 * (diff > 0).mean():.3f}% of pixels")


if __name__ == "__main__":
    main()
