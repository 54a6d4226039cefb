// Provides the varyings of pipeline.wgsl with screen-space interpolation (the
// lecture's scanline interpolation: linear in window coordinates, no division by w):
// @interpolate(linear). pipeline_perspective.wgsl is the same with
// @interpolate(perspective); WGSL fixes interpolation per struct member, so the two are
// separate files composed whole (no templating).

// Same in both files: the flat colour is not interpolated at all.
struct FlatVaryings {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(flat) color: vec3<f32>,
}

struct GouraudVaryings {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(linear) color: vec3<f32>,
}

struct PhongVaryings {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(linear) world: vec3<f32>,
    @location(1) @interpolate(linear) normal: vec3<f32>,
    @location(2) @interpolate(linear) color: vec3<f32>,
    // All corners of a face belong to one object: any provoking vertex is right.
    @location(3) @interpolate(flat) material: u32,
}
