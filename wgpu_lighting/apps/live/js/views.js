// @ts-check
// views.js: the two renderers (the browser backends' webgpu.js and webgl2.js, inlined in the
// page) drawing the state, and the third view, their difference magnified.
//
// Each frame both APIs draw offscreen and are read back; the page paints the bytes into its 2D
// canvases and the difference view is made from the same bytes. Classic script: one global,
// WgpuLightingViews.
"use strict";

globalThis.WgpuLightingViews = (() => {
  const { packFrame, packLights, packToon, packObjects, lightEnds } = WgpuLightingPacking;

  function base64Bytes(text) {
    const raw = atob(text);
    const bytes = new Uint8Array(raw.length);
    for (let i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
    return bytes;
  }

  // A page mesh (bundle.mesh_json) as the renderers' setMesh takes it; indices widened to uint32.
  function decodedMesh(mesh) {
    if (!mesh.decoded) {
      const indexBytes = base64Bytes(mesh.indices);
      const indices = mesh.index_bytes === 2 ? Uint32Array.from(new Uint16Array(indexBytes.buffer)) : new Uint32Array(indexBytes.buffer);
      mesh.decoded = {
        positions: new Float32Array(base64Bytes(mesh.positions).buffer),
        normals: new Float32Array(base64Bytes(mesh.normals_data).buffer),
        indices,
      };
    }
    return mesh.decoded;
  }

  // The shader of a variant, as one API's setShader takes it (README.md of backends/browser/js).
  function shaderFor(api, variant, pieces, state) {
    const join = (ids) => ids.map((i) => pieces[i].text).join("");
    if (api === "webgl2") return { vertex: join(variant.glsl_vertex), fragment: join(variant.glsl_fragment) };
    const constants = {};
    if (variant.takes_light_layout) {
      const ends = lightEnds(state);
      ["DIRECTIONAL_END", "POINT_END", "SPOT_END"].forEach((name, i) => (constants[name] = ends[i]));
    }
    return { wgsl: join(variant.wgsl), vertexEntry: variant.vertex_entry, fragmentEntry: variant.fragment_entry, constants };
  }

  // One API's view: its renderer, what it last compiled and uploaded, and its labels.
  class View {
    constructor(api, renderer, data) {
      this.api = api;
      this.renderer = renderer;
      this.data = data;
      this.shaderKey = null;
      this.frameMs = null;
    }

    // record: null to light the state, or "gbuffer" / "triangles" to record what each pixel shows
    async prepare(state, width, height, record = null) {
      const data = this.data;
      const variantName = record || WgpuLightingState.variantName(state, data.layout);
      const variant = record ? data[record] : data.variants[variantName];
      if (!variant) throw new Error(`no shader variant ${variantName} on this page`);
      const shader = shaderFor(this.api, variant, data.pieces, state);
      const key = JSON.stringify([variantName, shader.constants || null]);
      if (key !== this.shaderKey) {
        await this.renderer.setShader(shader);
        this.shaderKey = key;
      }
      const objects = state.objects.map((object, i) => {
        const mesh = WgpuLightingState.findMesh(data, object.mesh, object.normals);
        if (!mesh) throw new Error(`objects[${i}].mesh: ${JSON.stringify(object.mesh)} is not on this page`);
        const name = `mesh-${data.meshes.indexOf(mesh)}`;
        if (!this.renderer.hasMesh(name)) this.renderer.setMesh(name, decodedMesh(mesh));
        return { mesh: name, cull: WgpuLightingState.windowCull(state, object, mesh, data) };
      });
      const layout = data.layout;
      const packed = {
        Frame: packFrame(layout, state, width / height, this.renderer.depthRange),
        Lights: packLights(layout, state),
        Toon: packToon(layout, state.lighting),
        Object: packObjects(layout, state),
      };
      // by binding name, as the renderer's layout declares them (the browser backends' page_layout)
      this.renderer.setUniforms(Object.fromEntries(layout.renderer.bindings.map((b) => [b.name, packed[b.struct]])));
      return objects;
    }

    // The state drawn offscreen and read back (RGBA bytes, top row first), timed from the call to
    // the bytes; the page paints these very bytes, so what is shown is what readPixels returns.
    async read(state, width, height) {
      const start = performance.now();
      const objects = await this.prepare(state, width, height);
      await this.renderer.draw({ width, height, target: "rgba8unorm", clear: state.background, objects, toCanvas: false });
      const pixels = await this.renderer.readPixels();
      this.frameMs = performance.now() - start;
      return pixels;
    }
  }

  // What the per-pixel pass shades: view-space position and object index + 1,
  // normal and facing, each width x height x 4 floats, top row first (gbuffer.wgsl).
  View.prototype.readGBuffer = async function (state, width, height) {
    const objects = await this.prepare(state, width, height, "gbuffer");
    await this.renderer.draw({ width, height, target: "gbuffer", clear: [0, 0, 0, 0], objects, toCanvas: false });
    return this.renderer.readGBuffer();
  };

  // Each pixel's triangle index + 1 and object index + 1, width x height x 4 floats, top row
  // first (triangle_index.wgsl: the mesh drawn unindexed), for the per-vertex reference.
  View.prototype.readTriangles = async function (state, width, height) {
    const objects = await this.prepare(state, width, height, "triangles");
    await this.renderer.draw({ width, height, target: "triangles", clear: [0, 0, 0, 0], objects, toCanvas: false });
    return this.renderer.readTriangles();
  };

  // Bytes into a visible 2D canvas.
  function paint(canvas, pixels, width, height) {
    canvas.width = width;
    canvas.height = height;
    canvas.getContext("2d").putImageData(new ImageData(new Uint8ClampedArray(pixels.buffer, pixels.byteOffset, pixels.byteLength), width, height), 0, 0);
  }

  // WebGPU draws offscreen only: presenting to a WebGPU canvas loses the device in headless
  // Chromium on SwiftShader (docs/live-page.md); WebGL2 needs a canvas of its own for its context.
  async function createView(api, data) {
    const canvas = api === "webgpu" ? null : document.createElement("canvas");
    const factory = api === "webgpu" ? globalThis.WgpuLightingWebGPU : globalThis.WgpuLightingWebGL2;
    if (!factory) throw new Error(`the ${api} renderer script is not on this page`);
    return new View(api, await factory.create(canvas, data.layout.renderer), data);
  }

  // metrics.diff_heatmap (and its _ramp): black where equal, dim blue up to ``floor``/255 (rounding),
  // then red through yellow to white at ``levels``/255. Colours and levels come from Python.
  function heatmap(a, b, width, height, heat, target) {
    const out = target.createImageData(width, height);
    const span = Math.max(heat.levels - heat.floor, 1e-9);
    const clip = (x) => Math.min(1, Math.max(0, x));
    for (let p = 0; p < width * height; p++) {
      let d = 0;
      for (let c = 0; c < 4; c++) d = Math.max(d, Math.abs(a[4 * p + c] - b[4 * p + c]));
      let rgb = [0, 0, 0];
      if (d > heat.floor) {
        const t = 0.3 + 0.7 * clip((d - heat.floor) / span);
        rgb = [clip(3 * t), clip(3 * t - 1), clip(3 * t - 2)];
      } else if (d > 0) {
        rgb = heat.below_floor;
      }
      out.data.set([...rgb.map((x) => Math.round(x * 255)), 255], 4 * p);
    }
    target.putImageData(out, 0, 0);
  }

  // The largest channel difference of two readbacks, in 1/255.
  function largestDifference(a, b) {
    let largest = 0;
    for (let i = 0; i < a.length; i++) if ((i & 3) !== 3) largest = Math.max(largest, Math.abs(a[i] - b[i]));
    return largest;
  }

  return { createView, paint, heatmap, largestDifference, decodedMesh };
})();
