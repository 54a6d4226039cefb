// Provides the scalar type `real` = f64 (and `real3`) of the precision study's kernel
// (precision.wgsl, benchmarks.precision). Needs the device feature
// `shader-f64`.

alias real = f64;
alias real3 = vec3<f64>;
