// Provides a render-pipeline module: screen-space varyings from perspective interpolation,
// colour + triangle-id targets. An entry file (gpu_shading/backends/pipeline.py loads it).
//
// #include pipeline/varyings_screen.wgsl
// #include pipeline/fragment_id.wgsl
