// Provides what the render-pipeline stages share whatever their interpolation: the
// flat varyings (a flat colour is not interpolated at all, so flat shading needs no
// varyings file), PhongInputs (what every varyings file's phong_inputs() returns), the
// vertex inputs, clip_position() and world_at_fragment().
//
// #include pipeline/bindings.wgsl
// #include common/camera.wgsl

struct FlatVaryings {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(flat) color: vec3<f32>,
}

fn flat_varyings(clip: vec4<f32>, color: vec3<f32>) -> FlatVaryings {
    return FlatVaryings(clip, color);
}

fn flat_color(in: FlatVaryings) -> vec3<f32> {
    return in.color;
}

// What the Phong fragment stage lights: world position, interpolated normal (not yet
// renormalised) and vertex colour; every varyings file's phong_inputs() returns it.
struct PhongInputs {
    world: vec3<f32>,
    normal: vec3<f32>,
    color: vec3<f32>,
}

// packing.VERTEX_DTYPE
struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec3<f32>,
    @location(3) material: u32,
}

// packing.FLAT_VERTEX_DTYPE
struct FlatVertexIn {
    @location(0) position: vec3<f32>,
    @location(1) sample_point: vec3<f32>,
    @location(2) face_normal: vec3<f32>,
    @location(3) color: vec3<f32>,
    @location(4) material: u32,
}

fn clip_position(P: vec3<f32>) -> vec4<f32> {
    return frame.clip_from_world * vec4<f32>(P, 1.0);
}

// The surface point seen at a fragment (common/camera.wgsl's unproject).
// position: @builtin(position) of the fragment (pixel centre, depth z_ndc).
fn world_at_fragment(position: vec4<f32>) -> vec3<f32> {
    return unproject(frame.gpu_from_clip, frame.viewport, position.xy, position.z);
}
