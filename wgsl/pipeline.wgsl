// Provides the render-pipeline backend: its bindings (frame, lights, materials, read by
// lighting_loop.wgsl's shade_point()), vertex inputs and the vertex entry points
// vs_flat, vs_gouraud and vs_phong.
//
// Compose with (gpu_shading/backends/pipeline.py does): lighting.wgsl,
// lighting_loop.wgsl, camera.wgsl, one varyings file -- pipeline_perspective.wgsl,
// pipeline_screen.wgsl or pipeline_screen_linear.wgsl, which provide the same structs
// and functions with different interpolation -- and one fragment file,
// pipeline_fragment_id.wgsl (colour + triangle id, needs the primitive-index feature)
// or pipeline_fragment.wgsl. The lighting overrides specialise the shader per
// gpu_shading.features.FeatureKey.
//
//   flat     de-indexed vertices: every corner carries its face's sample point, face
//            normal and colour, so the vertex stage lights the face once per corner
//            and passes an @interpolate(flat) colour (any provoking vertex is right).
//   gouraud  lighting in the vertex stage, the colour interpolated (lecture 6.4).
//   phong    normal and colour (and, for screen-space interpolation, the world
//            position) interpolated; the fragment stage renormalises the normal and
//            lights the pixel. With perspective-correct interpolation the world
//            position is the surface point seen through the pixel centre, which
//            world_at_fragment() unprojects from the fragment's depth instead.

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> lights: array<Light>;
@group(0) @binding(2) var<storage, read> materials: array<Material>;

// packing.VERTEX_DTYPE
// The flat colour is not interpolated at all, so flat shading needs no varyings file.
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

@vertex
fn vs_flat(v: FlatVertexIn) -> FlatVaryings {
    let color = shade_point(v.sample_point, v.face_normal, v.color, v.material);
    return flat_varyings(clip_position(v.position), color);
}

@vertex
fn vs_gouraud(v: VertexIn) -> GouraudVaryings {
    let color = shade_point(v.position, v.normal, v.color, v.material);
    return gouraud_varyings(clip_position(v.position), color);
}

@vertex
fn vs_phong(v: VertexIn) -> PhongVaryings {
    return phong_varyings(
        clip_position(v.position), v.position, v.normal, v.color, v.material
    );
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

// The Phong fragment colour: renormalise the interpolated normal, light the pixel.
fn phong_color(in: PhongVaryings) -> vec3<f32> {
    let p = phong_inputs(in);
    return shade_point(p.world, safe_normalize(p.normal), p.color, in.material);
}
