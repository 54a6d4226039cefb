// Provides the shared vocabulary of the compute rasterizer (gpu_shading/backends/
// compute.py): the snapped screen-triangle record, the raster parameters, the pixel
// box and top-left rule, and the visibility-key encoding. The exact edge functions,
// which need a wide-integer file, are in edges.wgsl.
//
// Declares no bindings and no entry points. Raster rules: the docstring of
// gpu_shading/backends/reference (steps 1-7), implemented here independently; the
// arithmetic of rules 1-4 and 7 is in rule_exact.wgsl (or rule_f32.wgsl).

// Mirrors gpu_shading.frame.SUBPIXEL_BITS: 8 fractional bits per pixel.
const SUBPIXEL_BITS: u32 = 8u;
const SUBPIXEL: i32 = 256;
const HALF_PIXEL: i32 = 128;
// A clipped triangle fans into at most 7 triangles (9 polygon vertices); the low 3 bits
// of a triangle key number them, so ties go by (face, fan index) as in the oracle.
const FAN_BITS: u32 = 3u;
const CLASS_NONE: u32 = 0u;
const CLASS_SMALL: u32 = 1u;
const CLASS_LARGE: u32 = 2u;
const CLASS_EMPTY: u32 = 3u;  // kept, but no pixel centre inside its box
// Bit 0 of ScreenTri.flags: vertices 1 and 2 were swapped to make the area positive.
const FLAG_FLIPPED: u32 = 1u;
// Tiles of the large-triangle path are TILE x TILE pixels.
const TILE_BITS: u32 = 4u;
const TILE: i32 = 16;

// The per-face and per-vertex tables the passes read at a per-invocation index (the
// faces' corners, the snapped vertices) are 2-d textures TEXEL_ROW texels wide, read
// with textureLoad: entry i is texel (i % TEXEL_ROW, i / TEXEL_ROW). llvmpipe loads a
// storage buffer lane by lane, a texel for the whole SIMD group at once, about ten
// times cheaper (gpu_shading/backends/compute/texels.py; mirrors its ROW_BITS).
const TEXEL_ROW_BITS: u32 = 12u;

fn texel_at(i: u32) -> vec2<u32> {
    return vec2<u32>(i & ((1u << TEXEL_ROW_BITS) - 1u), i >> TEXEL_ROW_BITS);
}

// Invocations per workgroup of the 1-d passes (raster.WG in Python).
const WG: u32 = 64u;
// Width of the x dimension of a 2-d dispatch (dispatches are limited to 65535 per
// dimension): workgroup index = id.x + id.y * DISPATCH_X (raster.dispatch_2d).
const DISPATCH_X: u32 = 32768u;

// The indirect dispatch size (x, y, z) of n workgroups in that 2-d layout.
fn dispatch_size(n: u32) -> vec3<u32> {
    return vec3<u32>(min(n, DISPATCH_X), (n + DISPATCH_X - 1u) / DISPATCH_X, 1u);
}

// Counters (atomic u32 words, cleared every frame; word 0 is unused).
const C_LARGE: u32 = 1u;    // entries in the large list
const C_CLIP: u32 = 2u;     // slots taken by clipped fans (beyond n_faces)
const C_ITEMS: u32 = 3u;    // items raster_owned takes (stored from the start)
const C_TO_CLIP: u32 = 4u;  // faces listed for the clip pass
const C_TILES: u32 = 5u;    // tiles listed for raster_owned
const C_SPILL: u32 = 6u;    // items left to raster_tiles (stored from the end back)
const N_COUNTERS: u32 = 8u;

// One chunk of the mesh (compute.py splits a mesh whose buffers exceed the device's
// storage-binding limit): faces [face_base, face_base + n_faces), indexed locally in
// every buffer of raster.wgsl, with global keys.
struct Raster {
    width: u32,
    height: u32,
    n_faces: u32,         // slots [0, n_faces) are the unclipped faces themselves
    n_vertices: u32,
    clip_capacity: u32,   // slots [n_faces, n_faces + clip_capacity) hold clipped fans
    item_capacity: u32,
    large_capacity: u32,
    cull_backfaces: u32,
    guard: vec2<f32>,     // G_x, G_y of the guard-band planes |x| <= G_x w
    small_max: u32,       // a triangle is small if its pixel bbox has <= this many ...
    small_side: u32,      // ... pixels and neither side exceeds this
    face_base: u32,       // global index of face 0 of this chunk (keys are global)
    tiles_x: u32,         // tiles per row: ceil(width / TILE)
}

// One triangle after clipping, snapping and orientation (positive signed area).
// X, Y: snapped window coordinates in 1/256 px; z: z_ndc; w: clip w (for
// perspective-correct barycentrics); key: face << FAN_BITS | fan index.
struct ScreenTri {
    X: vec3<i32>,
    flags: u32,
    Y: vec3<i32>,
    key: u32,
    z: vec3<f32>,
    inv_area: f32,
    w: vec3<f32>,
    _pad: f32,
}

// A mesh vertex after raster rules 1-4, as raster.wgsl's transform writes it for
// setup and the shade pass: snapped window coordinates X, Y in 1/256 px, z_ndc and
// clip w. Meaningful only for a vertex inside every plane of rule 2 (its vert_z entry
// is then >= 0); the faces of other vertices are clipped or dropped.
struct ScreenVertex {
    X: i32,
    Y: i32,
    z: f32,
    w: f32,
}

// A ScreenVertex from its four words (a texel of the screen-vertex texture that the
// host copies from the array transform writes).
fn screen_vertex(s: vec4<u32>) -> ScreenVertex {
    return ScreenVertex(bitcast<i32>(s.x), bitcast<i32>(s.y), bitcast<f32>(s.z),
                        bitcast<f32>(s.w));
}

// Barycentrics of a clipped triangle's vertices in its original face (rows b[k]).
struct ClipBary {
    b0: vec4<f32>,
    b1: vec4<f32>,
    b2: vec4<f32>,
}

// Edge k is the edge opposite vertex k: (1, 2), (2, 0), (0, 1).
struct Edges {
    dX: vec3<i32>,
    dY: vec3<i32>,
    bias: vec3<i32>,   // 0 for top/left edges, -1 otherwise: E + bias >= 0 <=> inside
}

// Pixel bounding box: pixel index ranges whose centres lie in the triangle's bbox.
struct PixelBox {
    x0: i32,
    y0: i32,
    x1: i32,
    y1: i32,
}

// In Python: reference._top_left -- (dy == 0 and dx > 0) or dy < 0.
fn is_top_left(dx: i32, dy: i32) -> bool {
    return (dy == 0 && dx > 0) || dy < 0;
}

fn tri_edges(t: ScreenTri) -> Edges {
    var e: Edges;
    e.dX = vec3<i32>(t.X.z - t.X.y, t.X.x - t.X.z, t.X.y - t.X.x);
    e.dY = vec3<i32>(t.Y.z - t.Y.y, t.Y.x - t.Y.z, t.Y.y - t.Y.x);
    for (var k = 0u; k < 3u; k++) {
        e.bias[k] = select(-1, 0, is_top_left(e.dX[k], e.dY[k]));
    }
    return e;
}

// Window-space centre of pixel (i, j) in 1/256 px: (256 i + 128, 256 j + 128).
fn pixel_centre(i: i32) -> i32 {
    return i * SUBPIXEL + HALF_PIXEL;
}

// In Python (reference.rasterize): x0 = max(0, -((half - X.min) // 256)),
// x1 = min(W - 1, (X.max - half) // 256); >> is the floor division by 256 on i32.
fn pixel_box(t: ScreenTri, width: u32, height: u32) -> PixelBox {
    let xmin = min(t.X.x, min(t.X.y, t.X.z));
    let xmax = max(t.X.x, max(t.X.y, t.X.z));
    let ymin = min(t.Y.x, min(t.Y.y, t.Y.z));
    let ymax = max(t.Y.x, max(t.Y.y, t.Y.z));
    var b: PixelBox;
    b.x0 = max(0, -((HALF_PIXEL - xmin) >> SUBPIXEL_BITS));
    b.x1 = min(i32(width) - 1, (xmax - HALF_PIXEL) >> SUBPIXEL_BITS);
    b.y0 = max(0, -((HALF_PIXEL - ymin) >> SUBPIXEL_BITS));
    b.y1 = min(i32(height) - 1, (ymax - HALF_PIXEL) >> SUBPIXEL_BITS);
    return b;
}

// A u32 whose unsigned order is the order of the f32 depth (negative values included).
fn depth_order(z: f32) -> u32 {
    let u = bitcast<u32>(z);
    if ((u & 0x80000000u) != 0u) {
        return ~u;
    }
    return u | 0x80000000u;
}

// Inverse of depth_order (for the G-buffer depth).
fn depth_from_order(o: u32) -> f32 {
    if ((o & 0x80000000u) != 0u) {
        return bitcast<f32>(o & 0x7fffffffu);
    }
    return bitcast<f32>(~o);
}
