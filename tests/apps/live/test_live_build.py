"""The live page's build side (no browser): the shader text the page joins is the text Python
joins, every lecture field has a control, the page holds nothing from the network and stays a
few MB, and ``wgpu-lighting live`` refuses bad input by name with exit status 2, leaving nothing."""

from __future__ import annotations

import json
import os
import re
from html import unescape

import pytest

from wgpu_lighting.apps.cli import main
from wgpu_lighting.apps.live import bundle, controls
from wgpu_lighting.apps.live.page import embedded_json, render_html
from wgpu_lighting.shaders.glsl_es import glsl_es
from wgpu_lighting.shaders.glsl_stage import stage_source
from wgpu_lighting.shaders.variants import ShaderKey


@pytest.fixture(scope="module")
def data():
    return bundle.page_data()


def _joined(data, ids, field="text"):
    return "".join(data["pieces"][i][field] for i in ids)


def test_every_variant_the_page_joins_is_the_text_python_joins(data):
    keys = bundle.reachable_keys()
    assert set(data["variants"]) == set(keys)
    for name, key in keys.items():
        variant = data["variants"][name]
        assert _joined(data, variant["wgsl"]) == key.source(), name
        assert _joined(data, variant["glsl_vertex"]) == glsl_es(stage_source(key, "vertex")), name
        assert _joined(data, variant["glsl_fragment"]) == glsl_es(stage_source(key, "fragment")), name
        assert (variant["vertex_entry"], variant["fragment_entry"]) == key.entry_points
        assert variant["takes_light_layout"] == key.takes_light_layout


def test_the_highlighted_code_reads_as_the_code(data):
    variant = data["variants"]["phong/per_vertex/point+spot/two-sided"]
    html = _joined(data, variant["wgsl"], "html")
    assert "<span" in html
    assert unescape(re.sub(r"<[^>]+>", "", html)) == _joined(data, variant["wgsl"])
    assert "// ---- wgsl/per_vertex_two_sided.wgsl" in _joined(data, variant["wgsl"])


def test_the_layout_json_holds_every_offset_layout_py_declares(data):
    from wgpu_lighting.shading import layout

    for struct in layout.STRUCTS:
        exported = data["layout"]["structs"][struct.name]
        assert exported["size"] == struct.size
        assert [(f["name"], f["offset"]) for f in exported["fields"]] == [
            (f.name, o) for f, o in zip(struct.fields, struct.offsets, strict=True)
        ]
    assert data["layout"]["object_stride"] == layout.OBJECT_STRIDE


def test_every_lecture_field_has_a_control_or_a_reason():
    assert controls.uncovered_fields() == []


def test_presets_are_the_gallery_figures_in_order_with_captions(data):
    from wgpu_lighting.apps.gallery.figures import FIGURES

    expected = [(f"{f.id}/{p.slug}", f.caption) for f in FIGURES for p in f.panels]
    assert [(p["id"], p["caption"]) for p in data["presets"]] == expected


def test_every_preset_mesh_and_tessellation_is_on_the_page(data):
    held = {(json.dumps(m["mesh"], sort_keys=True), m["normals"]) for m in data["meshes"]}
    for preset in data["presets"]:
        for obj in preset["state"]["objects"]:
            assert (json.dumps(obj["mesh"], sort_keys=True), obj["normals"]) in held, preset["id"]
    spheres = [m["mesh"].get("segments") for m in data["meshes"] if m["mesh"].get("builtin") == "uv_sphere"]
    assert {6, 64} <= set(spheres)  # coarse enough to fail per vertex, fine enough to recover


def test_the_page_fetches_nothing_and_stays_a_few_mb(data):
    html = render_html(data)
    assert len(html.encode()) < 5_000_000
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", html)
    assert "fetch(" not in html and "import(" not in html and "XMLHttpRequest" not in html
    assert html.count("<script") == html.count("</script>")


def test_embedded_json_cannot_end_its_script():
    text = embedded_json({"a": "</script><!-- x"})
    assert "</" not in text and "<!--" not in text
    assert json.loads(text) == {"a": "</script><!-- x"}


def test_live_writes_one_page(tmp_path, capsys):
    out = tmp_path / "page"
    assert main(["live", "light_spot", "--out", str(out)]) == 0
    assert sorted(os.listdir(out)) == ["index.html"]
    html = (out / "index.html").read_text(encoding="utf-8")
    assert '"id":"scene/light_spot"' in html
    assert "wrote" in capsys.readouterr().out


def test_an_unknown_scene_is_named_and_exits_2(tmp_path, capsys):
    out = tmp_path / "page"
    assert main(["live", "no_such_scene", "--out", str(out)]) == 2
    assert "no_such_scene" in capsys.readouterr().err
    assert not out.exists() and os.listdir(tmp_path) == []


def test_an_unwritable_out_is_named_and_exits_2(tmp_path, capsys):
    if os.geteuid() == 0:
        target = tmp_path / "a-file"
        target.write_text("not a folder")
        assert main(["live", "--out", str(target / "page")]) == 2
        assert str(target) in capsys.readouterr().err
    folder = tmp_path / "locked"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        status = main(["live", "--out", str(folder / "page")])
        if os.geteuid() != 0:  # root may write anywhere
            assert status == 2
            assert str(folder / "page") in capsys.readouterr().err
    finally:
        folder.chmod(0o700)


def test_a_folder_holding_other_files_is_refused(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("keep me")
    assert main(["live", "--out", str(tmp_path)]) == 2
    assert "notes.txt" in capsys.readouterr().err
    assert os.listdir(tmp_path) == ["notes.txt"]


def test_a_failed_build_leaves_the_old_page(tmp_path, monkeypatch):
    out = tmp_path / "page"
    assert main(["live", "--out", str(out)]) == 0
    old = (out / "index.html").read_bytes()

    def broken(*args, **kwargs):
        raise ValueError("planted")

    monkeypatch.setattr(bundle, "page_data", broken)
    assert main(["live", "--out", str(out)]) == 2
    assert (out / "index.html").read_bytes() == old
    assert sorted(os.listdir(tmp_path)) == ["page"]


def test_the_gbuffer_variant_is_the_python_one(data):
    key = ShaderKey.gbuffer()
    assert _joined(data, data["gbuffer"]["wgsl"]) == key.source()
