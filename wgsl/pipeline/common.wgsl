// Provides what the render-pipeline stages share whatever their interpolation: the
// flat varyings (a flat colour is not interpolated at all, so flat shading needs no
// varyings file), PhongInputs (what every varyings file's phong_inputs() returns), the
// vertex inputs, clip_position() and world_at_fragment().
//
// #include pipeline/bindings.wgsl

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

// The surface point seen at a fragment: the pixel centre's ray at the fragment's depth,
// unprojected with the float64-inverted camera matrix. Perspective-correct
// interpolation of the world position gives the same point in exact arithmetic, but in
// float32 it cancels catastrophically on huge triangles (corners at 1e6 units put a
// point 3 units from the eye 0.06 units off); unprojecting stays within ~1e-5 units
// (1 - z_ndc resolved to 3e-6 relative) at any triangle size.
// position: @builtin(position) of the fragment (pixel centre, depth z_ndc).
fn world_at_fragment(position: vec4<f32>) -> vec3<f32> {
    let ndc = vec4<f32>(
        2.0 * position.x / frame.viewport.x - 1.0,
        1.0 - 2.0 * position.y / frame.viewport.y,
        position.z,
        1.0,
    );
    let p = frame.gpu_from_clip * ndc;
    // p.w = 1 / w_clip > 0 for every fragment that survived near-plane clipping.
    return p.xyz / p.w;
}
