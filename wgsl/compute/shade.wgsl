// Provides the shading passes of the compute backend (gpu_shading/backends/compute/):
//   light_vertices  Gouraud: the illumination model at every vertex (clamped)
//   light_faces     flat: the illumination model once per face, at its sample point
//                   with the face normal (lecture 6.4: one colour per face)
//   shade           per pixel listed by compute/gather.wgsl (per chunk of the mesh:
//                   the listed pixels won by the chunk's faces), or per listed quad
//                   of four pixels (shade_quads, an unsplit mesh): the winning
//                   triangle's barycentrics recomputed from its snapped vertices with
//                   the exact integer edge functions (reference.gbuffer), flat /
//                   Gouraud / Phong, then quantize + the gamma LUT into a packed RGBA8
//                   buffer (shade_quads: straight into the packed RGB8 image)
// Specialised by override constants: MODE, PERSPECTIVE, PROJECTION, FLAT_CENTROID,
// CLIPPED, REUSE, GAMMA_LUT, EXTRAS here, the lighting terms and light counts in
// common/lighting.wgsl and common/lighting_loop.wgsl (gpu_shading.features.FeatureKey;
// backends/compute/programs.py's shade_constants). The wide-integer file comes in two
// versions; a module's entry file (shade_wide64.wgsl, shade_wide32.wgsl) picks one.
//
// #include compute/shade_bindings.wgsl
// #include common/camera.wgsl
// #include common/lighting.wgsl
// #include common/lighting_loop.wgsl
// #include common/color.wgsl
// #include compute/edges.wgsl

const MODE_FLAT: u32 = 0u;
const MODE_GOURAUD: u32 = 1u;
const MODE_PHONG: u32 = 2u;
override MODE: u32 = MODE_PHONG;
// true: perspective-correct barycentrics; false: screen-space (the lecture's scanline).
override PERSPECTIVE: bool = true;
// Flat shading samples the face at its centroid (true) or its first vertex (false).
override FLAT_CENTROID: bool = true;
// Also write linear colour and barycentrics (comparison with the oracle).
override EXTRAS: bool = false;
// The camera's projection (0 perspective, 1 orthographic), or 2: Frame.orthographic
// decides (the general path). A perspective camera's Phong shader then reads no corner
// positions per pixel (llvmpipe would evaluate both sides of a uniform branch).
const PROJECTION_UNIFORM: u32 = 2u;
override PROJECTION: u32 = PROJECTION_UNIFORM;
// false: no face of the frame is clipped (the host's bound, compute/raster.py
// may_clip; the raster stage's C_CLIP counter confirms it): the clipped-fan mapping of
// pixel_hit is compiled out (llvmpipe would run its arithmetic for every pixel), and
// a face's slot is the face itself (no slot0 read).
override CLIPPED: bool = true;
// shade_quads: a pixel that sees its left neighbour's triangle reuses its data (true,
// for meshes of large triangles: the host's choice, renderer.REUSE_PIXELS); false:
// every pixel reads its own (small triangles: there the masked reloads cost more than
// they save).
override REUSE: bool = false;
// false: gamma = "none", the 8-bit value is the quantised linear one (the LUT would be
// the identity) and no LUT is bound.
override GAMMA_LUT: bool = true;

// The material index of face f / vertex v: 0 without a load where every object has
// the same material (common/lighting_loop.wgsl ONE_MATERIAL; the host then binds a
// placeholder for the index buffers).
fn face_material_of(f: u32) -> u32 {
    if (ONE_MATERIAL) {
        return 0u;
    }
    return face_material[f];
}

fn vertex_material_of(v: u32) -> u32 {
    if (ONE_MATERIAL) {
        return 0u;
    }
    return vertex_material[v];
}

@compute @workgroup_size(64)
fn light_vertices(@builtin(global_invocation_id) gid: vec3<u32>,
                  @builtin(num_workgroups) nwg: vec3<u32>) {
    let v = gid.x + gid.y * nwg.x * WG;
    if (v >= S.n_vertices) {
        return;
    }
    let c = shade_point(position(v), normal_at(v), color_at(v),
                        vertex_material_of(v));
    lit[v] = vec4<f32>(c, 1.0);
}

@compute @workgroup_size(64)
fn light_faces(@builtin(global_invocation_id) gid: vec3<u32>,
               @builtin(num_workgroups) nwg: vec3<u32>) {
    let face = gid.x + gid.y * nwg.x * WG;
    if (face >= S.n_faces) {
        return;
    }
    // The face normal at the sample point (shading.flat_samples).
    let corners = face_corners(face);
    let i0 = corners.x;
    var P = position(i0);
    var C = color_at(i0);
    if (FLAT_CENTROID) {
        let i1 = corners.y;
        let i2 = corners.z;
        P = (position(i0) + position(i1) + position(i2)) / 3.0;
        C = (color_at(i0) + color_at(i1) + color_at(i2)) / 3.0;
    }
    lit[face] = vec4<f32>(shade_point(P, face_normal_at(face), C,
                                      face_material_of(face)), 1.0);
}

struct PixelHit {
    B: vec3<f32>,
    z: f32,
}

// What shading a pixel reads of the triangle it sees: the screen triangle in `slot`
// (with a clipped fan's barycentric map), the corner values the mode interpolates and
// the material. Read once for the pixels of a quad that see the same triangle.
struct FaceData {
    face: u32,
    slot: u32,
    t: ScreenTri,
    cb: ClipBary,
    // flat: the face's lit colour (a0); Gouraud: the corners' lit colours; Phong:
    // the corners' normals.
    a0: vec3<f32>,
    a1: vec3<f32>,
    a2: vec3<f32>,
    // Phong: the corners' vertex colours (where a material uses them) and positions
    // (where the surface point is interpolated, not unprojected).
    c0: vec3<f32>,
    c1: vec3<f32>,
    c2: vec3<f32>,
    p0: vec3<f32>,
    p1: vec3<f32>,
    p2: vec3<f32>,
    material: u32,
}

// Whether the Phong surface point is interpolated from the corners (an orthographic
// camera, or screen-space interpolation) rather than unprojected.
fn interpolated_point() -> bool {
    var ortho = PROJECTION == 1u;
    if (PROJECTION == PROJECTION_UNIFORM) {
        ortho = frame.orthographic != 0u;
    }
    return !PERSPECTIVE || ortho;
}

// The screen triangle of an unclipped face with corners i, as raster.wgsl's setup
// made it from the same snapped vertices (setup stores no record for a small one):
// 12 words read against the record's 16, and none stored.
fn face_tri(i: vec3<u32>) -> ScreenTri {
    let a = snapped(i.x);
    let b = snapped(i.y);
    let c = snapped(i.z);
    let X = vec3<i32>(a.X, b.X, c.X);
    let Y = vec3<i32>(a.Y, b.Y, c.Y);
    var t = screen_tri(X, Y, twice_area(X, Y), 0u);
    t.z = oriented(t, vec3<f32>(a.z, b.z, c.z));
    t.w = oriented(t, vec3<f32>(a.w, b.w, c.w));
    return t;
}

// The data of this chunk's face `face`, seen with visibility key `key`.
fn face_data(face: u32, key: u32) -> FaceData {
    var d: FaceData;
    d.face = face;
    // A face inside every plane is its own slot; only a clipped face's fans take
    // slots beyond n_faces, from slot0[face] on. raster.wgsl's setup clipped the
    // faces with a corner outside a plane of rule 2 (vert_z < 0).
    d.slot = face;
    let corners = face_corners(face);
    let i0 = corners.x;
    let i1 = corners.y;
    let i2 = corners.z;
    if (CLIPPED) {
        let Z = vec3<i32>(vertex_z(i0), vertex_z(i1), vertex_z(i2));
        if (any(Z < vec3<i32>(0))) {
            d.slot = slot0[face] + (key & ((1u << FAN_BITS) - 1u));
        }
    }
    if (CLIPPED && d.slot >= S.n_faces) {
        // A fan's record and barycentrics (raster.wgsl fan_record).
        d.t = tris[d.slot - S.n_faces];
        d.cb = clip_bary[d.slot - S.n_faces];
    } else {
        d.t = face_tri(vec3<u32>(i0, i1, i2));
    }
    if (MODE == MODE_FLAT) {
        d.a0 = lit_at(face);  // one colour per face, lit once by light_faces
        return d;
    }
    if (MODE == MODE_GOURAUD) {
        d.a0 = lit_at(i0);
        d.a1 = lit_at(i1);
        d.a2 = lit_at(i2);
        return d;
    }
    d.a0 = normal_at(i0);
    d.a1 = normal_at(i1);
    d.a2 = normal_at(i2);
    if (VERTEX_COLORS) {
        d.c0 = color_at(i0);
        d.c1 = color_at(i1);
        d.c2 = color_at(i2);
    }
    if (interpolated_point()) {
        d.p0 = position(i0);
        d.p1 = position(i1);
        d.p2 = position(i2);
    }
    d.material = face_material_of(face);
    return d;
}

// Pixel (x, y) seen on the triangle of `d`: the barycentrics in its original face
// (reference.gbuffer: screen-space b = E / area, optionally perspective-corrected with
// the clip w of the screen triangle's vertices, then mapped through the clipped
// triangle's vertex barycentrics or the vertex permutation of an unclipped one) and
// the screen-space depth z_ndc.
fn pixel_hit(d: FaceData, x: i32, y: i32) -> PixelHit {
    let t = d.t;
    let E = edge_at(t, tri_edges(t), pixel_centre(x), pixel_centre(y));
    let z = screen_depth(t, E);
    var b = screen_bary(t, E);
    if (PERSPECTIVE) {
        let q = b / t.w;
        b = q / (q.x + q.y + q.z);
    }
    if (CLIPPED && d.slot >= S.n_faces) {
        let cb = d.cb;
        return PixelHit(b.x * cb.b0.xyz + b.y * cb.b1.xyz + b.z * cb.b2.xyz, z);
    }
    if ((t.flags & FLAG_FLIPPED) != 0u) {
        return PixelHit(b.xzy, z);
    }
    return PixelHit(b, z);
}

// The surface point seen at pixel (x, y) with depth z_ndc (common/camera.wgsl).
fn surface_point(x: i32, y: i32, z_ndc: f32) -> vec3<f32> {
    let viewport = vec2<f32>(f32(S.width), f32(S.height));
    let centre = vec2<f32>(f32(x) + 0.5, f32(y) + 0.5);
    return unproject(frame.gpu_from_clip, viewport, centre, z_ndc);
}

fn interp(B: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> vec3<f32> {
    return B.x * a + B.y * b + B.z * c;
}

fn pack_rgba8(c: vec3<f32>) -> u32 {
    if (!GAMMA_LUT) {
        return quantize(c.x) | (quantize(c.y) << 8u) | (quantize(c.z) << 16u)
            | 0xff000000u;
    }
    let ir = quantize(c.x);
    let ig = 256u + quantize(c.y);
    let ib = 512u + quantize(c.z);
    let r = lut[ir >> 2u][ir & 3u];
    let g = lut[ig >> 2u][ig & 3u];
    let b = lut[ib >> 2u][ib & 3u];
    return r | (g << 8u) | (b << 16u) | 0xff000000u;
}

// Pixel pix shaded as seen on the triangle of `d`: its linear colour and the
// barycentrics it was interpolated with.
struct Shaded {
    c: vec3<f32>,
    B: vec3<f32>,
}

fn shade_at(pix: u32, d: FaceData) -> Shaded {
    let x = i32(pix % S.width);
    let y = i32(pix / S.width);
    let h = pixel_hit(d, x, y);
    let B = h.B;
    if (MODE == MODE_FLAT) {
        return Shaded(d.a0, B);
    }
    if (MODE == MODE_GOURAUD) {
        // Lighting at the vertices, colours interpolated.
        return Shaded(interp(B, d.a0, d.a1, d.a2), B);
    }
    // Phong: position, normal (renormalised) and colour interpolated; the
    // perspective-correct position of a perspective camera as the unprojected pixel
    // centre (an orthographic camera interpolates exactly on screen).
    var P: vec3<f32>;
    if (interpolated_point()) {
        P = interp(B, d.p0, d.p1, d.p2);
    } else {
        P = surface_point(x, y, h.z);
    }
    let N = safe_normalize(interp(B, d.a0, d.a1, d.a2));
    let C = interp(B, d.c0, d.c1, d.c2);
    return Shaded(shade_point(P, N, C, d.material), B);
}

fn put_extras(pix: u32, s: Shaded) {
    linear_out[pix] = vec4<f32>(s.c, 1.0);
    bary_out[pix] = vec4<f32>(s.B, 0.0);
}

// Per pixel listed by gather (each chunk of a split mesh: the pixels its faces won),
// into the RGBA8 image that pack_rgb packs.
@compute @workgroup_size(64)
fn shade(@builtin(global_invocation_id) gid: vec3<u32>,
         @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = gid.x + gid.y * nwg.x * WG;
    if (i >= atomicLoad(&pix_count[0])) {
        return;
    }
    let pix = pixels[i];
    let key = ~vis_low(pix);
    // The winning face in this chunk's numbering (wraps around below face_base).
    let face = (key >> FAN_BITS) - S.face_base;
    if (face >= S.n_faces) {
        return;  // another chunk's pixel
    }
    let s = shade_at(pix, face_data(face, key));
    image[pix] = pack_rgba8(s.c);
    if (EXTRAS) {
        put_extras(pix, s);
    }
}

// The RGBA8 value of pixel pix of a listed quad, seen on the triangle of `d` where
// `hit`. A background pixel is shaded too, with a covered pixel's triangle (every
// listed quad has one), and its colour dropped: a branch around the shading would
// cost more (llvmpipe runs its arithmetic anyway, and masks every load and store in
// it: docs/performance.md, "Figures behind the code").
fn quad_value(pix: u32, hit: bool, d: FaceData) -> u32 {
    let s = shade_at(pix, d);
    if (EXTRAS && hit) {
        put_extras(pix, s);
    }
    return select(S.background_rgba8, pack_rgba8(s.c), hit);
}

// A quad's pixel (pixels past the end repeat the last), its visibility key (as read:
// ~0 where no triangle covers it) and whether one does.
struct QuadPixel {
    pix: u32,
    key: u32,
    hit: bool,
}

fn quad_pixel(i: u32, last: u32) -> QuadPixel {
    let pix = min(i, last);
    let low = vis_low(pix);
    return QuadPixel(pix, ~low, is_hit(low));
}

// The key a quad's pixel is shaded with: its own, or for a background pixel the
// quad's covered one `any`.
fn shading_key(p: QuadPixel, any: u32) -> u32 {
    return select(any, p.key, p.hit);
}

// Per quad listed by gather with QUADS (an unsplit mesh): its four pixels shaded in
// turn, the background where no triangle covers one, written as the quad's three
// words of packed RGB8. With REUSE a pixel that sees the triangle its left neighbour
// sees reuses its data: only the lanes whose triangle changed load (llvmpipe skips the
// loads of the others: faster on large triangles, slower on small ones, where
// neighbours see different triangles and the masked loads cost more; the host turns
// it on by pixels per face, REUSE_PIXELS). Four calls, not a loop: on llvmpipe the
// loop made the pass slower; the four copies of the shading code take its pipeline
// longer to create (docs/performance.md, "Figures behind the code").
@compute @workgroup_size(64)
fn shade_quads(@builtin(global_invocation_id) gid: vec3<u32>,
               @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = gid.x + gid.y * nwg.x * WG;
    if (i >= atomicLoad(&pix_count[0])) {
        return;
    }
    let q = pixels[i];
    let last = S.width * S.height - 1u;
    let a = quad_pixel(4u * q, last);
    let b = quad_pixel(4u * q + 1u, last);
    let c = quad_pixel(4u * q + 2u, last);
    let e = quad_pixel(4u * q + 3u, last);
    // The first covered pixel's key (gather lists a quad only if one is covered).
    let any = select(select(select(e.key, c.key, c.hit), b.key, b.hit), a.key, a.hit);
    let ka = shading_key(a, any);
    let kb = shading_key(b, any);
    let kc = shading_key(c, any);
    let ke = shading_key(e, any);
    var d = face_data(ka >> FAN_BITS, ka);
    let va = quad_value(a.pix, a.hit, d);
    if (!REUSE || kb != ka) {
        d = face_data(kb >> FAN_BITS, kb);
    }
    let vb = quad_value(b.pix, b.hit, d);
    if (!REUSE || kc != kb) {
        d = face_data(kc >> FAN_BITS, kc);
    }
    let vc = quad_value(c.pix, c.hit, d);
    if (!REUSE || ke != kc) {
        d = face_data(ke >> FAN_BITS, ke);
    }
    put_rgb_words(q, rgb_words(va, vb, vc, quad_value(e.pix, e.hit, d)));
}
