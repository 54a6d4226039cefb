// Provides the fragment entry points fs_flat, fs_gouraud and fs_phong writing two
// targets: linear colour with alpha = 1 (alpha is the coverage mask, cleared to 0) and
// the triangle id from @builtin(primitive_index) (r32uint, cleared to 0xffffffff). One
// indexed draw covers every object, or consecutive parts of it
// (gpu_shading/backends/pipeline.py DRAW_PART), each counting its primitives from 0:
// the id is the part's first face plus the primitive index, DrawData's face index.
// Needs the primitive-index feature; gpu_shading.gpu.shaders.load moves its enable
// directive before every declaration of the module, where WGSL wants it.
//
// #include pipeline/shading.wgsl

enable primitive_index;

// The draw's first face (the host writes it before each part's submission).
struct DrawPart {
    first_face: u32,
}

@group(0) @binding(3) var<uniform> draw_part: DrawPart;

struct FragmentOut {
    @location(0) color: vec4<f32>,
    @location(1) triangle: u32,
}

@fragment
fn fs_flat(in: FlatVaryings, @builtin(primitive_index) prim: u32) -> FragmentOut {
    return FragmentOut(vec4<f32>(flat_color(in), 1.0), draw_part.first_face + prim);
}

@fragment
fn fs_gouraud(in: GouraudVaryings, @builtin(primitive_index) prim: u32) -> FragmentOut {
    return FragmentOut(vec4<f32>(gouraud_color(in), 1.0), draw_part.first_face + prim);
}

@fragment
fn fs_phong(in: PhongVaryings, @builtin(primitive_index) prim: u32) -> FragmentOut {
    return FragmentOut(vec4<f32>(phong_color(in), 1.0), draw_part.first_face + prim);
}
