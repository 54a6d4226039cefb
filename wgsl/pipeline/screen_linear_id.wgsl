// Provides a render-pipeline module: screen-space varyings by @interpolate(linear),
// colour + triangle-id targets. An entry file (gpu_shading/backends/pipeline.py loads it).
//
// #include pipeline/varyings_screen_linear.wgsl
// #include pipeline/fragment_id.wgsl
