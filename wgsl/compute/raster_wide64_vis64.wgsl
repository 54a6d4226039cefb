// Provides the compute rasterizer's geometry module with the float32 raster
// rule (rule_f32.wgsl), 64-bit wide integers and the
// one-pass 64-bit visibility buffer (needs shader-int64-atomic-min-max).
// An entry file (gpu_shading/backends/compute/programs.py loads it).
//
// #include compute/wide64.wgsl
// #include compute/vis64.wgsl
// #include compute/rule_f32.wgsl
// #include compute/raster.wgsl
