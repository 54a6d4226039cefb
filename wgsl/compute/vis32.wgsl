// Provides vis_write for the 32-bit two-pass visibility buffer (adapters without
// 64-bit atomics). Two u32 words per pixel, laid out like the 64-bit value of
// vis64.wgsl read as vec2<u32>: word 2p + 1 = ~depth (the raster rule's depth-test
// value), word 2p = ~key.
// Pass 0 (VIS_PASS = 0) keeps the nearest depth with atomicMax; pass 1 re-rasterizes
// and, where a fragment's depth equals the stored one, keeps the lowest key. Ties go
// to the lowest key, exactly as in the one-pass 64-bit path.
//
// raster.wgsl calls it. Declares binding 13 of raster_bindings.wgsl's table, whose type
// is the variant.
//
// #include compute/common.wgsl

@group(0) @binding(13) var<storage, read_write> vis: array<atomic<u32>>;

override VIS_PASS: u32 = 0u;

fn vis_write(pix: u32, depth: u32, key: u32) {
    let d = ~depth;
    if (VIS_PASS == 0u) {
        if (d > atomicLoad(&vis[2u * pix + 1u])) {
            atomicMax(&vis[2u * pix + 1u], d);
        }
    } else if (atomicLoad(&vis[2u * pix + 1u]) == d) {
        atomicMax(&vis[2u * pix], ~key);
    }
}
