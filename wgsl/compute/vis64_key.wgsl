// Provides vis_value: a fragment's value in the 64-bit visibility buffer,
// ~depth << 32 | ~key, so that the largest value is the nearest depth and, among equal
// depths, the lowest triangle key (vis64.wgsl keeps the largest with atomicMax,
// tiles.wgsl in registers). depth is the raster rule's depth-test value, smaller is
// nearer; 0 is an empty pixel. Needs shader-int64.

fn vis_value(depth: u32, key: u32) -> u64 {
    return (u64(~depth) << 32u) | u64(~key);
}
