// Provides raster_owned, the large-triangle pass of the one-pass 64-bit visibility
// scheme (gpu_shading/backends/compute/raster.py runs it between raster.wgsl's
// bin_large and raster_tiles): one workgroup per tile that bin_large listed, owning the
// tile's pixels. Each invocation reads its column of the visibility buffer once, keeps
// the largest vis_value over the tile's listed triangles in registers and writes it
// back once: no atomics (llvmpipe runs atomics lane by lane; the atomic write per
// covered pixel was most of raster_tiles' time). No other invocation touches these
// pixels in this pass: setup wrote the small triangles before, raster_tiles writes the
// items beyond OWNED_MAX after.
//
// Declares binding 13 of raster_bindings.wgsl's table as plain u64 (vis64.wgsl
// declares it atomic for the other passes). An entry file picks the rule
// (tiles_exact.wgsl); this file alone has the float32 one.
//
// #include compute/wide64.wgsl
// #include compute/vis64_key.wgsl
// #include compute/tile_column.wgsl

@group(0) @binding(13) var<storage, read_write> vis: array<u64>;

// As in raster.wgsl: bin_large lists at most OWNED_MAX items per tile.
override OWNED_MAX: u32 = 2048u;
// Test mode: count every covered pixel of every triangle (raster.wgsl's COUNT_HITS).
override COUNT_HITS: bool = false;

@compute @workgroup_size(256u / TILE_ROWS)
fn raster_owned(@builtin(local_invocation_index) lid: u32,
                @builtin(workgroup_id) wid: vec3<u32>,
                @builtin(num_workgroups) nwg: vec3<u32>) {
    let ti = wid.x + wid.y * nwg.x;
    if (ti >= atomicLoad(&counters[C_TILES])) {
        return;
    }
    let tile = tile_list[ti];
    let o = column_origin((tile % P.r.tiles_x) | ((tile / P.r.tiles_x) << 16u), lid);
    let in_x = o.x < i32(P.r.width);
    var best: array<u64, 16>;
    for (var r = 0u; r < TILE_ROWS; r++) {
        let y = o.y + i32(r);
        if (in_x && y < i32(P.r.height)) {
            best[r] = vis[u32(y) * P.r.width + u32(o.x)];
        }
    }
    // The list holds at most OWNED_MAX items; the bound also ends a list that a frame
    // whose items overflowed left inconsistent (the host renders it again).
    var k = atomicLoad(&tile_head[tile]);
    for (var n = 0u; n < OWNED_MAX && k != 0u && k <= P.r.item_capacity; n++) {
        let item = items[k - 1u];
        k = item.z;
        var c = column_start(item.x, o.x, o.y);
        for (var r = 0u; r < TILE_ROWS; r++) {
            let y = o.y + i32(r);
            if (column_covers(c, y)) {
                best[r] = max(best[r], vis_value(column_depth(c), c.t.key));
                if (COUNT_HITS) {
                    atomicAdd(&hits[u32(y) * P.r.width + u32(o.x)], 1u);
                }
            }
            c = column_next(c);
        }
    }
    for (var r = 0u; r < TILE_ROWS; r++) {
        let y = o.y + i32(r);
        if (in_x && y < i32(P.r.height)) {
            vis[u32(y) * P.r.width + u32(o.x)] = best[r];
        }
    }
}
