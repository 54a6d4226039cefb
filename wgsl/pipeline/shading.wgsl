// Provides the lighting stages of the render-pipeline backend
// (gpu_shading/backends/pipeline.py): the vertex entry points vs_flat, vs_gouraud and
// vs_phong and the Phong fragment colour phong_color(). The lighting overrides
// specialise them per gpu_shading.features.FeatureKey.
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
//
// The varyings files below provide the same structs and functions with different
// interpolation; a module's entry file (pipeline/perspective.wgsl, ...) picks one.
//
// #include pipeline/bindings.wgsl
// #include common/lighting_loop.wgsl
// #include pipeline/common.wgsl
// #include pipeline/varyings_perspective.wgsl | pipeline/varyings_screen.wgsl | pipeline/varyings_screen_linear.wgsl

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

// The Phong fragment colour: renormalise the interpolated normal, light the pixel.
fn phong_color(in: PhongVaryings) -> vec3<f32> {
    let p = phong_inputs(in);
    return shade_point(p.world, safe_normalize(p.normal), p.color, in.material);
}
