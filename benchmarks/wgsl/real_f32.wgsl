// Provides the scalar type `real` = f32 (and `real3`) of the precision study's kernel
// (precision.wgsl, benchmarks.precision).

alias real = f32;
alias real3 = vec3<f32>;
