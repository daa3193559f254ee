"""The one place where the byte layout of every GPU struct is defined.

Each struct is declared once, below, as a list of typed fields. From that declaration come:

- :meth:`Struct.wgsl` - the WGSL struct text: ``wgsl/types.wgsl`` holds every struct
  the variants share, and ``wgsl/normals.wgsl`` (a standalone compute shader) holds
  NormalsParams in a generated block (:func:`normals_wgsl`);
- :meth:`Struct.glsl` - the GLSL std140 struct / uniform block text for the OpenGL port
  (:func:`glsl_types`, :func:`glsl_bindings`);
- :meth:`Struct.dtype` - a numpy structured dtype with the same offsets, used by the
  ``pack_*`` functions, which return ``bytes`` both renderers upload unchanged.

The compute workgroup sizes live here too (:data:`TILE_SIZE`, :data:`VERTEX_CHECK_WORKGROUP_SIZE`,
:data:`NORMALS_WORKGROUP_SIZE`), as WGSL ``const`` in the same generated text, so the shader's
``@workgroup_size`` and the Python that counts workgroups read one value.
``python -m wgpu_lighting.shaders.generated`` writes this text into the shader files (this module
knows structs, not files); ``tests/shaders/test_generated_shaders.py`` fails when a file differs.

The rules are WGSL's uniform address space rules, which equal std140 for the types used here
(docs/spec.md section 7): scalars align to 4; vec3 and vec4 align to 16 and a scalar may follow a
vec3 in its last 4 bytes; mat3x3 is three vec4 columns; mat4x4 is four; a struct aligns to 16
and its size rounds up to 16, so arrays of structs have a stride that is a multiple of 16.
Matrices are column-major on the GPU: the numpy (row-major, column-vector) matrix is stored
transposed.

Binding plan (group = update rate):

==========  =======  ===========  ===============================================
group       binding  struct       holds
==========  =======  ===========  ===============================================
0 (frame)   0        Frame        projection, global ambient, viewer, run-time switches
0 (frame)   1        Lights       up to MAX_LIGHTS lights in view space, sorted by kind
0 (frame)   2        Toon         the toon bands (thresholds and colours)
1 (object)  0        Object       view_from_local, the normal matrix, both materials, flags
==========  =======  ===========  ===============================================

Lights are sorted by effective kind (directional, point, spot) so a shader loops over one
contiguous range per kind and holds code only for the kinds present; ``Lights.toon_light`` is
where the scene's first light went (toon's intensity comes from it).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple, Union

import numpy as np

from ..scene.model import MAX_LIGHTS, Lighting, Material, Scene, SceneObject
from . import host
from .transforms import (
    DepthRange,
    ViewLight,
    clip_from_view,
    effective_light_kind,
    object_matrices,  # noqa: F401 - the reference's, read as layout.object_matrices by tests
    view_lights,
)

MAX_TOON_BANDS = Lighting.MAX_TOON_BANDS
UNIFORM_OFFSET_ALIGNMENT = 256
"""Dynamic uniform offsets must be multiples of this (WebGPU's minUniformBufferOffsetAlignment)."""

LIGHT_KINDS = ("directional", "point", "spot")
"""The order lights are stored in, and the kind codes (index) ``Light.kind`` holds."""
MODEL_CODES = {"lambert": 0, "phong": 1, "blinn_phong": 2, "toon": 3}
"""``Frame.model``: the reflection model the all-features variant picks at run time."""
SHADER_CODES = {
    **{f"MODEL_{model.upper()}": code for model, code in MODEL_CODES.items()},
    **{f"LIGHT_{kind.upper()}": code for code, kind in enumerate(LIGHT_KINDS)},
}
"""The u32 codes the shaders compare, by the names they compare them with (``Frame.model``,
``Light.kind``): ``const`` in types.wgsl, ``#define`` in glsl/types.glsl. No shader spells a code."""

# ------------------------------------------------------------------------------------------
# The type system: just what the structs below need.

# name: (align, size, numpy base, numpy shape, GLSL name)
_SCALARS = {
    "f32": (4, 4, np.float32, (), "float"),
    "u32": (4, 4, np.uint32, (), "uint"),
    "i32": (4, 4, np.int32, (), "int"),
    "vec3<f32>": (16, 12, np.float32, (3,), "vec3"),
    "vec4<f32>": (16, 16, np.float32, (4,), "vec4"),
    "vec4<u32>": (16, 16, np.uint32, (4,), "uvec4"),
    # columns of 4 floats: a mat3x3 column is a vec3 padded to 16 bytes
    "mat3x3<f32>": (16, 48, np.float32, (3, 4), "mat3"),
    "mat4x4<f32>": (16, 64, np.float32, (4, 4), "mat4"),
}


@dataclass(frozen=True)
class Array:
    """A fixed-size array; in the uniform address space its stride rounds up to 16."""

    element: str | Struct
    count: int


FieldType = Union[str, "Struct", Array]


@dataclass(frozen=True)
class Field:
    name: str
    type: FieldType
    doc: str = ""


def _align_size(t: FieldType) -> tuple[int, int]:
    if isinstance(t, Struct):
        return 16, t.size
    if isinstance(t, Array):
        align, size = _align_size(t.element)
        stride = _round_up(size, 16)
        return 16, stride * t.count
    align, size, *_ = _SCALARS[t]
    return align, size


def _round_up(n: int, to: int) -> int:
    return (n + to - 1) // to * to


def _wgsl_type(t: FieldType) -> str:
    if isinstance(t, Struct):
        return t.name
    if isinstance(t, Array):
        return f"array<{_wgsl_type(t.element)}, {t.count}>"
    return t


def _glsl_type(t: str | Struct) -> str:
    return t.name if isinstance(t, Struct) else _SCALARS[t][4]


def _np_type(t: FieldType):
    if isinstance(t, Struct):
        return t.dtype
    if isinstance(t, Array):
        return (_np_type(t.element), (t.count,))
    _, _, base, shape, _ = _SCALARS[t]
    return (base, shape) if shape else base


@dataclass(frozen=True)
class Struct:
    """A GPU struct: fields in order, offsets by the uniform (= std140) rules."""

    name: str
    fields: tuple[Field, ...]
    doc: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "fields", tuple(self.fields))
        offsets, offset = [], 0
        for f in self.fields:
            align, size = _align_size(f.type)
            offset = _round_up(offset, align)
            offsets.append(offset)
            offset += size
        object.__setattr__(self, "offsets", tuple(offsets))
        object.__setattr__(self, "size", _round_up(offset, 16))

    offsets: tuple[int, ...] = ()
    size: int = 0

    def offset_of(self, name: str) -> int:
        return self.offsets[[f.name for f in self.fields].index(name)]

    @property
    def dtype(self) -> np.dtype:
        return np.dtype(
            {
                "names": [f.name for f in self.fields],
                "formats": [_np_type(f.type) for f in self.fields],
                "offsets": list(self.offsets),
                "itemsize": self.size,
            }
        )

    def zeros(self) -> np.ndarray:
        """One zeroed record of this struct, to fill field by field and pass to ``to_bytes``."""
        return np.zeros((), dtype=self.dtype)

    def wgsl(self) -> str:
        lines = [f"// {line}" for line in self.doc.splitlines()] if self.doc else []
        lines.append(f"struct {self.name} {{")
        for f, off in zip(self.fields, self.offsets, strict=True):
            note = f"  // @{off}" + (f" {f.doc}" if f.doc else "")
            lines.append(f"    {f.name}: {_wgsl_type(f.type)},{note}")
        lines.append("}")
        return "\n".join(lines) + "\n"

    def glsl_members(self) -> list[str]:
        out = []
        for f in self.fields:
            if isinstance(f.type, Array):
                out.append(f"{_glsl_type(f.type.element)} {f.name}[{f.type.count}];")
            else:
                out.append(f"{_glsl_type(f.type)} {f.name};")
        return out

    def glsl(self) -> str:
        """A GLSL struct with the same members (usable inside a std140 block)."""
        body = "\n".join(f"    {m}" for m in self.glsl_members())
        return f"struct {self.name} {{\n{body}\n}};\n"

    def glsl_block(self, instance: str) -> str:
        """A ``layout(std140) uniform`` block named ``<Name>Block`` whose members are this struct's
        (GLSL 330 cannot give its binding point: the OpenGL backend binds blocks by name)."""
        body = "\n".join(f"    {m}" for m in self.glsl_members())
        return f"layout(std140) uniform {self.name}Block {{\n{body}\n}} {instance};\n"


# ------------------------------------------------------------------------------------------
# The declarations. Spaces: "view" is eye space (docs/spec.md section 2), where all lighting happens.

MATERIAL = Struct(
    "Material",
    (
        Field("emission", "vec3<f32>", "e_m"),
        Field("alpha", "f32", "the fragment's alpha (docs/spec.md section 2: the diffuse material's alpha)"),
        Field("ambient", "vec3<f32>", "a_m"),
        Field("shininess", "f32", "the specular exponent"),
        Field("diffuse", "vec3<f32>", "d_m"),
        Field("_pad0", "f32"),
        Field("specular", "vec3<f32>", "s_m"),
        Field("_pad1", "f32"),
    ),
    doc="glMaterial: the colours one side of a surface reflects.",
)

LIGHT = Struct(
    "Light",
    (
        Field("position", "vec4<f32>", "view space: xyz = position (w = 1) or unit direction TO the light (w = 0)"),
        Field("spot_direction", "vec3<f32>", "view space, unit: the cone's axis"),
        Field("cos_cutoff", "f32", "cos(spot_cutoff); -1 for non-spots"),
        Field("attenuation", "vec3<f32>", "k0, k1, k2"),
        Field("spot_exponent", "f32"),
        Field("ambient", "vec3<f32>", "a_l"),
        Field("kind", "u32", "LIGHT_DIRECTIONAL, LIGHT_POINT or LIGHT_SPOT (the index in LIGHT_KINDS)"),
        Field("diffuse", "vec3<f32>", "d_l"),
        Field("_pad0", "f32"),
        Field("specular", "vec3<f32>", "s_l"),
        Field("_pad1", "f32"),
    ),
    doc="glLight, moved into view space on the CPU in float64.",
)

LIGHTS = Struct(
    "Lights",
    (
        Field("directional_end", "u32", "items[0, directional_end) are directional"),
        Field("point_end", "u32", "items[directional_end, point_end) are point lights"),
        Field("spot_end", "u32", "items[point_end, spot_end) are spots; spot_end = light count"),
        Field("toon_light", "u32", "where the scene's first light is: toon takes its intensity from it"),
        Field("items", Array(LIGHT, MAX_LIGHTS)),
    ),
    doc="The scene's lights sorted by kind, one contiguous range per kind.",
)

FRAME = Struct(
    "Frame",
    (
        Field("clip_from_view", "mat4x4<f32>", "this API's projection (WebGPU: depth zero_to_one)"),
        Field("global_ambient", "vec3<f32>", "a_s"),
        Field("local_viewer", "u32", "1: V = normalize(-P); 0: V = (0, 0, 1)"),
        Field("model", "u32", "MODEL_CODES; read only by the all-features variant"),
        Field("two_sided", "u32", "1: back faces use the back material; read only by the all-features variant"),
        Field("_pad0", "u32"),
        Field("_pad1", "u32"),
    ),
    doc="Per frame: camera projection and scene-wide lighting options.",
)

TOON_BAND = Struct(
    "ToonBand",
    (
        Field("colour", "vec3<f32>"),
        Field("threshold", "f32", "this band is picked when intensity > threshold (the last band: always)"),
    ),
)

TOON = Struct(
    "Toon",
    (
        Field("band_count", "u32"),
        Field("_pad0", "u32"),
        Field("_pad1", "u32"),
        Field("_pad2", "u32"),
        Field("bands", Array(TOON_BAND, MAX_TOON_BANDS)),
    ),
    doc="Toon shading (docs/spec.md section 4): the first band whose threshold the intensity exceeds.",
)

OBJECT = Struct(
    "Object",
    (
        Field("view_from_local", "mat4x4<f32>", "model-view, multiplied in float64 on the CPU"),
        Field("normal_matrix", "mat3x3<f32>", "view-space normals: sign(det) * cofactor of view_from_local's 3x3"),
        Field("front", MATERIAL),
        Field("back", MATERIAL, "two-sided lighting's back material (= front when the object has none)"),
        Field("mirrored", "u32", "1 when det(view_from_local) < 0: the winding, so front_facing, is flipped"),
        Field("object_index", "u32", "the object's index in scene.objects (G-buffer)"),
        Field("_pad0", "u32"),
        Field("_pad1", "u32"),
    ),
    doc="Per object: where it is and what it is made of.",
)

DEFERRED = Struct(
    "Deferred",
    (
        Field("background", "vec4<f32>", "written where the G-buffer holds no object"),
        Field("width", "u32", "the image size in pixels"),
        Field("height", "u32"),
        Field("light_count", "u32", "lights in light_list (the many-light storage buffer)"),
        Field("tiles_x", "u32", "tiles per row (tiled path)"),
        Field("tile_capacity", "u32", "entries reserved per tile in tile_lights (= light_count)"),
        Field("_pad0", "u32"),
        Field("_pad1", "u32"),
        Field("_pad2", "u32"),
    ),
    doc="Per frame, the compute passes of the deferred and tiled paths (backends/wgpu/light_paths.py).",
)

NORMALS_PARAMS = Struct(
    "NormalsParams",
    (
        Field("fallback_normal", "vec4<f32>", "xyz: geometry.FALLBACK_NORMAL"),
        Field("triangle_count", "u32"),
        Field("vertex_count", "u32"),
        Field("triangle_row", "u32", "invocations in one row of a 2D dispatch (a row holds at most 65535 workgroups)"),
        Field("vertex_row", "u32"),
        Field("degenerate_flatness", "f32", "degenerate: |cross(e1, e2)| <= degenerate_flatness * (longest edge)^2"),
        Field("cancelled", "f32", "cancelled: |sum w n_t| <= max(cancelled, (k + 4) u) * sum w, k corners counted"),
        Field("_pad0", "u32"),
        Field("_pad1", "u32"),
    ),
    doc="The vertex-normal compute passes' parameters (backends/wgpu/gpu_normals.py).",
)

STRUCTS: tuple[Struct, ...] = (MATERIAL, LIGHT, LIGHTS, FRAME, TOON_BAND, TOON, OBJECT)
"""In dependency order: the order of the WGSL and GLSL text."""
COMPUTE_STRUCTS: tuple[Struct, ...] = (DEFERRED,)
"""Structs of the wgpu compute passes over the G-buffer, after STRUCTS in types.wgsl; the OpenGL
port has no compute path, so its GLSL has none of them."""

TILE_SIZE = 16
"""Pixels per tile side: the deferred and tiled compute passes (cs_deferred*, cs_tile_cull,
cs_tiled*) run one TILE_SIZE x TILE_SIZE workgroup per tile of the image."""
VERTEX_CHECK_WORKGROUP_SIZE = 64
"""Invocations per workgroup of cs_vertex_values (wgsl/vertex_check.wgsl), one per vertex."""
NORMALS_WORKGROUP_SIZE = 64
"""Invocations per workgroup of both passes of wgsl/normals.wgsl, one per triangle or vertex."""


class Binding(NamedTuple):
    """One uniform binding of every render variant: where it is bound, what struct it holds and
    the name the WGSL gives it. Group 0 is written once a frame; group 1 holds one OBJECT_STRIDE
    slot an object, chosen by a dynamic offset."""

    group: int
    binding: int
    struct: Struct
    name: str

    @property
    def dynamic_offset(self) -> bool:
        return self.group == OBJECT_GROUP


OBJECT_GROUP = 1
BINDINGS = (
    Binding(0, 0, FRAME, "frame"),
    Binding(0, 1, LIGHTS, "lights"),
    Binding(0, 2, TOON, "toon"),
    Binding(OBJECT_GROUP, 0, OBJECT, "object"),
)
"""The one declaration of the bindings: wgsl/bindings.wgsl, the GLSL blocks' binding points,
the wgpu renderer's bind group layouts and the browser pages' are made from it."""

OBJECT_STRIDE = _round_up(OBJECT.size, UNIFORM_OFFSET_ALIGNMENT)
"""Bytes between objects in the per-object uniform buffer (dynamic offsets)."""


def _wgsl_u32(name: str, value: int, note: str = "") -> str:
    return f"const {name}: u32 = {value}u;" + (f"  // {note}" if note else "") + "\n"


def wgsl_types() -> str:
    """The WGSL text of every struct and shared constant, as ``wgsl/types.wgsl`` holds it after
    its header."""
    consts = f"const MAX_LIGHTS: u32 = {MAX_LIGHTS}u;\nconst MAX_TOON_BANDS: u32 = {MAX_TOON_BANDS}u;\n" + "".join(
        _wgsl_u32(name, code) for name, code in SHADER_CODES.items()
    )
    consts += _wgsl_u32("TILE_SIZE", TILE_SIZE, "pixels per tile side; the compute passes run a workgroup per tile")
    consts += _wgsl_u32("VERTEX_CHECK_WORKGROUP_SIZE", VERTEX_CHECK_WORKGROUP_SIZE, "cs_vertex_values, a vertex each")
    return consts + "\n" + "\n".join(s.wgsl() for s in STRUCTS + COMPUTE_STRUCTS)


# ------------------------------------------------------------------------------------------
# Packing: scene values into the bytes above. float64 math happens before the cast to f32.


def _columns(m: np.ndarray, rows: int) -> np.ndarray:
    """A numpy matrix as GPU columns, each padded to 4 floats."""
    out = np.zeros((m.shape[1], 4), dtype=np.float64)
    out[:, :rows] = m.T[:, :rows]
    return out


def pack_material(record: np.ndarray, material: Material) -> None:
    record["emission"] = material.emission
    record["alpha"] = material.alpha
    record["ambient"] = material.ambient
    record["shininess"] = material.shininess
    record["diffuse"] = material.diffuse
    record["specular"] = material.specular


def pack_frame(scene: Scene, aspect: float, depth: DepthRange = "zero_to_one") -> bytes:
    """Frame bytes; ``depth`` is the API's clip depth (WebGPU zero_to_one, OpenGL negative_one_to_one)."""
    r = FRAME.zeros()
    r["clip_from_view"] = _columns(clip_from_view(scene.camera, aspect, depth), 4)
    r["global_ambient"] = scene.lighting.global_ambient
    r["local_viewer"] = int(scene.lighting.local_viewer)
    r["model"] = MODEL_CODES[scene.lighting.model]
    r["two_sided"] = int(scene.lighting.two_sided)
    return r.tobytes()


def sorted_lights(scene: Scene) -> tuple[list[ViewLight], int]:
    """The scene's view-space lights sorted by kind (stable), and where the first light went."""
    lights = view_lights(scene)
    order = sorted(range(len(lights)), key=lambda i: LIGHT_KINDS.index(lights[i].kind))
    toon_light = order.index(0) if lights else 0
    return [lights[i] for i in order], toon_light


def light_ends(scene: Scene) -> tuple[int, int, int]:
    """(directional_end, point_end, spot_end): where each kind's range of the sorted lights ends.
    The Lights uniform holds them, and the specialised variants' pipelines take them as the
    override constants of their light loops (variants.LIGHT_LAYOUT)."""
    kinds = [effective_light_kind(light) for light in scene.lights]
    directional, point = kinds.count("directional"), kinds.count("point")
    return directional, directional + point, len(kinds)


def pack_lights(scene: Scene) -> bytes:
    r = LIGHTS.zeros()
    lights, toon_light = sorted_lights(scene)
    r["directional_end"], r["point_end"], r["spot_end"] = light_ends(scene)
    r["toon_light"] = toon_light
    items = r["items"]
    for i, light in enumerate(lights):
        _pack_light(items[i], light)
    return r.tobytes()


def _pack_light(item: np.ndarray, light: ViewLight) -> None:
    item["position"] = light.position
    item["spot_direction"] = light.spot_direction
    item["cos_cutoff"] = light.cos_cutoff
    item["attenuation"] = light.attenuation
    item["spot_exponent"] = light.spot_exponent
    item["ambient"] = light.ambient
    item["kind"] = LIGHT_KINDS.index(light.kind)
    item["diffuse"] = light.diffuse
    item["specular"] = light.specular


def pack_light_list(lights: Sequence[ViewLight]) -> bytes:
    """Any number of view-space lights as a storage ``array<Light>`` (the many-light paths;
    the storage layout of Light is its uniform layout). At least one element, so the buffer
    is never empty."""
    records = np.zeros(max(1, len(lights)), dtype=LIGHT.dtype)
    for i, light in enumerate(lights):
        _pack_light(records[i], light)
    return records.tobytes()


def pack_materials(scene: Scene) -> bytes:
    """Every object's materials as a storage ``array<Material>``: [2 i] front, [2 i + 1] back
    of scene.objects[i] (the deferred pass picks them by the G-buffer's object index)."""
    records = np.zeros(2 * len(scene.objects), dtype=MATERIAL.dtype)
    for i, obj in enumerate(scene.objects):
        pack_material(records[2 * i], obj.material)
        pack_material(records[2 * i + 1], obj.back)
    return records.tobytes()


def pack_toon(lighting: Lighting) -> bytes:
    r = TOON.zeros()
    r["band_count"] = len(lighting.toon_colours)
    bands = r["bands"]
    for i, colour in enumerate(lighting.toon_colours):
        bands[i]["colour"] = colour
        # the last band is the "else": any intensity, even -inf, exceeds its threshold
        bands[i]["threshold"] = lighting.toon_thresholds[i] if i < len(lighting.toon_thresholds) else -np.inf
    return r.tobytes()


def pack_object(scene: Scene, obj: SceneObject, index: int = 0) -> bytes:
    """Object bytes (OBJECT.size long); place them OBJECT_STRIDE apart for dynamic offsets."""
    r = OBJECT.zeros()
    # the host's matrices with glm, as the lecture's C++ makes them (shading/host.py); the reference
    # makes its own in numpy (transforms.object_matrices), and tests/shading/test_host_matrices.py
    # proves the two equal
    view_from_local, normal, mirrored = host.object_matrices(scene, obj)
    r["view_from_local"] = _columns(view_from_local, 4)
    r["normal_matrix"] = _columns(normal, 3)
    pack_material(r["front"], obj.material)
    pack_material(r["back"], obj.back)
    r["mirrored"] = int(mirrored)
    r["object_index"] = index
    return r.tobytes()


def pack_objects(scene: Scene) -> bytes:
    """Every object's bytes at OBJECT_STRIDE intervals, for one buffer with dynamic offsets."""
    out = bytearray(OBJECT_STRIDE * len(scene.objects))
    for i, obj in enumerate(scene.objects):
        out[i * OBJECT_STRIDE : i * OBJECT_STRIDE + OBJECT.size] = pack_object(scene, obj, i)
    return bytes(out)


def read_record(struct: Struct, data: bytes | memoryview | np.ndarray) -> np.ndarray:
    """Bytes back into a record of ``struct`` (tests and debugging)."""
    return np.frombuffer(bytes(data)[: struct.size], dtype=struct.dtype)[0]


__all__ = [
    "Array",
    "Field",
    "Struct",
    "MATERIAL",
    "LIGHT",
    "LIGHTS",
    "FRAME",
    "TOON_BAND",
    "TOON",
    "OBJECT",
    "DEFERRED",
    "NORMALS_PARAMS",
    "STRUCTS",
    "COMPUTE_STRUCTS",
    "BINDINGS",
    "OBJECT_STRIDE",
    "LIGHT_KINDS",
    "MODEL_CODES",
    "SHADER_CODES",
    "MAX_TOON_BANDS",
    "TILE_SIZE",
    "VERTEX_CHECK_WORKGROUP_SIZE",
    "NORMALS_WORKGROUP_SIZE",
    "wgsl_types",
    "normals_wgsl",
    "glsl_types",
    "glsl_bindings",
    "GLSL_INSTANCE_NAMES",
    "pack_frame",
    "pack_lights",
    "pack_toon",
    "pack_object",
    "pack_objects",
    "pack_light_list",
    "pack_materials",
    "sorted_lights",
    "read_record",
]


GLSL_INSTANCE_NAMES = {"frame": "frame", "lights": "lights", "toon": "toon", "object": "object_"}
"""The GLSL instance name of each WGSL binding: WGSL's variable name, except ``object``, which
GLSL reserves for a future keyword."""


def glsl_types() -> str:
    """The GLSL of every constant and of the structs nested in the uniform blocks."""
    consts = f"#define MAX_LIGHTS {MAX_LIGHTS}\n#define MAX_TOON_BANDS {MAX_TOON_BANDS}\n" + "".join(
        f"#define {name} {code}u\n" for name, code in SHADER_CODES.items()
    )
    nested = [s for s in STRUCTS if s not in {b[2] for b in BINDINGS}]
    return consts + "\n" + "\n".join(s.glsl() for s in nested)


def glsl_bindings() -> str:
    """One std140 uniform block per WGSL binding, in BINDINGS order."""
    return "\n".join(struct.glsl_block(GLSL_INSTANCE_NAMES[name]) for _, _, struct, name in BINDINGS)


def normals_wgsl() -> str:
    """The WGSL of the standalone normals.wgsl's parameters and workgroup size."""
    note = "face_pass and vertex_pass, a triangle or a vertex each"
    return NORMALS_PARAMS.wgsl() + "\n" + _wgsl_u32("NORMALS_WORKGROUP_SIZE", NORMALS_WORKGROUP_SIZE, note)
