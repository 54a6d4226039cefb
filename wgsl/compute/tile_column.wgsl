// Provides the rasterization of one (triangle, tile) item that the two tile passes
// share (raster.wgsl's raster_tiles writes each covered pixel with an atomic,
// tiles.wgsl's raster_owned keeps the nearest in registers): the column of TILE_ROWS
// pixels of a 16 x 16 tile that one invocation covers, its edge functions stepped
// exactly from row to row.
//
// #include compute/raster_bindings.wgsl
// #include compute/rule_f32.wgsl | compute/rule_exact.wgsl

// Each invocation covers one column of TILE_ROWS pixels, so that the per-item set-up
// is shared by TILE_ROWS pixels. llvmpipe runs a workgroup as SIMD groups of 8 and
// recomputes the set-up for each; the host picks 16 rows (2 groups per tile) there
// and 1 row (256 invocations per tile) on hardware GPUs.
override TILE_ROWS: u32 = 1u;

// Invocation lid's column of tile `at` (tx | ty << 16): its x and first row y0.
fn column_origin(at: u32, lid: u32) -> vec2<i32> {
    let x = i32(at & 0xffffu) * TILE + i32(lid % u32(TILE));
    let y0 = i32(at >> 16u) * TILE + i32(lid / u32(TILE) * TILE_ROWS);
    return vec2<i32>(x, y0);
}

// One triangle's walk down the column from pixel (x, y0): its edge functions and
// depth stepped exactly from row to row (column_next).
struct Column {
    t: ScreenTri,
    e: Edges,
    d: DepthPlane,
    b: PixelBox,
    in_x: bool,
    E: Wide3,
    step: Wide3,
    depth: DepthWalk,
}

// r: the triangle's record (raster.wgsl's large list and items carry it).
fn column_start(r: u32, x: i32, y0: i32) -> Column {
    let t = tris[r];
    let b = pixel_box(t, P.r.width, P.r.height);
    let e = tri_edges(t);
    let d = depth_plane(r, t);
    let E = edge_at(t, e, pixel_centre(x), pixel_centre(y0));
    let step = edge_step_y(e);
    return Column(t, e, d, b, x >= b.x0 && x <= b.x1, E, step, depth_walk(d, E, step));
}

// Whether the triangle covers the column's current pixel, in row y.
fn column_covers(c: Column, y: i32) -> bool {
    return c.in_x && y >= c.b.y0 && y <= c.b.y1 && inside(c.E, c.e);
}

// The current pixel's depth-test value (the rule file's pixel_depth).
fn column_depth(c: Column) -> u32 {
    return walk_depth(c.d, c.depth);
}

fn column_next(c: Column) -> Column {
    var n = c;
    n.E = wide3_add(c.E, c.step);
    n.depth = walk_next(c.d, c.depth);
    return n;
}
