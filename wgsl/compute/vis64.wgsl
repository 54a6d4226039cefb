// Provides vis_write for the 64-bit visibility buffer: one atomicMax per covered pixel
// on (~depth << 32 | ~key), so the largest value is the nearest depth and, among equal
// depths, the lowest triangle key. depth is the raster rule's depth-test value,
// smaller is nearer: depth_order(z_ndc) in rule_f32.wgsl, the fixed-point depth D in
// rule_exact.wgsl. The buffer is cleared to 0 (= empty).
// Needs the adapter feature shader-int64-atomic-min-max.
//
// raster.wgsl calls it. Declares binding 13 of raster_bindings.wgsl's table, whose type
// is the variant.
//
// #include compute/common.wgsl
// #include compute/vis64_key.wgsl

@group(0) @binding(13) var<storage, read_write> vis: array<atomic<u64>>;

// 0: this module writes the whole key in one pass (vis32.wgsl needs two).
override VIS_PASS: u32 = 0u;

fn vis_write(pix: u32, depth: u32, key: u32) {
    // One locked read-modify-write, without a plain load first: llvmpipe runs each
    // storage access as a loop over the SIMD group's lanes, each about as dear as the
    // other on AMD Zen 3, so the load that let losing writes skip the max cost more
    // than it saved there (setup 9-15 % slower: docs/performance.md, "What llvmpipe
    // charges"; the fifth round measured the opposite on an Intel Xeon).
    atomicMax(&vis[pix], vis_value(depth, key));
}
