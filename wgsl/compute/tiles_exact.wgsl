// Provides the compute rasterizer's owned-tile module (tiles.wgsl) with the exact
// raster rule (needs shader-f64 and shader-int64).
// An entry file (gpu_shading/backends/compute/programs.py loads it).
//
// #include compute/rule_exact.wgsl
// #include compute/tiles.wgsl
