// Provides the float32 raster rule of the compute rasterizer, the fallback for adapters
// without shader-f64 or shader-int64 (gpu_shading/backends/compute/programs.py:
// check_rule): the vertex transform, clip-plane distances and crossing points, and
// snapping in float32, and z_ndc interpolated in float32 for the depth test. Its
// coverage is the oracle's given the same snapped vertices; float32 snapping and depth
// may pick another triangle than the oracle's exact rule on a few pixels.
// rule_exact.wgsl provides the same functions, exact.
//
// #include compute/edges.wgsl

alias Real = f32;

// Rule 1 in float32: clip = m (p, 1).
fn transform_point(m: mat4x4<f32>, p: vec3<f32>) -> vec4<f32> {
    return m * vec4<f32>(p, 1.0);
}

// Signed distances of a clip-space point to the six planes of raster rule 2:
// near z >= 0, far z <= w, then x >= -G_x w, x <= G_x w, y >= -G_y w, y <= G_y w.
fn plane_dist(c: vec4<f32>, p: u32, g: vec2<f32>) -> Real {
    switch p {
        case 0u: { return c.z; }
        case 1u: { return c.w - c.z; }
        case 2u: { return c.x + g.x * c.w; }
        case 3u: { return g.x * c.w - c.x; }
        case 4u: { return c.y + g.y * c.w; }
        default: { return g.y * c.w - c.y; }
    }
}

// Where the edge from vi (distance di) to vj (dj) crosses the plane: s = di / (di - dj)
// (for the barycentrics) and the point vi + s (vj - vi).
struct Crossing {
    v: vec4<f32>,
    s: f32,
}

fn crossing(vi: vec4<f32>, vj: vec4<f32>, di: Real, dj: Real) -> Crossing {
    let s = di / (di - dj);
    return Crossing(vi + s * (vj - vi), s);
}

// Perspective divide, viewport and snapping (rules 3-4) in float32:
// x_win = (x/w + 1) W/2, y_win = (1 - y/w) H/2, X = floor(256 x_win + 0.5).
fn snap_xy(c: vec4<f32>, size: vec2<u32>) -> vec2<i32> {
    let half_size = 0.5 * vec2<f32>(size);
    let x_win = (c.x / c.w + 1.0) * half_size.x;
    let y_win = (1.0 - c.y / c.w) * half_size.y;
    return vec2<i32>(floor(vec2<f32>(x_win, y_win) * f32(SUBPIXEL) + 0.5));
}

// What the depth of a pixel needs, read once per invocation.
struct DepthPlane {
    z: vec3<f32>,
    inv_area: f32,
}

// Nothing to store per triangle: the depth is interpolated from ScreenTri.z (Z is
// vertex_depth's, unused).
fn store_depth(r: u32, t: ScreenTri, Z: vec3<i32>, store: bool) -> DepthPlane {
    return DepthPlane(t.z, t.inv_area);
}

// No fixed-point vertex depth in this rule (the depth test interpolates z_ndc).
fn vertex_depth(c: vec4<f32>) -> i32 {
    return 0;
}

// This rule's depth test reads ScreenTri.z.
const DEPTH_FROM_Z: bool = true;

fn depth_plane(r: u32, t: ScreenTri) -> DepthPlane {
    return DepthPlane(t.z, t.inv_area);
}

// The depth-test value of a pixel centre (smaller is nearer): the order of z_ndc
// interpolated in float32 (edges.wgsl screen_depth).
fn pixel_depth(d: DepthPlane, E: Wide3) -> u32 {
    let b = wide3_to_f32(E) * d.inv_area;
    return depth_order(d.z.x + (b.y * (d.z.y - d.z.x) + b.z * (d.z.z - d.z.x)));
}

// The depths down a column of pixels (compute/tile_column.wgsl), each from its edge
// functions as pixel_depth computes it.
struct DepthWalk {
    E: Wide3,
    step: Wide3,
}

fn depth_walk(d: DepthPlane, E: Wide3, step: Wide3) -> DepthWalk {
    return DepthWalk(E, step);
}

fn walk_depth(d: DepthPlane, w: DepthWalk) -> u32 {
    return pixel_depth(d, w.E);
}

fn walk_next(d: DepthPlane, w: DepthWalk) -> DepthWalk {
    return DepthWalk(wide3_add(w.E, w.step), w.step);
}
