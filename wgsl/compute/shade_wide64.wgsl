// Provides the compute backend's shading module with 64-bit wide integers (needs shader-int64).
// An entry file (gpu_shading/backends/compute/programs.py loads it).
//
// #include compute/wide64.wgsl
// #include compute/shade.wgsl
