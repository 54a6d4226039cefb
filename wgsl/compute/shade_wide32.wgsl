// Provides the compute backend's shading module with 32-bit wide integers (pairs of i32, any adapter).
// An entry file (gpu_shading/backends/compute/programs.py loads it).
//
// #include compute/wide32.wgsl
// #include compute/shade.wgsl
