"""Scene files: a :class:`~wgpu_lighting.scene.Scene` as TOML and back, exactly.

The file mirrors the dataclasses of :mod:`wgpu_lighting.scene` key for key (docs/scene-files.md
has a worked example). Every key but ``objects`` may be left out and then takes the dataclass
default; ``dumps_scene`` writes every key, so a written file documents itself::

    name = "default"                      # Scene.name, Scene.description
    description = "..."
    background = [0.0, 0.0, 0.0, 1.0]     # RGBA in [0, 1]
    lights = []                           # only to say "no lights": a missing list means
                                          # Scene's default (one directional light)
    [camera]                              # Camera: eye, target, up, projection, fov_y,
    eye = [0.0, 0.0, 4.0]                 #   ortho_height, near, far, fit (framed when read)
    [lighting]                            # Lighting: model, frequency, local_viewer,
    model = "blinn_phong"                 #   two_sided, global_ambient, toon_thresholds,
                                          #   toon_colours (an array of [r, g, b])
    [[lights]]                            # one table per light, up to MAX_LIGHTS
    kind = "spot"                         # "directional" | "point" | "spot", then the
    position = [0.0, 2.0, 3.0]            #   fields of DirectionalLight / PointLight /
    spot_cutoff = 25.0                    #   SpotLight (camera_offset instead of position:
                                          #   the light rides on the camera)
    [[objects]]                           # SceneObject: name, mesh, normals, cull, up_axis, model
    mesh = { builtin = "uv_sphere", segments = 32 }   # a built-in mesh and its parameters
    # mesh = { path = "bunny.obj" }       # or a file trimesh reads
    model = [[1.0, 0.0, 0.0, 0.0], ...]   # world_from_local as 4 rows (p' = M p)
    [objects.material]                    # Material: emission, ambient, diffuse,
    diffuse = [0.8, 0.2, 0.2]             #   specular, shininess, alpha
    # material = "from_file"              # or the MTL's or glTF's colours, read when loaded
    [objects.back_material]               # optional; used by two-sided lighting

Errors name the value's full path: an unknown key is reported with the keys that table knows
(``lights[1].spot_cutof: unknown key; known: ...``) and every rule the dataclasses check comes
back under the path of the part that broke it (``objects[0].material.shininess: ...``).
:func:`load_scene` prefixes the file name; TOML syntax errors carry tomllib's line and column.

Mesh paths. A Scene has no folder of its own, so :func:`load_scene` makes a relative
``mesh.path`` absolute against the scene file's folder, and :func:`save_scene` writes it back
relative to the folder it writes into (when the two share more than the filesystem root).
Renderers therefore need no base directory: ``geometry.resolve_mesh(obj, None)`` works on a
loaded scene. :func:`loads_scene` resolves against ``base_dir`` when one is given and keeps paths
as written otherwise; :func:`dumps_scene` writes paths as stored unless given ``base_dir``.
A scene that holds an in-memory :class:`~wgpu_lighting.geometry.mesh.Mesh` cannot be written.

Writing: tomli_w formats every key and value (so strings are escaped and floats written with
repr precision, which reads back to the same float), but the layout is this module's: tomli_w
1.2 puts each array element on its own line, five lines for one colour. Each document written
is parsed back and compared before it is returned, so a writer bug cannot reach a file.
"""

from __future__ import annotations

import difflib
import inspect
import os
import tomllib
from dataclasses import fields
from typing import Any

import tomli_w

from .. import atomic, inputs
from ..errors import SceneError
from ..geometry.builtin import BUILTIN_MESHES
from ..geometry.mesh import Mesh
from .framing import fit_camera
from .meshes import file_material
from .model import (
    LIGHT_TYPES,
    MAX_OBJECTS,
    BuiltinMesh,
    Camera,
    Lighting,
    Material,
    MeshFile,
    Scene,
    SceneObject,
    field_names,
    too_many_objects,
)

__all__ = [
    "SceneFileError",
    "dumps_scene",
    "load_scene",
    "loads_scene",
    "save_scene",
    "scene_from_dict",
    "scene_to_dict",
]

PathLike = str | os.PathLike

MAX_SCENE_FILE_BYTES = 16 << 20
"""The largest scene file read. Every key written, an object takes about 400 bytes of TOML, so
MAX_OBJECTS of them with comments fit many times over, and reading 16 MiB takes a fraction of a
second; a larger "scene" is not one (/dev/zero, a sparse file), and is refused before it is read."""


class SceneFileError(SceneError):
    """A :class:`SceneError` found in a file: ``path`` and ``rule`` as usual, plus ``file``;
    ``str(error)`` is ``"file: path: rule"``."""

    def __init__(self, file: PathLike, path: str, rule: str):
        super().__init__(path, rule)
        self.file = os.fspath(file)
        self.args = (f"{self.file}: {self.args[0]}",)


# ---------------------------------------------------------------------------------------------
# Reading


def load_scene(path: PathLike) -> Scene:
    """Read a scene file; relative mesh paths become absolute against the file's folder."""
    file = os.fspath(path)
    try:  # a regular file of bounded size: never a FIFO (blocks), /dev/zero (endless) or a sparse 3 GB file
        raw = inputs.read_regular(file, MAX_SCENE_FILE_BYTES, "MAX_SCENE_FILE_BYTES")
    except SceneError as error:
        raise SceneFileError(file, "", error.rule) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as error:
        raise SceneFileError(file, "", f"is not UTF-8 text ({error.reason} at byte {error.start})") from None
    try:
        return loads_scene(text, base_dir=os.path.dirname(os.path.abspath(file)))
    except SceneError as error:
        raise SceneFileError(file, error.path, error.rule) from None


def loads_scene(text: str, base_dir: PathLike | None = None) -> Scene:
    """Parse a scene from TOML text; relative mesh paths are resolved against ``base_dir`` if
    one is given, else kept as written."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise SceneError("", f"invalid TOML: {error}") from None
    except RecursionError:  # tomllib parses nested arrays and inline tables recursively
        raise SceneError("", "invalid TOML: arrays or inline tables nested too deeply to read") from None
    except ValueError as error:  # an integer beyond Python's 4300-digit limit; drop its advice to programmers
        raise SceneError("", f"invalid TOML: {str(error).split(';')[0]}") from None
    return scene_from_dict(data, base_dir)


def scene_from_dict(data: dict[str, Any], base_dir: PathLike | None = None) -> Scene:
    """Build a Scene from the parsed TOML document (plain dicts, lists and scalars)."""
    data = _table("", data)
    _known_keys("", data, field_names(Scene))
    kwargs: dict[str, Any] = {k: data[k] for k in ("name", "description", "background") if k in data}
    if "camera" in data:
        kwargs["camera"] = _build("camera", Camera, data["camera"])
    if "lighting" in data:
        kwargs["lighting"] = _build("lighting", Lighting, data["lighting"])
    if "lights" in data:
        kwargs["lights"] = tuple(_light(p, t) for p, t in _array_of_tables("lights", data["lights"]))
    objects = data.get("objects", [])
    if isinstance(objects, list) and len(objects) > MAX_OBJECTS:  # before building any of them
        raise SceneError("objects", too_many_objects(len(objects)))
    kwargs["objects"] = tuple(_object(p, t, base_dir) for p, t in _array_of_tables("objects", objects))
    scene = Scene(**kwargs)
    # the file asks for a frame, so reading it gives the framed scene (square; render refits for its size)
    return fit_camera(scene, base_dir=base_dir) if scene.camera.fit else scene


def _join(prefix: str, key: str) -> str:
    return f"{prefix}.{key}" if prefix else key


def _table(path: str, value: Any) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise SceneError(path, f"{value!r} is not a table")
    return value


def _array_of_tables(path: str, value: Any) -> list[tuple[str, dict[str, Any]]]:
    if isinstance(value, dict):
        raise SceneError(path, f"is a table; write one [[{path}]] table per item")
    if not isinstance(value, list):
        raise SceneError(path, f"{value!r} is not an array of tables ([[{path}]])")
    return [(f"{path}[{i}]", _table(f"{path}[{i}]", item)) for i, item in enumerate(value)]


def _known_keys(path: str, table: dict[str, Any], known: tuple[str, ...]) -> None:
    for key in table:
        if key not in known:
            rule = f"unknown key; known: {', '.join(known)}"
            close = difflib.get_close_matches(key, known, n=1)
            if close:
                rule += f"; did you mean {close[0]}?"
            raise SceneError(_join(path, _key(key)), rule)  # as TOML writes it: "a\nb" stays on one line


def _construct(path: str, cls: type, kwargs: dict[str, Any]) -> Any:
    try:
        return cls(**kwargs)
    except SceneError as error:
        raise error.under(path) from None


def _build(path: str, cls: type, value: Any) -> Any:
    table = _table(path, value)
    _known_keys(path, table, field_names(cls))
    return _construct(path, cls, table)


def _light(path: str, table: dict[str, Any]) -> Any:
    kinds = ", ".join(map(repr, LIGHT_TYPES))
    if "kind" not in table:
        raise SceneError(_join(path, "kind"), f"missing; one of {kinds}")
    kind = table["kind"]
    if not isinstance(kind, str) or kind not in LIGHT_TYPES:
        raise SceneError(_join(path, "kind"), f"{kind!r} is not one of {kinds}")
    cls = LIGHT_TYPES[kind]
    _known_keys(path, table, ("kind",) + field_names(cls))
    if "camera_offset" in table and "position" in table:
        raise SceneError(
            _join(path, "position"), "the light has a camera_offset, which places it; write one of the two"
        )
    return _construct(path, cls, {k: v for k, v in table.items() if k != "kind"})


def _object(path: str, table: dict[str, Any], base_dir: PathLike | None) -> SceneObject:
    _known_keys(path, table, field_names(SceneObject))
    if "mesh" not in table:
        raise SceneError(
            _join(path, "mesh"), 'missing; write mesh = { builtin = "uv_sphere" } or mesh = { path = "file.obj" }'
        )
    kwargs = dict(table)
    kwargs["mesh"] = _mesh(_join(path, "mesh"), table["mesh"], base_dir)
    for key in ("material", "back_material"):
        if key == "material" and table.get(key) == FROM_FILE:
            kwargs[key] = _material_from_file(_join(path, key), kwargs["mesh"], base_dir)
        elif isinstance(table.get(key), str):
            raise SceneError(_join(path, key), f'{table[key]!r} is neither a table nor "{FROM_FILE}"')
        elif key in table:
            kwargs[key] = _build(_join(path, key), Material, table[key])
    return _construct(path, SceneObject, kwargs)


FROM_FILE = "from_file"
"""``material = "from_file"``: the object's material is the one its mesh file names."""


def _material_from_file(path: str, mesh: BuiltinMesh | MeshFile, base_dir: PathLike | None) -> Material:
    if not isinstance(mesh, MeshFile):
        raise SceneError(path, f'"{FROM_FILE}" needs a mesh read from a file (mesh = {{ path = "..." }})')
    try:
        return Material(**file_material(mesh, None if base_dir is None else os.fspath(base_dir)))
    except SceneError as error:  # the fault is the mesh file's: report it under objects[i].mesh.path
        raise SceneError(_join(path.rsplit(".", 1)[0], "mesh." + error.path), error.rule) from None


def _mesh(path: str, value: Any, base_dir: PathLike | None) -> BuiltinMesh | MeshFile:
    if not isinstance(value, dict):
        raise SceneError(
            path, f'{value!r} is not a table; write {{ builtin = "uv_sphere" }} or {{ path = "file.obj" }}'
        )
    if ("builtin" in value) == ("path" in value):
        raise SceneError(path, "needs exactly one of builtin (a built-in mesh name) or path (a mesh file)")
    if "path" in value:
        _known_keys(path, value, ("path",))
        file = value["path"]
        if not isinstance(file, str) or not file:
            raise SceneError(_join(path, "path"), f"{file!r} is not a file path")
        if base_dir is not None and not os.path.isabs(file):
            file = os.path.normpath(os.path.join(os.fspath(base_dir), file))
        return MeshFile(file)
    name = value["builtin"]
    if not isinstance(name, str) or not name:
        raise SceneError(_join(path, "builtin"), f"{name!r} is not a mesh name")
    params = {k: v for k, v in value.items() if k != "builtin"}
    _check_builtin_names(path, name, params)
    try:
        return BuiltinMesh(name, tuple(params.items()))
    except SceneError as error:
        # BuiltinMesh names its fields (name, params.segments); the file calls them builtin, segments.
        sub = "builtin" if error.path == "name" else error.path.removeprefix("params.")
        raise SceneError(_join(path, sub), error.rule) from None


def _check_builtin_names(path: str, name: str, params: dict[str, Any]) -> None:
    """Unknown mesh names and parameters are reported at load time, under their keys; the
    values are checked by geometry when the mesh is built. geometry is imported here, when
    needed, so that this module does not depend on it at import time."""
    if name not in BUILTIN_MESHES:
        known = tuple(BUILTIN_MESHES)
        raise SceneError(_join(path, "builtin"), f"{name!r} is not a built-in mesh; known: {', '.join(known)}")
    build, _ = BUILTIN_MESHES[name]
    _known_keys(path, {"builtin": name, **params}, ("builtin",) + tuple(inspect.signature(build).parameters))


# ---------------------------------------------------------------------------------------------
# Writing


def dumps_scene(scene: Scene, base_dir: PathLike | None = None) -> str:
    """The scene as TOML. With ``base_dir``, absolute mesh paths below a common folder are
    written relative to it (what :func:`save_scene` does for the file's folder)."""
    doc = scene_to_dict(scene, base_dir)
    text = "# A wgpu-lighting scene; the keys are described in docs/scene-files.md.\n" + _emit_document(doc)
    if tomllib.loads(text) != doc:  # pragma: no cover - a writer bug, never a user error
        raise AssertionError("scene.files wrote TOML that does not read back as the scene")
    return text


def save_scene(scene: Scene, path: PathLike) -> None:
    """Write ``scene`` to ``path`` atomically: a temporary file in the same folder, then
    os.replace, so a reader sees the old file or the new one and a failure leaves the old one."""
    file = os.path.abspath(os.fspath(path))
    data = dumps_scene(scene, base_dir=os.path.dirname(file)).encode("utf-8")  # every error before any file exists
    atomic.write_bytes(file, data)


def scene_to_dict(scene: Scene, base_dir: PathLike | None = None) -> dict[str, Any]:
    """The TOML document of ``scene`` as plain dicts and lists (every key written)."""
    doc: dict[str, Any] = {"name": scene.name, "description": scene.description, "background": list(scene.background)}
    doc["camera"] = _fields(scene.camera)
    doc["lighting"] = _fields(scene.lighting)
    # always written: an empty array says "no lights", a missing one would mean Scene's default light
    doc["lights"] = [_light_dict(light) for light in scene.lights]
    doc["objects"] = [_object_dict(f"objects[{i}]", obj, base_dir) for i, obj in enumerate(scene.objects)]
    return doc


def _plain(value: Any) -> Any:
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    return value


def _fields(obj: Any) -> dict[str, Any]:
    return {f.name: _plain(getattr(obj, f.name)) for f in fields(obj)}


def _light_dict(light: Any) -> dict[str, Any]:
    """A light's table; a camera-placed light's position is left out, since its camera_offset
    and the camera give it (and TOML has no null for an offset it does not have)."""
    table = {"kind": light.kind, **_fields(light)}
    if table.get("camera_offset") is None:
        table.pop("camera_offset", None)
    else:
        table.pop("position")
    return table


def _object_dict(path: str, obj: SceneObject, base_dir: PathLike | None) -> dict[str, Any]:
    table: dict[str, Any] = {"name": obj.name, "mesh": _mesh_dict(_join(path, "mesh"), obj.mesh, base_dir)}
    table["normals"] = obj.normals
    table["cull"] = obj.cull
    table["up_axis"] = obj.up_axis
    table["model"] = _plain(obj.model)
    table["material"] = _fields(obj.material)
    if obj.back_material is not None:
        table["back_material"] = _fields(obj.back_material)
    return table


def _mesh_dict(path: str, mesh: Any, base_dir: PathLike | None) -> dict[str, Any]:
    if isinstance(mesh, BuiltinMesh):
        return {"builtin": mesh.name, **dict(mesh.params)}
    if isinstance(mesh, MeshFile):
        return {"path": _portable_path(mesh.path, base_dir)}
    if isinstance(mesh, Mesh):
        raise SceneError(
            path,
            f"an in-memory Mesh ({mesh.name!r}, {mesh.vertex_count} vertices) cannot be written to TOML; "
            "export it to a file (e.g. OBJ with trimesh) and use MeshFile(path)",
        )
    raise SceneError(path, f"{type(mesh).__name__} cannot be written to TOML")  # pragma: no cover


def _portable_path(file: str, base_dir: PathLike | None) -> str:
    """``file`` relative to ``base_dir`` with forward slashes, when they share a folder below
    the root; else unchanged (a path through / is no more portable than an absolute one)."""
    if base_dir is None or not os.path.isabs(file):
        return file
    base = os.path.abspath(os.fspath(base_dir))
    try:
        common = os.path.commonpath([base, file])
    except ValueError:  # different drives
        return file
    if os.path.dirname(common) == common:
        return file
    return os.path.relpath(file, base).replace(os.sep, "/")


def _literal(value: Any) -> str:
    """One TOML value, formatted by tomli_w (escaping, float repr) except for the layout."""
    if isinstance(value, list):
        if value and all(isinstance(v, list) for v in value):
            return "[\n" + "".join(f"    {_literal(v)},\n" for v in value) + "]"  # a matrix: one row a line
        return "[" + ", ".join(_literal(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_literal(v)}" for k, v in value.items()) + " }" if value else "{}"
    return tomli_w.dumps({"v": value})[len("v = ") :].rstrip("\n")


def _key(key: str) -> str:
    return tomli_w.dumps({key: 0}).rsplit(" = ", 1)[0]


def _is_scalar(value: Any) -> bool:
    return not isinstance(value, (dict, list)) or isinstance(value, list) and all(_is_scalar(v) for v in value)


def _emit_document(doc: dict[str, Any]) -> str:
    out: list[str] = []
    _emit_table(out, doc, "", array_item=False)
    return "\n".join(out).lstrip("\n") + "\n"


def _emit_table(out: list[str], table: dict[str, Any], name: str, array_item: bool) -> None:
    """Key/values first (inline: scalars, arrays of scalars, and tables of plain scalars such as
    the mesh), then sub-tables, then arrays of tables, as TOML requires."""

    def inline(v: Any) -> bool:
        return _is_scalar(v) or isinstance(v, dict) and not any(isinstance(x, (dict, list)) for x in v.values())

    if name:
        out.append("")
        out.append(f"[[{name}]]" if array_item else f"[{name}]")
    for key, value in table.items():
        if inline(value):
            out.append(f"{_key(key)} = {_literal(value)}")
    for key, value in table.items():
        if isinstance(value, dict) and not inline(value):
            _emit_table(out, value, _join(name, _key(key)), array_item=False)
    for key, value in table.items():
        if isinstance(value, list) and not inline(value):
            for item in value:
                _emit_table(out, item, _join(name, _key(key)), array_item=True)
