// tiled.wgsl: tiled light culling (one workgroup per tile of TILE_SIZE x TILE_SIZE pixels,
// TILE_SIZE from types.wgsl, the value light_paths.py counts tiles with), then shading that
// visits only its tile's lights. A light is listed for a tile when the bounding sphere of its
// reach (light_bounds: where it can add more than epsilon, light_paths.light_bounds) meets
// the view-space box around the tile's part of the view volume between the nearest and the
// farthest depth its G-buffer pixels hold. Every step widens, never narrows: the test is
// conservative, so with epsilon 0 (unbounded spheres) the tile lists every light.

const CULL_BATCH: u32 = 4096u;  // lights tested per round, one bit each in hit_mask
const MASK_WORDS: u32 = CULL_BATCH / 32u;

// Depths (-z_view > 0) as bits: positive floats order as their bit patterns do.
var<workgroup> depth_near_bits: atomic<u32>;
var<workgroup> depth_far_bits: atomic<u32>;
var<workgroup> hit_mask: array<atomic<u32>, MASK_WORDS>;
var<workgroup> word_start: array<u32, MASK_WORDS>;
var<workgroup> listed: u32;

struct Box {
    low: vec3<f32>,
    high: vec3<f32>,
}

// x_view of the point at view depth z that projects to x_ndc, from x_ndc = (P00 x + P02 z +
// P03) / (P32 z + P33) with P = clip_from_view (perspective and orthographic alike).
fn view_x_at(x_ndc: f32, z: f32) -> f32 {
    let m = frame.clip_from_view;
    return (x_ndc * (m[2][3] * z + m[3][3]) - m[2][0] * z - m[3][0]) / m[0][0];
}

fn view_y_at(y_ndc: f32, z: f32) -> f32 {
    let m = frame.clip_from_view;
    return (y_ndc * (m[2][3] * z + m[3][3]) - m[2][1] * z - m[3][1]) / m[1][1];
}

// The tile's rectangle at one depth (x and y are linear in the NDC at a fixed z).
fn rectangle_at(x_ndc: vec2<f32>, y_ndc: vec2<f32>, z: f32) -> Box {
    let x = vec2<f32>(view_x_at(x_ndc.x, z), view_x_at(x_ndc.y, z));
    let y = vec2<f32>(view_y_at(y_ndc.x, z), view_y_at(y_ndc.y, z));
    return Box(vec3<f32>(min(x.x, x.y), min(y.x, y.y), z), vec3<f32>(max(x.x, x.y), max(y.x, y.y), z));
}

// The box around the tile's frustum between two depths: the hull of its 8 corners.
fn tile_box(tile_xy: vec2<u32>, depth_near: f32, depth_far: f32) -> Box {
    let size = vec2<f32>(f32(deferred.width), f32(deferred.height));
    // widened by half a pixel: an interpolated P projects to its pixel only up to rounding
    let low_px = vec2<f32>(tile_xy * TILE_SIZE) - 0.5;
    let high_px = vec2<f32>((tile_xy + 1u) * TILE_SIZE) + 0.5;
    let x_ndc = vec2<f32>(2.0 * low_px.x / size.x - 1.0, 2.0 * high_px.x / size.x - 1.0);
    let y_ndc = vec2<f32>(1.0 - 2.0 * low_px.y / size.y, 1.0 - 2.0 * high_px.y / size.y);
    let near = rectangle_at(x_ndc, y_ndc, -depth_near * (1.0 - 1e-5));
    let far = rectangle_at(x_ndc, y_ndc, -depth_far * (1.0 + 1e-5));
    let slack = 1e-5 * max(abs(far.low), abs(far.high));
    return Box(min(near.low, far.low) - slack, max(near.high, far.high) + slack);
}

fn sphere_meets_box(sphere: vec4<f32>, box: Box) -> bool {
    let outside = max(box.low - sphere.xyz, vec3<f32>(0.0)) + max(sphere.xyz - box.high, vec3<f32>(0.0));
    return sphere.w < 0.0 || dot(outside, outside) <= sphere.w * sphere.w;
}

@compute @workgroup_size(TILE_SIZE, TILE_SIZE)
fn cs_tile_cull(@builtin(global_invocation_id) id: vec3<u32>, @builtin(local_invocation_index) lane: u32,
                @builtin(workgroup_id) tile_xy: vec3<u32>) {
    if (lane == 0u) {
        atomicStore(&depth_near_bits, 0xffffffffu);
        atomicStore(&depth_far_bits, 0u);
        listed = 0u;
    }
    workgroupBarrier();
    if (inside_image(id.xy)) {
        let position_object = textureLoad(gbuffer_position, id.xy, 0);
        if (position_object.w > 0.0) {
            let depth_bits = bitcast<u32>(max(-position_object.z, 0.0));
            atomicMin(&depth_near_bits, depth_bits);
            atomicMax(&depth_far_bits, depth_bits);
        }
    }
    workgroupBarrier();
    let covered = atomicLoad(&depth_far_bits) != 0u;  // false: no pixel of the tile holds an object, list nothing
    let box = tile_box(tile_xy.xy, bitcast<f32>(atomicLoad(&depth_near_bits)), bitcast<f32>(atomicLoad(&depth_far_bits)));
    let tile = tile_xy.y * deferred.tiles_x + tile_xy.x;
    for (var batch = 0u; batch < deferred.light_count; batch = batch + CULL_BATCH) {
        let in_batch = min(CULL_BATCH, deferred.light_count - batch);
        let words = (in_batch + 31u) / 32u;
        if (lane < words) {
            atomicStore(&hit_mask[lane], 0u);
        }
        workgroupBarrier();
        for (var j = lane; j < in_batch; j = j + TILE_SIZE * TILE_SIZE) {
            if (covered && sphere_meets_box(light_bounds[batch + j], box)) {
                atomicOr(&hit_mask[j / 32u], 1u << (j % 32u));
            }
        }
        workgroupBarrier();
        // Where each word's lights go: a running count over the words keeps the list in light
        // order (sorted by kind, as the all-lights sum visits them).
        if (lane == 0u) {
            var running = listed;
            for (var w = 0u; w < words; w = w + 1u) {
                word_start[w] = running;
                running = running + countOneBits(atomicLoad(&hit_mask[w]));
            }
            listed = running;
        }
        workgroupBarrier();
        if (lane < words) {
            var bits = atomicLoad(&hit_mask[lane]);
            var at = tile * deferred.tile_capacity + word_start[lane];
            while (bits != 0u) {
                tile_lights[at] = batch + 32u * lane + firstTrailingBit(bits);
                at = at + 1u;
                bits = bits & (bits - 1u);
            }
        }
        workgroupBarrier();
    }
    if (lane == 0u) {
        tile_light_count[tile] = listed;
    }
}

fn tile_span(tile_xy: vec2<u32>) -> LightSpan {
    let tile = tile_xy.y * deferred.tiles_x + tile_xy.x;
    return LightSpan(tile * deferred.tile_capacity, tile_light_count[tile], true);
}

@compute @workgroup_size(TILE_SIZE, TILE_SIZE)
fn cs_tiled(@builtin(global_invocation_id) id: vec3<u32>, @builtin(workgroup_id) tile_xy: vec3<u32>) {
    if (inside_image(id.xy)) {
        light_span = tile_span(tile_xy.xy);
        textureStore(output_unorm, id.xy, deferred_colour(id.xy));
    }
}

@compute @workgroup_size(TILE_SIZE, TILE_SIZE)
fn cs_tiled_float(@builtin(global_invocation_id) id: vec3<u32>, @builtin(workgroup_id) tile_xy: vec3<u32>) {
    if (inside_image(id.xy)) {
        light_span = tile_span(tile_xy.xy);
        textureStore(output_float, id.xy, deferred_colour(id.xy));
    }
}
