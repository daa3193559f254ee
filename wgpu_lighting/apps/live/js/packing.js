// @ts-check
// packing.js: the page's scene state into the uniform bytes layout.py packs, in the browser.
//
// Two halves, each a port of one Python module (every function names the one it follows):
// - the spaces (shading/transforms.py, geometry/normal_matrix.py): view_from_world,
//   clip_from_view, the normal matrix, lights moved into view space; float64 here as there
//   (JavaScript numbers are float64), so the bytes differ from Python's by float32 rounding at most;
// - the bytes (shading/layout.py pack_*): records written field by field at the offsets of the
//   layout JSON the page embeds (bundle.layout_json). No offset is typed here.
//
// Matrices are rows of column vectors (p' = M p), as numpy's; the writer stores their columns,
// as layout._columns does. Classic script: one global, WgpuLightingPacking.
"use strict";

globalThis.WgpuLightingPacking = (() => {
  // --- small float64 vector and matrix helpers --------------------------------------------------

  const dot3 = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross3 = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const scale3 = (v, s) => [v[0] * s, v[1] * s, v[2] * s];
  const unit3 = (v) => scale3(v, 1 / Math.sqrt(dot3(v, v))); // transforms._unit
  const column3 = (m, j) => [m[0][j], m[1][j], m[2][j]];

  function multiply4(a, b) {
    const out = [];
    for (let r = 0; r < 4; r++) {
      out.push([0, 1, 2, 3].map((c) => a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c] + a[r][3] * b[3][c]));
    }
    return out;
  }

  // m (3x3 or more) applied to a 3-vector, upper-left 3x3 only: moves directions.
  const apply3x3 = (m, v) => [0, 1, 2].map((r) => m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2]);

  // --- the spaces: shading/transforms.py ----------------------------------------------------------

  // transforms.view_from_world: the look-at matrix (gluLookAt), the eye to the origin, the target along -z.
  function viewFromWorld(camera) {
    const eye = camera.eye;
    const forward = unit3([0, 1, 2].map((i) => camera.target[i] - eye[i]));
    const right = unit3(cross3(forward, camera.up));
    const up = cross3(right, forward);
    const back = scale3(forward, -1);
    return [[...right, -dot3(right, eye)], [...up, -dot3(up, eye)], [...back, -dot3(back, eye)], [0, 0, 0, 1]];
  }

  // transforms.clip_from_view: the projection for one API's clip depth; aspect = width / height.
  function clipFromView(camera, aspect, depth) {
    const n = camera.near;
    const f = camera.far;
    const m = [[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]];
    if (camera.projection === "perspective") {
      const t = 1 / Math.tan(radians(camera.fov_y) / 2);
      m[0][0] = t / aspect;
      m[1][1] = t;
      m[3][2] = -1;
      if (depth === "zero_to_one") {
        m[2][2] = f / (n - f);
        m[2][3] = (n * f) / (n - f);
      } else {
        m[2][2] = (f + n) / (n - f);
        m[2][3] = (2 * n * f) / (n - f);
      }
    } else {
      const halfHeight = camera.ortho_height / 2;
      m[0][0] = 1 / (halfHeight * aspect);
      m[1][1] = 1 / halfHeight;
      m[3][3] = 1;
      if (depth === "zero_to_one") {
        m[2][2] = 1 / (n - f);
        m[2][3] = n / (n - f);
      } else {
        m[2][2] = 2 / (n - f);
        m[2][3] = (f + n) / (n - f);
      }
    }
    return m;
  }

  // math.radians multiplies by the constant pi / 180 (CPython's degToRad), so this does too.
  const DEGREES_TO_RADIANS = Math.PI / 180;
  const radians = (degrees) => degrees * DEGREES_TO_RADIANS;

  // transforms.cos_degrees: exact at 90, where Math.cos gives 6e-17.
  const cosDegrees = (angle) => (angle === 90 ? 0 : Math.cos(radians(angle)));

  // --- normal matrices: geometry/normal_matrix.py --------------------------------------------------

  const upper3x3 = (m) => [0, 1, 2].map((r) => [m[r][0], m[r][1], m[r][2]]);

  // normal_matrix._unit_scaled: divided by the largest absolute entry, so nothing over- or underflows.
  function unitScaled(m3) {
    const biggest = Math.max(...m3.flat().map(Math.abs));
    return biggest > 0 ? m3.map((row) => row.map((x) => x / biggest)) : m3;
  }

  // normal_matrix._cofactor_of: columns b x c, c x a, a x b = det(M) M^-T, with no division.
  function cofactorOf(m3) {
    const [a, b, c] = [0, 1, 2].map((j) => column3(m3, j));
    const columns = [cross3(b, c), cross3(c, a), cross3(a, b)];
    return [0, 1, 2].map((r) => [columns[0][r], columns[1][r], columns[2][r]]);
  }

  // normal_matrix._determinant: a . (b x c), the cofactor's own products, so their signs agree.
  const determinant3 = (m3) => dot3(column3(m3, 0), cross3(column3(m3, 1), column3(m3, 2)));

  // normal_matrix.normal_matrix: sign(det) x cofactor, scaled to a Frobenius norm of sqrt(3).
  function normalMatrix(m) {
    const m3 = unitScaled(upper3x3(m));
    let cofactor = unitScaled(cofactorOf(m3));
    if (determinant3(m3) < 0) cofactor = cofactor.map((row) => row.map((x) => -x));
    const norm = Math.sqrt(cofactor.flat().reduce((sum, x) => sum + x * x, 0));
    return norm > 0 ? cofactor.map((row) => row.map((x) => x * (Math.sqrt(3) / norm))) : cofactor;
  }

  // normal_matrix.is_mirrored: det < 0 turns counter-clockwise triangles clockwise.
  const isMirrored = (m) => determinant3(unitScaled(upper3x3(m))) < 0;

  // transforms.object_matrices: view_from_local, its normal matrix, whether it mirrors.
  function objectMatrices(state, object) {
    const viewFromLocal = multiply4(viewFromWorld(state.camera), object.model);
    return { viewFromLocal, normal: normalMatrix(viewFromLocal), mirrored: isMirrored(viewFromLocal) };
  }

  // --- lights in view space: transforms.view_light, effective_light_kind ----------------------

  // transforms.effective_light_kind: a 180-degree spot is OpenGL's point light.
  const effectiveLightKind = (light) => (light.kind === "spot" && light.spot_cutoff === 180 ? "point" : light.kind);

  function viewLight(light, viewFromWorld_) {
    const colours = { ambient: light.ambient, diffuse: light.diffuse, specular: light.specular };
    if (light.kind === "directional") {
      const direction = unit3(apply3x3(viewFromWorld_, unit3(light.direction)));
      return {
        kind: "directional",
        position: [...direction, 0],
        spot_direction: [0, 0, -1],
        cos_cutoff: -1,
        spot_exponent: 0,
        attenuation: [1, 0, 0],
        ...colours,
      };
    }
    const p = light.position;
    const position = [0, 1, 2].map(
      (r) => viewFromWorld_[r][0] * p[0] + viewFromWorld_[r][1] * p[1] + viewFromWorld_[r][2] * p[2] + viewFromWorld_[r][3],
    );
    position.push(1);
    if (effectiveLightKind(light) === "spot") {
      const axis = unit3(apply3x3(viewFromWorld_, unit3(light.spot_direction)));
      return {
        kind: "spot",
        position,
        spot_direction: axis,
        cos_cutoff: cosDegrees(light.spot_cutoff),
        spot_exponent: light.spot_exponent,
        attenuation: light.attenuation,
        ...colours,
      };
    }
    return {
      kind: "point",
      position,
      spot_direction: [0, 0, -1],
      cos_cutoff: -1,
      spot_exponent: 0,
      attenuation: light.attenuation,
      ...colours,
    };
  }

  // layout.sorted_lights: view-space lights sorted by kind (a stable sort), and where the first went.
  function sortedLights(state, layoutJson) {
    const view = viewFromWorld(state.camera);
    const lights = state.lights.map((light) => viewLight(light, view));
    const kinds = layoutJson.light_kinds;
    const order = lights.map((_, i) => i).sort((a, b) => kinds.indexOf(lights[a].kind) - kinds.indexOf(lights[b].kind) || a - b);
    return { lights: order.map((i) => lights[i]), toonLight: lights.length ? order.indexOf(0) : 0 };
  }

  // layout.light_ends: where each kind's range of the sorted lights ends.
  function lightEnds(state) {
    const kinds = state.lights.map(effectiveLightKind);
    const directional = kinds.filter((k) => k === "directional").length;
    const point = kinds.filter((k) => k === "point").length;
    return [directional, directional + point, kinds.length];
  }

  // --- the bytes: a generic writer over the layout JSON ----------------------------------------

  const VECTOR_LANES = { "vec3<f32>": 3, "vec4<f32>": 4, "vec4<u32>": 4 };

  function writeValue(view, offset, type, value, structs, path) {
    if (typeof type === "object" && type.struct) return writeRecord(view, offset, structs[type.struct], value, structs, path);
    if (typeof type === "object" && type.array) {
      if (value.length > type.count) throw new Error(`${path}: ${value.length} items, the struct holds ${type.count}`);
      value.forEach((item, i) => writeValue(view, offset + i * type.stride, type.array, item, structs, `${path}[${i}]`));
      return;
    }
    if (type === "f32") return view.setFloat32(offset, value, true);
    if (type === "u32") return view.setUint32(offset, value, true);
    if (type === "i32") return view.setInt32(offset, value, true);
    if (type in VECTOR_LANES) {
      const setter = type === "vec4<u32>" ? "setUint32" : "setFloat32";
      for (let i = 0; i < VECTOR_LANES[type]; i++) view[setter](offset + 4 * i, value[i], true);
      return;
    }
    // matrices: GPU columns, each 4 floats (a mat3x3 column is a vec3 padded to 16 bytes)
    const size = { "mat4x4<f32>": 4, "mat3x3<f32>": 3 }[type];
    if (!size) throw new Error(`${path}: the packer does not know the type ${type}`);
    for (let column = 0; column < size; column++) {
      for (let row = 0; row < size; row++) view.setFloat32(offset + 16 * column + 4 * row, value[row][column], true);
    }
  }

  // One record of ``struct`` at ``offset``: every field of ``record`` at the layout's offset;
  // a field left out stays zero (as Struct.zeros()), a name the struct lacks is an error.
  function writeRecord(view, offset, struct, record, structs, path) {
    const fields = new Map(struct.fields.map((f) => [f.name, f]));
    for (const [name, value] of Object.entries(record)) {
      const field = fields.get(name);
      if (!field) throw new Error(`${path}.${name}: ${struct.name} has no such field`);
      writeValue(view, offset + field.offset, field.type, value, structs, `${path}.${name}`);
    }
  }

  function packStruct(layoutJson, name, record) {
    const struct = layoutJson.structs[name];
    const bytes = new ArrayBuffer(struct.size);
    writeRecord(new DataView(bytes), 0, struct, record, layoutJson.structs, name);
    return new Uint8Array(bytes);
  }

  // --- the records: layout.pack_* ---------------------------------------------------------------

  // layout.pack_material
  const materialRecord = (m) => ({
    emission: m.emission,
    alpha: m.alpha,
    ambient: m.ambient,
    shininess: m.shininess,
    diffuse: m.diffuse,
    specular: m.specular,
  });

  // layout.pack_frame; depth is the API's clip depth (WebGPU zero_to_one, WebGL2 negative_one_to_one).
  function packFrame(layoutJson, state, aspect, depth) {
    const lighting = state.lighting;
    return packStruct(layoutJson, "Frame", {
      clip_from_view: clipFromView(state.camera, aspect, depth),
      global_ambient: lighting.global_ambient,
      local_viewer: lighting.local_viewer ? 1 : 0,
      model: layoutJson.model_codes[lighting.model],
      two_sided: lighting.two_sided ? 1 : 0,
    });
  }

  // layout.pack_lights and layout._pack_light
  function packLights(layoutJson, state) {
    const { lights, toonLight } = sortedLights(state, layoutJson);
    const [directionalEnd, pointEnd, spotEnd] = lightEnds(state);
    const items = lights.map((light) => ({
      position: light.position,
      spot_direction: light.spot_direction,
      cos_cutoff: light.cos_cutoff,
      attenuation: light.attenuation,
      spot_exponent: light.spot_exponent,
      ambient: light.ambient,
      kind: layoutJson.light_kinds.indexOf(light.kind),
      diffuse: light.diffuse,
      specular: light.specular,
    }));
    return packStruct(layoutJson, "Lights", {
      directional_end: directionalEnd,
      point_end: pointEnd,
      spot_end: spotEnd,
      toon_light: toonLight,
      items,
    });
  }

  // layout.pack_toon: the last band is the "else", any intensity (even -inf) exceeds its threshold.
  function packToon(layoutJson, lighting) {
    const bands = lighting.toon_colours.map((colour, i) => ({
      colour,
      threshold: i < lighting.toon_thresholds.length ? lighting.toon_thresholds[i] : -Infinity,
    }));
    return packStruct(layoutJson, "Toon", { band_count: lighting.toon_colours.length, bands });
  }

  // layout.pack_object
  function packObject(layoutJson, state, object, index) {
    const { viewFromLocal, normal, mirrored } = objectMatrices(state, object);
    return packStruct(layoutJson, "Object", {
      view_from_local: viewFromLocal,
      normal_matrix: normal,
      front: materialRecord(object.material),
      back: materialRecord(object.back_material || object.material),
      mirrored: mirrored ? 1 : 0,
      object_index: index,
    });
  }

  // layout.pack_objects: every object's bytes object_stride apart (dynamic offsets).
  function packObjects(layoutJson, state) {
    const stride = layoutJson.object_stride;
    const out = new Uint8Array(stride * state.objects.length);
    state.objects.forEach((object, i) => out.set(packObject(layoutJson, state, object, i), i * stride));
    return out;
  }

  return {
    viewFromWorld,
    clipFromView,
    normalMatrix,
    isMirrored,
    objectMatrices,
    effectiveLightKind,
    viewLight,
    sortedLights,
    lightEnds,
    packStruct,
    packFrame,
    packLights,
    packToon,
    packObject,
    packObjects,
    multiply4,
  };
})();
