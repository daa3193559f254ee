"""Shader variants: each scene gets WGSL holding only what it uses.

A :class:`ShaderKey` names a variant: reflection ``model``, evaluation ``frequency``, the
effective ``light_kinds`` present, ``two_sided`` and the ``output`` (``colour`` for rgba8 and
float targets alike, ``gbuffer``, or ``vertices``, the compute pass that reads per-vertex
values back). It is frozen and hashable and is the renderer's pipeline cache key (together
with the target format and the sample count). The ``deferred`` and ``tiled`` outputs are compute
passes over the G-buffer (:mod:`wgpu_lighting.many_lights`): per_pixel by nature, and their lit
variants read lights from a storage list (any number, every kind: light kinds are data there).
The ``forward_list`` output is the colour pass (the same entry points, per_pixel or per_vertex)
summing that same list: the forward path beyond MAX_LIGHTS, lit models only.

The source of a variant is the WGSL files of ``wgsl/`` joined in one fixed order
(:data:`FILE_ORDER`), skipping those it does not need, plus a short generated *dispatch*
(:func:`dispatch_wgsl`): a handful of one-line functions that name the model's functions and
call one loop per light kind present. There is no template engine: every other line that
runs is on disk as it is.

What changes the key, and so compiles: the reflection model, the frequency, which light
kinds the scene has and two-sidedness. What does not: light values, the number of lights
(up to MAX_LIGHTS), materials, the camera, toon bands - they are uniforms.

The all-features variant (``ShaderKey.all_features(frequency)``, model ``all``) holds every
light kind and every model and picks model and sidedness at run time from ``Frame.model`` and
``Frame.two_sided``: the benchmark's baseline for what specialising saves.

``approximation`` (:data:`APPROXIMATIONS`, ``exact`` first) swaps a cheaper named WGSL
function in behind one of the dispatch's forwarders, ``specular_power`` or
``normalize_per_light`` (Filament's shape: one file per approximation, its first comment
citing its source, and a one-line dispatch picking it). They are for the speed-versus-error
benchmark, in lit colour variants only, and wgpu only: the GLSL port stays exact. The exact
variant holds no approximation code.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from itertools import combinations
from typing import Iterator

from . import shader_text, shown_path
from ..shading.layout import LIGHT_KINDS
from ..scene.model import FREQUENCIES, REFLECTION_MODELS, Scene
from ..shading.transforms import effective_light_kinds

LIT_MODELS = ("lambert", "phong", "blinn_phong")
OUTPUTS = ("colour", "gbuffer", "vertices", "deferred", "tiled", "forward_list")
LIST_OUTPUTS = ("deferred", "tiled")
"""Outputs computed from the G-buffer, whose lit variants loop over a storage list of lights."""
FORWARD_LIST = "forward_list"
"""The forward render pass (per_pixel(_two_sided).wgsl's entry points) with its lights from the
same storage list (light_list.wgsl, forward_list.wgsl): any number of lights, lit models,
per_pixel or per_vertex (per_vertex(_two_sided).wgsl's entry points: the vertex stage reads the
read-only list; the read_write tile lists are tile_list.wgsl's, never in this output)
(wgpu_lighting/many_lights.py)."""
ALL = "all"
NONE = "none"

APPROXIMATIONS = ("exact", "schlick_specular", "f16", "inverse_sqrt")
"""Shader approximations, the exact one first (benchmark only; wgpu only, see the module doc)."""
_APPROXIMATION_FILE = {"schlick_specular": "approx_schlick", "f16": "approx_f16", "inverse_sqrt": "approx_inverse_sqrt"}
# What the dispatch's specular_power(x, n) and normalize_per_light(v) forward to.
_SPECULAR_POWER = {"schlick_specular": "schlick_power", "f16": "power_f16"}
_NORMALIZE_PER_LIGHT = {"inverse_sqrt": "normalize_inverse_sqrt"}
_APPROXIMATED_MODELS = {"schlick_specular": ("phong", "blinn_phong"), "f16": ("phong", "blinn_phong"),
                        "inverse_sqrt": LIT_MODELS}
F16_DIRECTIVE = "enable f16;"
"""The first line of the variants that evaluate in half precision (needs the shader-f16 feature)."""

FILE_ORDER = (
    "types", "bindings", "spaces", "math", "approx_schlick", "approx_f16", "approx_inverse_sqrt", "surface",
    "lights", "attenuation", "light_directional", "light_point", "light_spot",
    "reflection", "lambert", "specular", "phong", "blinn_phong", "lit", "toon",
    "<dispatch>", "all_features",
    "pixel_varying", "per_pixel", "per_pixel_two_sided", "per_vertex", "per_vertex_two_sided",
    "gbuffer", "vertex_check", "light_span", "light_list", "tile_list", "forward_list", "deferred", "tiled",
)
"""Every WGSL module in the order a variant joins them; ``<dispatch>`` is the generated part."""


@dataclass(frozen=True)
class ShaderKey:
    """One shader variant. Build it with :meth:`for_scene`, :meth:`gbuffer` or
    :meth:`all_features`; the constructor checks and normalises (toon and the G-buffer do
    not loop over lights, so their ``light_kinds`` is empty)."""

    model: str
    frequency: str
    light_kinds: tuple[str, ...]
    two_sided: bool
    output: str = "colour"
    approximation: str = "exact"

    def __post_init__(self) -> None:
        if self.output not in OUTPUTS:
            raise ValueError(f"output {self.output!r} is not one of {OUTPUTS}")
        if self.frequency not in FREQUENCIES:
            raise ValueError(f"frequency {self.frequency!r} is not one of {FREQUENCIES}")
        kinds = tuple(k for k in LIGHT_KINDS if k in set(self.light_kinds))
        if len(kinds) != len(set(self.light_kinds)):
            raise ValueError(f"light kinds {self.light_kinds!r} are not a subset of {LIGHT_KINDS}")
        if self.output == "gbuffer":
            object.__setattr__(self, "model", NONE)
            object.__setattr__(self, "frequency", "per_pixel")
            object.__setattr__(self, "two_sided", False)
            kinds = ()
        elif self.output in LIST_OUTPUTS:
            if self.model not in REFLECTION_MODELS:
                raise ValueError(f"the {self.output} output takes one of {REFLECTION_MODELS}, not {self.model!r}")
            if self.output == "tiled" and self.model == "toon":
                raise ValueError("toon lights with one light: it has no light list to tile; use deferred")
            object.__setattr__(self, "frequency", "per_pixel")
            kinds = () if self.model == "toon" else LIGHT_KINDS
        elif self.output == FORWARD_LIST:
            if self.model not in LIT_MODELS:
                raise ValueError(f"the {FORWARD_LIST} output takes one of {LIT_MODELS}, not {self.model!r}")
            kinds = LIGHT_KINDS
        elif self.model == ALL:
            kinds = LIGHT_KINDS
            object.__setattr__(self, "two_sided", True)
        elif self.model == "toon":
            kinds = ()
        elif self.model not in REFLECTION_MODELS:
            raise ValueError(f"model {self.model!r} is not one of {REFLECTION_MODELS + (ALL,)}")
        if self.output == "vertices" and self.frequency != "per_vertex":
            raise ValueError("the vertices output reads the per_vertex stage: frequency must be per_vertex")
        object.__setattr__(self, "light_kinds", kinds)
        object.__setattr__(self, "two_sided", bool(self.two_sided))
        self._check_approximation()

    def _check_approximation(self) -> None:
        # Lit colour variants only. A model the approximation has nothing to act on (lambert has
        # no highlight, toon no light loop) draws exact, as toon drops its light kinds.
        if self.approximation not in APPROXIMATIONS:
            raise ValueError(f"approximation {self.approximation!r} is not one of {APPROXIMATIONS}")
        if self.approximation == "exact" or self.output == "gbuffer":
            object.__setattr__(self, "approximation", "exact")
            return
        if self.output != "colour" or self.model == ALL:
            raise ValueError(f"approximation {self.approximation!r} is for specialised colour variants, "
                             f"not {self.output}:{self.model}")
        if self.model not in _APPROXIMATED_MODELS[self.approximation]:
            object.__setattr__(self, "approximation", "exact")

    # --- construction -----------------------------------------------------------------------

    @classmethod
    def for_scene(cls, scene: Scene, output: str = "colour", *, all_features: bool = False,
                  approximation: str = "exact") -> "ShaderKey":
        if approximation != "exact" and output == "colour" and not all_features:
            key = cls.for_scene(scene, output)
            return cls(key.model, key.frequency, key.light_kinds, key.two_sided, output, approximation)
        lighting = scene.lighting
        if output == "gbuffer":
            return cls.gbuffer()
        if output in LIST_OUTPUTS:
            return cls(lighting.model, "per_pixel", (), lighting.two_sided, output)
        if output == FORWARD_LIST:
            return cls(lighting.model, lighting.frequency, (), lighting.two_sided, output)
        if all_features:
            return cls.all_features(lighting.frequency, output)
        frequency = "per_vertex" if output == "vertices" else lighting.frequency
        return cls(lighting.model, frequency, tuple(effective_light_kinds(scene)), lighting.two_sided, output)

    @classmethod
    def gbuffer(cls) -> "ShaderKey":
        return cls(NONE, "per_pixel", (), False, "gbuffer")

    @classmethod
    def all_features(cls, frequency: str = "per_pixel", output: str = "colour") -> "ShaderKey":
        return cls(ALL, frequency, LIGHT_KINDS, True, output)

    # --- what the variant holds -------------------------------------------------------------

    @property
    def models(self) -> tuple[str, ...]:
        """The reflection models whose code the variant holds."""
        if self.model == ALL:
            return REFLECTION_MODELS
        return () if self.model == NONE else (self.model,)

    @property
    def entry_points(self) -> tuple[str, ...]:
        """(vertex, fragment) entry points, or (compute,) for the vertices output."""
        if self.output == "gbuffer":
            return ("vs_per_pixel", "fs_gbuffer")
        if self.output == "vertices":
            return ("cs_vertex_values",)
        if self.output == "deferred":
            return ("cs_deferred", "cs_deferred_float")
        if self.output == "tiled":
            return ("cs_tile_cull", "cs_tiled", "cs_tiled_float")
        suffix = "_two_sided" if self.two_sided else ""
        if self.frequency == "per_pixel":
            return ("vs_per_pixel", "fs_per_pixel" + suffix)
        return ("vs_per_vertex" + suffix, "fs_per_vertex" + suffix)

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
        if self.output == "gbuffer":
            wanted |= {"pixel_varying", "gbuffer"}
        elif self.output == "vertices":
            wanted.add("vertex_check")
        elif self.output in LIST_OUTPUTS:
            wanted |= {"deferred", "tiled"} if self.output == "tiled" else {"deferred"}
            wanted.add("light_span")
            if lit:
                wanted |= {"light_list", "tile_list"}
        elif self.frequency == "per_pixel":
            wanted |= {"pixel_varying", "per_pixel_two_sided" if self.two_sided else "per_pixel"}
            if self.output == FORWARD_LIST:
                wanted |= {"light_span", "light_list", "forward_list"}
        else:
            wanted.add("per_vertex_two_sided" if self.two_sided else "per_vertex")
            if self.output == FORWARD_LIST:
                wanted |= {"light_span", "light_list", "forward_list"}
        if self.approximation != "exact":
            wanted.add(_APPROXIMATION_FILE[self.approximation])
        return tuple(name for name in FILE_ORDER if name in wanted)

    @property
    def label(self) -> str:
        kinds = "+".join(self.light_kinds) or "no-lights"
        sides = "two-sided" if self.two_sided else "one-sided"
        approximation = "" if self.approximation == "exact" else f"/{self.approximation}"
        return f"{self.output}:{self.model}/{self.frequency}/{kinds}/{sides}{approximation}"

    def source(self) -> str:
        return shader_source(self)


def all_keys() -> tuple[ShaderKey, ...]:
    """Every variant a scene can ask for, plus the all-features ones. Its size is pinned by
    tests/gpu/test_variants.py, so a new axis cannot slip in untested."""
    keys: dict[ShaderKey, None] = {}
    kind_sets = [c for r in range(len(LIGHT_KINDS) + 1) for c in combinations(LIGHT_KINDS, r)]
    for model in REFLECTION_MODELS:
        for frequency in FREQUENCIES:
            for kinds in kind_sets:
                for two_sided in (False, True):
                    keys[ShaderKey(model, frequency, kinds, two_sided, "colour")] = None
                    if frequency == "per_vertex":
                        keys[ShaderKey(model, frequency, kinds, two_sided, "vertices")] = None
    for model in REFLECTION_MODELS:
        for two_sided in (False, True):
            for output in LIST_OUTPUTS:
                if not (output == "tiled" and model == "toon"):
                    keys[ShaderKey(model, "per_pixel", (), two_sided, output)] = None
    for model in LIT_MODELS:
        for frequency in FREQUENCIES:
            for two_sided in (False, True):
                keys[ShaderKey(model, frequency, (), two_sided, FORWARD_LIST)] = None
    for frequency in FREQUENCIES:
        keys[ShaderKey.all_features(frequency)] = None
    keys[ShaderKey.all_features("per_vertex", "vertices")] = None
    keys[ShaderKey.gbuffer()] = None
    for approximation in APPROXIMATIONS[1:]:  # the benchmark's: lit colour variants only
        for model in _APPROXIMATED_MODELS[approximation]:
            for frequency in FREQUENCIES:
                for kinds in kind_sets:
                    for two_sided in (False, True):
                        keys[ShaderKey(model, frequency, kinds, two_sided, "colour", approximation)] = None
    return tuple(keys)


# --- the source -----------------------------------------------------------------------------

def module_text(name: str) -> str:
    """One WGSL file of this package's ``wgsl/``."""
    return shader_text("wgsl", name)


_SIGNATURE_CONTRIBUTION = "fn light_contribution(light: Light, incident: Incident, s: Surface, m: Material) -> vec3<f32>"


def dispatch_wgsl(key: ShaderKey) -> str:
    """The generated part of a variant: which model functions and light loops it calls."""
    lines = [f"// <dispatch>: generated by wgpu_lighting/variants.py for {key.label}"]
    models = key.models
    lit = [m for m in models if m in LIT_MODELS]
    if key.model == ALL:
        pass  # wgsl/all_features.wgsl picks the model at run time
    elif lit:
        (model,) = lit
        lines += [
            _SIGNATURE_CONTRIBUTION + f" {{ return contribution_{model}(light, incident, s, m); }}",
            "fn shade_surface(s: Surface, m: Material) -> vec4<f32> { return shade_lit(s, m); }",
            "fn vertex_value(s: Surface, m: Material) -> vec4<f32> { return vertex_value_lit(s, m); }",
            "fn colour_from_vertex_value(value: vec4<f32>) -> vec4<f32> { return value; }",
        ]
    elif models == ("toon",):
        lines += [
            "fn shade_surface(s: Surface, m: Material) -> vec4<f32> { return shade_toon(s, m); }",
            "fn vertex_value(s: Surface, m: Material) -> vec4<f32> { return vertex_value_toon(s, m); }",
            "fn colour_from_vertex_value(value: vec4<f32>) -> vec4<f32> { return colour_from_toon_value(value); }",
        ]
    if lit and key.output in LIST_OUTPUTS:
        lines.append("fn sum_lights(s: Surface, m: Material) -> vec3<f32> { return sum_listed_lights(s, m); }")
    elif lit and key.output == FORWARD_LIST:
        lines.append("fn sum_lights(s: Surface, m: Material) -> vec3<f32> { return sum_forward_listed_lights(s, m); }")
    elif lit:
        lines.append("fn sum_lights(s: Surface, m: Material) -> vec3<f32> {")
        lines.append("    var total = vec3<f32>(0.0);")
        lines += [f"    total = total + sum_{kind}_lights(s, m);" for kind in key.light_kinds]
        lines.append("    return total;")
        lines.append("}")
    if key.model != ALL and (key.two_sided or key.output in ("vertices",) + LIST_OUTPUTS):
        lines.append(f"fn two_sided_enabled() -> bool {{ return {'true' if key.two_sided else 'false'}; }}")
    if "specular" in key.modules:
        power = _SPECULAR_POWER.get(key.approximation, "safe_pow")
        lines.append(f"fn specular_power(x: f32, n: f32) -> f32 {{ return {power}(x, n); }}")
    if "lights" in key.modules:
        normalize = _NORMALIZE_PER_LIGHT.get(key.approximation, "normalize_or_zero")
        lines.append(f"fn normalize_per_light(v: vec3<f32>) -> vec3<f32> {{ return {normalize}(v); }}")
    return "\n".join(lines) + "\n"


@lru_cache(maxsize=None)
def shader_source(key: ShaderKey) -> str:
    """The full WGSL of a variant: its modules in FILE_ORDER, each headed by its file name."""
    parts = [F16_DIRECTIVE] if key.approximation == "f16" else []  # a directive precedes every declaration
    for name in key.modules:
        if name == "<dispatch>":
            parts.append(dispatch_wgsl(key))
        else:
            parts.append(f"// ---- {shown_path('wgsl', name)}\n" + module_text(name))
    return "\n".join(parts)


def iter_functions(source: str) -> Iterator[str]:
    """The names of the functions a WGSL source defines (tests and docs)."""
    for line in source.splitlines():
        stripped = line.strip()
        if stripped.startswith("fn "):
            yield stripped[3:].split("(", 1)[0].strip()
