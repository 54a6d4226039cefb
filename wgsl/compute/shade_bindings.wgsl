// Provides the bindings of the compute backend's shading passes (shade.wgsl and
// gather.wgsl; Shade in gpu_shading/backends/compute/bindings.py) and their uniform
// Shade, among them the frame, lights and materials that common/lighting_loop.wgsl's
// shade_point() reads.
//
// #include common/camera.wgsl
// #include common/lighting.wgsl
// #include compute/common.wgsl

// One chunk of the mesh (compute.py): faces [face_base, face_base + n_faces) and the
// vertices they use, indexed locally in every per-face and per-vertex binding below.
// Each chunk shades the listed pixels its faces won (gather writes the background).
// An unsplit mesh is one chunk with face_base 0.
struct Shade {
    width: u32,
    height: u32,
    n_faces: u32,
    n_vertices: u32,
    background: vec3<f32>,   // linear, clamped to [0, 1] on the host
    face_base: u32,
    background_rgba8: u32,   // the background's 8-bit pixel (gamma applied)
}

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<uniform> S: Shade;
// The raster stage's visibility buffer (vis64.wgsl, vis32.wgsl), copied by the host
// into a texture: two words a pixel, texel_at(pixel); read through vis_low.
@group(0) @binding(2) var vis: texture_2d<u32>;
// The raster stage's records of the triangles it stored (raster.wgsl fan_record): the
// clipped fans' first, then large triangles' (an unclipped face's triangle is rebuilt
// from `screen`: face_tri).
@group(0) @binding(3) var<storage, read> tris: array<ScreenTri>;
// The raster stage's snapped vertices and their vert_z (raster_bindings.wgsl
// screen_in, vert_z_in: textures, common.wgsl texel_at).
@group(0) @binding(25) var screen: texture_2d<u32>;
@group(0) @binding(26) var vert_z: texture_2d<i32>;
@group(0) @binding(4) var<storage, read> clip_bary: array<ClipBary>;
@group(0) @binding(5) var<storage, read> slot0: array<u32>;
// Per face f, its corners and f: (i0, i1, i2, f), a texture (raster_bindings.wgsl).
@group(0) @binding(6) var faces: texture_2d<u32>;
// Positions, lights and Frame.eye are relative to the eye (camera-relative).
// The raster stage's positions (raster_bindings.wgsl): a texture.
@group(0) @binding(7) var positions: texture_2d<f32>;
// Per vertex: normal, colour (x, y, z, 0); per face: its normal. Textures
// (common.wgsl texel_at), read through normal_at, color_at, face_normal_at.
@group(0) @binding(8) var normals: texture_2d<f32>;
@group(0) @binding(9) var colors: texture_2d<f32>;
@group(0) @binding(10) var<storage, read> vertex_material: array<u32>;
@group(0) @binding(11) var face_normals: texture_2d<f32>;
@group(0) @binding(12) var<storage, read> face_material: array<u32>;
// The material and light tables: in uniform buffers of TABLE_SIZE entries where both
// fit (TABLES = 0), else in storage buffers (TABLES = 1; the other pair is bound to
// placeholders). llvmpipe loads storage data lane by lane, uniform data once for the
// SIMD group, so the large-triangle shade pass is faster with the tables in uniform
// buffers (docs/performance.md, "Figures behind the code").
const TABLE_SIZE: u32 = 1024u;  // 64 KiB of 64-byte entries: WebGPU's least limit
override TABLES: u32 = 0u;
@group(0) @binding(13) var<uniform> materials: array<Material, TABLE_SIZE>;
@group(0) @binding(14) var<uniform> lights: array<Light, TABLE_SIZE>;
@group(0) @binding(23) var<storage, read> materials_big: array<Material>;
@group(0) @binding(24) var<storage, read> lights_big: array<Light>;

fn light_at(i: u32) -> Light {
    if (TABLES == 0u) {
        return lights[i];
    }
    return lights_big[i];
}

fn material_at(i: u32) -> Material {
    if (TABLES == 0u) {
        return materials[i];
    }
    return materials_big[i];
}
// The illumination model's result where it is evaluated less often than per pixel:
// per vertex (Gouraud, light_vertices) or per face (flat, light_faces).
@group(0) @binding(15) var<storage, read_write> lit: array<vec4<f32>>;
// The same, copied by the host after the light pass, for the shade pass (lit_at).
@group(0) @binding(27) var lit_in: texture_2d<f32>;
// color.gamma_lut, [3, 256] (entry i in lut[i / 4][i % 4]: a uniform array's stride is
// 16 bytes); a placeholder when GAMMA_LUT is false. Uniform rather than storage for the
// same reason as the tables (docs/performance.md, "Figures behind the code").
@group(0) @binding(16) var<uniform> lut: array<vec4<u32>, 192>;
// RGBA8 per pixel (the per-pixel path of a split mesh; pack_rgb packs it).
@group(0) @binding(17) var<storage, read_write> image: array<u32>;
@group(0) @binding(18) var<storage, read_write> linear_out: array<vec4<f32>>;
@group(0) @binding(19) var<storage, read_write> bary_out: array<vec4<f32>>;
// The covered pixels (their indices), or with QUADS the quads that hold one (quad q:
// pixels 4q .. 4q + 3), listed by gather for the shade pass, and their number (word 0).
@group(0) @binding(20) var<storage, read_write> pixels: array<u32>;
@group(0) @binding(21) var<storage, read_write> pix_count: array<atomic<u32>>;
// The image as packed RGB8, 3 bytes a pixel: written by pack_rgb (per-pixel path), or
// by gather and shade_quads (QUADS).
@group(0) @binding(22) var<storage, read_write> rgb_out: array<u32>;
// Face f's corners; vertex v as the raster stage snapped it, and its vert_z entry.
fn face_corners(f: u32) -> vec3<u32> {
    return textureLoad(faces, texel_at(f), 0).xyz;
}

fn snapped(v: u32) -> ScreenVertex {
    return screen_vertex(textureLoad(screen, texel_at(v), 0));
}

fn vertex_z(v: u32) -> i32 {
    return textureLoad(vert_z, texel_at(v), 0).x;
}

fn normal_at(v: u32) -> vec3<f32> {
    return textureLoad(normals, texel_at(v), 0).xyz;
}

fn color_at(v: u32) -> vec3<f32> {
    return textureLoad(colors, texel_at(v), 0).xyz;
}

fn face_normal_at(f: u32) -> vec3<f32> {
    return textureLoad(face_normals, texel_at(f), 0).xyz;
}

// Entry i (a vertex, or a face in flat mode) of lit, as the light pass wrote it.
fn lit_at(i: u32) -> vec3<f32> {
    return textureLoad(lit_in, texel_at(i), 0).xyz;
}

// Vertex v's position (camera-relative).
fn position(v: u32) -> vec3<f32> {
    return textureLoad(positions, texel_at(v), 0).xyz;
}

// The low word of pixel pix's visibility entry: ~key, or 0 where no triangle covers
// it.
fn vis_low(pix: u32) -> u32 {
    return textureLoad(vis, texel_at(pix), 0).x;
}

// Whether a pixel is covered, from the low word of its visibility entry: ~key, where
// key = face << FAN_BITS | fan index is never 0xffffffff (a fan has at most 7
// triangles), so the word is nonzero for a triangle and 0 in the cleared buffer (both
// visibility schemes).
fn is_hit(low: u32) -> bool {
    return low != 0u;
}

// Four RGBA8 pixels a, b, c, d (red in the low byte) as three words of packed RGB8:
// (a.rgb b.r) (b.gb c.rg) (c.b d.rgb).
fn rgb_words(a: u32, b: u32, c: u32, d: u32) -> vec3<u32> {
    return vec3<u32>((a & 0xffffffu) | (b << 24u), ((b >> 8u) & 0xffffu) | (c << 16u),
                     ((c >> 16u) & 0xffu) | (d << 8u));
}

// The words of quad q (pixels 4q .. 4q + 3) of the packed RGB8 image.
fn put_rgb_words(q: u32, w: vec3<u32>) {
    rgb_out[3u * q] = w.x;
    rgb_out[3u * q + 1u] = w.y;
    rgb_out[3u * q + 2u] = w.z;
}

// The shade pass's indirect dispatch size: a separate group, bound only in args_shade
// (a buffer may not be both bound as storage and read as indirect arguments).
@group(1) @binding(0) var<storage, read_write> shade_args: array<u32>;
