"""Shader variants: each scene gets WGSL holding only what it uses.

A :class:`ShaderKey` names a variant: the reflection ``model``, the evaluation ``frequency``,
the effective ``light_kinds`` present, ``two_sided``, the ``pass_name`` it runs in and where
its ``lights`` come from (and the benchmark's ``approximation``). It is frozen and hashable and
is the renderer's pipeline cache key (together with the target format and the sample count).

The passes (:data:`PASSES`): ``colour`` draws the scene (rgba8 and float targets alike),
``gbuffer`` writes what the per-pixel pass shades, ``triangles`` each pixel's triangle where the
API has no primitive index (the browsers'), ``vertices`` is the compute pass that reads
the per-vertex values back, and ``deferred`` and ``tiled`` are compute passes over the G-buffer
(:mod:`wgpu_lighting.backends.wgpu.light_paths`). The light sources (:data:`LIGHT_SOURCES`):
``uniform`` is the ``Lights`` uniform (at most MAX_LIGHTS, sorted by kind: the variant holds
code for the kinds present), ``list`` the storage list (any number, every kind: kinds are data
there), ``none`` a pass that lights nothing. Not every combination exists: :data:`COMBINATIONS`
is the table of the valid ones (as Filament's Variant.h documents its bits), the constructor
checks a key against it and :func:`all_keys` enumerates it.

The source of a variant is the WGSL files of ``wgsl/`` joined in one fixed order
(:data:`FILE_ORDER`), skipping those it does not need, plus a short generated *dispatch*
(:func:`dispatch`): a handful of one-line functions that name the model's functions and call
one loop per light kind present. :func:`dispatch` is one table, rendered into WGSL
(:func:`dispatch_wgsl`) and into the GLSL port's (:func:`dispatch_glsl`), so the two cannot
drift. There is no template engine: every other line that runs is on disk as it is.

What changes the key, and so compiles: the reflection model, the frequency, which light
kinds the scene has and two-sidedness. What does not: light values, materials, the camera,
toon bands - they are uniforms. The number of lights of each kind is the *light layout*
(``layout.light_ends``): a specialised variant's light loops are bounded by the override
constants :data:`LIGHT_LAYOUT`, which its pipeline sets, so the compiler knows the trip
counts (an unknown bound cost about half the per-pixel pass on lavapipe, docs/renderer.md).
A new light layout is a new pipeline of the same shader module (:meth:`ShaderKey.pipeline_constants`).

The all-features variant (``ShaderKey.all_features(frequency)``, model ``all``) holds every
light kind and every model and picks model and sidedness at run time from ``Frame.model`` and
``Frame.two_sided``, and its light loops read their bounds from the Lights uniform: the
benchmark's baseline for what specialising saves.

``approximation`` (:data:`APPROXIMATIONS`, ``exact`` first) swaps a cheaper named WGSL
function in behind one of the dispatch's forwarders, ``specular_power`` or
``normalize_per_light`` (Filament's shape: one file per approximation, its first comment
citing its source, and a one-line dispatch picking it). They are for the speed-versus-error
benchmark, in lit colour variants only, and wgpu only: the GLSL port calls the same forwarders,
always exact. The exact variant holds no approximation code.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import KW_ONLY, dataclass
from functools import cache
from itertools import combinations

import numpy as np

from ..scene.model import COLOR_MATERIAL_MODES, COLOR_MATERIAL_TERMS, FREQUENCIES, REFLECTION_MODELS, Scene
from ..shading.layout import LIGHT_KINDS
from ..shading.transforms import effective_light_kinds
from . import shader_text, shown_path

LIT_MODELS = ("lambert", "phong", "blinn_phong")
ALL = "all"
NONE = "none"
PASSES = ("colour", "gbuffer", "triangles", "vertices", "deferred", "tiled")
LIGHT_SOURCES = ("uniform", "list", "none")
PIXEL_RECORD_PASSES = ("gbuffer", "triangles")
"""The passes that record what each pixel shows for the reference instead of lighting it."""

APPROXIMATIONS = ("exact", "schlick_specular", "f16", "inverse_sqrt")
"""Shader approximations, the exact one first (benchmark only; wgpu only, see the module doc)."""
_APPROXIMATION_FILE = {"schlick_specular": "approx_schlick", "f16": "approx_f16", "inverse_sqrt": "approx_inverse_sqrt"}
# What the dispatch's specular_power(x, n) and normalize_per_light(v) forward to.
_SPECULAR_POWER = {"schlick_specular": "schlick_power", "f16": "power_f16"}
_NORMALIZE_PER_LIGHT = {"inverse_sqrt": "normalize_inverse_sqrt"}
_APPROXIMATED_MODELS = {
    "schlick_specular": ("phong", "blinn_phong"),
    "f16": ("phong", "blinn_phong"),
    "inverse_sqrt": LIT_MODELS,
}
LIGHT_LAYOUT = ("DIRECTIONAL_END", "POINT_END", "SPOT_END")
"""The override constants bounding a specialised variant's light loops, in ``layout.light_ends``
order; the Lights uniform's fields of the same names (lower case) hold the same values."""
F16_DIRECTIVE = "enable f16;"
"""The first line of the variants that evaluate in half precision (needs the shader-f16 feature)."""


# --- the valid combinations -----------------------------------------------------------------


@dataclass(frozen=True)
class Combination:
    """One row of :data:`COMBINATIONS`: a pass, where its lights come from, and the models,
    frequencies and sidednesses it takes. ``name`` starts the label of its variants.
    ``light_kinds``: ``scene`` (the kinds the scene has, one loop each), ``every`` (the list
    holds them as data) or ``none``."""

    name: str
    pass_name: str
    lights: str
    models: tuple[str, ...]
    frequencies: tuple[str, ...] = FREQUENCIES
    light_kinds: str = "scene"
    sides: tuple[bool, ...] = (False, True)
    approximations: tuple[str, ...] = ("exact",)
    color_materials: tuple[str, ...] = ("off",)


COMBINATIONS = (
    Combination(
        "colour",
        "colour",
        "uniform",
        REFLECTION_MODELS + (ALL,),
        approximations=APPROXIMATIONS,
        color_materials=COLOR_MATERIAL_MODES,
    ),
    Combination("forward_list", "colour", "list", LIT_MODELS, light_kinds="every"),
    Combination("vertices", "vertices", "uniform", REFLECTION_MODELS + (ALL,), ("per_vertex",)),
    Combination("gbuffer", "gbuffer", "none", (NONE,), ("per_pixel",), light_kinds="none", sides=(False,)),
    Combination("triangles", "triangles", "none", (NONE,), ("per_pixel",), light_kinds="none", sides=(False,)),
    Combination("deferred", "deferred", "list", LIT_MODELS, ("per_pixel",), light_kinds="every"),
    Combination("deferred", "deferred", "uniform", ("toon",), ("per_pixel",), light_kinds="none"),
    Combination("tiled", "tiled", "list", LIT_MODELS, ("per_pixel",), light_kinds="every"),
)
"""Every valid (pass, light source) pair and what it takes; wgsl/README.md has the same table.
Rules for every row: toon and ``none`` hold no light kinds (toon's one light is the uniform's
``lights.items[toon_light]``, even in the deferred pass); ``all`` holds every kind and is
two-sided; approximations are for specialised lit models only (:data:`_APPROXIMATED_MODELS`);
a colour material (``color_materials``, the scene's ``lighting.color_material``) is for the
specialised lit models, exact (toon's colours are its bands; the all-features variant is the
benchmark's baseline, which draws no colour array)."""


def combination(pass_name: str, lights: str | None, model: str) -> Combination:
    """The row a key belongs to (``lights`` None: the pass's first source for the model)."""
    if pass_name not in PASSES:
        raise ValueError(f"pass {pass_name!r} is not one of {PASSES}")
    rows = [row for row in COMBINATIONS if row.pass_name == pass_name and model in row.models]
    if not rows:
        models = sorted({m for row in COMBINATIONS if row.pass_name == pass_name for m in row.models})
        raise ValueError(f"the {pass_name} pass takes one of {tuple(models)}, not {model!r}")
    for row in rows:
        if lights in (None, row.lights):
            return row
    others = [row for row in COMBINATIONS if row.pass_name == pass_name and row.lights == lights]
    names = ", ".join(sorted({row.name for row in others})) or "no such variant"
    models = sorted({m for row in others for m in row.models})
    raise ValueError(f"the {pass_name} pass with {lights!r} lights ({names}) takes {tuple(models)}, not {model!r}")


FILE_ORDER = (
    "types",
    "bindings",
    "spaces",
    "math",
    "approx_schlick",
    "approx_f16",
    "approx_inverse_sqrt",
    "surface",
    "lights",
    "attenuation",
    "light_directional",
    "light_point",
    "light_spot",
    "reflection",
    "lambert",
    "specular",
    "phong",
    "blinn_phong",
    "lit",
    "toon",
    "<dispatch>",
    "all_features",
    "color_material",
    "pixel_varying",
    "pixel_varying_coloured",
    "per_pixel",
    "per_pixel_coloured",
    "per_pixel_two_sided",
    "per_pixel_two_sided_coloured",
    "per_vertex",
    "per_vertex_coloured",
    "per_vertex_two_sided",
    "per_vertex_two_sided_coloured",
    "gbuffer",
    "triangle_index",
    "vertex_check",
    "light_span",
    "light_list",
    "tile_list",
    "forward_list",
    "deferred",
    "tiled",
)
"""Every WGSL module in the order a variant joins them; ``<dispatch>`` is the generated part."""

_PASS_FILES = {
    "gbuffer": ("pixel_varying", "gbuffer"),
    "triangles": ("triangle_index",),
    "vertices": ("vertex_check",),
    "deferred": ("light_span", "deferred"),  # its entry points set light_span, even toon's
    "tiled": ("light_span", "deferred", "tiled"),
}
"""The entry points' files of every pass but colour (whose files are by frequency and sides)."""
_LIST_FILES = {
    "colour": ("light_span", "light_list", "forward_list"),
    "deferred": ("light_span", "light_list", "tile_list"),
    "tiled": ("light_span", "light_list", "tile_list"),
}
"""The storage list's files, by pass: a render pass never holds tile_list.wgsl's read_write
tile lists (vertex stages may not bind read_write storage)."""


@dataclass(frozen=True)
class ShaderKey:
    """One shader variant. Build it with :meth:`for_scene`, :meth:`gbuffer` or
    :meth:`all_features`; the constructor checks the key against :data:`COMBINATIONS` and
    normalises it (toon and the G-buffer do not loop over lights, so their ``light_kinds`` is
    empty)."""

    model: str
    frequency: str
    light_kinds: tuple[str, ...]
    two_sided: bool
    _: KW_ONLY
    pass_name: str = "colour"
    lights: str = "uniform"
    approximation: str = "exact"
    color_material: str = "off"

    def __post_init__(self) -> None:
        if self.pass_name not in PASSES:
            raise ValueError(f"pass {self.pass_name!r} is not one of {PASSES}")
        if self.lights not in LIGHT_SOURCES:
            raise ValueError(f"lights {self.lights!r} is not one of {LIGHT_SOURCES}")
        if self.frequency not in FREQUENCIES:
            raise ValueError(f"frequency {self.frequency!r} is not one of {FREQUENCIES}")
        kinds = tuple(k for k in LIGHT_KINDS if k in set(self.light_kinds))
        if len(kinds) != len(set(self.light_kinds)):
            raise ValueError(f"light kinds {self.light_kinds!r} are not a subset of {LIGHT_KINDS}")
        if self.model not in REFLECTION_MODELS + (ALL, NONE):
            raise ValueError(f"model {self.model!r} is not one of {REFLECTION_MODELS + (ALL,)}")
        if self.pass_name in PIXEL_RECORD_PASSES:  # one variant each, whatever the scene
            object.__setattr__(self, "model", NONE)
            object.__setattr__(self, "lights", "none")
        row = combination(self.pass_name, self.lights, self.model)
        # The passes over the G-buffer light pixels, whatever the scene's frequency; the vertices
        # pass reads the per-vertex stage, so a per_pixel key for it is a mistake.
        if len(row.frequencies) == 1 and self.pass_name != "vertices":
            object.__setattr__(self, "frequency", row.frequencies[0])
        if self.frequency not in row.frequencies:
            raise ValueError(
                f"the {self.pass_name} pass reads the {row.frequencies[0]} stage: "
                f"frequency must be {row.frequencies[0]}"
            )
        if self.model in ("toon", NONE) or row.light_kinds == "none":
            kinds = ()
        elif self.model == ALL or row.light_kinds == "every":
            kinds = LIGHT_KINDS
        object.__setattr__(self, "light_kinds", kinds)
        object.__setattr__(self, "two_sided", self.model == ALL or (bool(self.two_sided) and True in row.sides))
        self._check_approximation(row)
        self._check_color_material(row)

    def _check_color_material(self, row: Combination) -> None:
        # The colour array is drawn by the specialised lit colour variants, exact.
        if self.color_material not in COLOR_MATERIAL_MODES:
            raise ValueError(f"color_material {self.color_material!r} is not one of {COLOR_MATERIAL_MODES}")
        if self.color_material == "off":
            return
        if self.color_material not in row.color_materials or self.model not in LIT_MODELS:
            raise ValueError(
                f"color_material {self.color_material!r} is for the lit colour variants, not {row.name}:{self.model}"
            )
        if self.approximation != "exact":
            raise ValueError(f"color_material {self.color_material!r} draws exact, not {self.approximation!r}")

    def _check_approximation(self, row: Combination) -> None:
        # Specialised lit colour variants only. A model the approximation has nothing to act on
        # (lambert has no highlight, toon no light loop) draws exact, as toon drops its light kinds.
        if self.approximation not in APPROXIMATIONS:
            raise ValueError(f"approximation {self.approximation!r} is not one of {APPROXIMATIONS}")
        if self.approximation == "exact" or self.pass_name in PIXEL_RECORD_PASSES:
            object.__setattr__(self, "approximation", "exact")
            return
        if self.approximation not in row.approximations or self.model == ALL:
            raise ValueError(
                f"approximation {self.approximation!r} is for specialised colour variants, not {row.name}:{self.model}"
            )
        if self.model not in _APPROXIMATED_MODELS[self.approximation]:
            object.__setattr__(self, "approximation", "exact")

    # --- construction -----------------------------------------------------------------------

    @classmethod
    def for_scene(
        cls,
        scene: Scene,
        pass_name: str = "colour",
        *,
        lights: str | None = None,
        all_features: bool = False,
        approximation: str = "exact",
    ) -> ShaderKey:
        """The variant that draws ``scene`` in ``pass_name``, its lights from ``lights`` (None:
        the pass's first source in COMBINATIONS for the scene's model; ``list`` in the colour
        pass is the forward pass over the storage list)."""
        lighting = scene.lighting
        if pass_name == "gbuffer":
            return cls.gbuffer()
        if pass_name == "triangles":
            return cls.triangles()
        if all_features:
            if approximation != "exact":
                raise ValueError("approximations are for the specialised variants, not all_features")
            if lighting.color_material != "off":
                raise ValueError("color_material is for the specialised variants, not all_features")
            return cls.all_features(lighting.frequency, pass_name)
        frequency = "per_vertex" if pass_name == "vertices" else lighting.frequency
        lights = combination(pass_name, lights, lighting.model).lights
        return cls(
            lighting.model,
            frequency,
            tuple(effective_light_kinds(scene)),
            lighting.two_sided,
            pass_name=pass_name,
            lights=lights,
            approximation=approximation,
            color_material=lighting.color_material,
        )

    @classmethod
    def gbuffer(cls) -> ShaderKey:
        return cls(NONE, "per_pixel", (), False, pass_name="gbuffer")

    @classmethod
    def triangles(cls) -> ShaderKey:
        """Each pixel's triangle index, drawn unindexed (triangle_index.wgsl): the G-buffer's
        complement where no primitive index exists (WGSL without the extension, GLSL ES 3.00)."""
        return cls(NONE, "per_pixel", (), False, pass_name="triangles")

    @classmethod
    def all_features(cls, frequency: str = "per_pixel", pass_name: str = "colour") -> ShaderKey:
        return cls(ALL, frequency, LIGHT_KINDS, True, pass_name=pass_name)

    # --- what the variant holds -------------------------------------------------------------

    @property
    def combination(self) -> Combination:
        """The row of :data:`COMBINATIONS` this key is in."""
        return combination(self.pass_name, self.lights, self.model)

    @property
    def models(self) -> tuple[str, ...]:
        """The reflection models whose code the variant holds."""
        if self.model == ALL:
            return REFLECTION_MODELS
        return () if self.model == NONE else (self.model,)

    @property
    def entry_points(self) -> tuple[str, ...]:
        """(vertex, fragment) entry points, or the compute ones."""
        if self.pass_name == "gbuffer":
            return ("vs_per_pixel", "fs_gbuffer")
        if self.pass_name == "triangles":
            return ("vs_triangle_index", "fs_triangle_index")
        if self.pass_name == "vertices":
            return ("cs_vertex_values",)
        if self.pass_name == "deferred":
            return ("cs_deferred", "cs_deferred_float")
        if self.pass_name == "tiled":
            return ("cs_tile_cull", "cs_tiled", "cs_tiled_float")
        suffix = "_two_sided" if self.two_sided else ""
        coloured = "_coloured" if self.coloured else ""
        if self.frequency == "per_pixel":
            return ("vs_per_pixel" + coloured, "fs_per_pixel" + suffix + coloured)
        return ("vs_per_vertex" + suffix + coloured, "fs_per_vertex" + suffix)

    @property
    def coloured(self) -> bool:
        """Whether the variant reads the colour array (a colour material): its vertex input has
        location 2, the mesh's colours, in a vertex buffer of their own."""
        return self.color_material != "off"

    @property
    def modules(self) -> tuple[str, ...]:
        """The WGSL modules of this variant, in FILE_ORDER."""
        models = set(self.models)
        lit = bool(models & set(LIT_MODELS))
        kinds = set(self.light_kinds)
        wanted = {"types", "bindings", "spaces", "math", "surface"}
        if models:
            wanted |= {"lights", "<dispatch>"}
        if lit:
            wanted |= {"reflection", "lit"} | {f"light_{k}" for k in kinds}
            if kinds & {"point", "spot"}:
                wanted.add("attenuation")
            wanted |= models & set(LIT_MODELS)
            if models & {"phong", "blinn_phong"}:
                wanted.add("specular")
        if "toon" in models:
            wanted.add("toon")
        if self.model == ALL:
            wanted.add("all_features")
        if self.pass_name != "colour":
            wanted |= set(_PASS_FILES[self.pass_name])
        elif self.frequency == "per_pixel":
            coloured = "_coloured" if self.coloured else ""
            wanted |= {
                "pixel_varying" + coloured,
                ("per_pixel_two_sided" if self.two_sided else "per_pixel") + coloured,
            }
        else:
            stage = "per_vertex_two_sided" if self.two_sided else "per_vertex"
            wanted |= {stage, stage + "_coloured"} if self.coloured else {stage}
        if self.coloured:
            wanted.add("color_material")
        if self.lights == "list":
            wanted |= set(_LIST_FILES[self.pass_name])
        if self.approximation != "exact":
            wanted.add(_APPROXIMATION_FILE[self.approximation])
        return tuple(name for name in FILE_ORDER if name in wanted)

    @property
    def takes_light_layout(self) -> bool:
        """Whether the pipeline sets :data:`LIGHT_LAYOUT` (the variant loops over the Lights
        uniform's lights with bounds known when it is built); the all-features variant and the
        storage list's variants read their counts at run time."""
        return self.lights == "uniform" and self.model != ALL and bool(self.light_kinds)

    def pipeline_constants(self, light_ends: tuple[int, int, int] | None) -> dict[str, int]:
        """The override constants of this variant's pipeline for a scene's ``layout.light_ends``
        (None: a layout of one light of each kind the variant holds, to compile it alone)."""
        if not self.takes_light_layout:
            return {}
        if light_ends is None:
            counts = [int(kind in self.light_kinds) for kind in LIGHT_KINDS]
            light_ends = (counts[0], counts[0] + counts[1], sum(counts))
        return dict(zip(LIGHT_LAYOUT, light_ends, strict=True))

    @property
    def label(self) -> str:
        kinds = "+".join(self.light_kinds) or "no-lights"
        sides = "two-sided" if self.two_sided else "one-sided"
        approximation = "" if self.approximation == "exact" else f"/{self.approximation}"
        coloured = f"/color-{self.color_material}" if self.coloured else ""
        return f"{self.combination.name}:{self.model}/{self.frequency}/{kinds}/{sides}{approximation}{coloured}"

    def source(self) -> str:
        return shader_source(self)


def triangle_indices(recorded: np.ndarray, object_index: np.ndarray) -> np.ndarray:
    """(H, W) each pixel's triangle index from the triangles pass's read-back target (H, W, 4):
    x = triangle + 1, y = object + 1 (triangle_index.wgsl); -1 where nothing is, or where the
    pass showed another object than the G-buffer's ``object_index`` (a depth tie the two passes
    broke apart)."""
    same_object = recorded[..., 1].astype(np.int64) - 1 == object_index
    return np.where((object_index >= 0) & same_object, recorded[..., 0].astype(np.int64) - 1, -1)


def all_keys() -> tuple[ShaderKey, ...]:
    """Every variant :data:`COMBINATIONS` allows: every scene's, plus the all-features ones.
    Its size is pinned by tests/shaders/test_variants.py, so a new axis cannot slip in untested."""
    kind_sets = [c for r in range(len(LIGHT_KINDS) + 1) for c in combinations(LIGHT_KINDS, r)]
    kinds_of_row: dict[str, list[tuple[str, ...]]] = {"scene": kind_sets, "every": [LIGHT_KINDS], "none": [()]}
    keys: dict[ShaderKey, None] = {}  # the constructor normalises; equal keys collapse
    for row in COMBINATIONS:
        for approximation, color_material in [(a, "off") for a in row.approximations] + [
            ("exact", mode) for mode in row.color_materials if mode != "off"
        ]:
            for model in row.models:
                if approximation != "exact" and model not in _APPROXIMATED_MODELS[approximation]:
                    continue
                if color_material != "off" and model not in LIT_MODELS:
                    continue
                for frequency in row.frequencies:
                    for kinds in kinds_of_row[row.light_kinds]:
                        for two_sided in row.sides:
                            key = ShaderKey(
                                model,
                                frequency,
                                kinds,
                                two_sided,
                                pass_name=row.pass_name,
                                lights=row.lights,
                                approximation=approximation,
                                color_material=color_material,
                            )
                            keys[key] = None
    return tuple(keys)


# --- the dispatch: one table, two languages -------------------------------------------------


@dataclass(frozen=True)
class DispatchFunction:
    """A function the shader files call and a variant's dispatch defines, in WGSL types."""

    name: str
    returns: str
    parameters: tuple[tuple[str, str], ...] = ()


_SURFACE_MATERIAL = (("s", "Surface"), ("m", "Material"))
LIGHT_CONTRIBUTION = DispatchFunction(
    "light_contribution", "vec3<f32>", (("light", "Light"), ("incident", "Incident")) + _SURFACE_MATERIAL
)
SHADE_SURFACE = DispatchFunction("shade_surface", "vec4<f32>", _SURFACE_MATERIAL)
VERTEX_VALUE = DispatchFunction("vertex_value", "vec4<f32>", _SURFACE_MATERIAL)
COLOUR_FROM_VERTEX_VALUE = DispatchFunction("colour_from_vertex_value", "vec4<f32>", (("value", "vec4<f32>"),))
SUM_LIGHTS = DispatchFunction("sum_lights", "vec3<f32>", _SURFACE_MATERIAL)
TWO_SIDED_ENABLED = DispatchFunction("two_sided_enabled", "bool")
SPECULAR_POWER = DispatchFunction("specular_power", "f32", (("x", "f32"), ("n", "f32")))
LIGHT_RANGE_ENDS = tuple(DispatchFunction(name.lower(), "u32") for name in LIGHT_LAYOUT)
"""directional_end(), point_end(), spot_end(): the light loops' bounds."""
NORMALIZE_PER_LIGHT = DispatchFunction("normalize_per_light", "vec3<f32>", (("v", "vec3<f32>"),))
COLOR_MATERIAL_TERMS_FUNCTION = DispatchFunction("color_material_terms", "u32")
"""The material terms the colour material replaces: COLOUR_EMISSION | COLOUR_AMBIENT | ... of
color_material.wgsl, a constant of the variant."""
COLOUR_TERM_BITS = {"emission": 1, "ambient": 2, "diffuse": 4, "specular": 8}
"""color_material.wgsl's COLOUR_EMISSION, COLOUR_AMBIENT, COLOUR_DIFFUSE, COLOUR_SPECULAR."""


def color_material_bits(mode: str) -> int:
    """The COLOUR_* bits of the terms ``mode`` replaces (scene.model.COLOR_MATERIAL_TERMS)."""
    return sum(COLOUR_TERM_BITS[term] for term in COLOR_MATERIAL_TERMS[mode])


@dataclass(frozen=True)
class Forward:
    """One function of a variant's dispatch: ``function`` returns ``call`` of its own
    parameters, or ``value`` (a parameter, a literal or a uniform field, spelled alike in both languages), or,
    given ``sum_of``, the sum of those calls from zero, one a line (the light loops)."""

    function: DispatchFunction
    call: str = ""
    value: str = ""
    sum_of: tuple[str, ...] | None = None


def dispatch(key: ShaderKey) -> tuple[Forward, ...]:
    """What a variant's dispatch defines, in order: the one table both languages' text comes
    from. The all-features variant defines the model-level functions itself, at run time
    (all_features.wgsl / .glsl)."""
    lit = [m for m in key.models if m in LIT_MODELS]
    forwards: list[Forward] = []
    if key.model != ALL and lit:
        (model,) = lit
        forwards += [
            Forward(LIGHT_CONTRIBUTION, f"contribution_{model}"),
            Forward(SHADE_SURFACE, "shade_lit"),
            Forward(VERTEX_VALUE, "vertex_value_lit"),
            Forward(COLOUR_FROM_VERTEX_VALUE, value="value"),
        ]
    elif key.models == ("toon",):
        forwards += [
            Forward(SHADE_SURFACE, "shade_toon"),
            Forward(VERTEX_VALUE, "vertex_value_toon"),
            Forward(COLOUR_FROM_VERTEX_VALUE, "colour_from_toon_value"),
        ]
    if lit and key.lights == "list":
        forwards.append(
            Forward(SUM_LIGHTS, "sum_forward_listed_lights" if key.pass_name == "colour" else "sum_listed_lights")
        )
    elif lit:
        forwards.append(Forward(SUM_LIGHTS, sum_of=tuple(f"sum_{kind}_lights" for kind in key.light_kinds)))
    if lit and key.light_kinds:
        # The loops' bounds: the pipeline's override constants, or the uniform's fields at run
        # time (the all-features variant; the storage list's variants hold the loops unused).
        for function, constant in zip(LIGHT_RANGE_ENDS, LIGHT_LAYOUT, strict=True):
            value = constant if key.takes_light_layout else f"lights.{function.name}"
            forwards.append(Forward(function, value=value))
    # The compute passes' entry points always ask; a one-sided render pass's never do.
    if key.model != ALL and (key.two_sided or key.pass_name in ("vertices", "deferred", "tiled")):
        forwards.append(Forward(TWO_SIDED_ENABLED, value="true" if key.two_sided else "false"))
    modules = key.modules
    if "specular" in modules:
        forwards.append(Forward(SPECULAR_POWER, _SPECULAR_POWER.get(key.approximation, "safe_pow")))
    if "lights" in modules:
        forwards.append(Forward(NORMALIZE_PER_LIGHT, _NORMALIZE_PER_LIGHT.get(key.approximation, "normalize_or_zero")))
    if key.coloured:
        forwards.append(Forward(COLOR_MATERIAL_TERMS_FUNCTION, value=f"{color_material_bits(key.color_material)}u"))
    return tuple(forwards)


_GLSL_TYPES = {"f32": "float", "u32": "uint", "vec3<f32>": "vec3", "vec4<f32>": "vec4"}
"""WGSL type -> GLSL type; bool and the struct names are spelled alike."""


def glsl_type(wgsl_type: str) -> str:
    return _GLSL_TYPES.get(wgsl_type, wgsl_type)


def _signature(function: DispatchFunction, language: str) -> str:
    if language == "wgsl":
        parameters = ", ".join(f"{name}: {type_}" for name, type_ in function.parameters)
        return f"fn {function.name}({parameters}) -> {function.returns}"
    parameters = ", ".join(f"{glsl_type(type_)} {name}" for name, type_ in function.parameters)
    return f"{glsl_type(function.returns)} {function.name}({parameters})"


def _forward_text(forward: Forward, language: str) -> list[str]:
    head = _signature(forward.function, language)
    arguments = ", ".join(name for name, _ in forward.function.parameters)
    if forward.sum_of is None:
        return [f"{head} {{ return {forward.value or f'{forward.call}({arguments})'}; }}"]
    returns = forward.function.returns if language == "wgsl" else glsl_type(forward.function.returns)
    zero = f"var total = {returns}(0.0);" if language == "wgsl" else f"{returns} total = {returns}(0.0);"
    return (
        [f"{head} {{", f"    {zero}"]
        + [f"    total = total + {call}({arguments});" for call in forward.sum_of]
        + ["    return total;", "}"]
    )


def dispatch_source(key: ShaderKey, language: str = "wgsl") -> str:
    """The generated part of a variant, in ``wgsl`` or ``glsl`` (exact variants only: the GLSL
    port has no approximations)."""
    if language == "glsl" and key.approximation != "exact":
        raise ValueError(f"{key.label}: approximations are wgpu only; the GLSL port is exact")
    lines = [f"// ---- <dispatch>: generated by {__name__.replace('.', '/')}.py for {key.label}"]
    if key.takes_light_layout:
        lines += _light_layout_declarations(language)
    for forward in dispatch(key):
        lines += _forward_text(forward, language)
    return "\n".join(lines) + "\n"


def _light_layout_declarations(language: str) -> list[str]:
    # WGSL: pipeline-overridable constants, set by the pipeline (Renderer.pipeline). GLSL 330 has
    # no override: the port names the Lights uniform's fields (the same values), its programs
    # kept one per variant; it is the cross-check, not the fast path.
    if language == "wgsl":
        return [f"override {constant}: u32;" for constant in LIGHT_LAYOUT]
    return [f"#define {constant} lights.{constant.lower()}" for constant in LIGHT_LAYOUT]


def dispatch_wgsl(key: ShaderKey) -> str:
    return dispatch_source(key, "wgsl")


def dispatch_glsl(key: ShaderKey) -> str:
    return dispatch_source(key, "glsl")


# --- the source -----------------------------------------------------------------------------


def module_text(name: str) -> str:
    """One WGSL file of this package's ``wgsl/``."""
    return shader_text("wgsl", name)


@cache
def shader_source(key: ShaderKey) -> str:
    """The full WGSL of a variant: its modules in FILE_ORDER, each headed by its file name."""
    return overridden_source(key, {})


def overridden_source(key: ShaderKey, overrides: Mapping[str, str]) -> str:
    """The WGSL of a variant with some modules (a file stem, or ``<dispatch>``) replaced by
    ``overrides``' text: tests plant a known bug this way, in any backend that runs our WGSL."""
    parts = [F16_DIRECTIVE] if key.approximation == "f16" else []  # a directive precedes every declaration
    for name in key.modules:
        if name == "<dispatch>":
            parts.append(overrides.get(name, dispatch_wgsl(key)))
        else:
            parts.append(f"// ---- {shown_path('wgsl', name)}\n" + overrides.get(name, module_text(name)))
    return "\n".join(parts)


def iter_functions(source: str) -> Iterator[str]:
    """The names of the functions a WGSL source defines (tests and docs)."""
    for line in source.splitlines():
        stripped = line.strip()
        if stripped.startswith("fn "):
            yield stripped[3:].split("(", 1)[0].strip()
