// @ts-check
// webgl2.js: the GLSL twin through the browser's WebGL2 (in Chromium: ANGLE, GLSL ES 3.00), the
// twin of backends/gl.py. A classic script defining one global, WgpuLightingWebGL2 (README.md
// beside this file is the API). It runs the GLSL ES that shaders/glsl_es.py generates from the
// GLSL 330 files and the uniform bytes shading/layout.py packs, bound as the layout given to create
// says (layout.BINDINGS): this file copies bytes, draws and reads back; it never lights, and
// restates no layout.
"use strict";

(function () {
  // gbuffer: position_object, normal_facing; triangles: triangle_index.glsl's triangle and
  // object, drawn unindexed (ES 3.00 has no gl_PrimitiveID)
  const TARGETS = ["rgba8unorm", "rgba32float", "gbuffer", "triangles"];
  const RECORD_TARGETS = ["gbuffer", "triangles"]; // cleared to zero: w = 0 means nothing drawn
  const MULTISAMPLED_TARGET = "rgba8unorm"; // as in WebGPU, where rgba32float cannot be multisampled
  const CULL_MODES = ["none", "front", "back"];
  // programs a renderer keeps linked (the least recently set deleted first): a variant set again
  // (the same scene at another size, a page redrawn) is not compiled and linked again by ANGLE
  const COMPILED_VARIANTS = 16;

  /**
   * @param {string} where the API function that was called
   * @param {string} message what was wrong with its arguments
   * @returns {never}
   */
  function fail(where, message) {
    throw new Error(`WgpuLightingWebGL2.${where}: ${message}`);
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

  // The layout (Python: wgpu_lighting.backends.browser.page_layout()): the uniform bindings, each
  // a std140 block whose binding point is its place in the list (ES 3.00 has no
  // layout(binding=)), and the sample counts a draw may ask for.
  function checkLayout(layout) {
    if (layout === null || typeof layout !== "object" || !Array.isArray(layout.bindings) || layout.bindings.length === 0) {
      fail("create", "layout.bindings must be a non-empty array of bindings");
    }
    const seen = new Set();
    layout.bindings.forEach((b, i) => {
      const where = `layout.bindings[${i}]`;
      if (!b || typeof b.name !== "string" || !b.name || seen.has(b.name)) fail("create", `${where}.name must be a new non-empty string`);
      seen.add(b.name);
      if (typeof b.block !== "string" || !b.block) fail("create", `${where}.block must be the GLSL uniform block's name`);
      if (!Number.isInteger(b.size) || b.size <= 0 || b.size % 16 !== 0) fail("create", `${where}.size ${b.size} is not a positive multiple of 16 bytes`);
      if (b.dynamicOffset && (!Number.isInteger(b.stride) || b.stride < b.size)) fail("create", `${where}.stride ${b.stride} does not hold its ${b.size} bytes`);
    });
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

  // Rows: WebGL's readPixels gives the bottom row first; every read here returns top row first.
  function topRowFirst(array, width, height) {
    const row = width * 4;
    const out = new array.constructor(array.length);
    for (let y = 0; y < height; y += 1) out.set(array.subarray(y * row, (y + 1) * row), (height - 1 - y) * row);
    return out;
  }

  async function create(canvas, layout) {
    checkLayout(layout);
    if (!canvas || typeof canvas.getContext !== "function") fail("create", "give a canvas (HTMLCanvasElement or OffscreenCanvas)");
    const gl = canvas.getContext("webgl2", { antialias: false, depth: true, alpha: true, premultipliedAlpha: false, preserveDrawingBuffer: true });
    if (!gl) fail("create", "canvas.getContext('webgl2') gave no context");
    if (!gl.getExtension("EXT_color_buffer_float")) fail("create", "EXT_color_buffer_float is missing: no float targets");
    const alignment = gl.getParameter(gl.UNIFORM_BUFFER_OFFSET_ALIGNMENT);
    for (const b of layout.bindings.filter((binding) => binding.dynamicOffset)) {
      if (b.stride % alignment !== 0) fail("create", `binding ${b.name}: stride ${b.stride} is not a multiple of UNIFORM_BUFFER_OFFSET_ALIGNMENT ${alignment}`);
    }
    return new Renderer(canvas, layout, gl);
  }

  class Renderer {
    constructor(canvas, layout, gl) {
      this.api = "webgl2";
      this.depthRange = "negative_one_to_one"; // OpenGL's clip depth, as backends/gl.py
      const debug = gl.getExtension("WEBGL_debug_renderer_info");
      const renderer = debug ? gl.getParameter(debug.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
      this.description = `WebGL2: ${renderer} (${gl.getParameter(gl.VERSION)})`;
      this.maxTextureSize = Math.min(gl.getParameter(gl.MAX_TEXTURE_SIZE), gl.getParameter(gl.MAX_RENDERBUFFER_SIZE));
      this.canvas = canvas;
      this.gl = gl;
      this.sampleCounts = [...layout.sampleCounts];
      // binding name -> its declaration, binding point, buffer and, for one chosen by a dynamic
      // offset (WebGL2: a bindBufferRange an object), the slots setUniforms gave
      this.uniforms = new Map();
      layout.bindings.forEach((spec, point) => {
        const buffer = gl.createBuffer();
        gl.bindBuffer(gl.UNIFORM_BUFFER, buffer);
        gl.bufferData(gl.UNIFORM_BUFFER, spec.dynamicOffset ? spec.stride : spec.size, gl.DYNAMIC_DRAW);
        this.uniforms.set(spec.name, { spec: { ...spec }, point, buffer, slots: 0 });
      });
      this.program = null;
      this.programs = new Map(); // the two stages' text -> their linked program
      this.meshes = new Map();
      this.targets = null;
      this.drawn = null; // the target of the last offscreen draw, for read*
      // a colour material's colour (location 2) where a mesh has no colour array: white, GL's
      // current colour (the generic attribute is context state, not a vertex array's)
      gl.vertexAttrib3f(2, 1.0, 1.0, 1.0);
    }

    // Objects a draw may hold: one slot of every dynamic-offset binding each.
    slotCount() {
      const dynamic = [...this.uniforms.values()].filter((u) => u.spec.dynamicOffset);
      return dynamic.length ? Math.min(...dynamic.map((u) => u.slots)) : Infinity;
    }

    live(where) {
      if (this.gl === null) fail(where, "this renderer is destroyed");
      if (this.gl.isContextLost()) fail(where, "the WebGL2 context was lost");
    }

    // --- input ------------------------------------------------------------------------------

    compile(type, text, stage) {
      const gl = this.gl;
      const shader = gl.createShader(type);
      gl.shaderSource(shader, text);
      gl.compileShader(shader);
      if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) {
        const log = gl.getShaderInfoLog(shader);
        gl.deleteShader(shader);
        fail("setShader", `ANGLE rejects the ${stage} stage:\n${log}`);
      }
      return shader;
    }

    async setShader(shader) {
      this.live("setShader");
      if (!shader || typeof shader.vertex !== "string" || typeof shader.fragment !== "string") {
        fail("setShader", "shader must be { vertex, fragment }: the GLSL ES 3.00 text of both stages");
      }
      const key = JSON.stringify([shader.vertex, shader.fragment]);
      const linked = this.programs.get(key);
      if (linked) {
        this.programs.delete(key); // set again: the most recent now
        this.programs.set(key, linked);
        this.program = linked;
        return;
      }
      const program = this.link(shader);
      if (this.programs.size >= COMPILED_VARIANTS) {
        const [oldest, forgotten] = this.programs.entries().next().value;
        this.gl.deleteProgram(forgotten);
        this.programs.delete(oldest);
      }
      this.programs.set(key, program);
      this.program = program;
    }

    // The program of both stages, its uniform blocks bound to the layout's points
    link(shader) {
      const gl = this.gl;
      const vertex = this.compile(gl.VERTEX_SHADER, shader.vertex, "vertex");
      const fragment = this.compile(gl.FRAGMENT_SHADER, shader.fragment, "fragment");
      const program = gl.createProgram();
      gl.attachShader(program, vertex);
      gl.attachShader(program, fragment);
      gl.linkProgram(program);
      gl.deleteShader(vertex);
      gl.deleteShader(fragment);
      if (!gl.getProgramParameter(program, gl.LINK_STATUS)) {
        const log = gl.getProgramInfoLog(program);
        gl.deleteProgram(program);
        fail("setShader", `the stages do not link:\n${log}`);
      }
      for (const { spec, point } of this.uniforms.values()) {
        const index = gl.getUniformBlockIndex(program, spec.block);
        if (index !== gl.INVALID_INDEX) gl.uniformBlockBinding(program, index, point);
      }
      return program;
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
      if (mesh.colours !== undefined) {
        checkTypedArray(where, "colours", mesh.colours, Float32Array, 3);
        if (mesh.colours.length !== mesh.positions.length) {
          fail(where, `colours has ${mesh.colours.length} entries, positions ${mesh.positions.length}`);
        }
      }
      const gl = this.gl;
      this.deleteMesh(name);
      // one vertex array per mesh: p_local at location 0, n_local at 1 (bindings.glsl), and the
      // colour array of a colour material at 2 (color_material.glsl) when the mesh has colours;
      // without one, location 2 reads the generic attribute, white (set in the constructor)
      const arrays = mesh.colours === undefined ? [mesh.positions, mesh.normals] : [mesh.positions, mesh.normals, mesh.colours];
      const { vao, buffers } = this.vertexArray(arrays);
      const indices = gl.createBuffer();
      gl.bindVertexArray(vao);
      gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, indices);
      gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, mesh.indices, gl.STATIC_DRAW);
      gl.bindVertexArray(null);
      // source: for the unindexed copy the triangles target draws, made when first needed
      this.meshes.set(name, { vao, buffers: [...buffers, indices], indexCount: mesh.indices.length, source: mesh, unindexed: null });
    }

    vertexArray(arrays) {
      const gl = this.gl;
      const vao = gl.createVertexArray();
      gl.bindVertexArray(vao);
      const buffers = arrays.map((array, location) => {
        const buffer = gl.createBuffer();
        gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
        gl.bufferData(gl.ARRAY_BUFFER, array, gl.STATIC_DRAW);
        gl.enableVertexAttribArray(location);
        gl.vertexAttribPointer(location, 3, gl.FLOAT, false, 12, 0);
        return buffer;
      });
      gl.bindVertexArray(null);
      return { vao, buffers };
    }

    // Three vertices a triangle, in index-buffer order: gl_VertexID / 3 names the triangle
    // (triangle_index.glsl), and the positions are the indexed draw's, so are its pixels.
    unindexedArray(mesh) {
      if (!mesh.unindexed) {
        const { positions, normals, indices } = mesh.source;
        const expand = (values) => {
          const out = new Float32Array(indices.length * 3);
          indices.forEach((vertex, i) => out.set(values.subarray(vertex * 3, vertex * 3 + 3), i * 3));
          return out;
        };
        mesh.unindexed = this.vertexArray([expand(positions), expand(normals)]);
      }
      return mesh.unindexed;
    }

    hasMesh(name) {
      return this.meshes.has(name);
    }

    deleteMesh(name) {
      const old = this.meshes.get(name);
      if (old) {
        for (const { vao, buffers } of [old, old.unindexed].filter((arrays) => arrays)) {
          for (const buffer of buffers) this.gl.deleteBuffer(buffer);
          this.gl.deleteVertexArray(vao);
        }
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
      const gl = this.gl;
      for (const [name, data] of checked) {
        const uniform = this.uniforms.get(name);
        gl.bindBuffer(gl.UNIFORM_BUFFER, uniform.buffer);
        gl.bufferData(gl.UNIFORM_BUFFER, data, gl.DYNAMIC_DRAW);
        if (uniform.spec.dynamicOffset) uniform.slots = data.byteLength / uniform.spec.stride;
      }
    }

    // --- drawing ----------------------------------------------------------------------------

    // framebuffer: what is read back (single-sampled textures); at 4 samples the draw goes into
    // multisampled renderbuffers (drawFramebuffer) and is resolved into it with blitFramebuffer
    offscreenTargets(width, height, target, samples) {
      const t = this.targets;
      if (t && t.width === width && t.height === height && t.target === target && t.samples === samples) return t;
      const gl = this.gl;
      if (t) {
        for (const texture of t.colours) gl.deleteTexture(texture);
        for (const buffer of [t.depth, ...t.multisampled]) gl.deleteRenderbuffer(buffer);
        gl.deleteFramebuffer(t.framebuffer);
        if (t.drawFramebuffer !== t.framebuffer) gl.deleteFramebuffer(t.drawFramebuffer);
      }
      const framebuffer = gl.createFramebuffer();
      gl.bindFramebuffer(gl.FRAMEBUFFER, framebuffer);
      const internal = target === "rgba8unorm" ? gl.RGBA8 : gl.RGBA32F;
      const count = target === "gbuffer" ? 2 : 1;
      const colours = [];
      for (let i = 0; i < count; i += 1) {
        const texture = gl.createTexture();
        gl.bindTexture(gl.TEXTURE_2D, texture);
        gl.texStorage2D(gl.TEXTURE_2D, 1, internal, width, height);
        gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0 + i, gl.TEXTURE_2D, texture, 0);
        colours.push(texture);
      }
      const complete = (what) => {
        const status = gl.checkFramebufferStatus(gl.FRAMEBUFFER);
        if (status !== gl.FRAMEBUFFER_COMPLETE) fail("draw", `the ${what} framebuffer is incomplete (0x${status.toString(16)})`);
      };
      const renderbuffer = (format, attachment) => {
        const buffer = gl.createRenderbuffer();
        gl.bindRenderbuffer(gl.RENDERBUFFER, buffer);
        gl.renderbufferStorageMultisample(gl.RENDERBUFFER, samples === 1 ? 0 : samples, format, width, height);
        gl.framebufferRenderbuffer(gl.FRAMEBUFFER, attachment, gl.RENDERBUFFER, buffer);
        return buffer;
      };
      gl.drawBuffers(colours.map((_, i) => gl.COLOR_ATTACHMENT0 + i));
      let drawFramebuffer = framebuffer;
      const multisampled = [];
      if (samples !== 1) {
        complete(target);
        drawFramebuffer = gl.createFramebuffer();
        gl.bindFramebuffer(gl.FRAMEBUFFER, drawFramebuffer);
        multisampled.push(renderbuffer(internal, gl.COLOR_ATTACHMENT0));
        gl.drawBuffers([gl.COLOR_ATTACHMENT0]);
      }
      const depth = renderbuffer(gl.DEPTH_COMPONENT32F, gl.DEPTH_ATTACHMENT);
      complete(samples === 1 ? target : `${target} x${samples}`);
      this.targets = { width, height, target, samples, framebuffer, drawFramebuffer, colours, multisampled, depth, count };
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
      if (!TARGETS.includes(target)) fail("draw", `target ${JSON.stringify(target)} is not one of ${TARGETS.join(", ")}`);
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
      if (toCanvas && target !== "rgba8unorm") fail("draw", "toCanvas draws rgba8unorm only");
      if (!this.sampleCounts.includes(samples)) fail("draw", `samples ${samples} is not one of ${this.sampleCounts.join(", ")}`);
      if (samples !== 1 && (target !== MULTISAMPLED_TARGET || toCanvas)) {
        fail("draw", `samples ${samples} is for offscreen ${MULTISAMPLED_TARGET} draws (rgba32float cannot be multisampled in WebGPU)`);
      }
      if (!this.program) fail("draw", "setShader first");
      return { width, height, target, clear, objects: drawn, toCanvas, samples };
    }

    async draw(options) {
      this.live("draw");
      const { width, height, target, clear, objects, toCanvas, samples } = this.checkDraw(options);
      const gl = this.gl;
      let count = 1;
      if (toCanvas) {
        this.canvas.width = width;
        this.canvas.height = height;
        gl.bindFramebuffer(gl.FRAMEBUFFER, null);
      } else {
        count = this.offscreenTargets(width, height, target, samples).count;
        gl.bindFramebuffer(gl.FRAMEBUFFER, this.targets.drawFramebuffer);
      }
      gl.viewport(0, 0, width, height);
      gl.disable(gl.BLEND);
      gl.disable(gl.SCISSOR_TEST);
      gl.enable(gl.DEPTH_TEST);
      gl.depthFunc(gl.LESS);
      gl.depthMask(true);
      gl.colorMask(true, true, true, true);
      gl.frontFace(gl.CCW);
      const clearValue = RECORD_TARGETS.includes(target) ? [0, 0, 0, 0] : clear;
      for (let i = 0; i < count; i += 1) gl.clearBufferfv(gl.COLOR, i, clearValue);
      gl.clearBufferfv(gl.DEPTH, 0, [1.0]);
      gl.useProgram(this.program);
      const uniforms = [...this.uniforms.values()];
      for (const { spec, point, buffer } of uniforms) {
        if (!spec.dynamicOffset) gl.bindBufferBase(gl.UNIFORM_BUFFER, point, buffer);
      }
      for (const object of objects) {
        if (object.cull === "none") {
          gl.disable(gl.CULL_FACE);
        } else {
          gl.enable(gl.CULL_FACE);
          gl.cullFace(object.cull === "front" ? gl.FRONT : gl.BACK);
        }
        // WGSL's dynamic offset: one range of the block's buffer per object
        for (const { spec, point, buffer } of uniforms) {
          if (spec.dynamicOffset) gl.bindBufferRange(gl.UNIFORM_BUFFER, point, buffer, object.slot * spec.stride, spec.size);
        }
        const mesh = this.meshes.get(object.mesh);
        if (target === "triangles") {
          gl.bindVertexArray(this.unindexedArray(mesh).vao);
          gl.drawArrays(gl.TRIANGLES, 0, mesh.indexCount);
        } else {
          gl.bindVertexArray(mesh.vao);
          gl.drawElements(gl.TRIANGLES, mesh.indexCount, gl.UNSIGNED_INT, 0);
        }
      }
      gl.bindVertexArray(null);
      if (!toCanvas && samples !== 1) {
        // resolve: each pixel the average of its samples, as WebGPU's resolveTarget
        gl.bindFramebuffer(gl.READ_FRAMEBUFFER, this.targets.drawFramebuffer);
        gl.bindFramebuffer(gl.DRAW_FRAMEBUFFER, this.targets.framebuffer);
        gl.blitFramebuffer(0, 0, width, height, 0, 0, width, height, gl.COLOR_BUFFER_BIT, gl.NEAREST);
      }
      const error = gl.getError();
      this.drawn = toCanvas || error !== gl.NO_ERROR ? null : target;
      if (error !== gl.NO_ERROR) fail("draw", `WebGL reported error 0x${error.toString(16)}`);
    }

    // --- reading back -----------------------------------------------------------------------

    read(where, target, attachment) {
      this.live(where);
      if (this.drawn !== target) fail(where, `the last draw was not an offscreen draw into ${target}`);
      const gl = this.gl;
      const { width, height, framebuffer } = this.targets;
      gl.bindFramebuffer(gl.READ_FRAMEBUFFER, framebuffer);
      gl.readBuffer(gl.COLOR_ATTACHMENT0 + attachment);
      const float = target !== "rgba8unorm";
      const pixels = float ? new Float32Array(width * height * 4) : new Uint8Array(width * height * 4);
      gl.readPixels(0, 0, width, height, gl.RGBA, float ? gl.FLOAT : gl.UNSIGNED_BYTE, pixels);
      const error = gl.getError();
      if (error !== gl.NO_ERROR) fail(where, `WebGL reported error 0x${error.toString(16)}`);
      return topRowFirst(pixels, width, height);
    }

    async readPixels() {
      return this.read("readPixels", "rgba8unorm", 0);
    }

    async readFloat() {
      return this.read("readFloat", "rgba32float", 0);
    }

    async readGBuffer() {
      return { positionObject: this.read("readGBuffer", "gbuffer", 0), normalFacing: this.read("readGBuffer", "gbuffer", 1) };
    }

    async readTriangles() {
      return this.read("readTriangles", "triangles", 0);
    }

    destroy() {
      if (this.gl) {
        const lose = this.gl.getExtension("WEBGL_lose_context");
        if (lose) lose.loseContext();
        this.gl = null;
      }
    }
  }

  globalThis.WgpuLightingWebGL2 = { create };
})();
