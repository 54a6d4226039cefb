// Provides the precision study's kernel in f64 (needs shader-f64). An entry file
// (benchmarks/precision.py loads it).
//
// #include real_f64.wgsl
// #include precision.wgsl
