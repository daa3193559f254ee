// @ts-check
// state.js: the page's scene state, held as the TOML schema names it (docs/scene-files.md), and
// what follows from it: paths such as "lights[0].spot_cutoff", the checks setParam makes, the
// variant the state runs, the mesh each object draws, its cull mode, and the state as TOML.
//
// The state is the dictionary scene.files.scene_to_dict writes (the page gets it from Python as
// JSON), so the exported TOML is read by scene.files.loads_scene key for key. Classic script:
// one global, WgpuLightingState.
"use strict";

/**
 * The page's scene state: the dictionary scene.files.scene_to_dict writes, keyed as the TOML
 * schema names it (docs/scene-files.md); its fields are read by name, so loosely typed here.
 * @typedef {Record<string, any>} SceneState
 */
/**
 * A mesh the page holds (bundle.mesh_json): its arrays, its bounds and whether it is closed.
 * @typedef {{solid: boolean, low: number[], high: number[]} & Record<string, any>} PageMesh
 */

globalThis.WgpuLightingState = (() => {
  // --- paths ------------------------------------------------------------------------------------

  // "lights[0].position[1]" -> ["lights", 0, "position", 1]
  function parsePath(path) {
    if (typeof path !== "string" || !/^[a-z_]+(\[\d+\])*(\.[a-z_]+(\[\d+\])*)*$/.test(path)) {
      throw new Error(`${JSON.stringify(path)} is not a scene path such as "lights[0].spot_cutoff"`);
    }
    const steps = [];
    for (const part of path.split(".")) {
      const [name, ...indices] = part.split("[");
      steps.push(name, ...indices.map((i) => Number(i.slice(0, -1))));
    }
    return steps;
  }

  function getPath(state, path) {
    let node = state;
    for (const step of parsePath(path)) {
      if (node === undefined || node === null || !(step in Object(node))) {
        throw new Error(`${path}: the scene has no such value`);
      }
      node = node[step];
    }
    return node;
  }

  // The control that owns a path, and what is left of the path below the control's field:
  // "lights[2].attenuation[1]" -> the light row "attenuation", with element 1.
  function controlFor(controls, state, path) {
    const steps = parsePath(path);
    let root;
    let rest;
    if (steps[0] === "lighting" || steps[0] === "camera") {
      root = steps[0];
      rest = steps.slice(1);
    } else if (steps[0] === "lights" && typeof steps[1] === "number") {
      root = "light";
      rest = steps.slice(2);
    } else if (steps[0] === "objects" && typeof steps[1] === "number") {
      const side = steps[2];
      if (side === "material" || side === "back_material") {
        root = "material";
        rest = steps.slice(3);
      } else {
        root = "object";
        rest = steps.slice(2);
        if (rest[0] === "mesh" && rest.length === 2) rest = ["tessellation", rest[1]];
      }
    } else {
      throw new Error(`${path}: not a parameter the page controls`);
    }
    const control = controls.find((c) => c.root === root && c.field === rest[0]);
    if (!control) throw new Error(`${path}: not a parameter the page controls`);
    return { control, steps, element: rest.slice(1) };
  }

  // --- checks (the scene model's rules for what the controls set) ------------------------------

  function checkNumber(path, value, control) {
    if (typeof value !== "number" || !Number.isFinite(value)) throw new Error(`${path}: ${JSON.stringify(value)} is not a finite number`);
    const [low, high] = control.limits;
    if (control.also.includes(value)) return;
    const allowed = (low === null || value >= low) && (high === null || value <= high);
    if (!allowed) {
      const range = `[${low === null ? "-inf" : low}, ${high === null ? "inf" : high}]`;
      const also = control.also.length ? ` and not ${control.also.join(", ")}` : "";
      throw new Error(`${path}: ${value} is not in ${range}${also}`);
    }
  }

  function checkValue(path, value, control, element) {
    const kind = element.length ? (control.kind === "list" ? control.element : "range") : control.kind;
    if (kind === "select") {
      if (!control.options.includes(value)) throw new Error(`${path}: ${JSON.stringify(value)} is not one of ${control.options.join(", ")}`);
    } else if (kind === "checkbox") {
      if (typeof value !== "boolean") throw new Error(`${path}: ${JSON.stringify(value)} is not true or false`);
    } else if (kind === "colour" || kind === "vector") {
      if (!Array.isArray(value) || value.length !== 3) throw new Error(`${path}: ${JSON.stringify(value)} is not three numbers`);
      value.forEach((x, i) => checkNumber(`${path}[${i}]`, x, control));
    } else if (kind === "range") {
      checkNumber(path, value, control);
    } else if (kind === "list") {
      if (!Array.isArray(value)) throw new Error(`${path}: ${JSON.stringify(value)} is not a list`);
      value.forEach((x, i) => checkValue(`${path}[${i}]`, x, control, [i]));
    }
  }

  // Rules across fields, as scene.model checks them after a change.
  /**
   * Throws an Error "path: rule" for the first cross-field rule the state breaks.
   * @param {SceneState} state
   * @returns {void}
   */
  function checkScene(state) {
    state.lights.forEach((light, i) => {
      const vectors = light.kind === "directional" ? ["direction"] : light.kind === "spot" ? ["spot_direction"] : [];
      for (const name of vectors) {
        if (light[name].every((x) => x === 0)) throw new Error(`lights[${i}].${name}: (0, 0, 0) has no direction`);
      }
      if (light.kind !== "directional" && light.attenuation.every((x) => x === 0)) {
        throw new Error(`lights[${i}].attenuation: (0, 0, 0) divides by zero; at least one of k0, k1, k2 must be > 0`);
      }
    });
    const camera = state.camera;
    if (camera.eye.every((x, i) => x === camera.target[i])) throw new Error("camera.target: equals eye; the camera has no view direction");
    const thresholds = state.lighting.toon_thresholds;
    for (let i = 1; i < thresholds.length; i++) {
      if (thresholds[i] >= thresholds[i - 1]) {
        throw new Error(`lighting.toon_thresholds[${i}]: ${thresholds[i]} is not below the one before; thresholds must decrease`);
      }
    }
    if (state.lighting.model === "toon" && state.lights.length === 0) {
      throw new Error("lighting.model: toon needs at least one light for its intensity");
    }
  }

  // --- changes ----------------------------------------------------------------------------------

  const copy = (value) => JSON.parse(JSON.stringify(value));

  // A light turned into another kind keeps what both kinds have and takes the new kind's defaults
  // for the rest; a directional light points towards where the positional one was, and back.
  function changedKind(light, kind, defaults) {
    const out = copy(defaults.lights[kind]);
    for (const name of Object.keys(out)) if (name !== "kind" && name in light) out[name] = copy(light[name]);
    if (kind === "directional" && light.position) out.direction = copy(light.position);
    if (kind !== "directional" && light.kind === "directional") {
      const d = light.direction;
      const length = Math.hypot(d[0], d[1], d[2]);
      out.position = d.map((x) => (x / length) * 5);
    }
    if (out.direction && out.direction.every((x) => x === 0)) out.direction = [0, 0, 1];
    return out;
  }

  // The mesh table a tessellation level gives (bundle.ladder_of: the followers move with it).
  function tessellated(mesh, level, ladders) {
    const ladder = ladders[mesh.builtin];
    const out = { ...mesh, [ladder.level]: level };
    for (const [name, share] of Object.entries(ladder.follow)) out[name] = Math.max(2, Math.trunc(level * share));
    return out;
  }

  // setParam's work: a new state with ``path`` set to ``value``, or an Error naming the path.
  function withParam(state, path, value, data) {
    const { control, steps, element } = controlFor(data.controls, state, path);
    if ((steps[0] === "lights" || steps[0] === "objects") && !(steps[1] < state[steps[0]].length)) {
      throw new Error(`${path}: the scene has ${state[steps[0]].length} ${steps[0]}`);
    }
    const next = copy(state);
    if (control.kind === "tessellation") {
      const objectIndex = steps[1];
      const mesh = next.objects[objectIndex].mesh;
      const ladder = data.ladders[mesh.builtin];
      if (!ladder || steps[steps.length - 1] !== ladder.level) throw new Error(`${path}: the mesh has no such tessellation parameter`);
      if (!Number.isInteger(value)) throw new Error(`${path}: ${JSON.stringify(value)} is not a whole number`);
      const table = tessellated(mesh, value, data.ladders);
      if (!findMesh(data, table, next.objects[objectIndex].normals)) {
        throw new Error(`${path}: ${value} is not a tessellation this page holds for ${mesh.builtin} (see the tessellation control)`);
      }
      next.objects[objectIndex].mesh = table;
    } else if (control.kind === "mesh") {
      // another mesh comes with its own normals when the page holds none of the object's kind for it
      const object = next.objects[steps[1]];
      const normals = findMesh(data, value, object.normals) ? object.normals : "given";
      if (!findMesh(data, value, normals)) throw new Error(`${path}: ${JSON.stringify(value)} is not a mesh this page holds`);
      object.mesh = copy(value);
      object.normals = normals;
    } else {
      checkValue(path, value, control, element);
      if (control.root === "light" && control.field === "kind") {
        next.lights[steps[1]] = changedKind(state.lights[steps[1]], value, data.defaults);
      } else {
        setAt(next, steps, copy(value), path);
      }
    }
    checkScene(next);
    return next;
  }

  function setAt(next, steps, value, path) {
    // Setting a back-material value on an object without one starts from its front material.
    if (steps[0] === "objects" && steps[2] === "back_material" && !next.objects[steps[1]].back_material) {
      next.objects[steps[1]].back_material = copy(next.objects[steps[1]].material);
    }
    let node = next;
    for (const step of steps.slice(0, -1)) {
      if (node === undefined || node === null) break;
      node = node[step];
    }
    const last = steps[steps.length - 1];
    if (node === undefined || node === null || !(last in Object(node))) throw new Error(`${path}: the scene has no such value`);
    if (typeof last === "number" && typeof node[last] !== typeof value) throw new Error(`${path}: ${JSON.stringify(value)} is not a number`);
    node[last] = value;
  }

  // --- what follows from the state ------------------------------------------------------------

  // bundle.variant_name: the page's name of the state's shader variant.
  function variantName(state, layoutJson) {
    const kinds = new Set(state.lights.map(WgpuLightingPacking.effectiveLightKind));
    const ordered = layoutJson.light_kinds.filter((k) => kinds.has(k));
    const l = state.lighting;
    return `${l.model}/${l.frequency}/${ordered.join("+") || "none"}/${l.two_sided ? "two-sided" : "one-sided"}`;
  }

  // A built-in mesh's table with its defaults filled in (bundle.mesh_defaults), so that
  // { builtin: "teapot" } and { builtin: "teapot", tessellation: 8 } name one mesh.
  const complete = (table, defaults) => (table.builtin ? { ...(defaults[table.builtin] || {}), ...table } : table);

  function sameTable(a, b) {
    const keys = Object.keys(a).sort();
    return keys.length === Object.keys(b).length && keys.every((k) => k in b && a[k] === b[k]);
  }

  // The mesh the page holds for an object's mesh table and normals, or undefined.
  /**
   * @param {Record<string, any>} data the page's data
   * @param {Record<string, any>} table an object's mesh table
   * @param {string} normals the object's normals
   * @returns {PageMesh | undefined} the page's mesh drawn for them, if it holds one
   */
  function findMesh(data, table, normals) {
    const wanted = complete(table, data.mesh_defaults);
    return data.meshes.find((m) => m.normals === normals && sameTable(complete(m.mesh, data.mesh_defaults), wanted));
  }

  // The tessellations the page holds of an object's mesh: same mesh, normals and other parameters.
  function ladderOf(data, table, normals) {
    const ladder = data.ladders[table.builtin];
    if (!ladder) return [];
    const moving = new Set([ladder.level, ...Object.keys(ladder.follow)]);
    const fixed = (t) => Object.fromEntries(Object.entries(complete(t, data.mesh_defaults)).filter(([k]) => !moving.has(k)));
    return data.meshes
      .filter((m) => m.normals === normals && m.mesh.builtin === table.builtin && sameTable(fixed(m.mesh), fixed(table)))
      .map((m) => complete(m.mesh, data.mesh_defaults)[ladder.level])
      .filter((level) => level !== undefined)
      .sort((a, b) => a - b);
  }

  // Singular values of a 3x3 from the eigenvalues of M^T M (symmetric: the trigonometric
  // solution of its characteristic cubic, Smith 1961), largest first.
  function singularValues3(m) {
    const a = [0, 1, 2].map((i) => [0, 1, 2].map((j) => m[0][i] * m[0][j] + m[1][i] * m[1][j] + m[2][i] * m[2][j]));
    const p1 = a[0][1] ** 2 + a[0][2] ** 2 + a[1][2] ** 2;
    const q = (a[0][0] + a[1][1] + a[2][2]) / 3;
    const p2 = (a[0][0] - q) ** 2 + (a[1][1] - q) ** 2 + (a[2][2] - q) ** 2 + 2 * p1;
    if (p2 === 0) return [Math.sqrt(q), Math.sqrt(q), Math.sqrt(q)];
    const p = Math.sqrt(p2 / 6);
    const b = a.map((row, i) => row.map((x, j) => (x - (i === j ? q : 0)) / p));
    const detB = b[0][0] * (b[1][1] * b[2][2] - b[1][2] * b[2][1]) - b[0][1] * (b[1][0] * b[2][2] - b[1][2] * b[2][0]) + b[0][2] * (b[1][0] * b[2][1] - b[1][1] * b[2][0]);
    const phi = Math.acos(Math.min(1, Math.max(-1, detB / 2))) / 3;
    const largest = q + 2 * p * Math.cos(phi);
    const smallest = q + 2 * p * Math.cos(phi + (2 * Math.PI) / 3);
    const middle = 3 * q - largest - smallest;
    return [largest, middle, smallest].map((x) => Math.sqrt(Math.max(0, x)));
  }

  // geometry/topology.window_cull with _culling_is_invisible: "auto" culls back faces only of a
  // closed outward mesh wholly beyond the near plane and not flattened; a mirror swaps the faces.
  /**
   * @param {SceneState} state
   * @param {Record<string, any>} object one of state.objects
   * @param {PageMesh} mesh the page's mesh it draws
   * @param {{flattened: number}} data the page's data (topology.FLATTENED)
   * @returns {"none" | "back" | "front"} the pipeline's cull mode, counter-clockwise front faces in window space
   */
  function windowCull(state, object, mesh, data) {
    const { viewFromLocal, mirrored } = WgpuLightingPacking.objectMatrices(state, object);
    let cull = object.cull;
    if (cull === "auto") {
      const singular = singularValues3(viewFromLocal);
      let invisible = singular[2] > data.flattened * singular[0] && mesh.solid;
      if (invisible) {
        let farthest = -Infinity;
        for (const x of [mesh.low[0], mesh.high[0]]) {
          for (const y of [mesh.low[1], mesh.high[1]]) {
            for (const z of [mesh.low[2], mesh.high[2]]) {
              const r = viewFromLocal[2];
              farthest = Math.max(farthest, r[0] * x + r[1] * y + r[2] * z + r[3]);
            }
          }
        }
        invisible = Number.isFinite(farthest) && farthest < -state.camera.near * (1 + 1e-6);
      }
      cull = invisible ? "back" : "none";
    }
    if (cull === "none") return "none";
    return mirrored ? { back: "front", front: "back" }[cull] : cull;
  }

  // --- TOML (the layout of scene.files._emit_document) -------------------------------------------

  const TOML_HEADER = "# A wgpu-lighting scene; the keys are described in docs/scene-files.md.\n";

  function tomlKey(key) {
    return /^[A-Za-z0-9_-]+$/.test(key) ? key : JSON.stringify(key);
  }

  function tomlValue(value, path) {
    if (typeof value === "string") return JSON.stringify(value).replace(/\x7f/g, "\\u007f"); // TOML escapes DEL too
    if (typeof value === "boolean") return value ? "true" : "false";
    if (typeof value === "number") {
      if (!Number.isFinite(value)) throw new Error(`${path}: ${value} cannot be written to TOML`);
      return String(value); // the shortest text that reads back to the same float64, as repr
    }
    if (Array.isArray(value)) {
      if (value.length && value.every(Array.isArray)) return "[\n" + value.map((v, i) => `    ${tomlValue(v, `${path}[${i}]`)},\n`).join("") + "]";
      return "[" + value.map((v, i) => tomlValue(v, `${path}[${i}]`)).join(", ") + "]";
    }
    const entries = Object.entries(value).map(([k, v]) => `${tomlKey(k)} = ${tomlValue(v, `${path}.${k}`)}`);
    return entries.length ? `{ ${entries.join(", ")} }` : "{}";
  }

  const isScalar = (v) => typeof v !== "object" || v === null || (Array.isArray(v) && v.every(isScalar));
  const isInline = (v) => isScalar(v) || (!Array.isArray(v) && Object.values(v).every((x) => typeof x !== "object"));

  function emitTable(out, table, name, arrayItem) {
    if (name) out.push("", arrayItem ? `[[${name}]]` : `[${name}]`);
    const join = (key) => (name ? `${name}.${tomlKey(key)}` : tomlKey(key));
    for (const [k, v] of Object.entries(table)) if (isInline(v)) out.push(`${tomlKey(k)} = ${tomlValue(v, join(k))}`);
    for (const [k, v] of Object.entries(table)) if (!Array.isArray(v) && typeof v === "object" && !isInline(v)) emitTable(out, v, join(k), false);
    for (const [k, v] of Object.entries(table)) if (Array.isArray(v) && !isInline(v)) for (const item of v) emitTable(out, item, join(k), true);
  }

  // The state as a TOML scene file; a mesh made in Python (bundle.EMBEDDED) has no TOML name.
  /**
   * @param {SceneState} state
   * @returns {string} a TOML scene file that loads back to the state
   */
  function toToml(state) {
    state.objects.forEach((object, i) => {
      if ("embedded" in object.mesh) {
        throw new Error(`objects[${i}].mesh: "${object.mesh.embedded}" was made in Python for this figure and has no TOML form; pick another mesh first`);
      }
    });
    const out = [];
    emitTable(out, state, "", false);
    return TOML_HEADER + out.join("\n").replace(/^\n+/, "") + "\n";
  }

  return { parsePath, getPath, controlFor, withParam, checkScene, variantName, findMesh, ladderOf, windowCull, toToml, copy, tessellated, complete };
})();
