// Provides a render-pipeline module: screen-space varyings from perspective interpolation,
// one colour target. An entry file (gpu_shading/backends/pipeline.py loads it).
//
// #include pipeline/varyings_screen.wgsl
// #include pipeline/fragment.wgsl
