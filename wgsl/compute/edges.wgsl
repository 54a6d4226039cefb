// Provides the exact integer edge functions of the compute rasterizer with the
// top-left rule (inside), twice the signed area, and the screen-space barycentrics and
// depth of a pixel centre, on the Wide / Wide3 integers of one of the two
// wide-integer files below (identical results; wide64.wgsl needs shader-int64).
//
// #include compute/common.wgsl
// #include compute/wide32.wgsl | compute/wide64.wgsl

// E_ab(p) = (X_b - X_a)(p_y - Y_a) - (Y_b - Y_a)(p_x - X_a), exact (Wide: 49-bit
// integers from wide64.wgsl or wide32.wgsl): every factor is below
// 2^24 in magnitude, so each product is below 2^48. Edge k starts at vertex
// a = (k + 1) % 3.
fn edge_at(t: ScreenTri, e: Edges, px: i32, py: i32) -> Wide3 {
    let ax = vec3<i32>(t.X.y, t.X.z, t.X.x);
    let ay = vec3<i32>(t.Y.y, t.Y.z, t.Y.x);
    return wide3_mul_sub(e.dX, vec3<i32>(py) - ay, e.dY, vec3<i32>(px) - ax);
}

// The exact change of the edge functions one pixel right (-dY 256) and one pixel down
// (dX 256).
fn edge_step_x(e: Edges) -> Wide3 {
    return wide3_mul_sub(vec3<i32>(0), vec3<i32>(0), e.dY, vec3<i32>(SUBPIXEL));
}

fn edge_step_y(e: Edges) -> Wide3 {
    return wide3_mul_sub(e.dX, vec3<i32>(SUBPIXEL), vec3<i32>(0), vec3<i32>(0));
}

fn inside(E: Wide3, e: Edges) -> bool {
    return all(wide3_nonneg(wide3_add_small(E, e.bias)));
}

// Twice the signed area in window coordinates, exact (reference.signed_area); front
// faces (counter-clockwise in NDC) are negative.
fn twice_area(X: vec3<i32>, Y: vec3<i32>) -> Wide {
    return wide_mul_sub(X.y - X.x, Y.z - Y.x, Y.y - Y.x, X.z - X.x);
}

// Raster rule 5 (reference.orient): the snapped triangle (X, Y) of twice the signed
// area `area` (nonzero) as a ScreenTri of positive area, its vertices taken as
// (0, 2, 1) where the area is negative (FLAG_FLIPPED). Its z and w are the caller's,
// put in the same order by oriented(). Setup (raster.wgsl) and the shade pass, which
// rebuilds an unclipped face's triangle from its vertices, both make it here.
fn screen_tri(X: vec3<i32>, Y: vec3<i32>, area: Wide, key: u32) -> ScreenTri {
    let flip = wide_sign(area) < 0;
    var t: ScreenTri;
    t.X = select(X, X.xzy, flip);
    t.Y = select(Y, Y.xzy, flip);
    t.flags = select(0u, FLAG_FLIPPED, flip);
    t.inv_area = select(1.0, -1.0, flip) / wide_to_f32(area);
    t.key = key;
    return t;
}

// Per-vertex values v of t's triangle in t's vertex order.
fn oriented(t: ScreenTri, v: vec3<f32>) -> vec3<f32> {
    return select(v, v.xzy, (t.flags & FLAG_FLIPPED) != 0u);
}

fn oriented_i(t: ScreenTri, v: vec3<i32>) -> vec3<i32> {
    return select(v, v.xzy, (t.flags & FLAG_FLIPPED) != 0u);
}

// Screen-space barycentrics of the pixel centre: b_k = E_k / area, as
// reference.rasterize computes them (there in float64).
fn screen_bary(t: ScreenTri, E: Wide3) -> vec3<f32> {
    return wide3_to_f32(E) * t.inv_area;
}

// z_ndc interpolated linearly in screen space (raster rule 7). Written relative to
// vertex 0 so that a triangle of constant depth gets exactly that depth.
fn screen_depth(t: ScreenTri, E: Wide3) -> f32 {
    let b = screen_bary(t, E);
    return t.z.x + (b.y * (t.z.y - t.z.x) + b.z * (t.z.z - t.z.x));
}
