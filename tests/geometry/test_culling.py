"""SceneObject.cull on both backends: "auto" changes no image, and "back" / "front" / "none" do
what glEnable(GL_CULL_FACE) with glCullFace does, on wgpu and moderngl alike.

"No image changes" has one exception, which the tests name instead of hiding: on a silhouette
a closed mesh's back face and the front face in front of it meet at one edge, and float
rounding of their interpolated depths can let the back face win the depth test at a pixel or
two. The exact surface shows the front face there, which is what the culled image shows; so a
pixel may differ only where the unculled G-buffer shows a back face, and such pixels stay rare.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from wgpu_lighting.apps.bench.peers import user_uv_sphere
from wgpu_lighting.backends import get_renderer
from wgpu_lighting.errors import BackendUnavailable
from wgpu_lighting.geometry.mesh import Mesh
from wgpu_lighting.scene.library import compose, get_scene, rotate, scale, scene_names, translate
from wgpu_lighting.scene.model import (
    Camera,
    DirectionalLight,
    Lighting,
    Material,
    PointLight,
    Scene,
    SceneObject,
    SpotLight,
)
from wgpu_lighting.shading.transforms import object_matrices
from wgpu_lighting.verify.metrics import compare

pytestmark = pytest.mark.gpu

SIZE = (128, 96)
ROUNDING_PIXELS = 3
"""At most this many silhouette pixels per image where an unculled back face won by rounding
(measured: at most 1 on every built-in scene at 128x96)."""


@pytest.fixture(scope="module", params=["wgpu", "moderngl"])
def backend(request):
    try:
        return get_renderer(request.param)
    except BackendUnavailable as error:
        pytest.skip(str(error))


@pytest.fixture(scope="module")
def gl():
    try:
        return get_renderer("moderngl")
    except BackendUnavailable as error:
        pytest.skip(str(error))


def with_cull(scene: Scene, cull: str) -> Scene:
    return replace(scene, objects=tuple(replace(obj, cull=cull) for obj in scene.objects))


def assert_auto_invisible(renderer, scene: Scene) -> None:
    auto = renderer.render(with_cull(scene, "auto"), SIZE)  # a scene may choose its own cull
    unculled = with_cull(scene, "none")
    none = renderer.render(unculled, SIZE)
    differs = np.any(auto != none, axis=-1)
    if differs.any():
        gbuffer = renderer.render_gbuffer(unculled, SIZE)
        hidden_back_face = gbuffer.covered & ~gbuffer.facing
        assert not (differs & ~hidden_back_face).any(), f"{scene.name}: auto changed a front-face pixel"
        assert differs.sum() <= ROUNDING_PIXELS, f"{scene.name}: {differs.sum()} pixels"


# --- auto changes no image ----------------------------------------------------------------------


@pytest.mark.parametrize("frequency", ["per_pixel", "per_vertex"])
def test_auto_changes_no_image_on_any_built_in_scene(backend, frequency):
    for name in scene_names():
        assert_auto_invisible(backend, get_scene(name).with_lighting(frequency=frequency))


SEAMED = user_uv_sphere(16, 32, name="seamed sphere")


def _open_bowl() -> Mesh:
    """The seamed sphere's lower half: open at the equator, so its inside shows."""
    rows, cols = 16, 32
    keep = SEAMED.indices[: 2 * rows * cols]
    keep = keep[np.all(SEAMED.positions[keep][:, :, 1] <= 1e-9, axis=1)]
    return Mesh(SEAMED.positions, keep, SEAMED.normals, "open bowl")


OPEN_BOWL = _open_bowl()
LIGHTS = (
    DirectionalLight(direction=(0.3, 0.8, 0.6)),
    PointLight(position=(1.5, 1.0, 2.5), attenuation=(1.0, 0.1, 0.02)),
    SpotLight(position=(-1.0, 2.0, 2.0), spot_direction=(0.4, -0.8, -0.7), spot_cutoff=35.0, spot_exponent=4.0),
)
SHINY = Material(diffuse=(0.7, 0.3, 0.2), specular=(0.6, 0.6, 0.6), shininess=40.0)
BACK = Material(diffuse=(0.1, 0.5, 0.7))
TILTED = rotate((1.0, 0.0, 0.0), 35.0)
MIRRORED = compose(TILTED, scale(-1.0, 1.0, 1.0))
USER_MESHES = {
    "seamed": (SEAMED, TILTED, False, "back"),
    "seamed, two-sided": (SEAMED, TILTED, True, "back"),
    "seamed, mirrored": (SEAMED, MIRRORED, False, "front"),
    "seamed, mirrored, two-sided": (SEAMED, MIRRORED, True, "front"),
    "open": (OPEN_BOWL, TILTED, False, "none"),
    "open, two-sided": (OPEN_BOWL, TILTED, True, "none"),
    "open, mirrored": (OPEN_BOWL, MIRRORED, False, "none"),
}


def user_scene(mesh: Mesh, model, two_sided: bool) -> Scene:
    return Scene(
        objects=(SceneObject(mesh, model=model, material=SHINY, back_material=BACK),),
        lights=LIGHTS,
        camera=Camera(eye=(0.0, 0.8, 3.2)),
        lighting=Lighting(two_sided=two_sided),
        name="user mesh",
    )


@pytest.mark.parametrize("case", list(USER_MESHES))
@pytest.mark.parametrize("frequency", ["per_pixel", "per_vertex"])
def test_auto_changes_no_image_on_seamed_open_two_sided_and_mirrored_meshes(backend, case, frequency):
    mesh, model, two_sided, _ = USER_MESHES[case]
    assert_auto_invisible(backend, user_scene(mesh, model, two_sided).with_lighting(frequency=frequency))


@pytest.mark.parametrize("case", list(USER_MESHES))
def test_auto_culls_closed_seamed_meshes_and_not_open_ones(case):
    from wgpu_lighting.geometry.topology import window_cull

    mesh, model, two_sided, expected = USER_MESHES[case]
    scene = user_scene(mesh, model, two_sided)
    view_from_local, _, mirrored = object_matrices(scene, scene.objects[0])
    assert window_cull("auto", mesh, view_from_local, mirrored, scene.camera.near) == expected


def test_auto_does_not_cull_when_the_camera_is_inside_or_cuts_the_mesh():
    from wgpu_lighting.geometry.topology import window_cull

    for eye in ((0.0, 0.0, 0.5), (0.0, 0.0, 1.05)):
        scene = replace(user_scene(SEAMED, TILTED, False), camera=Camera(eye=eye, near=0.1))
        view_from_local, _, mirrored = object_matrices(scene, scene.objects[0])
        assert window_cull("auto", SEAMED, view_from_local, mirrored, scene.camera.near) == "none"


# --- back, front and none are OpenGL's ----------------------------------------------------------

QUAD = Mesh(
    [(-0.8, -0.8, 0.0), (0.8, -0.8, 0.0), (0.8, 0.8, 0.0), (-0.8, 0.8, 0.0)],
    [(0, 1, 2), (0, 2, 3)],
    [(0.0, 0.0, 1.0)] * 4,
    "quad",
)  # counter-clockwise as seen from +z, where the camera is: a front face


@pytest.mark.parametrize("mirror", [False, True], ids=["plain", "mirrored"])
@pytest.mark.parametrize("cull", ["back", "front", "none"])
def test_cull_modes_skip_the_faces_opengl_skips(backend, cull, mirror):
    """glCullFace(GL_BACK) keeps a quad that faces the camera and GL_FRONT removes it; turned
    around it is the other way; a mirroring model matrix keeps the lighting's sides (the
    quad's local winding), as glFrontFace(GL_CW) would for a mirrored object in OpenGL."""
    flip = scale(-1.0, 1.0, 1.0) if mirror else scale(1.0, 1.0, 1.0)
    for turned, front_shows in ((False, cull != "front"), (True, cull != "back")):
        model = compose(rotate((0.0, 1.0, 0.0), 180.0 if turned else 0.0), flip)
        scene = Scene(
            objects=(SceneObject(QUAD, model=model, cull=cull),),
            lights=LIGHTS[:1],
            lighting=Lighting(two_sided=True),
        )
        gbuffer = backend.render_gbuffer(scene, SIZE)
        assert gbuffer.covered.any() == front_shows
        if front_shows:
            assert gbuffer.facing[gbuffer.covered].all() != turned


@pytest.mark.parametrize("cull", ["back", "front"])
def test_a_culled_sphere_shows_only_the_faces_left(backend, cull):
    """A closed sphere with GL_FRONT shows its inside (back faces only), with GL_BACK its outside."""
    scene = with_cull(user_scene(SEAMED, MIRRORED, True), cull)
    gbuffer = backend.render_gbuffer(scene, SIZE)
    assert gbuffer.covered.sum() > 1000
    assert (gbuffer.facing[gbuffer.covered] == (cull == "back")).all()


@pytest.mark.parametrize("cull", ["auto", "back", "front", "none"])
def test_wgpu_and_moderngl_cull_alike(gl, cull):
    wgpu_renderer = get_renderer("wgpu")
    objects = (
        SceneObject(SEAMED, model=compose(translate(-0.9, 0.0, 0.0), TILTED), material=SHINY, cull=cull),
        SceneObject(OPEN_BOWL, model=compose(translate(0.9, 0.0, 0.0), MIRRORED), material=SHINY, cull=cull),
    )
    scene = Scene(objects=objects, lights=LIGHTS, camera=Camera(eye=(0.0, 0.8, 3.6)), lighting=Lighting(two_sided=True))
    a, b = wgpu_renderer.render(scene, SIZE), gl.render(scene, SIZE)
    result = compare(a, b, background=scene.background)
    assert result.passed, result.summary()
