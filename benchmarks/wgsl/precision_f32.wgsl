// Provides the precision study's kernel in f32. An entry file
// (benchmarks/precision.py loads it).
//
// #include real_f32.wgsl
// #include precision.wgsl
