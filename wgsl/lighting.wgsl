// Provides the local illumination model (lecture 6.2-6.3); filled in by the foundation.
fn saturate3(c: vec3<f32>) -> vec3<f32> { return clamp(c, vec3<f32>(0.0), vec3<f32>(1.0)); }
