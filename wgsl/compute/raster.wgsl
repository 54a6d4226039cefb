// Provides the geometry passes of the compute rasterizer
// (gpu_shading/backends/compute/raster.py), in dispatch order:
//   transform       per vertex: clip = clip_from_gpu (P, 1) (raster rule 1), its
//                   planes (rule 2), snapped X, Y (rules 3-4) and depth (rule 7)
//   setup           per face: cull; orient (rules 5-6) and classify small / large
//                   the faces inside every plane; list the others for clip
//   args_clip, clip per listed face: Sutherland-Hodgman, fan, snap, orient, classify
//   args_bins       indirect dispatch sizes for raster_small and bin_large
//   (setup and clip rasterize each small triangle at once: one invocation,
//   its pixel box through a coverage mask or one loop (raster_box); raster_small does
//   it again for the two-pass id pass)
//   bin_large       one workgroup per large triangle: emit the 16 x 16 tiles of its box
//                   that it touches (a tile outside one edge at all 4 corners is
//                   skipped), listed per tile (bin_item)
//   args_tiles      indirect dispatch sizes for raster_owned and raster_tiles
//   (raster_owned   one workgroup per listed tile, no atomics: compute/tiles.wgsl, a
//                   module of its own, runs here with the one-pass visibility)
//   raster_tiles    one workgroup per (triangle, tile) item raster_owned left,
//                   TILE_ROWS pixels per invocation (compute/tile_column.wgsl)
// All passes work on one chunk of the mesh (P.r: its faces and vertices, indexed
// locally; keys carry the global face index P.r.face_base + f), so a mesh too large
// for one storage binding is rasterized chunk by chunk into the same visibility buffer.
// llvmpipe ends an invocation after 65,535 loop iterations in total, so no loop here
// runs longer than that: a small triangle has at most small_max (<= 16384, host
// checked) pixels, bin_large does ceil(tiles / 64) <= 16,384 iterations even for a
// 16384^2 box, raster_tiles loops over at most 16 rows and raster_owned over at most
// OWNED_MAX (<= 2048) items of 16 rows.
//
// The raster rule, wide-integer and visibility files below come in two versions each;
// a module's entry file (raster_wide64_vis64_exact.wgsl, ...) picks them. The rule
// file (rule_exact.wgsl, or rule_f32.wgsl where the adapter lacks shader-f64 or
// shader-int64) does the arithmetic that decides which triangle a pixel shows: the
// vertex transform, plane distances and crossings, snapping and the depth test.
//
// #include compute/raster_bindings.wgsl
// #include compute/edges.wgsl
// #include compute/rule_f32.wgsl | compute/rule_exact.wgsl
// #include compute/wide32.wgsl | compute/wide64.wgsl
// #include compute/vis32.wgsl | compute/vis64.wgsl
// #include compute/tile_column.wgsl

// Count the triangles covering each pixel into `hits` (overdraw: a closed mesh seen
// from outside covers each pixel once per layer; watertightness checks).
override COUNT_HITS: bool = false;
// Store the record (cls, tris, tri_depth) of every face setup sees. Else setup stores
// only the large triangles', which bin_large and the tile passes read: a small
// triangle is rasterized at once, and the shade pass rebuilds an unclipped face's
// triangle from its vertices (compute/shade.wgsl face_tri), so its 84 bytes would
// never be read. On for the two-pass visibility (raster_small reads them) and for
// RasterStage.screen_triangles (its "setup_records" pipeline). (Clipped fans always
// are stored.)
override RECORD_ALL: bool = false;

// Where the records are (raster.py RasterStage.ensure sizes them): the clipped fans'
// first, fan slot s at s - n_faces (clip_bary's index too; the shade pass reads both),
// then the faces'. With RECORD_ALL face f's is at clip_capacity + f; without, only
// the large faces have one, at clip_capacity + their place in the large list, so a
// dense mesh's records take a few large_capacity entries, not one per face.
fn fan_record(slot: u32) -> u32 {
    return slot - P.r.n_faces;
}

fn face_record(f: u32) -> u32 {
    return P.r.clip_capacity + f;
}

// Slot s's record where every slot has one (RECORD_ALL).
fn slot_record(s: u32) -> u32 {
    return select(face_record(s), fan_record(s), s >= P.r.n_faces);
}

fn flat_index(wid: vec3<u32>, nwg: vec3<u32>) -> u32 {
    return wid.x + wid.y * nwg.x;
}

fn put_dispatch(at: u32, n: u32) {
    let d = dispatch_size(n);
    args[at] = d.x;
    args[at + 1u] = d.y;
    args[at + 2u] = d.z;
}

// d: the depth-test value of the rule file's pixel_depth (smaller is nearer).
fn covered(pix: u32, d: u32, key: u32) {
    if (COUNT_HITS && VIS_PASS == 0u) {
        atomicAdd(&hits[pix], 1u);
    }
    vis_write(pix, d, key);
}

// --------------------------------------------------------------------- transform

// Bit p set: outside plane p of raster rule 2 (the rule file's plane_dist).
fn outcode(c: vec4<f32>) -> u32 {
    var o = 0u;
    for (var p = 0u; p < 6u; p++) {
        if (plane_dist(c, p, P.r.guard) < 0.0) {
            o |= 1u << p;
        }
    }
    return o;
}

fn clip_at(v: u32) -> vec4<f32> {
    return transform_point(P.clip_from_gpu, position(v));
}

// Each vertex once, for the six faces or so that share it: its outcode, snapped
// position and depth (setup would otherwise compute them per face corner).
@compute @workgroup_size(64)
fn transform(@builtin(global_invocation_id) gid: vec3<u32>,
             @builtin(num_workgroups) nwg: vec3<u32>) {
    let v = gid.x + gid.y * nwg.x * WG;
    if (v >= P.r.n_vertices) {
        return;
    }
    let c = clip_at(v);
    let o = outcode(c);
    let s = snap_xy(c, vec2<u32>(P.r.width, P.r.height));
    screen[v] = ScreenVertex(s.x, s.y, c.z / c.w, c.w);
    vert_z[v] = select(vertex_depth(c), ~i32(o), o != 0u);
}

// --------------------------------------------------------------------- setup

// A small triangle's bounding box spans less than SMALL_SPAN sub-pixels (64 pixels)
// each way, also where its pixel box is clipped to the image: the edge functions over
// its box are then below 2^29, and raster_box's pixel depths exact in plain i64
// (rule_exact.wgsl pixel_depth).
const SMALL_SPAN: i32 = 64 * SUBPIXEL;

fn classify_tri(t: ScreenTri) -> u32 {
    let b = pixel_box(t, P.r.width, P.r.height);
    let nx = b.x1 - b.x0 + 1;
    let ny = b.y1 - b.y0 + 1;
    let span_x = max(t.X.x, max(t.X.y, t.X.z)) - min(t.X.x, min(t.X.y, t.X.z));
    let span_y = max(t.Y.x, max(t.Y.y, t.Y.z)) - min(t.Y.x, min(t.Y.y, t.Y.z));
    var c = CLASS_EMPTY;
    if (nx > 0 && ny > 0) {
        if (u32(nx * ny) <= P.r.small_max && u32(nx) <= P.r.small_side
            && u32(ny) <= P.r.small_side && span_x < SMALL_SPAN && span_y < SMALL_SPAN) {
            c = CLASS_SMALL;
        } else {
            c = CLASS_LARGE;
        }
    }
    return c;
}

// A large triangle's place in the large list. C_LARGE counts them all: beyond
// large_capacity none is listed, and the host grows the list and renders again.
fn next_large() -> u32 {
    return atomicAdd(&counters[C_LARGE], 1u);
}

// List the large triangle whose record is `r` at place i.
fn list_large(i: u32, r: u32) {
    if (i < P.r.large_capacity) {
        large[i] = r;
    }
}

// A box of at most MASK_W x 2 MASK_H pixels is rasterized through coverage masks
// (raster_box), one word per MASK_H rows: bit MASK_W r + c for the pixel centre in row
// r, column c of the word's rows.
const MASK_W: i32 = 8;
const MASK_H: i32 = 4;

// The coverage mask of a box of nx x ny <= 2 x 2 pixels (most triangles of about a
// pixel), without a loop; E: the edge functions at its first pixel centre.
fn mask_2x2(E: Wide3, e: Edges, step_x: Wide3, step_y: Wide3, nx: i32, ny: i32)
    -> u32 {
    let Ex = wide3_add(E, step_x);
    let Ey = wide3_add(E, step_y);
    let Exy = wide3_add(Ex, step_y);
    let down = u32(1 << u32(MASK_W));
    return select(0u, 1u, inside(E, e))
        | select(0u, 2u, nx == 2 && inside(Ex, e))
        | select(0u, down, ny == 2 && inside(Ey, e))
        | select(0u, down << 1u, nx == 2 && ny == 2 && inside(Exy, e));
}

// The coverage mask of a box of nx columns and n = nx ny pixels (nx <= MASK_W,
// ny <= MASK_H): one flat loop over its pixel centres (llvmpipe runs a SIMD group's
// loop until its longest lane is done, so one loop of nx * ny steps beats nested
// loops), the edge functions stepped exactly: one pixel right adds -dY * 256, one row
// down dX * 256.
fn mask_box(E0: Wide3, e: Edges, step_x: Wide3, step_y: Wide3, nx: i32, n: i32)
    -> u32 {
    var row = E0;
    var E = E0;
    var mask = 0u;
    var bit = 0u;
    var x = 0;
    for (var i = 0; i < n; i++) {
        if (inside(E, e)) {
            mask |= 1u << bit;
        }
        bit++;
        x++;
        E = wide3_add(E, step_x);
        if (x == nx) {
            x = 0;
            bit += u32(MASK_W - nx);
            row = wide3_add(row, step_y);
            E = row;
        }
    }
    return mask;
}

// Rasterize a small triangle with one invocation. llvmpipe runs a SIMD group's loop
// until its longest lane is done, and each visibility write there costs about the same
// however few of the group's lanes make it, so the writes are taken out of the loop
// over the box where it fits a coverage mask (nearly every triangle of about a pixel):
// the mask first, then one write per set bit, its pixel's edge functions anew from
// edge_at (the same integers as stepping): on the dense mesh a group's writes take
// half the loop steps, and setup is faster (docs/performance.md, "Figures behind the
// code"). Boxes of 5 to 8 rows take two masks (issue 30: the scanned mesh's setup
// 11-15 % faster, the sphere's 7 %, the dense mesh's 5 % slower). A larger box is
// one flat loop over its pixel centres, writing as it goes.
fn raster_box(t: ScreenTri, d: DepthPlane) {
    let e = tri_edges(t);
    let b = pixel_box(t, P.r.width, P.r.height);
    let step_x = edge_step_x(e);
    let step_y = edge_step_y(e);
    let nx = b.x1 - b.x0 + 1;
    let ny = b.y1 - b.y0 + 1;
    let n = nx * ny;
    var row = edge_at(t, e, pixel_centre(b.x0), pixel_centre(b.y0));
    if (nx <= MASK_W && ny <= 2 * MASK_H) {
        var mask: u32;
        var mask2 = 0u;
        if (nx <= 2 && ny <= 2) {
            mask = mask_2x2(row, e, step_x, step_y, nx, ny);
        } else if (ny <= MASK_H) {
            mask = mask_box(row, e, step_x, step_y, nx, n);
        } else {
            // Up to 2 MASK_H rows: the first MASK_H rows' mask, then the others'
            // from the edge functions at row MASK_H (the integers stepping reaches).
            mask = mask_box(row, e, step_x, step_y, nx, nx * MASK_H);
            let below = edge_at(t, e, pixel_centre(b.x0), pixel_centre(b.y0 + MASK_H));
            mask2 = mask_box(below, e, step_x, step_y, nx, nx * (ny - MASK_H));
        }
        // One write per set bit, the first mask's before the second's.
        while ((mask | mask2) != 0u) {
            let first = mask != 0u;
            let m = select(mask2, mask, first);
            let k = firstTrailingBit(m);
            let rest = m & (m - 1u);
            mask = select(mask, rest, first);
            mask2 = select(rest, mask2, first);
            let px = b.x0 + i32(k % u32(MASK_W));
            let py = b.y0 + i32(k / u32(MASK_W)) + select(MASK_H, 0, first);
            let E = edge_at(t, e, pixel_centre(px), pixel_centre(py));
            covered(u32(py) * P.r.width + u32(px), pixel_depth(d, E), t.key);
        }
        return;
    }
    var E = row;
    var x = b.x0;
    var y = b.y0;
    for (var i = 0; i < n; i++) {
        if (inside(E, e)) {
            covered(u32(y) * P.r.width + u32(x), pixel_depth(d, E), t.key);
        }
        x++;
        E = wide3_add(E, step_x);
        if (x > b.x1) {
            x = b.x0;
            y++;
            row = wide3_add(row, step_y);
            E = row;
        }
    }
}

// Classify the triangle whose record (stored) is `r`: the class stored, a large one
// listed, a small one rasterized at once (saves re-reading the triangle and its depth
// plane d). In the two-pass visibility scheme the id pass runs raster_small over the
// slots instead.
fn classify_and_raster(r: u32, t: ScreenTri, d: DepthPlane) {
    let c = classify_tri(t);
    cls[r] = c;
    if (c == CLASS_LARGE) {
        list_large(next_large(), r);
    }
    if (c == CLASS_SMALL) {
        raster_box(t, d);
    }
}

// Whether a triangle of twice the signed area `area` is kept (rule 6: degenerate
// ones never are; with culling, only front faces).
fn kept(area: Wide) -> bool {
    let sign = wide_sign(area);
    if (P.r.cull_backfaces != 0u) {
        return sign < 0;
    }
    return sign != 0;
}

// An unclipped face f with corners i and their vert_z entries Z (all >= 0): oriented
// (rule 5) from its vertices' snapped positions, classified, rasterized at once if
// small; its record (class, ScreenTri, depth plane) stored where a later pass reads
// it (a large one, or every one with RECORD_ALL).
fn emit_face(f: u32, key: u32, i: vec3<u32>, Z: vec3<i32>) {
    let v0 = snapped(i.x);
    let v1 = snapped(i.y);
    let v2 = snapped(i.z);
    let X = vec3<i32>(v0.X, v1.X, v2.X);
    let Y = vec3<i32>(v0.Y, v1.Y, v2.Y);
    let area = twice_area(X, Y);
    if (!kept(area)) {
        if (RECORD_ALL) {
            cls[face_record(f)] = CLASS_NONE;
        }
        return;
    }
    var t = screen_tri(X, Y, area, key);
    let c = classify_tri(t);
    var r = face_record(f);
    var record = RECORD_ALL;
    if (c == CLASS_LARGE) {
        let i = next_large();
        if (!RECORD_ALL) {
            r = P.r.clip_capacity + i;
            record = i < P.r.large_capacity;
        }
        list_large(i, r);
    }
    if (record || DEPTH_FROM_Z) {
        t.z = oriented(t, vec3<f32>(v0.z, v1.z, v2.z));
        t.w = oriented(t, vec3<f32>(v0.w, v1.w, v2.w));
    }
    if (record) {
        cls[r] = c;
        tris[r] = t;
    }
    let d = store_depth(r, t, oriented_i(t, Z), record);
    if (c == CLASS_SMALL) {
        raster_box(t, d);
    }
}

// A triangle of a clipped face's fan in `slot`: snapped (rules 3-4), oriented and
// stored with its vertices' barycentrics b in the original face (the shade pass reads
// both), classified, rasterized at once if small. c: its clip-space vertices.
fn emit_fan(slot: u32, key: u32, c0: vec4<f32>, c1: vec4<f32>, c2: vec4<f32>,
            b0: vec3<f32>, b1: vec3<f32>, b2: vec3<f32>) {
    let size = vec2<u32>(P.r.width, P.r.height);
    let s0 = snap_xy(c0, size);
    let s1 = snap_xy(c1, size);
    let s2 = snap_xy(c2, size);
    let X = vec3<i32>(s0.x, s1.x, s2.x);
    let Y = vec3<i32>(s0.y, s1.y, s2.y);
    let area = twice_area(X, Y);
    let r = fan_record(slot);
    if (!kept(area)) {
        cls[r] = CLASS_NONE;
        return;
    }
    var t = screen_tri(X, Y, area, key);
    t.z = oriented(t, vec3<f32>(c0.z / c0.w, c1.z / c1.w, c2.z / c2.w));
    t.w = oriented(t, vec3<f32>(c0.w, c1.w, c2.w));
    tris[r] = t;
    let Z = vec3<i32>(vertex_depth(c0), vertex_depth(c1), vertex_depth(c2));
    let d = store_depth(r, t, oriented_i(t, Z), true);
    var bb = array<vec3<f32>, 3>(b0, b1, b2);
    if ((t.flags & FLAG_FLIPPED) != 0u) {
        bb = array<vec3<f32>, 3>(b0, b2, b1);
    }
    clip_bary[r] = ClipBary(vec4<f32>(bb[0], 0.0), vec4<f32>(bb[1], 0.0),
                            vec4<f32>(bb[2], 0.0));
    classify_and_raster(r, t, d);
}

@compute @workgroup_size(64)
fn setup(@builtin(global_invocation_id) gid: vec3<u32>,
         @builtin(num_workgroups) nwg: vec3<u32>) {
    let at = gid.x + gid.y * nwg.x * WG;
    if (at >= P.r.n_faces) {
        return;
    }
    // The face setup takes at this place (setup_order) and its index f, by which
    // every later pass knows it (its key, its records).
    let face = textureLoad(setup_order, texel_at(at), 0);
    let f = face.w;
    let i = face.xyz;
    let Z = vec3<i32>(vertex_z(i.x), vertex_z(i.y), vertex_z(i.z));
    // The corners' outcodes (0 inside every plane).
    let o = select(vec3<u32>(0u), vec3<u32>(~Z), Z < vec3<i32>(0));
    let key = (P.r.face_base + f) << FAN_BITS;
    if ((o.x & o.y & o.z) != 0u) {
        if (RECORD_ALL) {
            cls[face_record(f)] = CLASS_NONE;  // entirely outside one plane: dropped
        }
        return;
    }
    if ((o.x | o.y | o.z) == 0u) {
        emit_face(f, key, i, Z);
        return;
    }
    // Crossing a plane: clipped in a separate pass over a compact list. (llvmpipe runs
    // both sides of a branch for a whole SIMD group, so the rare clipping code would
    // otherwise cost every face its full price.) Its fans' slots start at slot0[f]
    // (the shade pass reads it for a face with a corner outside, vert_z < 0).
    if (RECORD_ALL) {
        cls[face_record(f)] = CLASS_NONE;
    }
    let n = atomicAdd(&counters[C_TO_CLIP], 1u);
    slot0[f] = 0xffffffffu;
    clip_list[n] = f;
}

@compute @workgroup_size(1)
fn args_clip() {
    put_dispatch(12u, (atomicLoad(&counters[C_TO_CLIP]) + WG - 1u) / WG);
}

@compute @workgroup_size(64)
fn clip(@builtin(local_invocation_index) lid: u32,
        @builtin(workgroup_id) wid: vec3<u32>,
        @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = flat_index(wid, nwg) * WG + lid;
    if (i >= atomicLoad(&counters[C_TO_CLIP])) {
        return;
    }
    let f = clip_list[i];
    // transform's clip-space vertices again (the same arithmetic, the same bits).
    let corners = face_corners(f);
    let c0 = clip_at(corners.x);
    let c1 = clip_at(corners.y);
    let c2 = clip_at(corners.z);
    let key = (P.r.face_base + f) << FAN_BITS;
    let e0 = vec3<f32>(1.0, 0.0, 0.0);
    let e1 = vec3<f32>(0.0, 1.0, 0.0);
    let e2 = vec3<f32>(0.0, 0.0, 1.0);
    // Sutherland-Hodgman against each plane in turn (reference._clip_polygons): keep
    // the vertices inside, add the crossing point t = d_i / (d_i - d_j) of each edge
    // that changes side (the rule file's crossing: float32 vertices after each plane).
    // Each vertex carries its barycentrics in the original face.
    var pv: array<vec4<f32>, 9>;
    var pb: array<vec3<f32>, 9>;
    pv[0] = c0; pv[1] = c1; pv[2] = c2;
    pb[0] = e0; pb[1] = e1; pb[2] = e2;
    var n = 3u;
    for (var p = 0u; p < 6u; p++) {
        var qv: array<vec4<f32>, 9>;
        var qb: array<vec3<f32>, 9>;
        var m = 0u;
        for (var i = 0u; i < n; i++) {
            let j = select(0u, i + 1u, i + 1u < n);
            let di = plane_dist(pv[i], p, P.r.guard);
            let dj = plane_dist(pv[j], p, P.r.guard);
            if (di >= 0.0) {
                qv[m] = pv[i];
                qb[m] = pb[i];
                m++;
            }
            if ((di >= 0.0) != (dj >= 0.0)) {
                let x = crossing(pv[i], pv[j], di, dj);
                qv[m] = x.v;
                qb[m] = pb[i] + x.s * (pb[j] - pb[i]);
                m++;
            }
        }
        pv = qv;
        pb = qb;
        n = m;
    }
    if (n < 3u) {
        return;
    }
    let base = atomicAdd(&counters[C_CLIP], n - 2u);
    if (base + n - 2u > P.r.clip_capacity) {
        return;  // out of clip slots: the host sees the counter, grows and re-renders
    }
    let first = P.r.n_faces + base;
    slot0[f] = first;
    // Fan from vertex 0: (0, k + 1, k + 2).
    for (var k = 0u; k + 2u < n; k++) {
        emit_fan(first + k, key | k, pv[0], pv[k + 1u], pv[k + 2u], pb[0], pb[k + 1u],
                 pb[k + 2u]);
    }
}

// --------------------------------------------------------------------- raster

fn live_slots() -> u32 {
    return P.r.n_faces + min(atomicLoad(&counters[C_CLIP]), P.r.clip_capacity);
}

@compute @workgroup_size(1)
fn args_bins() {
    put_dispatch(0u, (live_slots() + WG - 1u) / WG);
    put_dispatch(4u, min(atomicLoad(&counters[C_LARGE]), P.r.large_capacity));
}

@compute @workgroup_size(1)
fn args_tiles() {
    put_dispatch(8u, min(atomicLoad(&counters[C_SPILL]), P.r.item_capacity));
    put_dispatch(16u, atomicLoad(&counters[C_TILES]));
}

// Two-pass visibility, id pass: the small triangles again (setup rasterized them for
// the depth pass).
@compute @workgroup_size(64)
fn raster_small(@builtin(local_invocation_index) lid: u32,
                @builtin(workgroup_id) wid: vec3<u32>,
                @builtin(num_workgroups) nwg: vec3<u32>) {
    let s = flat_index(wid, nwg) * WG + lid;
    if (s >= live_slots()) {
        return;
    }
    let r = slot_record(s);
    if (cls[r] != CLASS_SMALL) {
        return;
    }
    let t = tris[r];
    raster_box(t, depth_plane(r, t));
}

fn tile_rejected(t: ScreenTri, e: Edges, x0: i32, y0: i32, x1: i32, y1: i32) -> bool {
    // Edge functions are linear: their maximum over the tile's pixel centres is at a
    // corner. An edge negative (outside) at all four corners excludes the whole tile.
    let a = edge_at(t, e, pixel_centre(x0), pixel_centre(y0));
    let b = edge_at(t, e, pixel_centre(x1), pixel_centre(y0));
    let c = edge_at(t, e, pixel_centre(x0), pixel_centre(y1));
    let d = edge_at(t, e, pixel_centre(x1), pixel_centre(y1));
    let m = wide3_add_small(wide3_max(wide3_max(a, b), wide3_max(c, d)), e.bias);
    return !all(wide3_nonneg(m));
}

@compute @workgroup_size(64)
fn bin_large(@builtin(local_invocation_index) lid: u32,
             @builtin(workgroup_id) wid: vec3<u32>,
             @builtin(num_workgroups) nwg: vec3<u32>) {
    let li = flat_index(wid, nwg);
    if (li >= min(atomicLoad(&counters[C_LARGE]), P.r.large_capacity)) {
        return;
    }
    let r = large[li];
    let t = tris[r];
    let e = tri_edges(t);
    let b = pixel_box(t, P.r.width, P.r.height);
    let tx0 = b.x0 >> TILE_BITS;
    let ty0 = b.y0 >> TILE_BITS;
    let ntx = u32((b.x1 >> TILE_BITS) - tx0 + 1);
    let nty = u32((b.y1 >> TILE_BITS) - ty0 + 1);
    for (var i = lid; i < ntx * nty; i += WG) {
        let tx = tx0 + i32(i % ntx);
        let ty = ty0 + i32(i / ntx);
        let x0 = max(tx * TILE, b.x0);
        let y0 = max(ty * TILE, b.y0);
        let x1 = min(tx * TILE + TILE - 1, b.x1);
        let y1 = min(ty * TILE + TILE - 1, b.y1);
        if (tile_rejected(t, e, x0, y0, x1, y1)) {
            continue;
        }
        bin_item(r, tx, ty);
    }
}

// Tiles that at most OWNED_MAX triangles touch are rasterized by raster_owned, without
// atomics; the items of a tile beyond its first OWNED_MAX (all of them when
// OWNED_MAX = 0: the two-pass visibility scheme) go to raster_tiles, which runs after.
// 2048 items of 16 rows each keep raster_owned's loops within llvmpipe's 65,535
// iterations.
override OWNED_MAX: u32 = 0u;

// List a (triangle, tile) item, the triangle by its record r: items raster_owned takes from the start of the items
// buffer, linked into their tile's list; those left to raster_tiles from the end back.
// When the two meet the host sees C_ITEMS + C_SPILL > item_capacity, grows the buffer
// and renders again.
fn bin_item(r: u32, tx: i32, ty: i32) {
    let at = u32(tx) | (u32(ty) << 16u);
    var owned = false;
    if (OWNED_MAX > 0u) {
        let tile = u32(ty) * P.r.tiles_x + u32(tx);
        let rank = atomicAdd(&tile_count[tile], 1u);
        if (rank == 0u) {
            tile_list[atomicAdd(&counters[C_TILES], 1u)] = tile;
        }
        owned = rank < OWNED_MAX;
        if (owned) {
            let k = atomicAdd(&counters[C_ITEMS], 1u);
            if (k < P.r.item_capacity) {
                let next = atomicExchange(&tile_head[tile], k + 1u);
                items[k] = vec4<u32>(r, at, next, 0u);
            }
        }
    }
    if (!owned) {
        let j = atomicAdd(&counters[C_SPILL], 1u);
        if (j < P.r.item_capacity) {
            items[P.r.item_capacity - 1u - j] = vec4<u32>(r, at, 0u, 0u);
        }
    }
}

// One workgroup per item left to it (compute/tile_column.wgsl), an atomic write per
// covered pixel.
@compute @workgroup_size(256u / TILE_ROWS)
fn raster_tiles(@builtin(local_invocation_index) lid: u32,
                @builtin(workgroup_id) wid: vec3<u32>,
                @builtin(num_workgroups) nwg: vec3<u32>) {
    let ii = flat_index(wid, nwg);
    if (ii >= min(atomicLoad(&counters[C_SPILL]), P.r.item_capacity)) {
        return;
    }
    let item = items[P.r.item_capacity - 1u - ii];
    let o = column_origin(item.y, lid);
    var c = column_start(item.x, o.x, o.y);
    for (var r = 0u; r < TILE_ROWS; r++) {
        let y = o.y + i32(r);
        if (column_covers(c, y)) {
            covered(u32(y) * P.r.width + u32(o.x), column_depth(c), c.t.key);
        }
        c = column_next(c);
    }
}
