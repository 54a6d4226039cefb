// Provides the render-pipeline backend's bindings (group 0, the layout
// gpu_shading/backends/pipeline.py creates): the per-frame camera uniforms and the
// light and material tables that common/lighting_loop.wgsl's shade_point() reads.
//
// #include common/camera.wgsl
// #include common/lighting.wgsl

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> lights: array<Light>;
@group(0) @binding(2) var<storage, read> materials: array<Material>;

// The tables as common/lighting_loop.wgsl reads them. (Uniform buffers, as the compute
// backend has them, made this backend's frames slower on lavapipe:
// docs/performance.md, "Figures behind the code".)
fn light_at(i: u32) -> Light {
    return lights[i];
}

fn material_at(i: u32) -> Material {
    return materials[i];
}
