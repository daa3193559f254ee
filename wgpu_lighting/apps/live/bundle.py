"""What the live page knows, built in Python at build time and embedded in the page as JSON:
the uniform layout (every field's offset), the shader variants the page can reach (WGSL, and
GLSL ES 3.00 for each stage, with their highlighted HTML), the meshes, the presets and the
controls. The JavaScript reads all of it and re-types none of it.

Variants share most of their files, so each variant's text is kept as a list of *pieces*: the
source cut before every ``// ---- <file>`` header line, each distinct piece stored once with its
Pygments HTML. Joining a variant's pieces gives back exactly ``ShaderKey.source()`` (and the
GLSL ES stage text), which tests/apps/live/test_live_build.py checks for every variant.

Meshes are the presets' own plus a ladder of tessellations of each built-in mesh (so per-vertex
lighting can be shown failing on a coarse mesh and recovering on a fine one), as base64 of the
float32 positions and normals the Python renderers upload and the indices (uint16 where they fit).
"""

from __future__ import annotations

import base64
import inspect
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from functools import lru_cache
from itertools import combinations
from typing import Any

import numpy as np

from ... import __version__
from ...backends.browser.renderer import page_layout
from ...errors import SceneError
from ...extras import require
from ...geometry.builtin import BUILTIN_MESHES
from ...geometry.mesh import Mesh
from ...geometry.topology import FLATTENED, solidity
from ...scene.files import scene_to_dict
from ...scene.meshes import resolve_mesh
from ...scene.model import (
    FREQUENCIES,
    MAX_LIGHTS,
    REFLECTION_MODELS,
    BuiltinMesh,
    DirectionalLight,
    Light,
    MeshFile,
    PointLight,
    Scene,
    SceneObject,
    SpotLight,
)
from ...shaders.glsl_es import glsl_es
from ...shaders.glsl_stage import stage_source
from ...shaders.variants import ShaderKey
from ...shading import layout
from ...verify import metrics
from ..gallery.figures import DIFF_LEVELS, FIGURES
from .controls import controls_json

# --- the uniform layout ---------------------------------------------------------------------


def _type_json(t: layout.FieldType) -> Any:
    if isinstance(t, layout.Struct):
        return {"struct": t.name}
    if isinstance(t, layout.Array):
        if not isinstance(t.element, layout.Struct):
            raise TypeError(f"the page packs arrays of structs only, not of {t.element}")
        # the uniform address space rounds an array's stride up to 16 (layout._align_size)
        return {"array": _type_json(t.element), "count": t.count, "stride": (t.element.size + 15) // 16 * 16}
    return t


def struct_json(struct: layout.Struct) -> dict[str, Any]:
    """A struct as the page's packer reads it: its size and every field's name, offset and type."""
    return {
        "name": struct.name,
        "size": struct.size,
        "fields": [
            {"name": f.name, "offset": offset, "type": _type_json(f.type)}
            for f, offset in zip(struct.fields, struct.offsets, strict=True)
        ],
    }


def layout_json() -> dict[str, Any]:
    """layout.py's structs and codes, for JavaScript that packs the same bytes, and ``renderer``:
    the bindings and sample counts the renderers' ``create`` takes, as the browser backends
    give them (page_layout)."""
    return {
        "structs": {s.name: struct_json(s) for s in layout.STRUCTS},
        "renderer": page_layout(),
        "object_stride": layout.OBJECT_STRIDE,
        "light_kinds": list(layout.LIGHT_KINDS),
        "model_codes": dict(layout.MODEL_CODES),
    }


# --- the variants ---------------------------------------------------------------------------

_HEADER = "// ---- "


@lru_cache(maxsize=1)
def _formatter() -> Any:
    """Pygments' HTML formatter, imported when a page is built (the gallery extra; a core install
    has none, and the command line imports this module to build its parsers)."""
    formatters = require("pygments.formatters", "gallery", "the live page's highlighted shader code")
    return formatters.HtmlFormatter(nowrap=True)


def pieces_of(source: str) -> list[str]:
    """``source`` cut before every line that starts a joined file (``// ---- <file>``):
    ``"".join(pieces_of(s)) == s``."""
    lines = source.splitlines(keepends=True)
    pieces: list[list[str]] = [[]]
    for line in lines:
        if line.startswith(_HEADER) and pieces[-1]:
            pieces.append([])
        pieces[-1].append(line)
    return ["".join(p) for p in pieces if p]


def highlighted(text: str, language: str) -> str:
    """Pygments HTML of one piece, its newlines kept as they are (so pieces join)."""
    formatter = _formatter()
    from pygments import highlight
    from pygments.lexers import get_lexer_by_name

    lexer = get_lexer_by_name(language, stripnl=False, ensurenl=False)
    return highlight(text, lexer, formatter)


class PieceStore:
    """Distinct pieces of shader text, each kept once with its highlighted HTML."""

    def __init__(self) -> None:
        self.index: dict[tuple[str, str], int] = {}
        self.pieces: list[dict[str, str]] = []

    def add(self, source: str, language: str) -> list[int]:
        ids = []
        for piece in pieces_of(source):
            key = (language, piece)
            if key not in self.index:
                self.index[key] = len(self.pieces)
                self.pieces.append({"text": piece, "html": highlighted(piece, language)})
            ids.append(self.index[key])
        return ids


def reachable_keys() -> dict[str, ShaderKey]:
    """The colour-pass variant of every (model, frequency, light kinds, sidedness) a page state
    can have, by the name the page computes (:func:`variant_name`); toon holds no light kinds,
    so its names with different kinds share one key."""
    kind_sets = [c for r in range(len(layout.LIGHT_KINDS) + 1) for c in combinations(layout.LIGHT_KINDS, r)]
    keys = {}
    for model in REFLECTION_MODELS:
        for frequency in FREQUENCIES:
            for kinds in kind_sets:
                for two_sided in (False, True):
                    name = variant_name(model, frequency, kinds, two_sided)
                    keys[name] = ShaderKey(model, frequency, kinds, two_sided)
    return keys


def variant_name(model: str, frequency: str, kinds: Iterable[str], two_sided: bool) -> str:
    """The page's name of a state's variant: ``blinn_phong/per_pixel/point+spot/one-sided``
    (kinds in LIGHT_KINDS order; live.js builds the same string from the state)."""
    ordered = [k for k in layout.LIGHT_KINDS if k in set(kinds)]
    return f"{model}/{frequency}/{'+'.join(ordered) or 'none'}/{'two-sided' if two_sided else 'one-sided'}"


def record_pass_json(store: PieceStore, key: ShaderKey) -> dict[str, Any]:
    """A pass that records what each pixel shows, for the float64 reference to judge the page
    by: the G-buffer (view-space position and normal: the page's readGBuffer(api)) or the
    triangles (each pixel's triangle, drawn unindexed: readTriangles(api))."""
    vertex_entry, fragment_entry = key.entry_points
    return {
        "label": key.label,
        "vertex_entry": vertex_entry,
        "fragment_entry": fragment_entry,
        "takes_light_layout": False,
        "wgsl": store.add(key.source(), "wgsl"),
        "glsl_vertex": store.add(glsl_es(stage_source(key, "vertex")), "glsl"),
        "glsl_fragment": store.add(glsl_es(stage_source(key, "fragment")), "glsl"),
    }


def variants_json(store: PieceStore) -> dict[str, Any]:
    out = {}
    for name, key in reachable_keys().items():
        vertex_entry, fragment_entry = key.entry_points
        out[name] = {
            "label": key.label,
            "vertex_entry": vertex_entry,
            "fragment_entry": fragment_entry,
            "takes_light_layout": key.takes_light_layout,
            "wgsl": store.add(key.source(), "wgsl"),
            "glsl_vertex": store.add(glsl_es(stage_source(key, "vertex")), "glsl"),
            "glsl_fragment": store.add(glsl_es(stage_source(key, "fragment")), "glsl"),
        }
    return out


# --- the meshes -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Ladder:
    """How a built-in mesh is tessellated more finely: ``level`` is the parameter the page's
    tessellation control sets, ``follow`` the parameters that go with it (a uv_sphere's rings
    are half its segments), ``levels`` the values offered."""

    level: str
    levels: tuple[int, ...]
    follow: tuple[tuple[str, float], ...] = ()


LADDERS = {
    "uv_sphere": Ladder("segments", (6, 8, 10, 12, 16, 24, 32, 48, 64), (("rings", 0.5),)),
    "icosphere": Ladder("subdivisions", (0, 1, 2, 3, 4)),
    "teapot": Ladder("tessellation", (1, 2, 3, 4, 6, 8)),
    "torus": Ladder("segments", (12, 24, 48), (("sides", 0.5),)),
    "plane": Ladder("divisions", (1, 2, 4, 8, 16, 32, 64)),
}
"""Built-in meshes the tessellation control can refine; the cube has nothing to refine. Only
meshes with their own (analytic) normals get a ladder: the presets' face-normal and averaged
meshes are kept at the preset's tessellation, which keeps the page a few MB."""


def mesh_defaults(name: str) -> dict[str, Any]:
    """The parameters a built-in mesh takes when a scene leaves them out (its function's defaults)."""
    build, _ = BUILTIN_MESHES[name]
    return {p.name: p.default for p in inspect.signature(build).parameters.values()}


def _complete(mesh: BuiltinMesh) -> dict[str, Any]:
    return {**mesh_defaults(mesh.name), **dict(mesh.params)}


def ladder_of(mesh: BuiltinMesh) -> list[BuiltinMesh]:
    """Every other tessellation of ``mesh`` the page offers, its other parameters kept."""
    ladder = LADDERS.get(mesh.name)
    if ladder is None:
        return []
    params = dict(mesh.params)
    out = []
    for level in ladder.levels:
        changed = {**params, ladder.level: level}
        for name, share in ladder.follow:
            changed[name] = max(2, int(level * share))
        each = BuiltinMesh(mesh.name, tuple(changed.items()))
        if _complete(each) != _complete(mesh):
            out.append(each)
    return out


def _base64(array: np.ndarray, dtype: Any) -> str:
    return base64.b64encode(np.ascontiguousarray(array, dtype=dtype).tobytes()).decode("ascii")


def mesh_json(mesh_table: dict[str, Any], normals: str, drawn: Mesh) -> dict[str, Any]:
    """One mesh as the page holds it: what the state calls it (``mesh``, ``normals``), its
    arrays, and what cull = "auto" needs (closed and outward, and its bounds)."""
    assert drawn.normals is not None, "resolve_mesh always gives normals"
    found = solidity(drawn)
    return {
        "mesh": mesh_table,
        "normals": normals,
        "vertex_count": drawn.vertex_count,
        "triangle_count": len(drawn.indices),
        "positions": _base64(drawn.positions, "<f4"),
        "normals_data": _base64(drawn.normals, "<f4"),
        # uint16 where every index fits: a third of the page's mesh bytes (the page widens them)
        "index_bytes": 2 if drawn.vertex_count <= 65536 else 4,
        "indices": _base64(drawn.indices, "<u2" if drawn.vertex_count <= 65536 else "<u4"),
        "solid": bool(found.solid),
        "low": [float(v) for v in found.low],
        "high": [float(v) for v in found.high],
    }


def builtin_table(mesh: BuiltinMesh) -> dict[str, Any]:
    return {"builtin": mesh.name, **dict(mesh.params)}


class MeshStore:
    """The meshes of the page, each (mesh table, normals) once."""

    def __init__(self) -> None:
        self.meshes: list[dict[str, Any]] = []
        self._seen: set[tuple[str, str]] = set()
        self._file_names: dict[str, str] = {}  # a mesh file's absolute path -> the name the page shows

    def file_name(self, path: str, base_dir: str | None) -> str:
        """The name the page gives a mesh file: its file name, with as many of its folders as
        tell it from another file of the same name. Never the absolute path: a page is shared,
        and the user's folders are not the reader's business (the exported TOML names the file
        as a neighbour of the scene, which is where to put it)."""
        where = os.path.abspath(os.path.join(base_dir or "", path))
        if where not in self._file_names:
            parts = where.replace(os.sep, "/").split("/")
            taken = set(self._file_names.values())
            shown = next(
                (name for depth in range(1, len(parts)) if (name := "/".join(parts[-depth:])) not in taken),
                f"{len(taken)}-{parts[-1]}",
            )
            self._file_names[where] = shown
        return self._file_names[where]

    def add(self, table: dict[str, Any], normals: str, drawn: Mesh) -> None:
        key = (repr(sorted(table.items())), normals)
        if key not in self._seen:
            self._seen.add(key)
            self.meshes.append(mesh_json(table, normals, drawn))

    def add_builtin(self, mesh: BuiltinMesh, normals: str) -> None:
        chosen = [mesh] + (ladder_of(mesh) if normals == "given" else [])
        for each in chosen:
            self.add(builtin_table(each), normals, resolve_mesh(SceneObject(each, normals=normals)))  # type: ignore[arg-type]


# --- presets --------------------------------------------------------------------------------


EMBEDDED = "embedded"
"""The mesh-table key of a mesh made in Python that a TOML file cannot name (the normal-matrix
figure's wrong normals): the page draws it, the TOML export refuses it by name."""


def scene_state(scene: Scene, meshes: MeshStore, base_dir: str | None = None) -> dict[str, Any]:
    """The scene as the TOML schema names it (scene_to_dict), its meshes added to ``meshes``.
    A mesh built in Python is drawn under {"embedded": name}. The page orbits its own camera, so
    a camera the scene asks to fit is fitted here, and a light riding on the camera
    (camera_offset) is placed where it is in the world: the exported TOML says so too."""
    if scene.lighting.color_material != "off":
        # the page's variants (reachable_keys) and its meshes carry no colour array
        raise SceneError(
            "lighting.color_material",
            f'"{scene.lighting.color_material}": the live page draws no colour material '
            '(render and compare do); set it to "off" to show the scene here',
        )
    if getattr(scene.camera, "fit", False):
        from ...scene.framing import fit_camera

        scene = fit_camera(scene, base_dir=base_dir)
    objects = []
    memory: dict[int, Mesh] = {}
    for i, obj in enumerate(scene.objects):
        if isinstance(obj.mesh, Mesh):
            memory[i] = obj.mesh
            obj = replace(obj, mesh=BuiltinMesh("cube"))  # a stand-in the TOML writer can name
        objects.append(obj)
    state = scene_to_dict(replace(scene, objects=tuple(objects)))
    if "fit" in state["camera"]:
        state["camera"]["fit"] = False
    for light, table in zip(scene.lights, state["lights"], strict=True):
        rides_on_camera = table.pop("camera_offset", None) is not None or "position" not in table
        if rides_on_camera and isinstance(light, (PointLight, SpotLight)):
            table["position"] = [float(v) for v in light.position]
    for i, obj in enumerate(scene.objects):
        table = state["objects"][i]
        if i in memory:
            table["mesh"] = {EMBEDDED: memory[i].name}
            meshes.add(table["mesh"], obj.normals, resolve_mesh(obj))
        elif isinstance(obj.mesh, BuiltinMesh):
            meshes.add_builtin(obj.mesh, obj.normals)
        elif isinstance(obj.mesh, MeshFile):
            table["mesh"] = {"path": meshes.file_name(obj.mesh.path, base_dir)}
            meshes.add(table["mesh"], obj.normals, resolve_mesh(obj, base_dir))
    return state


def figure_presets(meshes: MeshStore) -> list[dict[str, Any]]:
    """Every panel of every gallery figure, in the lecture's order, with the figure's caption."""
    out = []
    for fig in FIGURES:
        for panel in fig.panels:
            out.append(
                {
                    "id": f"{fig.id}/{panel.slug}",
                    "group": fig.title,
                    "label": panel.label,
                    "caption": fig.caption,
                    "state": scene_state(panel.build(fig.id), meshes),
                }
            )
    return out


def scene_presets(scenes: Sequence[tuple[Scene, str | None]], meshes: MeshStore) -> list[dict[str, Any]]:
    """The scenes named on the command line, first, each its own preset."""
    out = []
    for i, (scene, base_dir) in enumerate(scenes):
        name = scene.name or f"scene {i + 1}"
        out.append(
            {
                "id": f"scene/{name}",
                "group": "Scenes",
                "label": name,
                "caption": scene.description,
                "state": scene_state(scene, meshes, base_dir),
            }
        )
    return out


# --- defaults the page fills in -------------------------------------------------------------


def defaults_json() -> dict[str, Any]:
    """What a light added on the page, or turned into another kind, starts from: the model's
    defaults for that kind, as the TOML schema names them."""
    lights: tuple[Light, ...] = (DirectionalLight(), PointLight(), SpotLight())
    tables = scene_to_dict(Scene(objects=(SceneObject(BuiltinMesh("cube")),), lights=lights))["lights"]
    return {
        "lights": {light.kind: table for light, table in zip(lights, tables, strict=True)},
        "builtin_meshes": list(LADDERS) + ["cube"],
    }


def ladders_json() -> dict[str, Any]:
    return {name: {"level": ladder.level, "follow": dict(ladder.follow)} for name, ladder in LADDERS.items()}


def mesh_defaults_json() -> dict[str, dict[str, Any]]:
    """Every built-in mesh's parameter defaults: the page compares mesh tables with them filled in,
    so ``{ builtin = "teapot" }`` and ``{ builtin = "teapot", tessellation = 8 }`` are one mesh."""
    return {name: mesh_defaults(name) for name in BUILTIN_MESHES}


def page_data(scenes: Sequence[tuple[Scene, str | None]] = (), figures: bool = True) -> dict[str, Any]:
    """Everything the page embeds, as plain JSON data."""
    meshes = MeshStore()
    presets = scene_presets(scenes, meshes) + (figure_presets(meshes) if figures else [])
    for name in LADDERS:  # every built-in mesh, so the mesh control can offer any of them
        meshes.add_builtin(BuiltinMesh(name), "given")
    meshes.add_builtin(BuiltinMesh("cube"), "given")
    store = PieceStore()
    variants = variants_json(store)
    gbuffer = record_pass_json(store, ShaderKey.gbuffer())
    triangles = record_pass_json(store, ShaderKey.triangles())
    return {
        "generator": f"wgpu-lighting {__version__} live",
        "layout": layout_json(),
        "flattened": FLATTENED,
        "heat": {"levels": DIFF_LEVELS, "floor": 1.0, "below_floor": list(metrics.HEATMAP_BELOW_FLOOR)},
        "variants": variants,
        "gbuffer": gbuffer,
        "triangles": triangles,
        "pieces": store.pieces,
        "meshes": meshes.meshes,
        "ladders": ladders_json(),
        "mesh_defaults": mesh_defaults_json(),
        "presets": presets,
        "controls": controls_json(),
        "defaults": defaults_json(),
        "max_lights": MAX_LIGHTS,
    }
