// Provides the varyings of the render pipeline (pipeline/shading.wgsl) with
// screen-space interpolation (the lecture's scanline interpolation, linear in window
// coordinates), built from perspective-correct interpolation: pass a w and w itself,
// divide per fragment.
//
// With screen-space barycentrics b_i, perspective interpolation of a_i w_i gives
// sum(b_i a_i) / sum(b_i / w_i), and of w_i gives 1 / sum(b_i / w_i); their ratio is
// sum(b_i a_i), exactly the screen-space interpolation of the original triangle, also
// where the driver clips it (clipping is exact for perspective attributes).
// Why not @interpolate(linear) (varyings_screen_linear.wgsl): lavapipe (Mesa 22.3)
// returns NaN for linear varyings of triangles its guard-band clipper cuts.
// Division: w >= near > 0 for every fragment that survives near-plane clipping.
//
// Same structs' names and functions as varyings_perspective.wgsl (see there).
//
// #include pipeline/common.wgsl

struct GouraudVaryings {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(perspective) color_w: vec3<f32>,
    @location(1) @interpolate(perspective) w: f32,
}

struct PhongVaryings {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(perspective) world_w: vec3<f32>,
    @location(1) @interpolate(perspective) normal_w: vec3<f32>,
    @location(2) @interpolate(perspective) color_w: vec3<f32>,
    @location(3) @interpolate(perspective) w: f32,
    // All corners of a face belong to one object: any provoking vertex is right.
    @location(4) @interpolate(flat) material: u32,
}

fn gouraud_varyings(clip: vec4<f32>, color: vec3<f32>) -> GouraudVaryings {
    return GouraudVaryings(clip, color * clip.w, clip.w);
}

fn gouraud_color(in: GouraudVaryings) -> vec3<f32> {
    return in.color_w / in.w;
}

fn phong_varyings(
    clip: vec4<f32>, world: vec3<f32>, normal: vec3<f32>, color: vec3<f32>,
    material: u32
) -> PhongVaryings {
    let w = clip.w;
    return PhongVaryings(clip, world * w, normal * w, color * w, w, material);
}

fn phong_inputs(in: PhongVaryings) -> PhongInputs {
    return PhongInputs(in.world_w / in.w, in.normal_w / in.w, in.color_w / in.w);
}
