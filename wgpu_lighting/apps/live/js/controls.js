// @ts-check
// controls.js: the control panel, built from the rows Python describes (apps/live/controls.py)
// for the lights, objects and options the state has. Every input carries data-param, its path in
// the TOML schema, and calls set(path, value) when moved; refresh() puts the state's values back
// after any change (a preset, a drag, setParam from a script). Classic script: one global,
// WgpuLightingControls.
"use strict";

globalThis.WgpuLightingControls = (() => {
  const element = (tag, attributes = {}, ...children) => {
    const node = document.createElement(tag);
    for (const [name, value] of Object.entries(attributes)) {
      if (name === "text") node.textContent = value;
      else node.setAttribute(name, value);
    }
    node.append(...children);
    return node;
  };

  const shown = (x) => (Number.isInteger(x) ? String(x) : x.toFixed(Math.abs(x) < 10 ? 3 : 1).replace(/0+$/, "").replace(/\.$/, ""));
  const colourText = (rgb) => rgb.map((x) => x.toFixed(2)).join(" ");
  const hex = (rgb) => "#" + rgb.map((x) => Math.round(Math.min(1, Math.max(0, x)) * 255).toString(16).padStart(2, "0")).join("");
  const fromHex = (text) => [1, 3, 5].map((i) => parseInt(text.slice(i, i + 2), 16) / 255);

  // --- one row per kind of control ---------------------------------------------------------

  function rangeRow(label, path, control, set) {
    const input = element("input", { type: "range", min: control.low, max: control.high, step: control.step, "data-param": path, "aria-label": label });
    input.addEventListener("input", () => set(path, Number(input.value)));
    return element("div", { class: "row" }, element("label", {}, element("span", { text: label }), element("output", { "data-shows": path })), input);
  }

  function colourRow(label, path, set) {
    const input = element("input", { type: "color", "data-param": path, "aria-label": label });
    input.addEventListener("input", () => set(path, fromHex(input.value)));
    return element("div", { class: "row colour" }, element("label", {}, element("span", { text: label }), element("output", { "data-shows": path })), input);
  }

  function selectRow(label, path, options, set, parse = (x) => x) {
    const select = element("select", { "data-param": path, "aria-label": label });
    for (const [value, text] of options) select.append(element("option", { value, text }));
    select.addEventListener("change", () => set(path, parse(select.value)));
    return element("div", { class: "row" }, element("label", {}, element("span", { text: label })), select);
  }

  function checkboxRow(label, path, set) {
    const input = element("input", { type: "checkbox", "data-param": path });
    input.addEventListener("change", () => set(path, input.checked));
    return element("div", { class: "row check" }, element("label", {}, input, element("span", { text: label })));
  }

  function vectorRows(label, path, control, set) {
    const group = element("div", { class: "vector", "data-param": path }, element("div", { class: "vector-label", text: label }));
    control.parts.forEach((part, i) => group.append(rangeRow(part, `${path}[${i}]`, control, set)));
    return group;
  }

  function rowFor(control, path, value, set) {
    if (control.kind === "select") return selectRow(control.label, path, control.options.map((o) => [o, o.replace(/_/g, " ")]), set);
    if (control.kind === "checkbox") return checkboxRow(control.label, path, set);
    if (control.kind === "range") return rangeRow(control.label, path, control, set);
    if (control.kind === "colour") return colourRow(control.label, path, set);
    if (control.kind === "vector") return vectorRows(control.label, path, control, set);
    if (control.kind === "list") {
      const group = element("div", { class: "list", "data-param": path }, element("div", { class: "vector-label", text: control.label }));
      value.forEach((_, i) => {
        const label = `${i + 1}`;
        const item = `${path}[${i}]`;
        group.append(control.element === "colour" ? colourRow(label, item, set) : rangeRow(label, item, control, set));
      });
      return group;
    }
    throw new Error(`controls.py names a control kind the page does not know: ${control.kind}`);
  }

  // --- the groups -------------------------------------------------------------------------------

  const rowsOf = (data, root) => data.controls.filter((c) => c.root === root);

  function section(title, ...children) {
    return element("fieldset", {}, element("legend", { text: title }), ...children);
  }

  function lightingSection(state, data, set) {
    const rows = rowsOf(data, "lighting").filter((c) => state.lighting.model === "toon" || !c.field.startsWith("toon_"));
    return section("Lighting", ...rows.map((c) => rowFor(c, `lighting.${c.field}`, state.lighting[c.field], set)));
  }

  function lightSection(state, data, i, actions, set) {
    const light = state.lights[i];
    const remove = element("button", { type: "button", class: "small", "data-action": `remove-light-${i}`, text: "remove" });
    remove.addEventListener("click", () => actions.removeLight(i));
    const rows = rowsOf(data, "light").filter((c) => !c.kinds.length || c.kinds.includes(light.kind));
    return section(`Light ${i}`, ...rows.map((c) => rowFor(c, `lights[${i}].${c.field}`, light[c.field], set)), remove);
  }

  function meshOptions(state, data, object) {
    const options = [[JSON.stringify(object.mesh), meshLabel(object.mesh)]];
    for (const name of data.defaults.builtin_meshes) {
      const given = data.meshes.find((m) => m.normals === "given" && m.mesh.builtin === name && Object.keys(m.mesh).length === 1);
      if (given && given.mesh.builtin !== object.mesh.builtin) options.push([JSON.stringify(given.mesh), meshLabel(given.mesh)]);
    }
    return options;
  }

  function meshLabel(table) {
    if (table.embedded) return table.embedded;
    if (table.path) return table.path.split("/").pop();
    const params = Object.entries(table).filter(([k]) => k !== "builtin");
    return table.builtin.replace(/_/g, " ") + (params.length ? ` (${params.map(([k, v]) => `${k} ${v}`).join(", ")})` : "");
  }

  function objectSection(state, data, ui, set) {
    const i = ui.object;
    const object = state.objects[i];
    const children = [];
    if (state.objects.length > 1) {
      const choices = state.objects.map((o, k) => [String(k), o.name || `object ${k}`]);
      const pick = selectRow("object", "", choices, (_, value) => ui.chooseObject(Number(value)));
      pick.querySelector("select").removeAttribute("data-param");
      pick.querySelector("select").id = "object-choice";
      children.push(pick);
    }
    children.push(selectRow("mesh", `objects[${i}].mesh`, meshOptions(state, data, object), set, JSON.parse));
    const ladder = data.ladders[object.mesh.builtin];
    const levels = WgpuLightingState.ladderOf(data, object.mesh, object.normals);
    if (ladder && levels.length > 1) {
      const parse = Number;
      children.push(selectRow(`tessellation (${ladder.level})`, `objects[${i}].mesh.${ladder.level}`, levels.map((l) => [String(l), String(l)]), set, parse));
    }
    const side = ui.side;
    const sideChoice = selectRow("material side", "", [["material", "front"], ["back_material", "back"]], (_, value) => ui.chooseSide(value));
    sideChoice.querySelector("select").removeAttribute("data-param");
    sideChoice.querySelector("select").id = "material-side";
    children.push(sideChoice);
    const material = object[side] || object.material;
    children.push(...rowsOf(data, "material").map((c) => rowFor(c, `objects[${i}].${side}.${c.field}`, material[c.field], set)));
    return section(state.objects.length > 1 ? "Object and material" : "Material", ...children);
  }

  function cameraSection(state, data, set) {
    return section("Camera", ...rowsOf(data, "camera").map((c) => rowFor(c, `camera.${c.field}`, state.camera[c.field], set)));
  }

  // The whole panel for the state's structure (its lights, objects and model).
  function build(container, state, data, ui, actions, set) {
    const sections = [lightingSection(state, data, set)];
    state.lights.forEach((_, i) => sections.push(lightSection(state, data, i, actions, set)));
    if (state.lights.length < data.max_lights) {
      const add = element("button", { type: "button", "data-action": "add-light", text: "add a light" });
      add.addEventListener("click", () => actions.addLight());
      sections.push(add);
    }
    sections.push(objectSection(state, data, ui, set), cameraSection(state, data, set));
    container.replaceChildren(...sections);
    refresh(container, state, ui, data);
  }

  // What decides which rows exist: rebuild when it changes, else only refresh the values.
  function structure(state, ui) {
    return JSON.stringify([
      state.lights.map((l) => l.kind),
      state.objects.map((o) => [o.mesh, o.normals]),
      state.lighting.model === "toon" ? [state.lighting.toon_thresholds.length] : 0,
      ui.object,
      ui.side,
    ]);
  }

  // Every input and its value text from the state (a back material not yet made shows the front's).
  function refresh(container, state, ui, data) {
    const object = state.objects[ui.object];
    const valueAt = (path) => {
      const fallback = path.replace(".back_material.", ".material.");
      const usesFront = path.includes(".back_material.") && !object.back_material;
      const steps = WgpuLightingState.parsePath(path);
      if (steps[2] === "mesh" && steps.length === 4) {
        return WgpuLightingState.complete(state.objects[steps[1]].mesh, data.mesh_defaults)[steps[3]]; // the tessellation
      }
      return WgpuLightingState.getPath(state, usesFront ? fallback : path);
    };
    for (const input of container.querySelectorAll("input[data-param], select[data-param]")) {
      const path = input.dataset.param;
      const value = valueAt(path);
      if (input.type === "checkbox") input.checked = value;
      else if (input.type === "color") input.value = hex(value);
      else if (input.tagName === "SELECT") input.value = typeof value === "object" ? JSON.stringify(value) : String(value);
      else if (document.activeElement !== input) input.value = value;
      const output = container.querySelector(`output[data-shows="${CSS.escape(path)}"]`);
      if (output) output.textContent = Array.isArray(value) ? colourText(value) : shown(value);
    }
    const side = container.querySelector("#material-side");
    if (side) side.value = ui.side;
    const choice = container.querySelector("#object-choice");
    if (choice) choice.value = String(ui.object);
  }

  return { build, refresh, structure };
})();
