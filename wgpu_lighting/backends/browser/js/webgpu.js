// webgpu.js: our WGSL through the browser's WebGPU (in Chromium: Dawn, with Tint compiling the
// WGSL), the twin of backends/wgpu/renderer.py. A classic script defining one global,
// WgpuLightingWebGPU (README.md beside this file is the API). It runs the WGSL text Python
// joins (ShaderKey.source) with the override constants the wgpu renderer sets, and the uniform
// bytes shading/layout.py packs: this file copies bytes, draws and reads back; it never lights.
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
  const SAMPLE_COUNTS = [1, 4]; // WebGPU guarantees 4; 4x is rgba8unorm only (rgba32float cannot be multisampled)
  const DEPTH_FORMAT = "depth32float";
  const BYTES_PER_ROW_ALIGNMENT = 256; // copyTextureToBuffer's rule
  const SIZE_NAMES = ["frame", "lights", "toon", "object", "objectStride"];

  // --- checking input: every bad argument gets an Error naming it -----------------------------

  function fail(where, message) {
    throw new Error(`WgpuLightingWebGPU.${where}: ${message}`);
  }

  function bytesOf(where, name, value) {
    if (value instanceof ArrayBuffer) return new Uint8Array(value);
    if (ArrayBuffer.isView(value)) return new Uint8Array(value.buffer, value.byteOffset, value.byteLength);
    fail(where, `${name} is ${typeof value}, not an ArrayBuffer or typed array`);
  }

  function checkSizes(sizes) {
    if (sizes === null || typeof sizes !== "object") fail("create", "sizes must be an object of struct byte sizes");
    for (const name of SIZE_NAMES) {
      const value = sizes[name];
      if (!Number.isInteger(value) || value <= 0 || value % 16 !== 0) {
        fail("create", `sizes.${name} is ${value}, not a positive multiple of 16 bytes`);
      }
    }
    if (sizes.objectStride < sizes.object || sizes.objectStride % 256 !== 0) {
      fail("create", `sizes.objectStride ${sizes.objectStride} must be a multiple of 256 holding an object`);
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

  async function create(canvas, sizes) {
    checkSizes(sizes);
    if (!globalThis.navigator || !navigator.gpu) {
      fail("create", "navigator.gpu is missing: WebGPU needs a secure context and, in Chromium on Linux, --enable-unsafe-webgpu");
    }
    const adapter = await navigator.gpu.requestAdapter();
    if (!adapter) fail("create", "navigator.gpu.requestAdapter() gave no adapter");
    const device = await adapter.requestDevice({ label: "wgpu-lighting" });
    return new Renderer(canvas || null, sizes, adapter, device);
  }

  class Renderer {
    constructor(canvas, sizes, adapter, device) {
      this.api = "webgpu";
      this.depthRange = "zero_to_one";
      this.description = adapterDescription(adapter);
      this.maxTextureSize = device.limits.maxTextureDimension2D;
      this.canvas = canvas;
      this.sizes = { ...sizes };
      this.device = device;
      this.lost = null;
      device.lost.then((info) => {
        this.lost = `the WebGPU device was lost: ${info.message}`;
      });
      const uniform = (label, size) =>
        device.createBuffer({ label, size, usage: GPUBufferUsage.UNIFORM | GPUBufferUsage.COPY_DST });
      this.frameBuffer = uniform("Frame", sizes.frame);
      this.lightsBuffer = uniform("Lights", sizes.lights);
      this.toonBuffer = uniform("Toon", sizes.toon);
      this.objectsBuffer = uniform("Objects", sizes.objectStride);
      this.objectCount = 0;
      // group 0 per frame, group 1 per object with a dynamic offset (bindings.wgsl); explicit,
      // because "auto" would drop the bindings a variant does not read
      const visibility = GPUShaderStage.VERTEX | GPUShaderStage.FRAGMENT;
      this.frameLayout = device.createBindGroupLayout({
        label: "group 0: frame",
        entries: [0, 1, 2].map((binding) => ({ binding, visibility, buffer: { type: "uniform" } })),
      });
      this.objectLayout = device.createBindGroupLayout({
        label: "group 1: object",
        entries: [{ binding: 0, visibility, buffer: { type: "uniform", hasDynamicOffset: true } }],
      });
      this.pipelineLayout = device.createPipelineLayout({
        label: "frame + object",
        bindGroupLayouts: [this.frameLayout, this.objectLayout],
      });
      this.frameGroup = device.createBindGroup({
        label: "group 0: frame",
        layout: this.frameLayout,
        entries: [this.frameBuffer, this.lightsBuffer, this.toonBuffer].map((buffer, binding) => ({
          binding,
          resource: { buffer },
        })),
      });
      this.objectGroup = this.makeObjectGroup();
      this.shader = null;
      this.pipelines = new Map(); // "formats|cull" -> GPURenderPipeline of this.shader
      this.meshes = new Map();
      this.targets = null; // the offscreen textures of the last size and target
      this.readback = null; // what the last offscreen draw copied out
      this.context = null;
    }

    makeObjectGroup() {
      return this.device.createBindGroup({
        label: "group 1: object",
        layout: this.objectLayout,
        entries: [{ binding: 0, resource: { buffer: this.objectsBuffer, size: this.sizes.object } }],
      });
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
      const module = this.device.createShaderModule({ label: shader.label || "variant", code: shader.wgsl });
      const info = await module.getCompilationInfo();
      const errors = info.messages.filter((m) => m.type === "error");
      if (errors.length) {
        const lines = errors.map((m) => `line ${m.lineNum}:${m.linePos}: ${m.message}`);
        fail("setShader", `Tint rejects the WGSL:\n${lines.join("\n")}`);
      }
      this.shader = { module, vertexEntry: shader.vertexEntry, fragmentEntry: shader.fragmentEntry, constants };
      this.pipelines = new Map();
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

    hasMesh(name) {
      return this.meshes.has(name);
    }

    deleteMesh(name) {
      const old = this.meshes.get(name);
      if (old) {
        const unindexed = old.unindexed ? [old.unindexed.positions, old.unindexed.normals] : [];
        for (const buffer of [old.positions, old.normals, old.indices, ...unindexed]) buffer.destroy();
        this.meshes.delete(name);
      }
    }

    setUniforms(bytes) {
      this.live("setUniforms");
      if (!bytes || typeof bytes !== "object") fail("setUniforms", "give an object of ArrayBuffers");
      const fixed = { frame: this.frameBuffer, lights: this.lightsBuffer, toon: this.toonBuffer };
      const unknown = Object.keys(bytes).filter((name) => !(name in fixed) && name !== "objects");
      if (unknown.length) fail("setUniforms", `unknown bindings ${unknown.join(", ")}`);
      const checked = {};
      for (const name of Object.keys(fixed)) {
        if (bytes[name] === undefined) continue;
        checked[name] = bytesOf("setUniforms", name, bytes[name]);
        if (checked[name].byteLength !== this.sizes[name]) {
          fail("setUniforms", `${name} is ${checked[name].byteLength} bytes, not ${this.sizes[name]}`);
        }
      }
      let objects = null;
      if (bytes.objects !== undefined) {
        objects = bytesOf("setUniforms", "objects", bytes.objects);
        if (objects.byteLength === 0 || objects.byteLength % this.sizes.objectStride !== 0) {
          fail("setUniforms", `objects is ${objects.byteLength} bytes, not a positive multiple of ${this.sizes.objectStride}`);
        }
      }
      // checked first, written after: a bad argument leaves every buffer as it was
      for (const [name, data] of Object.entries(checked)) this.device.queue.writeBuffer(fixed[name], 0, data);
      if (objects) {
        if (objects.byteLength > this.objectsBuffer.size) {
          this.objectsBuffer.destroy();
          this.objectsBuffer = this.device.createBuffer({
            label: "Objects",
            size: objects.byteLength,
            usage: GPUBufferUsage.UNIFORM | GPUBufferUsage.COPY_DST,
          });
          this.objectGroup = this.makeObjectGroup();
        }
        this.device.queue.writeBuffer(this.objectsBuffer, 0, objects);
        this.objectCount = objects.byteLength / this.sizes.objectStride;
      }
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
          vertex: { module, entryPoint: vertexEntry, constants, buffers: [attribute(0), attribute(1)] },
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
      if (objects.length > this.objectCount) {
        fail("draw", `${objects.length} objects but setUniforms gave ${this.objectCount} object slots`);
      }
      objects.forEach((object, i) => {
        if (!this.meshes.has(object.mesh)) fail("draw", `objects[${i}].mesh ${JSON.stringify(object.mesh)} was never set`);
        if (!CULL_MODES.includes(object.cull)) fail("draw", `objects[${i}].cull ${JSON.stringify(object.cull)} is not one of ${CULL_MODES.join(", ")}`);
      });
      if (toCanvas && (target !== "rgba8unorm" || !this.canvas)) fail("draw", "toCanvas draws rgba8unorm into the canvas given to create");
      if (!SAMPLE_COUNTS.includes(samples)) fail("draw", `samples ${samples} is not one of ${SAMPLE_COUNTS.join(", ")}`);
      if (samples !== 1 && (target !== "rgba8unorm" || toCanvas)) {
        fail("draw", `samples ${samples} is for offscreen rgba8unorm draws (rgba32float cannot be multisampled in WebGPU)`);
      }
      if (!this.shader) fail("draw", "setShader first");
      return { width, height, target, clear, objects, toCanvas, samples };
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
      pass.setBindGroup(0, this.frameGroup);
      objects.forEach((object, i) => {
        const mesh = this.meshes.get(object.mesh);
        pass.setPipeline(this.pipeline(formats, object.cull, samples));
        pass.setBindGroup(1, this.objectGroup, [i * this.sizes.objectStride]);
        if (target === "triangles") {
          const unindexed = this.unindexedBuffers(mesh);
          pass.setVertexBuffer(0, unindexed.positions);
          pass.setVertexBuffer(1, unindexed.normals);
          pass.draw(mesh.indexCount);
        } else {
          pass.setVertexBuffer(0, mesh.positions);
          pass.setVertexBuffer(1, mesh.normals);
          pass.setIndexBuffer(mesh.indices, "uint32");
          pass.drawIndexed(mesh.indexCount);
        }
      });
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
