"""The lecture gallery: every figure of the lecture, rendered by WebGPU and OpenGL side by side.

:data:`FIGURES` is the one list of figures, in the lecture's order. A :class:`Figure` is a
series of :class:`Panel` s; each panel starts from a scene of the registry
(:mod:`wgpu_lighting.scene.library`) and may change one thing in it (a term zeroed, the light turned,
an exponent raised), which its label says. :func:`run_gallery` puts every panel through the
cross-check (:func:`wgpu_lighting.verify.crosscheck.crosscheck`: wgpu on lavapipe against moderngl on
llvmpipe, each also against the float64 reference on its own pixels). A panel the fixed function
can draw (per vertex, Blinn-Phong or Lambert: :func:`~wgpu_lighting.backends.fixed_function.refusal`)
is drawn a third time by OpenGL's own glLight lighting and judged in the same cross-check, on
another backend's G-buffer. Asked for by name (``backends``, the command's ``--backends``), any
further backend, the browser ones say, gets a row of its own the same way: its image of each
panel and its difference to WebGPU's, judged in the same cross-check. The default leaves the
browser out, to stay fast; a backend named that cannot start stops the run before the folder is
touched. It writes into one folder:

- ``images/<figure>/<panel>-wgpu.png``, ``-moderngl.png`` and ``-diff.png`` (the difference
  magnified: 1/255 is already red, 8/255 white, cyan where only one API covers a pixel), and
  for each further row ``-<backend>.png`` and ``-<backend>-diff.png`` (against WebGPU), such as
  ``-fixed-function.png`` and ``-fixed-function-diff.png`` on a fixed-function panel;
- ``report.json``: the figures, their panels, metrics, PASS or FAIL, the WGSL and GLSL of
  the functions each figure is about and the C of its fixed-function state calls;
- ``index.html``: the same data as a page that opens from disk (:mod:`wgpu_lighting.apps.gallery.page`).

The page and the JSON are made from one dictionary (:func:`run_gallery` returns it), so they
cannot disagree. The folder is built beside the old one and swapped in whole at the end
(:func:`wgpu_lighting.atomic.replace_folder`), so it always holds one run's output: a run that
fails or is killed midway leaves the old gallery as it was. :func:`write_readme_images` renders a
few of the figures into the small composite PNGs the README shows.
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from ... import __version__, atomic
from ...backends import backend_names, get_renderer
from ...backends.fixed_function import refusal, scene_calls
from ...errors import BackendUnavailable, LightingError, SceneError
from ...geometry.mesh import Mesh
from ...scene.library import get_scene
from ...scene.meshes import resolve_mesh
from ...scene.model import Scene, SceneObject
from ...shaders import LANGUAGES, shader_stems, shader_text, shown_path
from ...verify import metrics
from ...verify.crosscheck import crosscheck
from . import page as gallery_page

BACKENDS = ("wgpu", "moderngl")
"""The two APIs the gallery shows side by side, in every run: each card is WebGPU's image over
OpenGL's and their difference, and every further row is a difference to WebGPU's image."""
FIXED_FUNCTION = gallery_page.FIXED_FUNCTION
"""The third row: OpenGL's fixed-function lighting, on the panels it can draw."""
DEFAULT_ROWS = (FIXED_FUNCTION,)
"""The rows below the two APIs unless ``backends`` says otherwise: the fixed function, where it
starts (without it the gallery still builds, with a note). The browser backends are left out, so
that the default stays a few seconds; ``--backends`` asks for them."""
DEFAULT_SIZE = 224
"""Pixels per side: the whole gallery (about 50 panels) renders in well under a minute on 2 cores."""
DIFF_LEVELS = 8.0
"""The difference images show ``DIFF_LEVELS``/255 as white."""

Derive = Callable[[Scene], Scene]


# --- the figure list ----------------------------------------------------------------------------


@dataclass(frozen=True)
class Panel:
    """One image of a figure: the registry scene ``scene``, changed by ``derive`` if given."""

    slug: str
    label: str
    scene: str
    derive: Derive | None = None

    def build(self, figure_id: str) -> Scene:
        scene = get_scene(self.scene)
        if self.derive is not None:
            scene = self.derive(scene)
        return replace(scene, name=f"{figure_id}-{self.slug}")


@dataclass(frozen=True)
class Figure:
    """A figure of the lecture: what it shows (``caption``, the lecture's point in English),
    its panels, and the shader functions it is about (shown in WGSL and GLSL)."""

    id: str
    title: str
    caption: str
    functions: tuple[str, ...]
    panels: tuple[Panel, ...]


def _objects(scene: Scene, change: Callable[[Any], Any], names: Iterable[str] | None = None) -> Scene:
    wanted = None if names is None else set(names)
    objects = tuple(change(o) if wanted is None or o.name in wanted else o for o in scene.objects)
    return replace(scene, objects=objects)


def material(only: Iterable[str] | None = None, **changes: Any) -> Derive:
    """Change the material of every object (or of the objects named in ``only``)."""
    return lambda s: _objects(s, lambda o: replace(o, material=replace(o.material, **changes)), only)


def light(index: int = 0, **changes: Any) -> Derive:
    """Change one light's fields."""

    def derive(s: Scene) -> Scene:
        lights = list(s.lights)
        lights[index] = replace(lights[index], **changes)
        return replace(s, lights=tuple(lights))

    return derive


def lighting(**changes: Any) -> Derive:
    return lambda s: s.with_lighting(**changes)


def normals(source: str) -> Derive:
    """Where every object's normals come from (SceneObject.normals)."""
    return lambda s: _objects(s, lambda o: replace(o, normals=source))


def chain(*steps: Derive) -> Derive:
    def derive(s: Scene) -> Scene:
        for step in steps:
            s = step(s)
        return s

    return derive


def directional_at(degrees: float) -> Derive:
    """The first light, a directional one, turned ``degrees`` from +z (the wall's normal) towards +x."""
    a = math.radians(degrees)
    return light(0, direction=(round(math.sin(a), 15), 0.0, round(math.cos(a), 15)))


def model_matrix_normals(mesh, model) -> np.ndarray:
    """Normals that make the renderers show the WRONG transform, n' = M n.

    Every pipeline transforms a normal by the normal matrix of view_from_local = V M, which has
    the direction of (V M)^-T = V^-T M^-T = V M^-T, since V's upper 3x3 is a rotation
    (V^-T = V). Giving the mesh n_given = M^T M n makes the pipeline compute
    V M^-T M^T M n = V (M n): the model-view matrix applied to the true normal, the mistake the
    lecture warns about. Directions only: the shaders renormalise."""
    m3 = np.asarray(model, dtype=np.float64)[:3, :3]
    n = np.asarray(mesh.normals, dtype=np.float64) @ (m3.T @ m3).T
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def _normals_transformed_by_model(scene: Scene) -> Scene:
    return _objects(scene, lambda o: replace(o, mesh=_model_normals_mesh(o.mesh, o.model, o.normals), normals="given"))


@lru_cache(maxsize=4)
def _model_normals_mesh(source, model, source_normals):
    # Cached: one Mesh object per run, so the renderers upload it once (they key meshes by identity).
    mesh = resolve_mesh(SceneObject(source, normals=source_normals))
    return Mesh(mesh.positions, mesh.indices, model_matrix_normals(mesh, model), name=f"{mesh.name} (normals by M)")


def _cos_label(degrees: float) -> str:
    return f"θ = {degrees:g}°, cos θ = {max(math.cos(math.radians(degrees)), 0.0):.2f}"


_CUTOFFS = (10.0, 20.0, 30.0, 45.0)
_EXPONENTS = (0.0, 4.0, 16.0, 64.0)
_SHININESS = (2.0, 8.0, 32.0, 64.0, 128.0)
_ANGLES = (0.0, 30.0, 60.0, 75.0, 90.0)
_ATTENUATIONS = ((1.0, 0.0, 0.0), (1.0, 0.5, 0.0), (1.0, 0.0, 0.5), (1.0, 0.5, 1.0))

FIGURES: tuple[Figure, ...] = (
    Figure(
        "components",
        "Ambient, diffuse and specular",
        "The Phong model splits reflected light into three terms, and real materials always combine them. "
        "Ambient alone makes the teapot flat, diffuse gives it shape, specular adds the highlight; the first "
        "three panels each drop one term by setting its material colour to zero.",
        ("shade_lit", "ambient_and_diffuse", "specular_blinn_phong"),
        (
            Panel("ambient-diffuse", "ambient + diffuse", "components", material(specular=(0.0, 0.0, 0.0))),
            Panel("ambient-specular", "ambient + specular", "components", material(diffuse=(0.0, 0.0, 0.0))),
            Panel("diffuse-specular", "diffuse + specular", "components", material(ambient=(0.0, 0.0, 0.0))),
            Panel("all", "ambient + diffuse + specular", "components"),
        ),
    ),
    Figure(
        "lambert_law",
        "Lambert's cosine law",
        "Diffuse light depends only on the angle θ between the light and the surface normal: the wall "
        "reflects cos θ of the light, so it dims as the light turns away and goes black at 90°. "
        "The ball shows the same law at every angle at once.",
        ("diffuse_lambert", "directional_light"),
        tuple(Panel(f"angle-{int(a)}", _cos_label(a), "lambert_wall", directional_at(a)) for a in _ANGLES),
    ),
    Figure(
        "normal_matrix",
        "The normal matrix",
        "Normals are not positions: under a non-uniform scale a normal transformed by the model matrix no "
        "longer stands perpendicular to the surface, and the lighting slides off the shape. The inverse "
        "transpose (M⁻¹)ᵀ keeps it perpendicular, since nᵀ M⁻¹ M v = 0.",
        ("view_normal",),
        (
            Panel("model-matrix", "wrong: n' = M n", "flattened_sphere", _normals_transformed_by_model),
            Panel("inverse-transpose", "right: n' = (M⁻¹)ᵀ n", "flattened_sphere"),
        ),
    ),
    Figure(
        "face_vs_vertex_normals",
        "Face normals against averaged vertex normals",
        "With one normal per triangle every face is lit evenly and the mesh looks faceted. Averaging the "
        "normals of the faces that share a vertex, normalize(n₁ + n₂ + n₃), makes the same coarse mesh look smooth.",
        ("make_surface", "vertex_pass"),
        (
            Panel("sphere-face", "sphere, face normals", "faceted_sphere"),
            Panel("sphere-vertex", "sphere, averaged normals", "faceted_sphere", normals("uniform")),
            Panel("teapot-face", "teapot, face normals", "faceted_teapot"),
            Panel("teapot-vertex", "teapot, averaged normals", "faceted_teapot", normals("uniform")),
        ),
    ),
    Figure(
        "light_kinds",
        "Directional, point and spot lights",
        "A directional light (the sun) comes from one direction everywhere; a point light (a bulb) shines from "
        "a position in every direction and fades with distance; a spot light shines from a position into a cone.",
        ("directional_light", "point_light", "spot_light"),
        (
            Panel("directional", "directional (w = 0)", "light_directional"),
            Panel("point", "point (w = 1)", "light_point"),
            Panel("spot", "spot (cutoff 25°, exponent 8)", "light_spot"),
        ),
    ),
    Figure(
        "attenuation",
        "Attenuation",
        "A positional light fades as 1 / (k₀ + k₁ d + k₂ d²) with the distance d: the constant term alone keeps "
        "it at full strength everywhere, the linear and quadratic terms shrink the pool of light on the floor.",
        ("attenuation", "point_light"),
        tuple(
            Panel(f"k-{i}", f"k = ({k[0]:g}, {k[1]:g}, {k[2]:g})", "attenuation_floor", light(0, attenuation=k))
            for i, k in enumerate(_ATTENUATIONS)
        ),
    ),
    Figure(
        "spot_cutoff",
        "Spot cutoff",
        "A spot light lights only the cone within its cutoff angle of the spot direction; with exponent 0 the "
        "cone is lit evenly and ends in a sharp edge.",
        ("spot_effect", "spot_light"),
        tuple(Panel(f"cutoff-{int(c)}", f"cutoff {c:g}°", "spot_floor", light(0, spot_cutoff=c)) for c in _CUTOFFS),
    ),
    Figure(
        "spot_exponent",
        "Spot exponent",
        "Inside the cone the light falls off as cos^e of the angle from the spot direction: exponent 0 is "
        "uniform, larger exponents concentrate the light in the middle of the cone (cutoff 40° here).",
        ("spot_effect",),
        tuple(
            Panel(f"exponent-{int(e)}", f"exponent {e:g}", "spot_floor", light(0, spot_cutoff=40.0, spot_exponent=e))
            for e in _EXPONENTS
        ),
    ),
    Figure(
        "shininess",
        "Shininess",
        "The specular term is cos^s of the angle between the reflected light R and the eye: a high shininess s "
        "makes the highlight small and sharp, a low one spreads it over the surface (Phong).",
        ("specular_phong", "reflect_vector"),
        tuple(
            Panel(f"shininess-{int(s)}", f"shininess {s:g}", "shininess_sphere", material(shininess=s))
            for s in _SHININESS
        ),
    ),
    Figure(
        "phong_vs_blinn",
        "Phong against Blinn-Phong",
        "Blinn-Phong replaces the reflection vector by the half vector H = normalize(L + V), which is cheaper. "
        "With the same exponent its highlight is larger; about four times the exponent makes it look like Phong's.",
        ("specular_phong", "specular_blinn_phong", "half_vector"),
        (
            Panel("phong-16", "Phong, shininess 16", "shininess_sphere", material(shininess=16.0)),
            Panel(
                "blinn-16",
                "Blinn-Phong, shininess 16",
                "shininess_sphere",
                chain(material(shininess=16.0), lighting(model="blinn_phong")),
            ),
            Panel(
                "blinn-64",
                "Blinn-Phong, shininess 64 (4×)",
                "shininess_sphere",
                chain(material(shininess=64.0), lighting(model="blinn_phong")),
            ),
        ),
    ),
    Figure(
        "per_vertex_vs_per_pixel_coarse",
        "Per vertex against per pixel on a coarse mesh",
        "Lit per vertex (Gouraud), a point or spot light is only sampled at the few vertices and the colour is "
        "interpolated between them: the highlight smears into the triangles and a small spot can vanish. "
        "Lit per pixel the same coarse mesh shows the light where it falls.",
        ("vs_per_vertex", "vertex_value_lit", "fs_per_pixel"),
        (
            Panel("point-per-vertex", "point light, per vertex", "coarse_sphere_per_vertex"),
            Panel("point-per-pixel", "point light, per pixel", "coarse_sphere_per_pixel"),
            Panel("spot-per-vertex", "spot light, per vertex", "coarse_spot_per_vertex"),
            Panel("spot-per-pixel", "spot light, per pixel", "coarse_spot_per_vertex", lighting(frequency="per_pixel")),
        ),
    ),
    Figure(
        "per_vertex_vs_per_pixel_fine",
        "Per vertex against per pixel on a fine mesh",
        "The same lights on finely tessellated meshes: with enough vertices the per-vertex image comes close "
        "to the per-pixel one, which is why per-vertex lighting needs a precise representation of the object.",
        ("vs_per_vertex", "vertex_value_lit", "fs_per_pixel"),
        (
            Panel("point-per-vertex", "point light, per vertex", "fine_point_per_vertex"),
            Panel(
                "point-per-pixel", "point light, per pixel", "fine_point_per_vertex", lighting(frequency="per_pixel")
            ),
            Panel("spot-per-vertex", "spot light, per vertex", "fine_spot_per_vertex"),
            Panel("spot-per-pixel", "spot light, per pixel", "fine_spot_per_vertex", lighting(frequency="per_pixel")),
        ),
    ),
    Figure(
        "two_sided",
        "Two-sided lighting",
        "A material may differ between the front and the back of a polygon. With two-sided lighting the back "
        "faces use the back material and the negated normal; one-sided, the back of the turned-away plane is "
        "lit as if it faced away from the lights.",
        ("fs_per_pixel_two_sided", "is_front"),
        (
            Panel("one-sided", "one-sided (OpenGL's default)", "two_sided", lighting(two_sided=False)),
            Panel("two-sided", "two-sided: orange front, teal back", "two_sided"),
        ),
    ),
    Figure(
        "toon",
        "Toon shading",
        "The simplest non-photorealistic shader: intensity = dot(L, n) picks one of four tones of one colour. "
        "As in the lecture the intensity is computed per vertex and interpolated, and the band is picked per "
        "fragment; computed per pixel instead, the band edges follow the interpolated normals.",
        ("toon_band", "toon_intensity", "vertex_value_toon"),
        (
            Panel("per-vertex", "intensity per vertex (the lecture's)", "toon_bands_teapot"),
            Panel("per-pixel", "intensity per pixel", "toon_bands_teapot", lighting(frequency="per_pixel")),
        ),
    ),
)
"""Every figure of the lecture, in its order; tests check this against the gallery issue's list."""

FIGURE_IDS = tuple(f.id for f in FIGURES)


def figure(figure_id: str) -> Figure:
    for f in FIGURES:
        if f.id == figure_id:
            return f
    raise KeyError(f"unknown figure {figure_id!r}; figures: {', '.join(FIGURE_IDS)}")


# --- shader source by function name ---------------------------------------------------------------


def _shader_files(language: str) -> list[tuple[str, str]]:
    """(shown path, text) of every shader file of one language, in name order."""
    return [(shown_path(language, stem), shader_text(language, stem)) for stem in shader_stems(language)]


def _is_definition(line: str, name: str, language: str) -> bool:
    head = line.split("(", 1)[0].split()
    if not head or head[-1] != name or line[:1].isspace():
        return False
    if language == "wgsl":
        return head == ["fn", name]
    return len(head) == 2 and not line.rstrip().endswith(";")  # a return type, then the name; not a declaration


def function_source(name: str, language: str) -> tuple[str, str] | None:
    """(file, text) of the function ``name`` in the ``language`` ('wgsl' or 'glsl') shader files:
    the comment lines right above it and its body to the closing brace; None when it has none."""
    for path, text in _shader_files(language):
        lines = text.splitlines()
        for i, line in enumerate(lines):
            if not _is_definition(line, name, language):
                continue
            start = i
            while start > 0 and lines[start - 1].lstrip().startswith("//"):
                start -= 1
            depth, seen, end = 0, False, i
            for end in range(i, len(lines)):
                depth += lines[end].count("{") - lines[end].count("}")
                seen = seen or "{" in lines[end]
                if seen and depth <= 0:
                    break
            return path, "\n".join(lines[start : end + 1])
    return None


_NO_GLSL = {
    "vertex_pass": "No GLSL counterpart: this compute pass (wgpu_lighting/backends/wgpu/gpu_normals.py) "
    "averages normals on the GPU for wgpu only. Both backends draw these images with the same averaged normals from "
    "geometry.vertex_normals on the CPU, which follows the same rules.",
}


def figure_code(fig: Figure) -> list[dict[str, Any]]:
    """For each function of a figure: its WGSL and its GLSL (file, source), or a note saying why one is missing."""
    out = []
    for name in fig.functions:
        entry: dict[str, Any] = {"function": name}
        for language in LANGUAGES:
            found = function_source(name, language)
            if found is None:
                entry[language] = {
                    "file": None,
                    "source": None,
                    "note": _NO_GLSL.get(name, f"no {language.upper()} function named {name}"),
                }
            else:
                entry[language] = {"file": found[0], "source": found[1], "note": None}
        out.append(entry)
    return out


# --- rendering ------------------------------------------------------------------------------------

COMPARISONS = (
    "wgpu vs moderngl",
    "wgpu vs reference",
    "moderngl vs reference",
    "wgpu vs fixed-function",
    "moderngl vs fixed-function",
    "fixed-function vs reference",
)
METRICS = ("max_abs_255", "share_above_small", "coverage_mismatch", "psnr", "flip_mean")
"""What the page shows of each comparison (all of it is in report.json's ``crosscheck``)."""


def _metric_values(comparison: dict[str, Any]) -> dict[str, Any]:
    return {
        "max_abs_255": comparison["max_abs_255"],
        "share_above_small": comparison["share_above_small"],
        "coverage_mismatch": comparison["only_a"] + comparison["only_b"],
        "psnr": comparison["psnr"],
        "flip_mean": comparison["flip_mean"],
        "passed": comparison["passed"],
    }


def _panel_metrics(report: dict[str, Any]) -> dict[str, dict[str, Any]]:
    out = {}
    for key, comparison in report["pairs"].items():
        out[key] = _metric_values(comparison)
    for name, run in report["backends"].items():
        if run.get("vs_reference") is not None:
            out[f"{name} vs reference"] = _metric_values(run["vs_reference"])
    return {k: out[k] for k in COMPARISONS if k in out} | {k: v for k, v in out.items() if k not in COMPARISONS}


def fixed_function_refusal(scene: Scene, renderer: Any) -> str | None:
    """Why the fixed function does not draw ``scene``, in one short line (the field and the rule,
    without the CLI hint), or None when it does."""
    error = refusal(scene, getattr(renderer, "max_lights", 8))
    if error is None:
        return None
    return f"{error.path}: {error.rule.split(' (', 1)[0]}" if error.path else error.rule


def render_panel(
    fig: Figure,
    panel: Panel,
    size: int,
    out_dir: Path | None,
    renderers: dict[str, Any],
    rows: Sequence[str] = DEFAULT_ROWS,
) -> tuple[dict[str, Any], Any]:
    """Cross-check one panel with the two APIs and the backends of ``rows`` (the fixed function
    only when it is running and can draw the scene); write its PNGs under ``out_dir`` (when
    given). Returns the panel's report entry and the cross-check report (for the README composites)."""
    entry: dict[str, Any] = {
        "id": panel.slug,
        "label": panel.label,
        "scene": panel.scene,
        "derived": panel.derive is not None,
    }
    start = time.perf_counter()
    fixed = renderers.get(FIXED_FUNCTION) if FIXED_FUNCTION in rows else None
    fixed_function: dict[str, Any] = {"drawn": False, "refused": None, "calls": None}
    try:
        scene = panel.build(fig.id)
        if fixed is not None:
            fixed_function["refused"] = fixed_function_refusal(scene, fixed)
            if fixed_function["refused"] is None:
                fixed_function.update(drawn=True, calls=scene_calls(scene, 1.0))
        drawn = tuple(row for row in rows if row != FIXED_FUNCTION or fixed_function["drawn"])
        backends = (*BACKENDS, *drawn)
        report = crosscheck(scene, backends, (size, size), renderers=renderers)
    except LightingError as error:
        entry.update(
            passed=False,
            failures=[f"{type(error).__name__}: {error}"],
            images={},
            metrics={},
            crosscheck=None,
            fixed_function=fixed_function,
            seconds=round(time.perf_counter() - start, 3),
        )
        return entry, None
    excluded = report.excluded  # toon pixels on a band threshold, left out of every comparison
    data = report.to_dict()
    failures = list(report.failures)
    images: dict[str, str] = {}
    runs = report.runs
    for name in backends:
        if runs.get(name) is None or runs[name].image is None:
            failures.append(f"{name}: no image")
    if out_dir is not None:
        folder = Path("images") / fig.id
        for name in backends:
            run = runs.get(name)
            if run is not None and run.image is not None:
                images[name] = (folder / f"{panel.slug}-{name}.png").as_posix()
                metrics.write_png(out_dir / images[name], run.image)
        # the difference of each row to WebGPU's image: OpenGL's in "diff", each further row's below it
        for name, kind in ((BACKENDS[1], "diff"), *((row, f"{row}-diff") for row in drawn)):
            a, b = runs.get(BACKENDS[0]), runs.get(name)
            if a is not None and b is not None and a.image is not None and b.image is not None:
                heat = metrics.diff_heatmap(a.image, b.image, mask_a=a.covered, mask_b=b.covered, levels=DIFF_LEVELS)
                images[kind] = (folder / f"{panel.slug}-{kind}.png").as_posix()
                metrics.write_png(out_dir / images[kind], heat)
    entry.update(
        passed=not failures,
        failures=failures,
        images=images,
        metrics=_panel_metrics(data),
        crosscheck=data,
        fixed_function=fixed_function,
        band_edge_pixels_excluded=excluded,
        seconds=round(time.perf_counter() - start, 3),
    )
    return entry, report


def figure_fixed_function(panels: Sequence[dict[str, Any]], available: bool) -> dict[str, Any]:
    """A figure's fixed-function part: which panels it drew, the C state calls of the first of them
    (every drawn panel's are in its own entry), or why it drew none."""
    drawn = [p for p in panels if p["fixed_function"]["drawn"]]
    calls = None
    if drawn:
        first = drawn[0]
        calls = {"panel": first["id"], "label": first["label"], "source": first["fixed_function"]["calls"]}
    reasons = list(dict.fromkeys(p["fixed_function"]["refused"] for p in panels if p["fixed_function"]["refused"]))
    note = None
    if available and not drawn:
        note = "no panel drawn by the fixed function: " + "; ".join(reasons)
    return {"drawn": [p["id"] for p in drawn], "calls": calls, "note": note}


def _renderers(why_not: dict[str, str] | None = None) -> dict[str, Any]:
    """One renderer per backend of the default gallery for the whole run (start-up is the costly
    part). A backend that cannot start is left out, and why goes into ``why_not``: the cross-check
    reports the two APIs as unavailable, with what to install; without the fixed function the page
    has no third row."""
    out = {}
    for name in (*BACKENDS, *DEFAULT_ROWS):
        try:
            out[name] = get_renderer(name)
        except LightingError as error:
            if why_not is not None:
                why_not[name] = str(error)
    return out


def gallery_backends(names: Sequence[str]) -> tuple[str, ...]:
    """The backends of a gallery asked for by name: the two APIs first, then the further rows in
    the order given, each once, except that the fixed function's row goes last: it is the row a
    panel may lack, so the rows every panel has stay in one place on every card. A SceneError
    (worded for ``--backends``) names a name that is no backend, or the API that is missing:
    every card is WebGPU's image against OpenGL's, and every further row is compared with both."""
    known = backend_names()  # the registry's: a third party's backend is a row like ours
    unknown = [name for name in names if name not in known]
    if unknown:
        raise SceneError("--backends", f"{', '.join(unknown)} is not one of {', '.join(known)}")
    missing = [name for name in BACKENDS if name not in names]
    if missing:
        raise SceneError(
            "--backends",
            f"the gallery draws every figure with {' and '.join(BACKENDS)} (each card is WebGPU's image against "
            f"OpenGL's, and every further row is compared with both); add {', '.join(missing)}",
        )
    further = sorted((name for name in dict.fromkeys(names) if name not in BACKENDS), key=lambda n: n == FIXED_FUNCTION)
    return (*BACKENDS, *further)


def _named_renderers(names: Sequence[str]) -> dict[str, Any]:
    """One renderer per backend asked for, for the whole run. Unlike the default gallery's, a
    backend that cannot start is an error (BackendUnavailable with what to install): a gallery
    asked to show Chromium's images and quietly showing none would look like one that has them."""
    out = {}
    for name in names:
        try:
            out[name] = get_renderer(name)
        except LightingError as error:
            raise BackendUnavailable(f"--backends: {name} cannot start here: {error}") from None
    return out


def _progress(total: int, enabled: bool):
    """A tqdm bar on stderr, or None: only when enabled and stderr is a terminal, so that a
    log or a CI job gets no carriage-return clutter."""
    if enabled and sys.stderr.isatty():
        try:
            from tqdm import tqdm

            return tqdm(total=total, unit="panel", desc="gallery", leave=False, file=sys.stderr)
        except ImportError:  # pragma: no cover - tqdm is a dependency
            pass
    return None


GALLERY_FILES = frozenset({"images", "report.json", "index.html"})
"""What a gallery folder holds. The whole folder is replaced, so one holding anything else
(``--out .``, say) is refused rather than emptied."""


def run_gallery(
    out_dir: str | os.PathLike,
    size: int = DEFAULT_SIZE,
    *,
    figures: Sequence[str] | None = None,
    progress: bool = True,
    backends: Sequence[str] | None = None,
) -> dict[str, Any]:
    """Render the figures (all, or those named) into ``out_dir``: PNGs, report.json and index.html,
    and nothing else (a folder holding other files is refused). ``backends`` names the backends
    to draw (:func:`gallery_backends`; each must start); without it, the two APIs and the fixed
    function where it starts. Returns the report dictionary both files were written from."""
    chosen = FIGURES if not figures else tuple(figure(f) for f in figures)
    rows = DEFAULT_ROWS if backends is None else gallery_backends(backends)[len(BACKENDS) :]
    out = Path(out_dir)
    atomic.refuse_foreign_folder(out, GALLERY_FILES, "a gallery")
    gallery_page.token_css()  # the page's highlighter (the gallery extra), asked before a minute of rendering
    start = time.perf_counter()
    why_not: dict[str, str] = {}
    # Started before the folder is: a backend asked for that cannot start stops the run with the old gallery intact.
    asked = None if backends is None else (*BACKENDS, *rows)
    renderers = _renderers(why_not) if asked is None else _named_renderers(asked)
    return atomic.replace_folder(
        out, lambda folder: _build_gallery(folder, chosen, size, progress, rows, asked, renderers, why_not, start)
    )


def _build_gallery(
    out: Path,
    chosen: Sequence[Figure],
    size: int,
    progress: bool,
    rows: Sequence[str],
    backends: Sequence[str] | None,
    renderers: dict[str, Any],
    why_not: dict[str, str],
    start: float,
) -> dict[str, Any]:
    fixed_available = FIXED_FUNCTION in rows and FIXED_FUNCTION in renderers
    bar = _progress(sum(len(f.panels) for f in chosen), progress)
    entries: list[dict[str, Any]] = []
    try:
        for fig in chosen:
            panels = []
            for panel in fig.panels:
                if bar is not None:
                    bar.set_postfix_str(f"{fig.id}/{panel.slug}", refresh=False)
                panels.append(render_panel(fig, panel, size, out, renderers, rows)[0])
                if bar is not None:
                    bar.update(1)
            entries.append(
                {
                    "id": fig.id,
                    "title": fig.title,
                    "caption": fig.caption,
                    "passed": all(p["passed"] for p in panels),
                    "panels": panels,
                    "code": figure_code(fig),
                    "fixed_function": figure_fixed_function(panels, fixed_available),
                }
            )
    finally:
        if bar is not None:
            bar.close()
    report = {
        "title": "Lighting and materials: the lecture's figures on WebGPU and OpenGL",
        "generator": f"wgpu-lighting {__version__} gallery",
        "created": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "size": [size, size],
        "backends": {name: str(getattr(r, "description", "")) for name, r in renderers.items()},
        "rows": list(rows),  # the backends below the two APIs, in the cards' order
        "backends_asked": None if backends is None else list(backends),  # None: the default gallery
        "fixed_function": {
            "available": fixed_available,
            "note": None
            if fixed_available or FIXED_FUNCTION not in rows
            else "no fixed-function row: the fixed-function backend is unavailable "
            f"({why_not.get(FIXED_FUNCTION, 'not started')})",
        },
        "diff_levels": DIFF_LEVELS,
        "passed": all(e["passed"] for e in entries),
        "figure_count": len(entries),
        "panel_count": sum(len(e["panels"]) for e in entries),
        "seconds": round(time.perf_counter() - start, 2),
        "figures": entries,
    }
    gallery_page.write(report, out)
    return report


# --- README images --------------------------------------------------------------------------------

README_IMAGES: dict[str, tuple[str, tuple[str, ...], int]] = {
    # file stem: (figure, panels in order, columns)
    "components": ("components", ("ambient-diffuse", "ambient-specular", "diffuse-specular", "all"), 2),
    "per-vertex-vs-per-pixel": (
        "per_vertex_vs_per_pixel_coarse",
        ("point-per-vertex", "point-per-pixel", "spot-per-vertex", "spot-per-pixel"),
        4,
    ),
    "toon": ("toon", ("per-vertex", "per-pixel"), 2),
}
README_CROSSCHECK = ("webgpu-opengl-difference", "light_kinds", "spot")
"""One panel as WebGPU | OpenGL | magnified difference."""


def _labelled(image: np.ndarray, label: str) -> np.ndarray:
    """The image with ``label`` on a dark strip under it."""
    from PIL import Image, ImageDraw

    tile = Image.fromarray(metrics.as_uint8(image)).convert("RGB")
    strip = 18
    canvas = Image.new("RGB", (tile.width, tile.height + strip), (24, 24, 28))
    canvas.paste(tile, (0, 0))
    draw = ImageDraw.Draw(canvas)
    text = label
    while draw.textlength(text) > tile.width - 8 and len(text) > 4:
        # "..." rather than an ellipsis: Pillow 10.0's default bitmap font is latin-1 only.
        text = text[:-4].rstrip() + "..."
    draw.text(((tile.width - draw.textlength(text)) / 2, tile.height + 3), text, fill=(235, 235, 235))
    return np.asarray(canvas.convert("RGBA"))


def _grid(tiles: list[np.ndarray], columns: int, gap: int = 4) -> np.ndarray:
    rows = [
        metrics.side_by_side(*tiles[i : i + columns], gap=gap, gap_colour=(24, 24, 28, 255))
        for i in range(0, len(tiles), columns)
    ]
    width = max(r.shape[1] for r in rows)
    parts = []
    for i, row in enumerate(rows):
        if i:
            parts.append(np.tile(np.array((24, 24, 28, 255), np.uint8), (gap, width, 1)))
        padded = np.tile(np.array((24, 24, 28, 255), np.uint8), (row.shape[0], width, 1))
        padded[:, : row.shape[1]] = row
        parts.append(padded)
    return np.concatenate(parts, axis=0)


def _ascii(label: str) -> str:
    """PIL's built-in bitmap font has no Greek or superscripts."""
    return label.replace("θ", "theta").replace("°", " deg").replace("×", "x").replace("⁻¹", "^-1").replace("ᵀ", "^T")


def write_readme_images(folder: str | os.PathLike, size: int = 192) -> tuple[list[Path], list[str]]:
    """The README's composites: WebGPU images of a few figures with labels, and one panel as
    WebGPU | OpenGL | difference. Returns the files written and the cross-check failures (a
    composite is written even when its panel fails, so the failure can be seen)."""
    out = Path(folder)
    renderers = _renderers()
    written: list[Path] = []
    failures: list[str] = []

    def panel_report(figure_id: str, slug: str):
        fig = figure(figure_id)
        panel = next(p for p in fig.panels if p.slug == slug)
        entry, report = render_panel(fig, panel, size, None, renderers)
        failures.extend(f"{figure_id}/{slug}: {f}" for f in entry["failures"])
        if report is None:
            raise RuntimeError(f"{figure_id}/{slug} could not be rendered: {entry['failures']}")
        return panel, report

    for stem, (figure_id, slugs, columns) in README_IMAGES.items():
        tiles = []
        for slug in slugs:
            panel, report = panel_report(figure_id, slug)
            tiles.append(_labelled(report.runs["wgpu"].image, _ascii(panel.label)))
        written.append(metrics.write_png(out / f"{stem}.png", _grid(tiles, columns)))
    stem, figure_id, slug = README_CROSSCHECK
    panel, report = panel_report(figure_id, slug)
    a, b = report.runs["wgpu"], report.runs["moderngl"]
    heat = metrics.diff_heatmap(a.image, b.image, mask_a=a.covered, mask_b=b.covered, levels=DIFF_LEVELS)
    pair = report.pairs[("wgpu", "moderngl")]
    tiles = [
        _labelled(a.image, "WebGPU (lavapipe)"),
        _labelled(b.image, "OpenGL (llvmpipe)"),
        _labelled(heat, f"difference x{255 / DIFF_LEVELS:.0f}: max {pair.max_abs_255:.0f}/255"),
    ]
    written.append(metrics.write_png(out / f"{stem}.png", _grid(tiles, 3)))
    return written, failures
