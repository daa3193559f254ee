"""`wgpu-lighting bench-peers --quick`: every peer runs in its own process and the report has
its structure. No timing is asserted (a shared two-core machine gives whatever it gives)."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from wgpu_lighting.apps import cli
from wgpu_lighting.apps.bench import peers

pytestmark = pytest.mark.slow


@pytest.mark.gpu
def test_the_quick_peers_run_reports_every_peer(tmp_path, capsys):
    out = tmp_path / "peers.json"
    assert cli.main(["bench-peers", "--quick", "--json", str(out)]) == 0
    results = json.loads(out.read_text())
    (mesh,) = results["meshes"].values()
    assert mesh["triangles"] == 2 * 8 * 16
    assert set(mesh["peers"]) == set(peers.PEERS)
    for name, entry in mesh["peers"].items():
        assert entry["frame_ms"] > 0 and entry["startup_ms"] > 0, name
        assert entry["adapter"] and entry["versions"], name
        if name not in peers.UNLIT_PEERS:
            assert entry["image_max_diff"] <= 1, name  # the lit peers draw the same picture
    assert "image_max_diff" not in mesh["peers"]["floor"]  # it writes the normal: nothing to compare
    assert mesh["peers"]["moderngl"]["frame_ratio"] == 1.0
    text = capsys.readouterr().out
    assert "| mesh | peer | frame | vs moderngl |" in text
    for name in peers.PEERS:
        assert f"| {name} |" in text
    assert "(writes the normal)" in text


@pytest.mark.gpu
@pytest.mark.parametrize("peer", ["moderngl", "raw_wgpu", "floor"])
def test_the_hand_written_peers_cull_back_faces(tmp_path, peer):
    """Seen from inside the closed sphere every face turns its back to the eye: a peer that culls
    back faces, as the Renderer's cull = "auto" does for this mesh, draws only the clear colour;
    one that drew every face (the unfair setup before issue 27) would light the inside."""
    scene = peers.scene_numbers(peers.peers_scene(peers.user_uv_sphere(2, 4)))
    scene["camera"]["eye"], scene["camera"]["target"] = [0.0, 0.0, 0.0], [0.0, 0.0, -1.0]
    job = {"rows": 8, "cols": 16, "size": 32, "frames": 1, "scene": scene, "image": str(tmp_path / "inside.npy")}
    peers._run_once(peer, job, sys.executable, bytecode_folder=str(tmp_path / "bytecode"))
    inside = np.load(tmp_path / "inside.npy")
    assert (inside[..., :3] == 0).all(), f"{peer} drew {int((inside[..., :3] > 0).any(axis=-1).sum())} back-face pixels"
    scene["camera"]["eye"] = [0.0, 0.0, 3.0]  # and from outside it does draw the sphere
    peers._run_once(peer, {**job, "scene": scene}, sys.executable, bytecode_folder=str(tmp_path / "bytecode"))
    assert (np.load(tmp_path / "inside.npy")[..., :3] > 0).any(axis=-1).mean() > 0.2


def test_the_user_sphere_has_seams_and_pole_rows():
    mesh = peers.user_uv_sphere(4, 8)
    assert mesh.triangle_count == 64 and mesh.vertex_count == 5 * 9
    assert (mesh.positions[0] == mesh.positions[8]).all()  # a pole row of copies
