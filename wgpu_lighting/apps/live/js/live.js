// @ts-check
// live.js: the page itself. It holds the state (the scene as the TOML schema names it), applies
// presets, draws through both views when anything changes, drags the camera or a light, shows
// the running variant's code, exports TOML, and exposes all of it as window.wgpuLighting
// (docs/live-page.md). Classic script, run last.
"use strict";

(() => {
  const data = JSON.parse(document.getElementById("live-data").textContent);
  const { withParam, toToml, variantName, copy } = WgpuLightingState;
  const $ = (selector) => document.querySelector(selector);
  const APIS = ["webgpu", "webgl2"];

  let state = null;
  let presetIndex = 0;
  const ui = { object: 0, side: "material", chooseObject, chooseSide };
  const views = {};
  const unavailable = {};
  let fixedSize = null;
  let shownVariant = null;
  let structure = null;

  // --- drawing: a change marks the state dirty; one loop draws until it is clean -----------------

  let dirty = false;
  let drawing = false;
  let waiters = [];
  let lastFrame = null;

  function renderSize() {
    if (fixedSize) return fixedSize;
    const box = document.querySelector("#views canvas.drag:not([hidden])").getBoundingClientRect();
    const side = Math.max(64, Math.min(1024, Math.round(box.width * (window.devicePixelRatio || 1))));
    return [side, side];
  }

  function changed() {
    dirty = true;
    if (!drawing) drawLoop();
    return idle();
  }

  const idle = () => (drawing || dirty ? new Promise((resolve) => waiters.push(resolve)) : Promise.resolve());

  async function drawLoop() {
    drawing = true;
    while (dirty) {
      dirty = false;
      const [width, height] = renderSize();
      const frame = { width, height };
      for (const api of Object.keys(views)) {
        try {
          frame[api] = await views[api].read(state, width, height);
          WgpuLightingViews.paint($(`#canvas-${api}`), frame[api], width, height);
          $(`#label-${api}`).textContent = `${views[api].renderer.description} · ${views[api].frameMs.toFixed(1)} ms`;
        } catch (error) {
          report(`${api}: ${error.message}`);
        }
      }
      lastFrame = frame;
      if (frame.webgpu && frame.webgl2) showDifference(frame);
    }
    drawing = false;
    const resolved = waiters;
    waiters = [];
    resolved.forEach((resolve) => resolve());
  }

  // The difference view, magnified: from the same bytes both canvases show.
  function showDifference(frame) {
    const canvas = $("#canvas-diff");
    canvas.width = frame.width;
    canvas.height = frame.height;
    WgpuLightingViews.heatmap(frame.webgpu, frame.webgl2, frame.width, frame.height, data.heat, canvas.getContext("2d"));
    const largest = WgpuLightingViews.largestDifference(frame.webgpu, frame.webgl2);
    $("#label-diff").textContent = `largest difference ${largest}/255`;
  }

  function report(message) {
    $("#status").textContent = message;
    console.error(message);
  }

  // --- state changes ----------------------------------------------------------------------------

  function setParam(path, value) {
    state = withParam(state, path, value, data);
    afterChange();
    return changed();
  }

  // From a control: a refused value is shown, not thrown (the control goes back to the state).
  function setFromControl(path, value) {
    try {
      $("#status").textContent = "";
      return setParam(path, value);
    } catch (error) {
      $("#status").textContent = error.message;
      WgpuLightingControls.refresh($("#controls"), state, ui, data);
      return Promise.resolve();
    }
  }

  function afterChange() {
    ui.object = Math.min(ui.object, state.objects.length - 1);
    const now = WgpuLightingControls.structure(state, ui);
    if (now !== structure) {
      structure = now;
      WgpuLightingControls.build($("#controls"), state, data, ui, actions, setFromControl);
      dragTargets();
    } else {
      WgpuLightingControls.refresh($("#controls"), state, ui, data);
    }
    showCode();
  }

  function chooseObject(i) {
    ui.object = i;
    afterChange();
  }

  function chooseSide(side) {
    ui.side = side;
    afterChange();
  }

  const actions = {
    addLight(kind = "point") {
      if (state.lights.length >= data.max_lights) throw new Error(`lights: at most ${data.max_lights} lights`);
      const next = copy(state);
      next.lights.push(copy(data.defaults.lights[kind]));
      state = next;
      afterChange();
      return changed();
    },
    removeLight(i) {
      const next = copy(state);
      next.lights.splice(i, 1);
      if (next.lighting.model === "toon" && !next.lights.length) throw new Error("lights: toon needs at least one light");
      state = next;
      afterChange();
      return changed();
    },
  };

  // --- presets ----------------------------------------------------------------------------------

  function showPreset(which) {
    const index = typeof which === "number" ? which : data.presets.findIndex((p) => p.id === which);
    if (!(index >= 0 && index < data.presets.length)) throw new Error(`preset ${JSON.stringify(which)}: no such preset`);
    presetIndex = index;
    const preset = data.presets[index];
    state = copy(preset.state);
    ui.object = 0;
    ui.side = "material";
    $("#preset").value = String(index);
    $("#preset-title").textContent = `${preset.group}: ${preset.label}`;
    $("#caption").textContent = preset.caption;
    $("#preset-count").textContent = `${index + 1} / ${data.presets.length}`;
    structure = null;
    afterChange();
    return changed();
  }

  const step = (by) => showPreset((presetIndex + by + data.presets.length) % data.presets.length);

  function presetMenu() {
    const select = $("#preset");
    let group = null;
    data.presets.forEach((preset, i) => {
      if (!group || group.label !== preset.group) {
        group = document.createElement("optgroup");
        group.label = preset.group;
        select.append(group);
      }
      group.append(new Option(preset.label, String(i)));
    });
    select.addEventListener("change", () => showPreset(Number(select.value)));
    $("#previous").addEventListener("click", () => step(-1));
    $("#next").addEventListener("click", () => step(1));
    // left / right (and a presenter remote's page keys) step like slides, unless a control has them
    document.addEventListener("keydown", (event) => {
      const target = /** @type {Element} */ (event.target); // keydown reaches elements only
      if (target.closest("input, select, textarea") || event.altKey || event.ctrlKey || event.metaKey) return;
      const by = { ArrowRight: 1, PageDown: 1, ArrowLeft: -1, PageUp: -1 }[event.key];
      if (by) {
        event.preventDefault();
        step(by);
      }
    });
  }

  // --- the code of the running variant ----------------------------------------------------------

  function showCode() {
    const name = variantName(state, data.layout);
    if (name === shownVariant) return;
    shownVariant = name;
    const variant = data.variants[name];
    const html = (ids) => ids.map((i) => data.pieces[i].html).join("");
    $("#variant-label").textContent = variant.label;
    $("#code-wgsl").innerHTML = html(variant.wgsl);
    $("#code-glsl-vertex").innerHTML = html(variant.glsl_vertex);
    $("#code-glsl-fragment").innerHTML = html(variant.glsl_fragment);
  }

  function codeTabs() {
    for (const tab of document.querySelectorAll("#code [role=tab]")) {
      tab.addEventListener("click", () => {
        for (const other of document.querySelectorAll("#code [role=tab]")) {
          const chosen = other === tab;
          other.setAttribute("aria-selected", String(chosen));
          $(`#${other.getAttribute("aria-controls")}`).hidden = !chosen;
        }
      });
    }
  }

  // --- dragging: orbit the camera, or move a light around the camera's target ------------------

  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const unit = (v) => v.map((x) => x / Math.hypot(...v));

  // Rodrigues' rotation of v about the unit axis k by angle radians.
  function rotate(v, k, angle) {
    const c = Math.cos(angle);
    const s = Math.sin(angle);
    const kxv = cross(k, v);
    const kv = dot(k, v);
    return v.map((x, i) => x * c + kxv[i] * s + k[i] * kv * (1 - c));
  }

  const RADIANS_PER_PIXEL = 0.01;

  // The turn a drag of (dx, dy) pixels makes: about the camera's up, then about its right axis.
  function dragTurn(dx, dy) {
    const camera = state.camera;
    const up = unit(camera.up);
    const forward = unit(camera.target.map((t, i) => t - camera.eye[i]));
    const right = unit(cross(forward, up));
    return (v) => rotate(rotate(v, up, -dx * RADIANS_PER_PIXEL), right, -dy * RADIANS_PER_PIXEL);
  }

  function orbitCamera(dx, dy) {
    const camera = state.camera;
    const turn = dragTurn(dx, dy);
    const offset = turn(camera.eye.map((e, i) => e - camera.target[i]));
    const sine = Math.hypot(...cross(unit(offset), unit(camera.up)));
    if (sine < 0.05) return; // not over the pole: the view would flip
    return setParam("camera.eye", offset.map((x, i) => x + camera.target[i]));
  }

  function moveLight(i, dx, dy) {
    const light = state.lights[i];
    const turn = dragTurn(dx, dy);
    const target = state.camera.target;
    let next = state;
    if (light.kind === "directional") {
      next = withParam(next, `lights[${i}].direction`, turn(light.direction), data);
    } else {
      const position = turn(light.position.map((p, k) => p - target[k])).map((x, k) => x + target[k]);
      next = withParam(next, `lights[${i}].position`, position, data);
      if (light.kind === "spot") next = withParam(next, `lights[${i}].spot_direction`, turn(light.spot_direction), data);
    }
    state = next;
    afterChange();
    return changed();
  }

  function dragTargets() {
    const select = $("#drag-target");
    const chosen = select.value || "camera";
    select.replaceChildren(new Option("orbit the camera", "camera"), ...state.lights.map((l, i) => new Option(`move light ${i} (${l.kind})`, `light-${i}`)));
    select.value = [...select.options].some((o) => o.value === chosen) ? chosen : "camera";
  }

  function dragging() {
    let last = null;
    const canvases = /** @type {NodeListOf<HTMLCanvasElement>} */ (document.querySelectorAll("canvas.drag"));
    for (const canvas of canvases) {
      canvas.addEventListener("pointerdown", (event) => {
        last = [event.clientX, event.clientY];
        canvas.setPointerCapture(event.pointerId);
      });
      canvas.addEventListener("pointermove", (event) => {
        if (!last) return;
        const [dx, dy] = [event.clientX - last[0], event.clientY - last[1]];
        last = [event.clientX, event.clientY];
        const target = $("#drag-target").value;
        const light = event.shiftKey && state.lights.length ? 0 : target.startsWith("light-") ? Number(target.slice(6)) : null;
        try {
          if (light === null) orbitCamera(dx, dy);
          else moveLight(light, dx, dy);
        } catch (error) {
          $("#status").textContent = error.message;
        }
      });
      const end = () => (last = null);
      canvas.addEventListener("pointerup", end);
      canvas.addEventListener("pointercancel", end);
    }
  }

  // --- export -----------------------------------------------------------------------------------

  function exportToml() {
    try {
      const text = toToml(state);
      $("#toml-text").value = text;
      const link = $("#download");
      URL.revokeObjectURL(link.href);
      link.href = URL.createObjectURL(new Blob([text], { type: "application/toml" }));
      $("#export-panel").open = true;
      $("#status").textContent = "";
    } catch (error) {
      $("#status").textContent = error.message;
    }
  }

  // --- start ------------------------------------------------------------------------------------

  async function start() {
    presetMenu();
    codeTabs();
    dragging();
    $("#export").addEventListener("click", exportToml);
    for (const api of APIS) {
      try {
        views[api] = await WgpuLightingViews.createView(api, data);
      } catch (error) {
        unavailable[api] = error.message;
        const note = $(`#unavailable-${api}`);
        note.textContent = `${api === "webgpu" ? "WebGPU" : "WebGL2"} is not available in this browser (${error.message}); the other API is shown alone.`;
        note.hidden = false;
        $(`#canvas-${api}`).hidden = true;
      }
    }
    if (!Object.keys(views).length) throw new Error("neither WebGPU nor WebGL2 is available in this browser");
    window.addEventListener("resize", () => changed());
    await showPreset(0);
  }

  // The bytes the canvas of ``api`` shows, once every change so far is drawn.
  async function readPixels(api) {
    if (!views[api]) throw new Error(`readPixels(${JSON.stringify(api)}): ${unavailable[api] || "not one of webgpu, webgl2"}`);
    await idle();
    if (!lastFrame || !lastFrame[api]) throw new Error(`readPixels("${api}"): its last draw failed (see the page's status line)`);
    return new Uint8Array(lastFrame[api]);
  }

  // What one API's per-pixel pass sees of the state: { positionObject, normalFacing } (tests).
  async function readGBuffer(api) {
    if (!views[api]) throw new Error(`readGBuffer(${JSON.stringify(api)}): ${unavailable[api] || "not one of webgpu, webgl2"}`);
    await idle();
    const [width, height] = renderSize();
    return views[api].readGBuffer(state, width, height);
  }

  async function readTriangles(api) {
    if (!views[api]) throw new Error(`readTriangles(${JSON.stringify(api)}): ${unavailable[api] || "not one of webgpu, webgl2"}`);
    await idle();
    const [width, height] = renderSize();
    return views[api].readTriangles(state, width, height);
  }

  // A whole state at once (a script's own scene; its meshes must be among the page's).
  function setState(next) {
    next.objects.forEach((object, i) => {
      if (!WgpuLightingState.findMesh(data, object.mesh, object.normals)) {
        throw new Error(`objects[${i}].mesh: ${JSON.stringify(object.mesh)} with ${object.normals} normals is not on this page`);
      }
    });
    state = copy(next);
    ui.object = 0;
    afterChange();
    return changed();
  }

  // The bytes the page uploads for a state (the packer test compares them with layout.pack_*).
  function pack(someState, aspect, depth) {
    const layout = data.layout;
    const P = WgpuLightingPacking;
    return {
      frame: P.packFrame(layout, someState, aspect, depth),
      lights: P.packLights(layout, someState),
      toon: P.packToon(layout, someState.lighting),
      objects: P.packObjects(layout, someState),
    };
  }

  globalThis.wgpuLighting = {
    ready: start(),
    get state() {
      return copy(state);
    },
    setParam,
    setState,
    readPixels,
    readGBuffer,
    readTriangles,
    idle,
    showPreset,
    next: () => step(1),
    previous: () => step(-1),
    get presets() {
      return data.presets.map((p) => p.id);
    },
    get preset() {
      return data.presets[presetIndex].id;
    },
    get variant() {
      return data.variants[variantName(state, data.layout)].label;
    },
    addLight: (kind) => actions.addLight(kind),
    removeLight: (i) => actions.removeLight(i),
    exportToml: () => toToml(state),
    setSize(width, height) {
      fixedSize = width ? [width, height] : null;
      return changed();
    },
    get size() {
      return renderSize();
    },
    get adapters() {
      return Object.fromEntries(APIS.map((api) => [api, views[api] ? views[api].renderer.description : null]));
    },
    unavailable,
    pack,
  };
})();
