// Provides struct Frame: the per-frame camera uniforms (gpu_shading/camera.py), and
// unproject(): the surface point seen at a pixel centre, for both GPU backends.
// lighting.wgsl's view_vector() takes its eye / orthographic / view_dir fields.
//
// Declares no bindings: a backend binds a Frame as it likes. The layout is mirrored by
// FRAME_DTYPE in gpu_shading/gpu/packing.py (tests/gpu/test_packing.py round-trips it).

struct Frame {
    // column-major, as WGSL stores matrices (packing.pack_frame transposes).
    clip_from_world: mat4x4<f32>,
    eye: vec3<f32>,
    orthographic: u32,   // 1: the viewer is at infinity in direction view_dir
    view_dir: vec3<f32>, // unit, from the target towards the eye
    n_lights: u32,
    viewport: vec2<f32>, // output width, height in pixels
    // inverse of clip_from_world (float64 inverse, then cast): unprojects a fragment.
    gpu_from_clip: mat4x4<f32>,
}

// The surface point seen at a pixel centre (window coordinates, row 0 on top) with
// depth z_ndc: the centre's ray unprojected with the float64-inverted camera matrix.
// Perspective-correct interpolation of the corners gives the same point in exact
// arithmetic, but in float32 it cancels catastrophically on huge triangles (corners at
// 1e6 units put a point 3 units from the eye 0.06 units off); unprojecting stays within
// ~1e-5 units (1 - z_ndc resolved to 3e-6 relative) at any triangle size.
fn unproject(
    gpu_from_clip: mat4x4<f32>, viewport: vec2<f32>, pixel: vec2<f32>, z_ndc: f32
) -> vec3<f32> {
    let ndc = vec4<f32>(
        2.0 * pixel.x / viewport.x - 1.0,
        1.0 - 2.0 * pixel.y / viewport.y,
        z_ndc,
        1.0,
    );
    let p = gpu_from_clip * ndc;
    // p.w = 1 / w_clip > 0 for every point that survived near-plane clipping.
    return p.xyz / p.w;
}
