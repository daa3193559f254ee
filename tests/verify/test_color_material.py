"""glColorMaterial (issue 25): per-vertex colours replacing the material terms a mode names, on
every backend that draws it, judged by the float64 reference on the same pixels (per vertex: each
vertex lit with its colour; per pixel: the colour interpolated with the weights the G-buffer's
triangle and position give). A backend that ignores the colours fails; the fixed function draws it
with its own glColorMaterial; what cannot be drawn is refused by name."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from wgpu_lighting.backends.fixed_function import frame_calls, refusal
from wgpu_lighting.backends.gl import GLRenderer
from wgpu_lighting.errors import SceneError
from wgpu_lighting.frame.plan import plan_frame
from wgpu_lighting.geometry.builtin import build_builtin
from wgpu_lighting.geometry.mesh import Mesh
from wgpu_lighting.scene.library import get_scene
from wgpu_lighting.scene.model import COLOR_MATERIAL_MODES, Lighting, Material, SceneObject
from wgpu_lighting.shaders.glsl_stage import module_text
from wgpu_lighting.shaders.variants import ShaderKey
from wgpu_lighting.shading import reference
from wgpu_lighting.verify import crosscheck as cc

pytestmark = pytest.mark.gpu

SIZE = (96, 72)
MODES = tuple(mode for mode in COLOR_MATERIAL_MODES if mode != "off")


def scene_in(mode: str, frequency: str = "per_pixel", two_sided: bool = False):
    scene = get_scene("color_material")
    # a material whose every term shows, so each mode's replacement changes the image
    material = Material(
        emission=(0.05, 0.0, 0.1),
        ambient=(0.3, 0.1, 0.1),
        diffuse=(0.2, 0.5, 0.2),
        specular=(0.2, 0.2, 0.6),
        shininess=24.0,  # not 0: GPUs disagree on 0^0 (docs/spec.md section 7), which is not this test
    )
    objects = (replace(scene.objects[0], material=material, back_material=Material()),) + scene.objects[1:]
    return replace(scene, objects=objects).with_lighting(color_material=mode, frequency=frequency, two_sided=two_sided)


@pytest.mark.parametrize("mode", MODES)
def test_every_mode_passes_per_pixel_on_wgpu_and_moderngl(mode):
    report = cc.crosscheck(scene_in(mode), backends=("wgpu", "moderngl"), size=SIZE)
    assert report.passed, report.table()
    assert report.runs["wgpu"].vs_reference is not None and report.runs["moderngl"].vs_reference is not None


@pytest.mark.parametrize("mode", MODES)
def test_every_mode_passes_per_vertex_with_the_fixed_functions_own_glcolormaterial(mode):
    report = cc.crosscheck(scene_in(mode, "per_vertex"), backends=("wgpu", "moderngl", "fixed-function"), size=SIZE)
    assert report.passed, report.table()
    assert report.runs["fixed-function"].vs_reference is not None


def coloured_planes(frequency: str):
    """The two_sided scene (two planes, the right one turned away, orange fronts and teal backs)
    with colours across its planes, under a diffuse colour material."""
    scene = get_scene("two_sided")
    plane = build_builtin("plane", (("divisions", 6),))
    colours = np.column_stack(
        [0.5 + 0.5 * plane.positions[:, 0], 0.5 - 0.5 * plane.positions[:, 1], np.full(len(plane.positions), 0.3)]
    )
    mesh = Mesh(plane.positions, plane.indices, plane.normals, "painted plane", colours)
    objects = tuple(replace(obj, mesh=mesh) for obj in scene.objects)
    return replace(scene, objects=objects).with_lighting(color_material="diffuse", frequency=frequency)


@pytest.mark.parametrize("frequency", ["per_pixel", "per_vertex"])
def test_two_sided_colours_the_back_material_too(frequency):
    scene = coloured_planes(frequency)
    assert scene.lighting.two_sided
    backends = ("wgpu", "moderngl") + (("fixed-function",) if frequency == "per_vertex" else ())
    report = cc.crosscheck(scene, backends=backends, size=SIZE)
    assert report.passed, report.table()
    # the turned-away plane shows its back, lit with the back material's other terms and the colours
    image = report.runs["wgpu"].image
    off = cc.crosscheck(scene.with_lighting(color_material="off"), backends=("wgpu",), size=SIZE).runs["wgpu"].image
    right = np.s_[:, SIZE[0] // 2 :]
    assert np.abs(image[right].astype(int) - off[right].astype(int)).max() > 20


def test_each_mode_changes_the_image():
    from wgpu_lighting.backends import make_renderer

    renderer = make_renderer("wgpu")
    images = {mode: renderer.render(plan_frame(scene_in(mode), SIZE)).image for mode in COLOR_MATERIAL_MODES}
    for a in COLOR_MATERIAL_MODES:
        for b in COLOR_MATERIAL_MODES:
            if a < b:
                assert np.abs(images[a].astype(int) - images[b].astype(int)).max() > 8, (a, b)


def test_a_backend_that_ignores_the_colours_fails():
    # the GLSL port with coloured_material planted to keep the material's own terms
    text = module_text("color_material")
    start = text.index("Material coloured_material(")
    planted = text[:start] + "Material coloured_material(Material m, vec3 colour) {\n    return m;\n}\n"
    ignoring = GLRenderer(overrides={"color_material": planted})
    try:
        scene = scene_in("ambient_and_diffuse")
        report = cc.crosscheck(scene, backends=("wgpu", "moderngl"), size=SIZE, renderers={"moderngl": ignoring})
    finally:
        ignoring.close()
    assert not report.passed, report.table()
    wgpu, moderngl = report.runs["wgpu"].vs_reference, report.runs["moderngl"].vs_reference
    assert wgpu is not None and moderngl is not None, report.table()
    assert wgpu.passed and not moderngl.passed


def test_the_reference_replaces_the_named_terms_on_both_sides():
    p, n = np.array([[0.0, 0.0, -3.0]]), np.array([[0.0, 0.0, 1.0]])
    lights = reference.view_lights(get_scene("default"))
    colour = np.array([[0.9, 0.1, 0.4]])
    base = Material(ambient=(0.0, 0.0, 0.0), diffuse=(0.0, 0.0, 0.0), emission=(0.0, 0.0, 0.0))
    for mode in ("emission", "ambient", "diffuse"):
        lit = reference.shade(p, n, lights, base, Lighting(color_material=mode), colours=colour)
        alone = reference.shade(p, n, lights, replace(base, **{mode: tuple(colour[0])}), Lighting(), colours=None)
        np.testing.assert_allclose(lit, alone)
    front, back = reference.shade_vertices(
        p, n, lights, base, Lighting(color_material="emission", two_sided=True), base, colours=colour
    )
    np.testing.assert_allclose(front[0, :3], colour[0] + 0.0, atol=0.2)
    np.testing.assert_allclose(back[0, :3], colour[0])  # the back side: emission only, the colour
    with pytest.raises(ValueError, match="colours"):
        reference.shade(p, n, lights, base, Lighting(color_material="diffuse"))


def test_colours_given_in_code_draw():
    positions = np.array([[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]])
    colours = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    mesh = Mesh(positions, [[0, 1, 2]], np.tile([0.0, 0.0, 1.0], (3, 1)), "triangle", colours)
    scene = replace(get_scene("default"), objects=(SceneObject(mesh),)).with_lighting(color_material="diffuse")
    report = cc.crosscheck(scene, backends=("wgpu", "moderngl"), size=(48, 48))
    assert report.passed, report.table()
    with pytest.raises(SceneError, match=r"colours\[0\]\[0\].*not in \[0, 1\]"):
        Mesh(positions, [[0, 1, 2]], None, "triangle", colours * 2.0)


def test_what_cannot_be_drawn_is_refused_by_name():
    scene = scene_in("specular", "per_vertex").with_lighting(model="lambert")
    found = refusal(scene)
    assert found is not None and found.path == "lighting.color_material"
    translucent = scene_in("diffuse", "per_vertex")
    objects = (replace(translucent.objects[0], material=replace(translucent.objects[0].material, alpha=0.5)),)
    found = refusal(replace(translucent, objects=objects + translucent.objects[1:]))
    assert found is not None and found.path == "objects[0].material.alpha"
    with pytest.raises(ValueError, match="all_features"):
        ShaderKey.for_scene(scene_in("diffuse"), all_features=True)
    with pytest.raises(ValueError, match="lit colour variants"):
        ShaderKey("phong", "per_pixel", ("directional",), False, lights="list", color_material="diffuse")


def test_the_fixed_function_calls_its_own_glcolormaterial():
    calls = [(c.function, c.args) for c in frame_calls(scene_in("ambient_and_diffuse", "per_vertex"), 1.0)]
    at = calls.index(("glColorMaterial", ("GL_FRONT_AND_BACK", "GL_AMBIENT_AND_DIFFUSE")))
    assert calls[at + 1] == ("glEnable", ("GL_COLOR_MATERIAL",))
    assert ("glDisable", ("GL_COLOR_MATERIAL",)) in [
        (c.function, c.args) for c in frame_calls(get_scene("default"), 1.0)
    ]


def test_only_a_colour_materials_variant_holds_the_colour_array():
    coloured, plain = ShaderKey.for_scene(get_scene("color_material")), ShaderKey.for_scene(get_scene("default"))
    assert coloured.coloured and "color_material" in coloured.modules and "@location(2)" in coloured.source()
    assert not plain.coloured and "color_material" not in plain.source() and "@location(2)" not in plain.source()


def test_the_live_page_refuses_a_colour_material_by_name():
    from wgpu_lighting.apps.live.bundle import MeshStore, scene_state

    with pytest.raises(SceneError, match="color_material") as caught:
        scene_state(get_scene("color_material"), MeshStore())
    assert caught.value.path == "lighting.color_material"


def test_a_backend_whose_capabilities_do_not_say_so_refuses_by_name():
    from wgpu_lighting.backends import get_renderer
    from wgpu_lighting.backends.contract import Capabilities, lighting_refusal

    found = lighting_refusal(Capabilities(outputs=frozenset({"colour"})), get_scene("color_material"))
    assert found is not None and found.path == "lighting.color_material"
    assert lighting_refusal(Capabilities(outputs=frozenset({"colour"})), get_scene("default")) is None
    for name in ("wgpu", "moderngl"):
        renderer = get_renderer(name)
        assert renderer.capabilities.color_material and renderer.refusal(get_scene("color_material")) is None
