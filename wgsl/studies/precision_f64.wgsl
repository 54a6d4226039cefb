// Provides the precision study's kernel in f64 (needs shader-f64). An entry file
// (gpu_shading/study.py loads it).
//
// #include studies/real_f64.wgsl
// #include studies/precision.wgsl
