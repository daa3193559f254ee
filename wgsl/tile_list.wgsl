// tile_list.wgsl: the per-tile light lists of the compute paths (deferred and tiled variants).
// cs_tile_cull (tiled.wgsl) writes them, so they are read_write: WebGPU allows that in compute
// and fragment stages only, which is why they are not in light_list.wgsl (forward_list's
// vertex stages read that file).

// group 3, beside light_list.wgsl's: tile t lists its lights at
// [t * tile_capacity, t * tile_capacity + tile_light_count[t])
@group(3) @binding(2) var<storage, read_write> tile_lights: array<u32>;
@group(3) @binding(3) var<storage, read_write> tile_light_count: array<u32>;

// The list index of the span's i-th light: through the tile's list when indexed (cs_tiled).
fn light_span_index(i: u32) -> u32 {
    if (light_span.indexed) {
        return tile_lights[light_span.first + i];
    }
    return light_span.first + i;
}
