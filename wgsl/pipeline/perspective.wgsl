// Provides a render-pipeline module: perspective-correct varyings,
// one colour target. An entry file (gpu_shading/backends/pipeline.py loads it).
//
// #include pipeline/varyings_perspective.wgsl
// #include pipeline/fragment.wgsl
