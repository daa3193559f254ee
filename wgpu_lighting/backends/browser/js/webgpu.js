// @ts-check
// webgpu.js: our WGSL through the browser's WebGPU (in Chromium: Dawn, with Tint compiling the
// WGSL), the twin of backends/wgpu/renderer.py. A classic script defining one global,
// WgpuLightingWebGPU (README.md beside this file is the API). It runs the WGSL text Python
// joins (ShaderKey.source) with the override constants the wgpu renderer sets, and the uniform
// bytes shading/layout.py packs, bound as the layout given to create says (layout.BINDINGS):
// this file copies bytes, draws and reads back; it never lights, and restates no layout.
"use strict";

(function () {
  // target name -> the colour attachments' formats (gbuffer: position_object, normal_facing;
  // triangles: triangle_index.wgsl's triangle and object, drawn unindexed)
  const TARGET_FORMATS = {
    rgba8unorm: ["rgba8unorm"],
    rgba32float: ["rgba32float"],
    gbuffer: ["rgba32float", "rgba32float"],
    triangles: ["rgba32float"],
  };
  const RECORD_TARGETS = ["gbuffer", "triangles"]; // cleared to zero: w = 0 means nothing drawn
  const CULL_MODES = ["none", "front", "back"];
  const MULTISAMPLED_TARGET = "rgba8unorm"; // rgba32float cannot be multisampled in WebGPU
  const DEPTH_FORMAT = "depth32float";
  const BYTES_PER_ROW_ALIGNMENT = 256; // copyTextureToBuffer's rule
  // variants a renderer keeps compiled, with their pipelines (the least recently set forgotten
  // first): a variant set again (the same scene at another size, a page redrawn) is not given to
  // Tint and SwiftShader's pipeline compiler again, which is most of a small draw's time
  const COMPILED_VARIANTS = 16;

  // --- checking input: every bad argument gets an Error naming it -----------------------------

  /**
   * @param {string} where the API function that was called
   * @param {string} message what was wrong with its arguments
   * @returns {never}
   */
  function fail(where, message) {
    throw new Error(`WgpuLightingWebGPU.${where}: ${message}`);
  }

  /**
   * @param {string} where
   * @param {string} name
   * @param {unknown} value an ArrayBuffer or a typed array
   * @returns {Uint8Array} a view of its bytes (no copy)
   */
  function bytesOf(where, name, value) {
    if (value instanceof ArrayBuffer) return new Uint8Array(value);
    if (ArrayBuffer.isView(value)) return new Uint8Array(value.buffer, value.byteOffset, value.byteLength);
    fail(where, `${name} is ${typeof value}, not an ArrayBuffer or typed array`);
  }

  // The layout (Python: wgpu_lighting.backends.browser.page_layout()): the uniform bindings, in
  // groups numbered from 0, and the sample counts a draw may ask for.
  function checkLayout(layout) {
    if (layout === null || typeof layout !== "object" || !Array.isArray(layout.bindings) || layout.bindings.length === 0) {
      fail("create", "layout.bindings must be a non-empty array of bindings");
    }
    const seen = new Set();
    layout.bindings.forEach((b, i) => {
      const where = `layout.bindings[${i}]`;
      if (!b || typeof b.name !== "string" || !b.name || seen.has(b.name)) fail("create", `${where}.name must be a new non-empty string`);
      seen.add(b.name);
      if (!Number.isInteger(b.group) || b.group < 0 || !Number.isInteger(b.binding) || b.binding < 0) {
        fail("create", `${where}: group ${b.group} and binding ${b.binding} must be integers >= 0`);
      }
      if (!Number.isInteger(b.size) || b.size <= 0 || b.size % 16 !== 0) fail("create", `${where}.size ${b.size} is not a positive multiple of 16 bytes`);
      if (b.dynamicOffset && (!Number.isInteger(b.stride) || b.stride < b.size)) fail("create", `${where}.stride ${b.stride} does not hold its ${b.size} bytes`);
    });
    const groups = new Set(layout.bindings.map((b) => b.group));
    for (let group = 0; group < groups.size; group += 1) {
      if (!groups.has(group)) fail("create", `layout.bindings: the groups must be numbered 0 to ${groups.size - 1}, without a gap`);
    }
    const counts = layout.sampleCounts;
    if (!Array.isArray(counts) || !counts.includes(1) || !counts.every((n) => Number.isInteger(n) && n >= 1)) {
      fail("create", "layout.sampleCounts must be whole numbers, 1 among them");
    }
  }

  function checkTypedArray(where, name, value, type, per) {
    if (!(value instanceof type)) fail(where, `${name} is not a ${type.name}`);
    if (value.length === 0 || value.length % per !== 0) {
      fail(where, `${name} has ${value.length} entries, not a positive multiple of ${per}`);
    }
  }

  // --- the renderer -------------------------------------------------------------------------

  function adapterDescription(adapter) {
    // GPUAdapterInfo's fields are prototype getters: JSON.stringify(adapter.info) gives {}
    const info = adapter.info || {};
    const parts = [info.vendor, info.architecture, info.description].filter((part) => part);
    return `WebGPU: ${parts.join(" ") || "unknown adapter"} (${navigator.userAgent.match(/Chrom\w+\/[\d.]+/) || "browser"})`;
  }

  async function create(canvas, layout) {
    checkLayout(layout);
    if (!globalThis.navigator || !navigator.gpu) {
      fail("create", "navigator.gpu is missing: WebGPU needs a secure context and, in Chromium on Linux, --enable-unsafe-webgpu");
    }
    const adapter = await navigator.gpu.requestAdapter();
    if (!adapter) fail("create", "navigator.gpu.requestAdapter() gave no adapter");
    const device = await adapter.requestDevice({ label: "wgpu-lighting" });
    const alignment = device.limits.minUniformBufferOffsetAlignment;
    for (const b of layout.bindings.filter((binding) => binding.dynamicOffset)) {
      if (b.stride % alignment !== 0) fail("create", `binding ${b.name}: stride ${b.stride} is not a multiple of minUniformBufferOffsetAlignment ${alignment}`);
    }
    return new Renderer(canvas || null, layout, adapter, device);
  }

  class Renderer {
    constructor(canvas, layout, adapter, device) {
      this.api = "webgpu";
      this.depthRange = "zero_to_one";
      this.description = adapterDescription(adapter);
      this.maxTextureSize = device.limits.maxTextureDimension2D;
      this.canvas = canvas;
      this.device = device;
      this.lost = null;
      device.lost.then((info) => {
        this.lost = `the WebGPU device was lost: ${info.message}`;
      });
      this.sampleCounts = [...layout.sampleCounts];
      // binding name -> its declaration, its buffer and, for one chosen by a dynamic offset,
      // the slots setUniforms gave (one an object); by binding number within each group
      this.uniforms = new Map();
      for (const spec of [...layout.bindings].sort((a, b) => a.group - b.group || a.binding - b.binding)) {
        const buffer = this.uniformBuffer(spec.struct, spec.dynamicOffset ? spec.stride : spec.size);
        this.uniforms.set(spec.name, { spec: { ...spec }, buffer, slots: 0 });
      }
      // one bind group layout a group, as the layout declares it (bindings.wgsl is generated from
      // the same table); explicit, because "auto" would drop the bindings a variant does not read
      const visibility = GPUShaderStage.VERTEX | GPUShaderStage.FRAGMENT;
      const specs = [...this.uniforms.values()].map((u) => u.spec);
      const groupCount = Math.max(...specs.map((spec) => spec.group)) + 1;
      this.groupLayouts = Array.from({ length: groupCount }, (_, group) =>
        device.createBindGroupLayout({
          label: `group ${group}`,
          entries: specs
            .filter((spec) => spec.group === group)
            .map((spec) => ({
              binding: spec.binding,
              visibility,
              buffer: { type: "uniform", hasDynamicOffset: spec.dynamicOffset, minBindingSize: spec.size },
            })),
        }),
      );
      this.pipelineLayout = device.createPipelineLayout({ label: "bindings", bindGroupLayouts: this.groupLayouts });
      this.makeGroups();
      this.shader = null;
      this.pipelines = new Map(); // "formats|cull" -> GPURenderPipeline of this.shader
      this.compiled = new Map(); // a variant's text, entries and constants -> { shader, pipelines }
      this.meshes = new Map();
      this.targets = null; // the offscreen textures of the last size and target
      this.readback = null; // what the last offscreen draw copied out
      this.context = null;
    }

    uniformBuffer(label, size) {
      return this.device.createBuffer({ label, size, usage: GPUBufferUsage.UNIFORM | GPUBufferUsage.COPY_DST });
    }

    // Every bind group over today's buffers (made again when setUniforms grows one), each with
    // the bindings its dynamic offsets are for, in binding order (setBindGroup's order)
    makeGroups() {
      const uniforms = [...this.uniforms.values()];
      this.groups = this.groupLayouts.map((layout, group) => {
        const members = uniforms.filter((u) => u.spec.group === group);
        return {
          bindGroup: this.device.createBindGroup({
            label: `group ${group}`,
            layout,
            entries: members.map((u) => ({ binding: u.spec.binding, resource: { buffer: u.buffer, size: u.spec.size } })),
          }),
          dynamic: members.map((u) => u.spec).filter((spec) => spec.dynamicOffset),
        };
      });
    }

    // Objects a draw may hold: one slot of every dynamic-offset binding each.
    slotCount() {
      const dynamic = [...this.uniforms.values()].filter((u) => u.spec.dynamicOffset);
      return dynamic.length ? Math.min(...dynamic.map((u) => u.slots)) : Infinity;
    }

    live(where) {
      if (this.device === null) fail(where, "this renderer is destroyed");
      if (this.lost) fail(where, this.lost);
    }

    // --- input ------------------------------------------------------------------------------

    async setShader(shader) {
      this.live("setShader");
      if (!shader || typeof shader.wgsl !== "string") fail("setShader", "shader.wgsl must be the WGSL text");
      for (const name of ["vertexEntry", "fragmentEntry"]) {
        if (typeof shader[name] !== "string" || !shader.wgsl.includes(`fn ${shader[name]}(`)) {
          fail("setShader", `shader.${name} ${JSON.stringify(shader[name])} is not a function of the WGSL`);
        }
      }
      const constants = shader.constants || {};
      for (const [name, value] of Object.entries(constants)) {
        if (!Number.isFinite(value)) fail("setShader", `constant ${name} is ${value}, not a number`);
      }
      // colours: the variant reads the colour array of a colour material (vertex buffer 2)
      const colours = shader.colours === true;
      const key = JSON.stringify([shader.wgsl, shader.vertexEntry, shader.fragmentEntry, constants, colours]);
      let compiled = this.compiled.get(key);
      if (compiled) {
        this.compiled.delete(key); // set again: the most recent now
      } else {
        const module = this.device.createShaderModule({ label: shader.label || "variant", code: shader.wgsl });
        const info = await module.getCompilationInfo();
        const errors = info.messages.filter((m) => m.type === "error");
        if (errors.length) {
          const lines = errors.map((m) => `line ${m.lineNum}:${m.linePos}: ${m.message}`);
          fail("setShader", `Tint rejects the WGSL:\n${lines.join("\n")}`);
        }
        const variant = { module, vertexEntry: shader.vertexEntry, fragmentEntry: shader.fragmentEntry, constants, colours };
        compiled = { shader: variant, pipelines: new Map() };
        if (this.compiled.size >= COMPILED_VARIANTS) this.compiled.delete(this.compiled.keys().next().value);
      }
      this.compiled.set(key, compiled);
      this.shader = compiled.shader;
      this.pipelines = compiled.pipelines;
    }

    setMesh(name, mesh) {
      this.live("setMesh");
      const where = `setMesh(${JSON.stringify(name)})`;
      if (typeof name !== "string" || !name) fail("setMesh", "a mesh needs a non-empty string name");
      checkTypedArray(where, "positions", mesh && mesh.positions, Float32Array, 3);
      checkTypedArray(where, "normals", mesh.normals, Float32Array, 3);
      checkTypedArray(where, "indices", mesh.indices, Uint32Array, 3);
      if (mesh.normals.length !== mesh.positions.length) {
        fail(where, `normals has ${mesh.normals.length} entries, positions ${mesh.positions.length}`);
      }
      if (mesh.colours !== undefined) {
        checkTypedArray(where, "colours", mesh.colours, Float32Array, 3);
        if (mesh.colours.length !== mesh.positions.length) {
          fail(where, `colours has ${mesh.colours.length} entries, positions ${mesh.positions.length}`);
        }
      }
      const vertexCount = mesh.positions.length / 3;
      const largest = mesh.indices.reduce((a, b) => (a > b ? a : b), 0);
      if (largest >= vertexCount) fail(where, `index ${largest} is out of range for ${vertexCount} vertices`);
      const upload = (label, array, usage) => {
        const buffer = this.device.createBuffer({ label: `${name}: ${label}`, size: array.byteLength, usage: usage | GPUBufferUsage.COPY_DST });
        this.device.queue.writeBuffer(buffer, 0, array);
        return buffer;
      };
      this.deleteMesh(name);
      this.meshes.set(name, {
        positions: upload("positions", mesh.positions, GPUBufferUsage.VERTEX),
        normals: upload("normals", mesh.normals, GPUBufferUsage.VERTEX),
        indices: upload("indices", mesh.indices, GPUBufferUsage.INDEX),
        colours: mesh.colours === undefined ? null : upload("colours", mesh.colours, GPUBufferUsage.VERTEX),
        indexCount: mesh.indices.length,
        source: mesh, // for the unindexed copy the triangles target draws, made when first needed
        unindexed: null,
      });
    }

    // Three vertices a triangle, in index-buffer order: the vertex index names the triangle
    // (triangle_index.wgsl), and the positions are the indexed draw's, so are its pixels.
    unindexedBuffers(mesh) {
      if (!mesh.unindexed) {
        const { positions, normals, indices } = mesh.source;
        const expand = (values) => {
          const out = new Float32Array(indices.length * 3);
          indices.forEach((vertex, i) => out.set(values.subarray(vertex * 3, vertex * 3 + 3), i * 3));
          return out;
        };
        const upload = (label, array) => {
          const buffer = this.device.createBuffer({ label, size: array.byteLength, usage: GPUBufferUsage.VERTEX | GPUBufferUsage.COPY_DST });
          this.device.queue.writeBuffer(buffer, 0, array);
          return buffer;
        };
        mesh.unindexed = { positions: upload("unindexed positions", expand(positions)), normals: upload("unindexed normals", expand(normals)) };
      }
      return mesh.unindexed;
    }

    // The colour array a colour material's variant reads; a mesh without one is white (GL's
    // current colour where no colour array is enabled), made when first drawn so.
    coloursOf(mesh) {
      if (!mesh.colours) {
        const white = new Float32Array(mesh.source.positions.length).fill(1.0);
        mesh.colours = this.device.createBuffer({ label: "white colours", size: white.byteLength, usage: GPUBufferUsage.VERTEX | GPUBufferUsage.COPY_DST });
        this.device.queue.writeBuffer(mesh.colours, 0, white);
      }
      return mesh.colours;
    }

    hasMesh(name) {
      return this.meshes.has(name);
    }

    deleteMesh(name) {
      const old = this.meshes.get(name);
      if (old) {
        const unindexed = old.unindexed ? [old.unindexed.positions, old.unindexed.normals] : [];
        const colours = old.colours ? [old.colours] : [];
        for (const buffer of [old.positions, old.normals, old.indices, ...colours, ...unindexed]) buffer.destroy();
        this.meshes.delete(name);
      }
    }

    setUniforms(bytes) {
      this.live("setUniforms");
      if (!bytes || typeof bytes !== "object") fail("setUniforms", "give an object of ArrayBuffers");
      const unknown = Object.keys(bytes).filter((name) => !this.uniforms.has(name));
      if (unknown.length) fail("setUniforms", `unknown bindings ${unknown.join(", ")} (the layout's: ${[...this.uniforms.keys()].join(", ")})`);
      /** @type {[string, Uint8Array][]} */
      const checked = [];
      for (const [name, value] of Object.entries(bytes)) {
        if (value === undefined) continue;
        const { spec } = this.uniforms.get(name);
        const data = bytesOf("setUniforms", name, value);
        if (spec.dynamicOffset && (data.byteLength === 0 || data.byteLength % spec.stride !== 0)) {
          fail("setUniforms", `${name} is ${data.byteLength} bytes, not a positive multiple of ${spec.stride} (a slot an object)`);
        }
        if (!spec.dynamicOffset && data.byteLength !== spec.size) fail("setUniforms", `${name} is ${data.byteLength} bytes, not ${spec.size}`);
        checked.push([name, data]);
      }
      // checked first, written after: a bad argument leaves every buffer as it was
      let grown = false;
      for (const [name, data] of checked) {
        const uniform = this.uniforms.get(name);
        if (data.byteLength > uniform.buffer.size) {
          uniform.buffer.destroy();
          uniform.buffer = this.uniformBuffer(uniform.spec.struct, data.byteLength);
          grown = true;
        }
        this.device.queue.writeBuffer(uniform.buffer, 0, data);
        if (uniform.spec.dynamicOffset) uniform.slots = data.byteLength / uniform.spec.stride;
      }
      if (grown) this.makeGroups();
    }

    // --- drawing ----------------------------------------------------------------------------

    pipeline(formats, cull, samples) {
      const key = `${formats.join(",")}|${cull}|${samples}`;
      let pipeline = this.pipelines.get(key);
      if (!pipeline) {
        const { module, vertexEntry, fragmentEntry, constants } = this.shader;
        const attribute = (shaderLocation) => ({
          arrayStride: 12,
          attributes: [{ shaderLocation, offset: 0, format: "float32x3" }],
        });
        pipeline = this.device.createRenderPipeline({
          label: `${vertexEntry}/${fragmentEntry} ${key}`,
          layout: this.pipelineLayout,
          vertex: { module, entryPoint: vertexEntry, constants, buffers: [attribute(0), attribute(1), ...(this.shader.colours ? [attribute(2)] : [])] },
          fragment: { module, entryPoint: fragmentEntry, constants, targets: formats.map((format) => ({ format })) },
          primitive: { topology: "triangle-list", frontFace: "ccw", cullMode: cull },
          depthStencil: { format: DEPTH_FORMAT, depthWriteEnabled: true, depthCompare: "less" },
          multisample: { count: samples },
        });
        this.pipelines.set(key, pipeline);
      }
      return pipeline;
    }

    // colours: what is read back (single-sampled); at 4 samples the pass draws into
    // multisampled textures and resolves into them
    offscreenTargets(width, height, target, samples) {
      const t = this.targets;
      if (t && t.width === width && t.height === height && t.target === target && t.samples === samples) return t;
      if (t) for (const texture of [...t.colours, ...t.multisampled, t.depth]) texture.destroy();
      const usage = GPUTextureUsage.RENDER_ATTACHMENT | GPUTextureUsage.COPY_SRC;
      const size = [width, height];
      const formats = TARGET_FORMATS[target];
      this.targets = {
        width,
        height,
        target,
        samples,
        colours: formats.map((format, i) => this.device.createTexture({ label: `${target} ${i}`, size, format, usage })),
        multisampled:
          samples === 1
            ? []
            : formats.map((format, i) =>
                this.device.createTexture({ label: `${target} ${i} x${samples}`, size, format, sampleCount: samples, usage: GPUTextureUsage.RENDER_ATTACHMENT }),
              ),
        depth: this.device.createTexture({ label: "depth", size, format: DEPTH_FORMAT, sampleCount: samples, usage: GPUTextureUsage.RENDER_ATTACHMENT }),
      };
      return this.targets;
    }

    checkDraw(options) {
      if (!options || typeof options !== "object") fail("draw", "give an options object");
      const { width, height, target = "rgba8unorm", clear = [0, 0, 0, 0], objects, toCanvas = false, samples = 1 } = options;
      for (const [name, value] of [["width", width], ["height", height]]) {
        if (!Number.isInteger(value) || value < 1 || value > this.maxTextureSize) {
          fail("draw", `${name} ${value} is not an integer in [1, ${this.maxTextureSize}]`);
        }
      }
      if (!(target in TARGET_FORMATS)) fail("draw", `target ${JSON.stringify(target)} is not one of ${Object.keys(TARGET_FORMATS).join(", ")}`);
      if (!Array.isArray(clear) || clear.length !== 4 || !clear.every(Number.isFinite)) fail("draw", "clear must be 4 finite numbers");
      if (!Array.isArray(objects) || objects.length === 0) fail("draw", "objects must be a non-empty array");
      const slots = this.slotCount();
      const drawn = objects.map((object, i) => {
        if (!object || !this.meshes.has(object.mesh)) fail("draw", `objects[${i}].mesh ${JSON.stringify(object && object.mesh)} was never set`);
        if (!CULL_MODES.includes(object.cull)) fail("draw", `objects[${i}].cull ${JSON.stringify(object.cull)} is not one of ${CULL_MODES.join(", ")}`);
        const slot = object.slot === undefined ? i : object.slot;
        if (!Number.isInteger(slot) || slot < 0 || slot >= slots) fail("draw", `objects[${i}].slot ${slot}: setUniforms gave ${slots} object slots`);
        return { mesh: object.mesh, cull: object.cull, slot };
      });
      if (toCanvas && (target !== "rgba8unorm" || !this.canvas)) fail("draw", "toCanvas draws rgba8unorm into the canvas given to create");
      if (!this.sampleCounts.includes(samples)) fail("draw", `samples ${samples} is not one of ${this.sampleCounts.join(", ")}`);
      if (samples !== 1 && (target !== MULTISAMPLED_TARGET || toCanvas)) {
        fail("draw", `samples ${samples} is for offscreen ${MULTISAMPLED_TARGET} draws (rgba32float cannot be multisampled in WebGPU)`);
      }
      if (!this.shader) fail("draw", "setShader first");
      return { width, height, target, clear, objects: drawn, toCanvas, samples };
    }

    async draw(options) {
      this.live("draw");
      const { width, height, target, clear, objects, toCanvas, samples } = this.checkDraw(options);
      const device = this.device;
      device.pushErrorScope("validation");
      let views;
      let resolveViews = [];
      let formats;
      let depth;
      if (toCanvas) {
        if (!this.context) {
          this.context = this.canvas.getContext("webgpu");
          this.canvasFormat = navigator.gpu.getPreferredCanvasFormat();
          this.context.configure({ device, format: this.canvasFormat, alphaMode: "opaque" });
        }
        this.canvas.width = width;
        this.canvas.height = height;
        formats = [this.canvasFormat];
        views = [this.context.getCurrentTexture().createView()];
        depth = device.createTexture({ size: [width, height], format: DEPTH_FORMAT, usage: GPUTextureUsage.RENDER_ATTACHMENT });
      } else {
        const targets = this.offscreenTargets(width, height, target, samples);
        formats = TARGET_FORMATS[target];
        views = targets.colours.map((texture) => texture.createView());
        if (samples !== 1) {
          resolveViews = views;
          views = targets.multisampled.map((texture) => texture.createView());
        }
        depth = targets.depth;
      }
      const clearValue = RECORD_TARGETS.includes(target) ? [0, 0, 0, 0] : clear;
      const encoder = device.createCommandEncoder({ label: "draw" });
      const pass = encoder.beginRenderPass({
        colorAttachments: views.map((view, i) =>
          samples === 1
            ? { view, clearValue, loadOp: "clear", storeOp: "store" }
            : { view, resolveTarget: resolveViews[i], clearValue, loadOp: "clear", storeOp: "discard" },
        ),
        depthStencilAttachment: { view: depth.createView(), depthClearValue: 1.0, depthLoadOp: "clear", depthStoreOp: "store" },
      });
      this.groups.forEach(({ bindGroup, dynamic }, group) => {
        if (dynamic.length === 0) pass.setBindGroup(group, bindGroup);
      });
      for (const object of objects) {
        const mesh = this.meshes.get(object.mesh);
        pass.setPipeline(this.pipeline(formats, object.cull, samples));
        this.groups.forEach(({ bindGroup, dynamic }, group) => {
          if (dynamic.length) pass.setBindGroup(group, bindGroup, dynamic.map((spec) => object.slot * spec.stride));
        });
        if (target === "triangles") {
          const unindexed = this.unindexedBuffers(mesh);
          pass.setVertexBuffer(0, unindexed.positions);
          pass.setVertexBuffer(1, unindexed.normals);
          pass.draw(mesh.indexCount);
        } else {
          pass.setVertexBuffer(0, mesh.positions);
          pass.setVertexBuffer(1, mesh.normals);
          if (this.shader.colours) pass.setVertexBuffer(2, this.coloursOf(mesh));
          pass.setIndexBuffer(mesh.indices, "uint32");
          pass.drawIndexed(mesh.indexCount);
        }
      }
      pass.end();
      if (this.readback) for (const buffer of this.readback.buffers) buffer.destroy();
      this.readback = toCanvas ? null : this.copyOut(encoder, width, height, target);
      device.queue.submit([encoder.finish()]);
      const error = await device.popErrorScope();
      if (toCanvas) depth.destroy();
      if (error) {
        this.readback = null;
        fail("draw", `WebGPU validation error: ${error.message}`);
      }
    }

    copyOut(encoder, width, height, target) {
      const bytesPerPixel = target === "rgba8unorm" ? 4 : 16;
      const bytesPerRow = Math.ceil((width * bytesPerPixel) / BYTES_PER_ROW_ALIGNMENT) * BYTES_PER_ROW_ALIGNMENT;
      const buffers = this.targets.colours.map((texture, i) => {
        const buffer = this.device.createBuffer({
          label: `readback ${i}`,
          size: bytesPerRow * height,
          usage: GPUBufferUsage.COPY_DST | GPUBufferUsage.MAP_READ,
        });
        encoder.copyTextureToBuffer({ texture }, { buffer, bytesPerRow, rowsPerImage: height }, [width, height]);
        return buffer;
      });
      return { width, height, target, bytesPerPixel, bytesPerRow, buffers };
    }

    // --- reading back: rows come top row first, as WebGPU's texture copies give them --------

    async read(where, target) {
      this.live(where);
      const readback = this.readback;
      if (!readback || readback.target !== target) {
        fail(where, `the last draw was not an offscreen draw into ${target}`);
      }
      const { width, height, bytesPerPixel, bytesPerRow, buffers } = readback;
      const tightRow = width * bytesPerPixel;
      const out = [];
      for (const buffer of buffers) {
        await buffer.mapAsync(GPUMapMode.READ);
        const padded = new Uint8Array(buffer.getMappedRange());
        const tight = new Uint8Array(tightRow * height);
        for (let row = 0; row < height; row += 1) {
          tight.set(padded.subarray(row * bytesPerRow, row * bytesPerRow + tightRow), row * tightRow);
        }
        buffer.unmap();
        out.push(tight);
      }
      return out;
    }

    async readPixels() {
      const [rgba] = await this.read("readPixels", "rgba8unorm");
      return rgba;
    }

    async readFloat() {
      const [rgba] = await this.read("readFloat", "rgba32float");
      return new Float32Array(rgba.buffer);
    }

    async readGBuffer() {
      const [positionObject, normalFacing] = await this.read("readGBuffer", "gbuffer");
      return { positionObject: new Float32Array(positionObject.buffer), normalFacing: new Float32Array(normalFacing.buffer) };
    }

    async readTriangles() {
      const [triangleObject] = await this.read("readTriangles", "triangles");
      return new Float32Array(triangleObject.buffer);
    }

    destroy() {
      if (this.device) {
        this.device.destroy();
        this.device = null;
      }
    }
  }

  globalThis.WgpuLightingWebGPU = { create };
})();
