"""`wgpu-lighting bench-peers --quick`: every peer runs in its own process and the report has
its structure. No timing is asserted (a shared two-core machine gives whatever it gives)."""

from __future__ import annotations

import json

from wgpu_lighting.apps import cli
from wgpu_lighting.apps.bench import peers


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
        assert entry["image_max_diff"] <= 1, name  # the three draw the same picture
    assert mesh["peers"]["moderngl"]["frame_ratio"] == 1.0
    text = capsys.readouterr().out
    assert "| mesh | peer | frame | vs moderngl |" in text
    for name in peers.PEERS:
        assert f"| {name} |" in text


def test_the_user_sphere_has_seams_and_pole_rows():
    mesh = peers.user_uv_sphere(4, 8)
    assert mesh.triangle_count == 64 and mesh.vertex_count == 5 * 9
    assert (mesh.positions[0] == mesh.positions[8]).all()  # a pole row of copies
