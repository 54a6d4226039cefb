// Provides a render-pipeline module: screen-space varyings by @interpolate(linear),
// one colour target. An entry file (gpu_shading/backends/pipeline.py loads it).
//
// #include pipeline/varyings_screen_linear.wgsl
// #include pipeline/fragment.wgsl
