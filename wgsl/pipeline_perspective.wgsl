// Provides the varyings of pipeline.wgsl with perspective-correct interpolation
// (attribute / w and 1 / w interpolated linearly on screen): @interpolate(perspective).
// pipeline_screen.wgsl is the same with @interpolate(linear). WGSL fixes interpolation
// per struct member, so the two are separate files composed whole (no templating).

// Same in both files: the flat colour is not interpolated at all.
struct FlatVaryings {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(flat) color: vec3<f32>,
}

struct GouraudVaryings {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(perspective) color: vec3<f32>,
}

struct PhongVaryings {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(perspective) world: vec3<f32>,
    @location(1) @interpolate(perspective) normal: vec3<f32>,
    @location(2) @interpolate(perspective) color: vec3<f32>,
    // All corners of a face belong to one object: any provoking vertex is right.
    @location(3) @interpolate(flat) material: u32,
}
