// Provides the varyings of the render pipeline (pipeline/shading.wgsl) with
// perspective-correct interpolation (attribute / w and 1 / w interpolated linearly on
// screen): @interpolate(perspective).
//
// Every varyings file (this one, varyings_screen.wgsl, varyings_screen_linear.wgsl)
// defines the same two varyings structs and the same four functions, so
// pipeline/shading.wgsl works with any of them: *_varyings() builds the struct in the
// vertex stage, gouraud_color() / phong_inputs() read it back in the fragment stage
// (flat shading, whose colour is not interpolated, lives in pipeline/common.wgsl).
// WGSL fixes interpolation per struct member, hence whole files rather than templating.
//
// #include pipeline/common.wgsl

struct GouraudVaryings {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(perspective) color: vec3<f32>,
}

// No world position: the fragment stage unprojects it (world_at_fragment in
// pipeline/common.wgsl), which is the perspective-correct surface point without float32
// cancellation.
struct PhongVaryings {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(perspective) normal: vec3<f32>,
    @location(1) @interpolate(perspective) color: vec3<f32>,
    // All corners of a face belong to one object: any provoking vertex is right.
    @location(2) @interpolate(flat) material: u32,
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
    return PhongVaryings(clip, normal, color, material);
}

fn phong_inputs(in: PhongVaryings) -> PhongInputs {
    return PhongInputs(world_at_fragment(in.clip), in.normal, in.color);
}
