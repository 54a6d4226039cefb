// Provides the fragment entry points fs_flat, fs_gouraud and fs_phong writing one
// target: linear colour with alpha = 1, so alpha is the coverage mask (cleared to 0).
// fragment_id.wgsl adds the triangle id where primitive-index is available.
//
// #include pipeline/shading.wgsl

@fragment
fn fs_flat(in: FlatVaryings) -> @location(0) vec4<f32> {
    return vec4<f32>(flat_color(in), 1.0);
}

@fragment
fn fs_gouraud(in: GouraudVaryings) -> @location(0) vec4<f32> {
    return vec4<f32>(gouraud_color(in), 1.0);
}

@fragment
fn fs_phong(in: PhongVaryings) -> @location(0) vec4<f32> {
    return vec4<f32>(phong_color(in), 1.0);
}
