"""The live page's controls: one row per lecture parameter, named by its path in the TOML schema
(docs/scene-files.md), so ``data-param`` on the page, ``setParam(path, value)`` and the exported
TOML all say ``lights[0].spot_cutoff``.

A :class:`Control` names its ``field`` below a ``root``: ``lighting`` and ``camera`` are tables
of the scene, ``light`` is ``lights[i]``, ``material`` is ``objects[i].material`` and
``objects[i].back_material``, ``object`` is ``objects[i]``; the page puts in the index. The
slider range is for the hand (``low``, ``high``, ``step``); what the scene model accepts is
``limits`` (a closed interval, with ``also`` for lone values such as a 180-degree cutoff), and
``setParam`` refuses a value outside it by path, as the model would. Every field of the model
that the lecture talks about has a row here; :func:`uncovered_fields` says which fields do not,
so a new field cannot slip past the page unnoticed (tests/apps/live/test_live_build.py).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from ...scene.model import (
    FREQUENCIES,
    REFLECTION_MODELS,
    DirectionalLight,
    Lighting,
    Material,
    PointLight,
    SceneObject,
    SpotLight,
    field_names,
)

ROOTS = ("lighting", "light", "material", "object", "camera")


@dataclass(frozen=True)
class Control:
    """One control. ``kind``: ``select`` (``options``), ``checkbox``, ``range`` (a number),
    ``colour`` (three numbers, shown as a colour and its values), ``vector`` (three sliders) or
    ``list`` (one ``range`` or ``colour`` per element, for the toon bands); ``mesh`` and
    ``tessellation`` pick among the meshes the page holds. ``kinds``: the light kinds the row is
    for (a light control only); ``parts``: a vector's element names."""

    root: str
    field: str
    label: str
    kind: str
    low: float = 0.0
    high: float = 1.0
    step: float = 0.01
    limits: tuple[float | None, float | None] = (None, None)
    also: tuple[float, ...] = ()
    options: tuple[str, ...] = ()
    element: str = ""
    kinds: tuple[str, ...] = ()
    parts: tuple[str, ...] = ("x", "y", "z")

    def as_json(self) -> dict[str, object]:
        return asdict(self)


_POSITIONAL = ("point", "spot")
_COLOUR_LIMITS: tuple[float | None, float | None] = (None, None)  # colours are not clamped (docs/spec.md section 1)

CONTROLS: tuple[Control, ...] = (
    Control("lighting", "model", "reflection model", "select", options=REFLECTION_MODELS),
    Control("lighting", "frequency", "frequency", "select", options=FREQUENCIES),
    Control("lighting", "local_viewer", "local viewer", "checkbox"),
    Control("lighting", "two_sided", "two-sided", "checkbox"),
    Control("lighting", "global_ambient", "global ambient", "colour", limits=_COLOUR_LIMITS),
    Control("lighting", "toon_thresholds", "toon thresholds", "list", -1.0, 1.0, 0.01, element="range"),
    Control("lighting", "toon_colours", "toon colours", "list", element="colour"),
    Control("light", "kind", "kind", "select", options=("directional", "point", "spot")),
    Control("light", "position", "position", "vector", -8.0, 8.0, 0.05, kinds=_POSITIONAL),
    Control("light", "direction", "direction (towards the light)", "vector", -1.0, 1.0, 0.01, kinds=("directional",)),
    Control(
        "light",
        "attenuation",
        "attenuation",
        "vector",
        0.0,
        2.0,
        0.01,
        (0.0, None),
        kinds=_POSITIONAL,
        parts=("k0", "k1", "k2"),
    ),
    Control("light", "spot_direction", "spot direction", "vector", -1.0, 1.0, 0.01, kinds=("spot",)),
    Control(
        "light", "spot_cutoff", "spot cutoff (degrees)", "range", 0.0, 90.0, 0.5, (0.0, 90.0), (180.0,), kinds=("spot",)
    ),
    Control("light", "spot_exponent", "spot exponent", "range", 0.0, 128.0, 0.5, (0.0, None), kinds=("spot",)),
    Control("light", "ambient", "ambient", "colour"),
    Control("light", "diffuse", "diffuse", "colour"),
    Control("light", "specular", "specular", "colour"),
    Control("material", "emission", "emission", "colour"),
    Control("material", "ambient", "ambient", "colour"),
    Control("material", "diffuse", "diffuse", "colour"),
    Control("material", "specular", "specular", "colour"),
    Control("material", "shininess", "shininess", "range", 0.0, 256.0, 0.5, (0.0, None)),
    Control("camera", "eye", "eye (drag to orbit)", "vector", -12.0, 12.0, 0.05),
    Control("camera", "fov_y", "field of view (degrees)", "range", 10.0, 120.0, 0.5, (1.0, 179.0)),
    Control("object", "mesh", "mesh", "mesh"),
    Control("object", "tessellation", "tessellation", "tessellation"),
)
"""Every control, in the order the page shows them within their group."""

NOT_CONTROLLED = {
    "lighting": {
        "toon_thresholds_count": "the number of toon bands is the preset's",
        "color_material": "the page's meshes carry no colour array: a scene with one is refused (bundle.scene_state)",
    },
    "light": {"camera_offset": "the page places every light in the world (bundle.scene_state)"},
    "material": {"alpha": "the page draws opaque surfaces, as the lecture does"},
    "object": {
        "model": "an object's placement is the preset's",
        "material": "its own group",
        "back_material": "the material group's back side",
        "normals": "the preset's (face or averaged normals come with the mesh)",
        "name": "a label",
        "cull": "never changes the image",
        "up_axis": "how the preset's mesh file stands",
    },
}
"""Fields of the model the page leaves to the preset, and why (the camera moves by dragging)."""


def uncovered_fields() -> list[str]:
    """Fields of Lighting, the lights, Material and SceneObject with neither a control nor a
    reason in NOT_CONTROLLED: a new model field the page has not caught up with."""
    covered = {(c.root, c.field) for c in CONTROLS}
    fields_by_root = {
        "lighting": field_names(Lighting),
        "light": ("kind",) + field_names(DirectionalLight) + field_names(PointLight) + field_names(SpotLight),
        "material": field_names(Material),
        "object": field_names(SceneObject),
    }
    missing = []
    for root, names in fields_by_root.items():
        for name in dict.fromkeys(names):
            if (root, name) not in covered and name not in NOT_CONTROLLED.get(root, {}):
                missing.append(f"{root}.{name}")
    return missing


def controls_json() -> list[dict[str, object]]:
    return [c.as_json() for c in CONTROLS]
