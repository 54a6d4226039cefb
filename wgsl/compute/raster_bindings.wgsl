// Provides the bindings of the compute rasterizer's geometry passes (raster.wgsl;
// gpu_shading.backends.compute.bindings.Raster) and their uniform Params.
//
// #include compute/common.wgsl

struct Params {
    // gpu_shading.camera.clip_from_world @ translate(eye): positions arrive relative
    // to the eye (camera-relative, see compute.py).
    clip_from_gpu: mat4x4<f32>,
    r: Raster,
}

@group(0) @binding(0) var<uniform> P: Params;
// Per vertex (x, y, z, 0), camera-relative: a texture (texel_at), which the host
// writes again for each new camera (a viewer's every frame).
@group(0) @binding(2) var positions: texture_2d<f32>;
// Per face f, its corners and f: (i0, i1, i2, f) (common.wgsl texel_at).
@group(0) @binding(3) var faces: texture_2d<u32>;
// Per vertex, written by transform: the vertex after rules 1-4 (setup reads X, Y of
// every face's vertices; the shade pass rebuilds an unclipped face's triangle from
// them), read by the later passes from its copy screen_in ...
@group(0) @binding(4) var<storage, read_write> screen: array<ScreenVertex>;
// The records (raster.wgsl fan_record, face_record): a triangle's ScreenTri, its class
// and its depth plane (tri_depth, rule_exact.wgsl), for the clipped fans and the faces
// a later pass reads.
@group(0) @binding(5) var<storage, read_write> tris: array<ScreenTri>;
@group(0) @binding(6) var<storage, read_write> clip_bary: array<ClipBary>;
// Per clipped face (setup and clip write it for those alone): its fans' first slot.
@group(0) @binding(7) var<storage, read_write> slot0: array<u32>;
@group(0) @binding(8) var<storage, read_write> cls: array<u32>;
@group(0) @binding(9) var<storage, read_write> large: array<u32>;
// The large list: records (raster.wgsl list_large).
// Items: (triangle record, tile x | tile y << 16, next item + 1 in the tile's list, 0).
@group(0) @binding(10) var<storage, read_write> items: array<vec4<u32>>;
@group(0) @binding(11) var<storage, read_write> counters: array<atomic<u32>>;
@group(0) @binding(12) var<storage, read_write> clip_list: array<u32>;
// ... and, for a vertex inside every plane of rule 2, its fixed-point depth Z
// (rule_exact.wgsl; 0 with the float32 rule), else ~outcode (negative: bit p set
// outside plane p).
@group(0) @binding(19) var<storage, read_write> vert_z: array<i32>;
// Copies of screen (its four words as u32) and vert_z that the host makes after
// transform, for setup: texels are read for a whole SIMD group at once.
@group(0) @binding(20) var screen_in: texture_2d<u32>;
@group(0) @binding(21) var vert_z_in: texture_2d<i32>;
// Setup's invocation i takes texel i: a face's corners and its index f (faces' own
// texels, or the same in a spatial order: raster.py setup_order).
@group(0) @binding(22) var setup_order: texture_2d<u32>;
// Binding 13, the visibility buffer, is declared by vis64.wgsl or vis32.wgsl.
@group(0) @binding(14) var<storage, read_write> hits: array<atomic<u32>>;
// Per 16 x 16 tile, indexed ty * tiles_x + tx (cleared for every chunk): the items
// bin_large gave it, the head of the list of those raster_owned takes (item + 1;
// 0 ends the list), and the tiles that have any, in any order (C_TILES of them).
@group(0) @binding(16) var<storage, read_write> tile_count: array<atomic<u32>>;
@group(0) @binding(17) var<storage, read_write> tile_head: array<atomic<u32>>;
@group(0) @binding(18) var<storage, read_write> tile_list: array<u32>;
// Indirect dispatch arguments: a separate group, bound only in the args_* passes
// (a buffer may not be both bound as storage and read as indirect arguments).
@group(1) @binding(0) var<storage, read_write> args: array<u32>;

// Face f's corners.
fn face_corners(f: u32) -> vec3<u32> {
    return textureLoad(faces, texel_at(f), 0).xyz;
}

// Vertex v as transform wrote it, and its vert_z entry.
fn snapped(v: u32) -> ScreenVertex {
    return screen_vertex(textureLoad(screen_in, texel_at(v), 0));
}

fn vertex_z(v: u32) -> i32 {
    return textureLoad(vert_z_in, texel_at(v), 0).x;
}

// Vertex v's position (camera-relative).
fn position(v: u32) -> vec3<f32> {
    return textureLoad(positions, texel_at(v), 0).xyz;
}
