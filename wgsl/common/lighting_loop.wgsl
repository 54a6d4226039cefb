// Provides shade_point(): the light loop of gpu_shading.lighting.shade for one surface
// point (an unlit material: its colour, no loop), shared by both GPU backends, and its
// specialisation overrides GENERAL,
// N_AMBIENT, N_DIRECTIONAL, N_POINT, N_SPOT and ONE_MATERIAL
// (gpu_shading.features.FeatureKey).
//
// It reads the module-scope binding `frame: Frame` and the light and material tables,
// through `light_at(i)` and `material_at(i)`, from the bindings file of the backend it
// runs in, named below as alternatives: WGSL cannot pass a storage array to a function
// (naga rejects storage pointer arguments), and each backend numbers its bindings and
// keeps its tables its own way (the compute backend in uniform buffers where they fit).
//
// #include common/lighting.wgsl
// #include common/camera.wgsl
// #include pipeline/bindings.wgsl | compute/shade_bindings.wgsl
//
// The host packs the lights grouped by kind -- ambient, directional, point, spot, scene
// order within a kind (features.shader_lights) -- for both paths, so both sum the same
// terms in the same order:
//
//   GENERAL = true   (the default) one loop over frame.n_lights lights with a switch on
//                    Light.kind (light_contribution): any number of lights of any kind,
//                    every term compiled in, the uniforms decide.
//   GENERAL = false  one loop per kind with its count fixed when the pipeline is made:
//                    a kind the scene lacks is a loop of zero iterations, compiled out,
//                    and the switch is gone. This matters most on llvmpipe, which runs
//                    every branch of a SIMD group, taken or not: the general loop pays
//                    for all three kinds at every light.

override GENERAL: bool = true;
override N_AMBIENT: u32 = 0u;
override N_DIRECTIONAL: u32 = 0u;
override N_POINT: u32 = 0u;
override N_SPOT: u32 = 0u;
// true: every object of the scene has the same material (FeatureKey.one_material), so
// shade_point reads entry 0 whatever index it is given, and the callers need not
// load a per-face or per-vertex index at all. On llvmpipe a table entry at an index
// that is the same for every lane is loaded once for the SIMD group instead of lane
// by lane, and the arithmetic on its fields is done once too (measured on the dense
// scene's shade pass: docs/performance.md, "Figures behind the code").
override ONE_MATERIAL: bool = false;

// Mirrors gpu_shading.lighting.shade for one point: the sum over the lights (grouped by
// kind, which changes only the float32 rounding of the sum), one clamp at the end.
// P: position (camera-relative, like the lights); N: unit normal or zero; color: the
// vertex colour; material: index into materials (ignored with ONE_MATERIAL).
fn shade_point(P: vec3<f32>, N: vec3<f32>, color: vec3<f32>, material: u32)
    -> vec3<f32> {
    let m = material_at(select(material, 0u, ONE_MATERIAL));
    let V = view_vector(P, frame.eye, frame.orthographic, frame.view_dir);
    let ka = vertex_colored(m.ka, m, color);
    let kd = vertex_colored(m.kd, m, color);
    if (UNLIT_MODEL && m.model == MODEL_UNLIT) {
        return shade_clamp(kd);  // no light reaches an unlit material
    }
    var I = vec3<f32>(0.0);
    if (GENERAL) {
        for (var l = 0u; l < frame.n_lights; l++) {
            let light = light_at(l);
            if (light.kind == LIGHT_AMBIENT) {
                I += ambient_term(light, ka);
            } else {
                I += light_contribution(light, P, N, V, m, kd);
            }
        }
        return shade_clamp(I);
    }
    var l = 0u;
    for (var i = 0u; i < N_AMBIENT; i++) {
        I += ambient_term(light_at(l), ka);
        l++;
    }
    for (var i = 0u; i < N_DIRECTIONAL; i++) {
        I += directional_contribution(light_at(l), N, V, m, kd);
        l++;
    }
    for (var i = 0u; i < N_POINT; i++) {
        I += point_contribution(light_at(l), P, N, V, m, kd);
        l++;
    }
    for (var i = 0u; i < N_SPOT; i++) {
        I += spot_contribution(light_at(l), P, N, V, m, kd);
        l++;
    }
    return shade_clamp(I);
}
