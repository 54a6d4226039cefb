// Provides the precision study's kernel in f32. An entry file
// (gpu_shading/study.py loads it).
//
// #include studies/real_f32.wgsl
// #include studies/precision.wgsl
