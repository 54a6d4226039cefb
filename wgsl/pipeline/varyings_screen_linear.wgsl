// Provides the varyings of the render pipeline (pipeline/shading.wgsl) with
// screen-space interpolation (the lecture's scanline interpolation, linear in window
// coordinates) by the WGSL builtin: @interpolate(linear).
//
// Not the default for shading.interpolation = "screen" (varyings_screen.wgsl is):
// lavapipe (Mesa 22.3) returns NaN for linear varyings of triangles its guard-band
// clipper cuts (vertices a few viewports off screen); select this file with
// Renderer("pipeline", screen_varyings="linear") where the driver handles them.
//
// Same structs' names and functions as varyings_perspective.wgsl (see there).
//
// #include pipeline/common.wgsl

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

fn gouraud_varyings(clip: vec4<f32>, color: vec3<f32>) -> GouraudVaryings {
    return GouraudVaryings(clip, color);
}

fn gouraud_color(in: GouraudVaryings) -> vec3<f32> {
    return in.color;
}

fn phong_varyings(
    clip: vec4<f32>, world: vec3<f32>, normal: vec3<f32>, color: vec3<f32>,
    material: u32
) -> PhongVaryings {
    return PhongVaryings(clip, world, normal, color, material);
}

fn phong_inputs(in: PhongVaryings) -> PhongInputs {
    return PhongInputs(in.world, in.normal, in.color);
}
