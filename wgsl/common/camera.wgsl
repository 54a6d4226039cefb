// Provides struct Frame: the per-frame camera uniforms (gpu_shading/camera.py).
// lighting.wgsl's view_vector() takes its eye / orthographic / view_dir fields.
//
// Declares no bindings: a backend binds a Frame as it likes. The layout is mirrored by
// FRAME_DTYPE in gpu_shading/gpu/packing.py (tests/test_packing.py round-trips it).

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
