// light_span.wgsl: the part of light_list (light_list.wgsl) the current pixel or vertex visits,
// [first, first + count), through tile_lights (tile_list.wgsl) when indexed. Each entry point
// that sums a list sets it before shading: every light (cs_deferred, the forward list's fragment
// or vertex stages) or its tile's list (cs_tiled). Shared by the deferred, tiled and
// forward_list variants.

struct LightSpan {
    first: u32,
    count: u32,
    indexed: bool,
}
var<private> light_span: LightSpan;
