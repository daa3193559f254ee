// @ts-check
// bridge.js: the Python backends' glue (backends/browser/session.py), not part of the renderer
// API: bytes cross page.evaluate as base64 strings (Playwright returns a typed array as a list of
// numbers, slower still), and one call draws a whole frame plan, every target, so a frame costs
// one round trip. A page that uses webgpu.js or webgl2.js needs none of this.
"use strict";

(function () {
  const renderers = new Map();
  // renderer id -> the read-back arrays of its last frame, when they were more than one reply
  // carries: Python takes them a slice at a time (read), so no page.evaluate holds a whole
  // large frame's base64 (at 2048x2048 a G-buffer plan reads back 218 MB)
  const held = new Map();
  let nextId = 1;

  /**
   * @template {ArrayBufferView} T
   * @param {string} base64
   * @param {new (buffer: ArrayBuffer) => T} Type
   * @returns {Promise<T>}
   */
  async function decode(base64, Type) {
    // a data: URL decodes in native code, far faster than atob and a loop for megabytes
    const response = await fetch(`data:application/octet-stream;base64,${base64}`);
    return new Type(await response.arrayBuffer());
  }

  /**
   * @param {ArrayBufferView} array
   * @returns {Promise<string>} its bytes as base64
   */
  function encode(array) {
    // the page's arrays are never over shared memory, which a Blob could not take
    const bytes = new Uint8Array(/** @type {ArrayBuffer} */ (array.buffer), array.byteOffset, array.byteLength);
    return new Promise((resolve, reject) => {
      const reader = new FileReader();
      reader.onload = () => {
        const url = /** @type {string} */ (reader.result); // readAsDataURL's result is a string
        resolve(url.slice(url.indexOf(",") + 1));
      };
      reader.onerror = () => reject(reader.error);
      reader.readAsDataURL(new Blob([bytes]));
    });
  }

  function renderer(id) {
    const found = renderers.get(id);
    if (!found) throw new Error(`WgpuLightingBridge: no renderer ${id} (destroyed?)`);
    return found;
  }

  /**
   * @param {"webgpu" | "webgl2"} api
   * @param {Record<string, any>} layout the bindings and sample counts (Python: page_layout())
   * @returns {Promise<{id: number, description: string, depthRange: any, maxTextureSize: number}>}
   */
  async function create(api, layout) {
    const canvas = document.createElement("canvas");
    const made = api === "webgpu" ? await globalThis.WgpuLightingWebGPU.create(canvas, layout) : await globalThis.WgpuLightingWebGL2.create(canvas, layout);
    const id = nextId;
    nextId += 1;
    renderers.set(id, made);
    return { id, description: made.description, depthRange: made.depthRange, maxTextureSize: made.maxTextureSize };
  }

  // request: { meshes?: {name: {positions, normals, indices, colours?} as base64}, forget?: [name],
  //            uniforms?: {binding name: base64}, replyBytes: the most read-back bytes one reply carries,
  //            draws: [{ shader?, draw: draw options, read: "pixels" | "float" | "gbuffer" | "triangles" }] }
  /**
   * One whole frame plan in one round trip: the meshes and bytes the request names, then each of
   * its draws (its own shader, when it has one) with its read-back. The read-backs come back as
   * base64 when they are request.replyBytes or less together; else they are held for read and
   * only their sizes come back.
   * @param {number} id a renderer made by create
   * @param {Record<string, any>} request (backends/browser/renderer.py builds it)
   * @returns {Promise<{images?: string[][], sizes?: number[][], drawMs: number}>} per draw, its
   *   images (base64) or their sizes in bytes
   */
  async function frame(id, request) {
    const made = renderer(id);
    held.delete(id); // a frame's read-backs replace the last one's
    for (const [name, mesh] of Object.entries(request.meshes || {})) {
      made.setMesh(name, {
        positions: await decode(mesh.positions, Float32Array),
        normals: await decode(mesh.normals, Float32Array),
        indices: await decode(mesh.indices, Uint32Array),
        ...(mesh.colours ? { colours: await decode(mesh.colours, Float32Array) } : {}),
      });
    }
    for (const name of request.forget || []) made.deleteMesh(name);
    if (request.uniforms) {
      const uniforms = {};
      for (const [name, base64] of Object.entries(request.uniforms)) uniforms[name] = await decode(base64, Uint8Array);
      made.setUniforms(uniforms);
    }
    /** @type {ArrayBufferView[][]} */
    const readBacks = [];
    let drawMs = 0;
    for (const { shader, draw, read } of request.draws) {
      if (shader) await made.setShader(shader);
      const start = performance.now();
      await made.draw(draw);
      if (read === "pixels") readBacks.push([await made.readPixels()]);
      else if (read === "float") readBacks.push([await made.readFloat()]);
      else if (read === "triangles") readBacks.push([await made.readTriangles()]);
      else {
        const gbuffer = await made.readGBuffer();
        readBacks.push([gbuffer.positionObject, gbuffer.normalFacing]);
      }
      drawMs += performance.now() - start; // draw and readback, inside the page
    }
    const bytes = readBacks.flat().reduce((sum, array) => sum + array.byteLength, 0);
    if (bytes <= request.replyBytes) {
      const images = await Promise.all(readBacks.map((arrays) => Promise.all(arrays.map(encode))));
      return { images, drawMs };
    }
    held.set(id, readBacks.flat());
    return { sizes: readBacks.map((arrays) => arrays.map((array) => array.byteLength)), drawMs };
  }

  /**
   * A slice of an image the renderer's last frame held back, as base64.
   * @param {number} id a renderer made by create
   * @param {number} index the image's place among the frame's read-backs, draw after draw
   * @param {number} offset its first byte
   * @param {number} length how many bytes at most
   */
  function read(id, index, offset, length) {
    const images = held.get(id);
    const image = images ? images[index] : undefined;
    if (!image) throw new Error(`WgpuLightingBridge.read: renderer ${id} holds no image ${index}`);
    const end = Math.min(offset + length, image.byteLength);
    return encode(new Uint8Array(/** @type {ArrayBuffer} */ (image.buffer), image.byteOffset + offset, end - offset));
  }

  /** @param {number} id the renderer whose held read-backs Python has taken */
  function release(id) {
    held.delete(id);
  }

  /** @param {number} id */
  function destroy(id) {
    const found = renderers.get(id);
    if (found) {
      found.destroy();
      renderers.delete(id);
      held.delete(id);
    }
  }

  globalThis.WgpuLightingBridge = { create, frame, read, release, destroy };
})();
