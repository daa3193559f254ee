// deferred.wgsl: per-pixel lighting as a compute pass over the G-buffer (gbuffer.wgsl wrote
// it with the per-pixel vertex stage, so it holds exactly the pixels fs_per_pixel shades).
// The shading is the forward path's: make_surface and shade_surface on the same P and N.

// group 2: the G-buffer and what the pass writes (the Deferred struct is types.wgsl's)
@group(2) @binding(0) var gbuffer_position: texture_2d<f32>;  // xyz = P (view), w = object index + 1; 0: empty
@group(2) @binding(1) var gbuffer_normal: texture_2d<f32>;    // xyz = N (unit), w = +1 front, -1 back
@group(2) @binding(2) var<storage, read> materials: array<Material>;  // [2 i] front, [2 i + 1] back of object i
@group(2) @binding(3) var<uniform> deferred: Deferred;
@group(2) @binding(4) var output_unorm: texture_storage_2d<rgba8unorm, write>;  // clamps on write, as rgba8 targets do
@group(2) @binding(5) var output_float: texture_storage_2d<rgba32float, write>;  // the raw sum

// light_span (light_span.wgsl) is set by each entry point below before it shades.

// fs_per_pixel(_two_sided) on the G-buffer's P and N: the back material and -N on back faces
// when lighting is two-sided.
fn deferred_colour(pixel: vec2<u32>) -> vec4<f32> {
    let position_object = textureLoad(gbuffer_position, pixel, 0);
    if (position_object.w <= 0.0) {
        return deferred.background;
    }
    let normal_facing = textureLoad(gbuffer_normal, pixel, 0);
    let object_index = u32(position_object.w) - 1u;
    if (two_sided_enabled() && normal_facing.w < 0.0) {
        return shade_surface(make_surface(position_object.xyz, -normal_facing.xyz), materials[2u * object_index + 1u]);
    }
    return shade_surface(make_surface(position_object.xyz, normal_facing.xyz), materials[2u * object_index]);
}

fn inside_image(pixel: vec2<u32>) -> bool {
    return pixel.x < deferred.width && pixel.y < deferred.height;
}

@compute @workgroup_size(TILE_SIZE, TILE_SIZE)
fn cs_deferred(@builtin(global_invocation_id) id: vec3<u32>) {
    if (inside_image(id.xy)) {
        light_span = LightSpan(0u, deferred.light_count, false);
        textureStore(output_unorm, id.xy, deferred_colour(id.xy));
    }
}

@compute @workgroup_size(TILE_SIZE, TILE_SIZE)
fn cs_deferred_float(@builtin(global_invocation_id) id: vec3<u32>) {
    if (inside_image(id.xy)) {
        light_span = LightSpan(0u, deferred.light_count, false);
        textureStore(output_float, id.xy, deferred_colour(id.xy));
    }
}
