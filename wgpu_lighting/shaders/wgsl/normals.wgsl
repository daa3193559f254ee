// Vertex normals on the GPU, in two compute passes over an indexed triangle mesh (SPEC.md s. 5),
// with the rules of wgpu_lighting/geometry.py's vertex_normals:
//
//   face pass    one invocation per triangle t: its unit face normal n_t = normalize(cross(v1 - v0,
//                v2 - v0)), its area A_t and its corner angles; a degenerate (collinear) triangle
//                gets n_t = 0 and contributes to no vertex.
//   vertex pass  one invocation per vertex v: sum_t w n_t over the corners around v, read from a
//                CSR adjacency list built on the CPU, then normalize. Each vertex owns its sum, so
//                no atomics are needed. Where the sum cancels, or no face counts, the normal is
//                that of the largest adjacent face (the first on a tie), else the fallback normal.
//
// Symbols: t triangle, c = 3 t + k corner k of t (k = 0, 1, 2), v vertex, n_t unit face normal,
// A_t area, alpha_c the angle of t at corner c, w the weight (1, A_t or alpha_c).
//
// Buffers are flat array<f32> or vec4<f32>: array<vec3<f32>> would have a 16-byte stride.
// Positions arrive as a float32 pair hi + lo, the float64 position (recentred and scaled by a
// power of two on the CPU) to about 2^-48 of the mesh's size, so an edge is accurate to float32
// rounding of the edge itself, wherever the mesh sits.

struct NormalsParams {
    fallback_normal: vec4<f32>,  // xyz: geometry.FALLBACK_NORMAL
    triangle_count: u32,
    vertex_count: u32,
    // Invocations in one row of a 2D dispatch (a dispatch row holds at most 65535 workgroups).
    triangle_row: u32,
    vertex_row: u32,
    // Degenerate: |cross(e1, e2)| <= degenerate_flatness * (longest edge)^2.
    degenerate_flatness: f32,
    // Cancelled: |sum w n_t| <= max(cancelled, (k + 4) u) * sum w, over k contributing corners.
    cancelled: f32,
    _pad0: u32,
    _pad1: u32,
}

// 0 uniform (the lecture's sum of unit normals), 1 area, 2 angle; fixed per pipeline.
override WEIGHTING: u32 = 0u;
const WEIGHTING_UNIFORM: u32 = 0u;
const WEIGHTING_AREA: u32 = 1u;
const WEIGHTING_ANGLE: u32 = 2u;

const WORKGROUP_SIZE: u32 = 64u;
const UNIT_ROUNDOFF: f32 = 5.9604645e-8;  // 2^-24
const PI: f32 = 3.14159265358979;
const TAN_PI_8: f32 = 0.414213562373095;

@group(0) @binding(0) var<uniform> params: NormalsParams;
@group(0) @binding(1) var<storage, read> position_hi: array<f32>;  // 3 per vertex
@group(0) @binding(2) var<storage, read> position_lo: array<f32>;  // 3 per vertex
@group(0) @binding(3) var<storage, read> indices: array<u32>;  // 3 per triangle
@group(0) @binding(4) var<storage, read_write> face_normal_area: array<vec4<f32>>;  // xyz n_t, w A_t
@group(0) @binding(5) var<storage, read_write> corner_angle: array<f32>;  // alpha_c, per corner c
@group(0) @binding(6) var<storage, read> adjacency_offsets: array<u32>;  // vertex_count + 1
@group(0) @binding(7) var<storage, read> adjacency_corners: array<u32>;  // corners c, by vertex
@group(0) @binding(8) var<storage, read_write> vertex_normal: array<vec4<f32>>;  // xyz n, w 1 if fallback

// --- math ---------------------------------------------------------------------------------

// atan(x) for x in [0, 1] to about one float32 rounding. WGSL allows atan and atan2 an error of
// 4096 ULP; llvmpipe's atan2 is 3.4e-6 rad off (about 30 ULP), its acos 3e-4. Range reduction
// atan(x) = pi/4 + atan((x - 1) / (x + 1)) leaves |y| <= tan(pi/8), where atan(y) = y + y z Q(z),
// z = y^2, and Q is a degree-4 fit made for this file (relative error 6.7e-10 in float64,
// about 1 ULP evaluated in float32).
fn atan_unit(x: f32) -> f32 {
    var base = 0.0;
    var y = x;
    if (x > TAN_PI_8) {
        base = 0.25 * PI;
        y = (x - 1.0) / (x + 1.0);
    }
    let z = y * y;
    let q = (((-0.060782217 * z + 0.10593814) * z - 0.14243533) * z + 0.19998472) * z - 0.33333316;
    return base + (y + y * z * q);
}

// atan2(s, c) for s >= 0: the angle in [0, pi] with sine and cosine proportional to s and c.
// From |a x b| and a . b it stays accurate near 0 and pi, where acos of a dot product does not.
fn angle_of(s: f32, c: f32) -> f32 {
    if (s <= abs(c)) {
        let a = atan_unit(s / abs(c));
        return select(a, PI - a, c < 0.0);
    }
    let a = atan_unit(abs(c) / s);
    return select(0.5 * PI - a, 0.5 * PI + a, c < 0.0);
}

// --- face pass ----------------------------------------------------------------------------

// The edge from vertex i to vertex j, rounded once to float32. Subtracting the hi parts alone
// would lose the low bits of positions far from the origin; the lo parts put them back.
fn edge(i: u32, j: u32) -> vec3<f32> {
    let hi = vec3<f32>(position_hi[3u * j] - position_hi[3u * i],
                       position_hi[3u * j + 1u] - position_hi[3u * i + 1u],
                       position_hi[3u * j + 2u] - position_hi[3u * i + 2u]);
    let lo = vec3<f32>(position_lo[3u * j] - position_lo[3u * i],
                       position_lo[3u * j + 1u] - position_lo[3u * i + 1u],
                       position_lo[3u * j + 2u] - position_lo[3u * i + 2u]);
    return hi + lo;
}

fn invocation_index(id: vec3<u32>, row: u32) -> u32 {
    return id.x + id.y * row;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn face_pass(@builtin(global_invocation_id) id: vec3<u32>) {
    let t = invocation_index(id, params.triangle_row);
    if (t >= params.triangle_count) {
        return;
    }
    let i0 = indices[3u * t];
    let i1 = indices[3u * t + 1u];
    let i2 = indices[3u * t + 2u];
    let e01 = edge(i0, i1);
    let e02 = edge(i0, i2);
    let e12 = edge(i1, i2);
    let c = cross(e01, e02);
    let twice_area = length(c);  // |a x b| is the same at all three corners
    let longest_sq = max(max(dot(e01, e01), dot(e02, e02)), dot(e12, e12));
    if (!(twice_area > params.degenerate_flatness * longest_sq)) {
        face_normal_area[t] = vec4<f32>(0.0);
        corner_angle[3u * t] = 0.0;
        corner_angle[3u * t + 1u] = 0.0;
        corner_angle[3u * t + 2u] = 0.0;
        return;
    }
    face_normal_area[t] = vec4<f32>(c / twice_area, 0.5 * twice_area);
    corner_angle[3u * t] = angle_of(twice_area, dot(e01, e02));
    corner_angle[3u * t + 1u] = angle_of(twice_area, -dot(e01, e12));
    corner_angle[3u * t + 2u] = angle_of(twice_area, dot(e02, e12));
}

// --- vertex pass --------------------------------------------------------------------------

fn corner_weight(c: u32, area: f32) -> f32 {
    switch WEIGHTING {
        case WEIGHTING_AREA: { return area; }
        case WEIGHTING_ANGLE: { return corner_angle[c]; }
        default: { return 1.0; }
    }
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn vertex_pass(@builtin(global_invocation_id) id: vec3<u32>) {
    let v = invocation_index(id, params.vertex_row);
    if (v >= params.vertex_count) {
        return;
    }
    var sum = vec3<f32>(0.0);
    var total = 0.0;  // sum of the weights, the scale cancellation is judged against
    var terms = 0u;
    var largest = vec4<f32>(params.fallback_normal.xyz, -1.0);  // xyz n_t, w A_t
    for (var i = adjacency_offsets[v]; i < adjacency_offsets[v + 1u]; i += 1u) {
        let c = adjacency_corners[i];
        let face = face_normal_area[c / 3u];
        if (all(face.xyz == vec3<f32>(0.0))) {
            continue;  // degenerate
        }
        let w = corner_weight(c, face.w);
        sum += w * face.xyz;
        total += w;
        terms += 1u;
        // Corners come in increasing order, so a strict > keeps the first face on a tie.
        if (face.w > largest.w) {
            largest = face;
        }
    }
    // The float32 sum of k terms is only known to about (k + 4) u of the total (k - 1 for the
    // additions, the rest for each term's own rounding); below that, it has cancelled.
    let cancel_ratio = max(params.cancelled, f32(terms + 4u) * UNIT_ROUNDOFF);
    let len = length(sum);
    if (total > 0.0 && len > cancel_ratio * total) {
        vertex_normal[v] = vec4<f32>(sum / len, 0.0);
    } else {
        vertex_normal[v] = vec4<f32>(largest.xyz, 1.0);
    }
}
