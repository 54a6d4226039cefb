// Provides the compute rasterizer's geometry module with the float32 raster
// rule (rule_f32.wgsl), 64-bit wide integers and the
// two-pass 32-bit visibility buffer.
// An entry file (gpu_shading/backends/compute/programs.py loads it).
//
// #include compute/wide64.wgsl
// #include compute/vis32.wgsl
// #include compute/rule_f32.wgsl
// #include compute/raster.wgsl
