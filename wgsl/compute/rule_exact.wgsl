// Provides the exact raster rule of the compute rasterizer (needs shader-f64 and
// shader-int64): the oracle's rules 1-4 and 7 (gpu_shading/backends/reference), to the
// bit. Every float64 product below is of operands short enough to be exact, so an
// implementation that fuses a multiply and an add rounds the same; the snapped
// coordinates and depths are exact floors of rationals, found from a float64 candidate
// and one exact test each way, so they do not depend on how division rounds.
// rule_f32.wgsl provides the same functions in float32 (the fallback).
//
// Declares binding 15 of raster_bindings.wgsl's table (the records' fixed-point depths).
//
// #include compute/wide64.wgsl
// #include compute/edges.wgsl

alias Real = f64;

// Z_0, Z_1 - Z_0, Z_2 - Z_0 (rule 7) of each screen triangle, in its record
// (raster.wgsl fan_record, face_record).
@group(0) @binding(15) var<storage, read_write> tri_depth: array<vec4<i32>>;

// Fractional bits of the fixed-point depth: Z = floor(2^28 z_ndc) (reference
// DEPTH_BITS).
const DEPTH_ONE: f64 = 268435456.0;

// Rule 1: ((m_j0 x + m_j1 y) + m_j2 z) + m_j3 in float64 -- float32 times float32 is
// exact in float64 -- then rounded to float32. In Python: reference.raster.transform.
fn transform_point(m: mat4x4<f32>, p: vec3<f32>) -> vec4<f32> {
    let x = f64(p.x);
    let y = f64(p.y);
    let z = f64(p.z);
    var c: vec4<f32>;
    for (var j = 0; j < 4; j++) {
        c[j] = f32(((f64(m[0][j]) * x + f64(m[1][j]) * y) + f64(m[2][j]) * z)
                   + f64(m[3][j]));
    }
    return c;
}

// Rule 2's distances (gpu_shading.frame.plane_distances) in float64 from float32
// coordinates and float32 G: one rounded sum of exact terms each, so its sign is exact.
fn plane_dist(c: vec4<f32>, p: u32, g: vec2<f32>) -> Real {
    let v = vec4<f64>(c);
    let gx = f64(g.x);
    let gy = f64(g.y);
    switch p {
        case 0u: { return v.z; }
        case 1u: { return v.w - v.z; }
        case 2u: { return v.x + gx * v.w; }
        case 3u: { return gx * v.w - v.x; }
        case 4u: { return v.y + gy * v.w; }
        default: { return gy * v.w - v.y; }
    }
}

struct Crossing {
    v: vec4<f32>,
    s: f32,
}

// The crossing point in float64, rounded to float32 (reference._clip_polygons); s in
// float32 for the barycentrics.
fn crossing(vi: vec4<f32>, vj: vec4<f32>, di: Real, dj: Real) -> Crossing {
    let s = di / (di - dj);
    let a = vec4<f64>(vi);
    return Crossing(vec4<f32>(a + s * (vec4<f64>(vj) - a)), f32(s));
}

// floor(s (n / w + 1) / 2 + 1/2) exactly for float32 n, w > 0 and s = 256 size
// (reference.raster._floor_ratio): X is right iff
// (2X - 1 - s) w <= s n < (2X + 1 - s) w; 2X - 1 - s is an integer below 2^26, w has
// 24 significant bits, s n at most 39: every product is exact.
fn floor_ratio(n: f32, w: f32, s: f64) -> i32 {
    let nn = f64(n);
    let ww = f64(w);
    var X = floor((nn / ww + 1.0) * (0.5 * s) + 0.5);
    let sn = s * nn;
    if ((2.0 * X - 1.0 - s) * ww > sn) {
        X -= 1.0;
    }
    if ((2.0 * X + 1.0 - s) * ww <= sn) {
        X += 1.0;
    }
    return i32(X);
}

// Rules 3-4, exact: X = floor(128 W (x/w + 1) + 1/2), Y = floor(128 H (1 - y/w) + 1/2).
fn snap_xy(c: vec4<f32>, size: vec2<u32>) -> vec2<i32> {
    let s = 256.0 * vec2<f64>(size);
    return vec2<i32>(floor_ratio(c.x, c.w, s.x), floor_ratio(-c.y, c.w, s.y));
}

// Rule 7, per vertex: Z = floor(2^28 z / w) clamped to [0, 2^28], exactly
// (reference.raster.vertex_depth): q w <= 2^28 z < (q + 1) w with |q| <= 2^28 + 2.
fn vertex_depth(c: vec4<f32>) -> i32 {
    let z = f64(c.z);
    let w = f64(c.w);
    var q = clamp(floor(z / w * DEPTH_ONE), -1.0, DEPTH_ONE + 1.0);
    let zs = z * DEPTH_ONE;
    if (q * w > zs) {
        q -= 1.0;
    } else if ((q + 1.0) * w <= zs) {
        q += 1.0;
    }
    return i32(clamp(q, 0.0, DEPTH_ONE));
}

// The depth plane of the oriented triangle t of record `r` with its vertices' depths Z
// (vertex_depth, in t's vertex order), for setup's inline rasterization; stored for
// the passes that read it back (depth_plane) where `store`.
fn store_depth(r: u32, t: ScreenTri, Z: vec3<i32>, store: bool) -> DepthPlane {
    let dz = vec3<i32>(Z.x, Z.y - Z.x, Z.z - Z.x);
    if (store) {
        tri_depth[r] = vec4<i32>(dz, 0);
    }
    let A = twice_area(t.X, t.Y);
    return DepthPlane(dz, A, 1.0 / f64(A));
}

// This rule's depth test reads the fixed-point depths, not ScreenTri.z.
const DEPTH_FROM_Z: bool = false;

struct DepthPlane {
    dz: vec3<i32>,  // Z_0, Z_1 - Z_0, Z_2 - Z_0
    A: i64,         // twice the area (> 0)
    inv_a: f64,     // 1 / A, for the candidate quotient only
}

fn depth_plane(r: u32, t: ScreenTri) -> DepthPlane {
    let A = twice_area(t.X, t.Y);
    return DepthPlane(tri_depth[r].xyz, A, 1.0 / f64(A));
}

// floor(N / A) and the remainder N - A floor(N / A) in [0, A), for A > 0: q modulo
// 2^64 (a depth needs its low 32 bits), r exactly. Given N exactly modulo 2^64 and nf,
// N in float64 within 2^27 + 2^-52 |N| of it, |N| < 2^80. The float64 candidate
// floor(nf / A) is within 2^28 / A + 1 of the quotient (taken modulo 2^64 through its
// two 32-bit halves, so a quotient beyond the i64 range still works), so the
// remainder of the candidate is below 2^29 + 2A < 2^50 in magnitude: exact in wrapping
// i64 arithmetic, and a second float64 quotient of it is within 1. (A column walk
// starts above its pixels, where a thin sliver's quotient reaches 2^60 and the first
// candidate is hundreds off: tests/gpu/test_compute_raster.py test_far_slivers_exact_depth.)
struct QR {
    q: i64,
    r: i64,
}

fn floor_div(n: i64, nf: f64, d: DepthPlane) -> QR {
    let qf = floor(nf * d.inv_a);
    let hi = floor(qf * (1.0 / 4294967296.0));
    var q = (i64(hi) << 32u) + i64(qf - hi * 4294967296.0);
    q += i64(floor(f64(n - q * d.A) * d.inv_a));
    var r = n - q * d.A;
    if (r < 0li) {
        q -= 1li;
        r += d.A;
    } else if (r >= d.A) {
        q += 1li;
        r -= d.A;
    }
    return QR(q, r);
}

// Rule 7, per pixel: D = floor((E_0 Z_0 + E_1 Z_1 + E_2 Z_2) / A)
// = Z_0 + floor(N / A), N = E_1 dZ_1 + E_2 dZ_2 = h 2^24 + l with each E split at
// bit 24 (|h| < 2^55, |l| < 2^53): N is exact modulo 2^64 in wrapping i64 arithmetic,
// h 2^24 + l in float64 within 2^27 + 2^-52 |N| of it. In Python:
// reference.raster.pixel_depth (there by long division).
struct SplitN {
    n: i64,
    nf: f64,
}

fn split_n(d: DepthPlane, E: Wide3) -> SplitN {
    let m = 0xffffffli;
    let dz1 = i64(d.dz.y);
    let dz2 = i64(d.dz.z);
    let h = (E.y >> 24u) * dz1 + (E.z >> 24u) * dz2;
    let l = (E.y & m) * dz1 + (E.z & m) * dz2;
    return SplitN((h << 24u) + l, f64(h) * 16777216.0 + f64(l));
}

// D of a pixel centre of a small triangle's box (raster.wgsl's raster_box, its only
// caller): there every |E_k| is below 2 (2^14)^2 = 2^29 (the triangle spans less
// than 2^14 sub-pixels each way, and so do the box's pixel centres from its
// vertices: classify_tri), so |N| is below 2^58: exact in i64, no split. Inside the
// triangle N / A is a convex combination of 0, dZ_1 and dZ_2, at most 2^28 in
// magnitude, so the float64 candidate is within 1 of floor(N / A) and one correction
// each way is enough (column walks start outside and over larger triangles:
// split_n, floor_div).
fn pixel_depth(d: DepthPlane, E: Wide3) -> u32 {
    let n = E.y * i64(d.dz.y) + E.z * i64(d.dz.z);
    var q = i64(floor(f64(n) * d.inv_a));
    let r = n - q * d.A;
    if (r < 0li) {
        q -= 1li;
    } else if (r >= d.A) {
        q += 1li;
    }
    return u32(i64(d.dz.x) + q);
}

// The depths down a column of pixels (compute/tile_column.wgsl), exactly and without
// a product per pixel: N changes by dN = dE_1 dZ_1 + dE_2 dZ_2 (|dE| < 2^33, so
// |dN| < 2^62 is exact) from one pixel to the next, so floor(N / A) and its
// remainder step by floor(dN / A) and its remainder, with one carry.
struct DepthWalk {
    at: QR,
    step: QR,
}

fn depth_walk(d: DepthPlane, E: Wide3, step: Wide3) -> DepthWalk {
    let dn = step.y * i64(d.dz.y) + step.z * i64(d.dz.z);
    let s = split_n(d, E);
    return DepthWalk(floor_div(s.n, s.nf, d), floor_div(dn, f64(dn), d));
}

fn walk_depth(d: DepthPlane, w: DepthWalk) -> u32 {
    return u32(i64(d.dz.x) + w.at.q);
}

fn walk_next(d: DepthPlane, w: DepthWalk) -> DepthWalk {
    var q = w.at.q + w.step.q;
    var r = w.at.r + w.step.r;
    if (r >= d.A) {
        q += 1li;
        r -= d.A;
    }
    return DepthWalk(QR(q, r), w.step);
}
