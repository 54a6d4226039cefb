// Provides a render-pipeline module: perspective-correct varyings,
// colour + triangle-id targets. An entry file (gpu_shading/backends/pipeline.py loads it).
//
// #include pipeline/varyings_perspective.wgsl
// #include pipeline/fragment_id.wgsl
