// Provides Wide / Wide3: exact signed integers of up to 49 bits for the edge functions,
// as pairs of i32 -- value = h 2^24 + l with l in [0, 2^24) -- for adapters without
// shader-int64. Same functions and results as wide64.wgsl (the i64 version).
//
// Operands of the products are below 2^24 in magnitude (snapped coordinates and their
// differences, raster rule 5 of gpu_shading/backends/reference), so products stay
// below 2^48 and h below 2^25.

struct Wide {
    h: i32,
    l: i32,
}

struct Wide3 {
    h: vec3<i32>,
    l: vec3<i32>,
}

const WIDE_LOW_MASK: i32 = 0xffffff;

// Carry l into h so that l is in [0, 2^24) again (l in (-2^25, 2^25) on entry; >> is
// arithmetic on i32, a floor division by 2^24).
fn wide3_norm(h: vec3<i32>, l: vec3<i32>) -> Wide3 {
    return Wide3(h + (l >> vec3<u32>(24u)), l & vec3<i32>(WIDE_LOW_MASK));
}

// a b exactly for |a|, |b| < 2^24: 12-bit halves a = a1 2^12 + a0 (a0 in [0, 4096)),
// so every partial product fits in i32:
// a b = a1 b1 2^24 + (a1 b0 + a0 b1) 2^12 + a0 b0.
fn wide3_mul(a: vec3<i32>, b: vec3<i32>) -> Wide3 {
    let a1 = a >> vec3<u32>(12u);
    let a0 = a & vec3<i32>(0xfff);
    let b1 = b >> vec3<u32>(12u);
    let b0 = b & vec3<i32>(0xfff);
    let mid = a1 * b0 + a0 * b1;
    let h = a1 * b1 + (mid >> vec3<u32>(12u));
    let l = ((mid & vec3<i32>(0xfff)) << vec3<u32>(12u)) + a0 * b0;
    return wide3_norm(h, l);
}

fn wide3_mul_sub(a: vec3<i32>, b: vec3<i32>, c: vec3<i32>, d: vec3<i32>) -> Wide3 {
    let p = wide3_mul(a, b);
    let q = wide3_mul(c, d);
    return wide3_norm(p.h - q.h, p.l - q.l);
}

fn wide_mul_sub(a: i32, b: i32, c: i32, d: i32) -> Wide {
    let r = wide3_mul_sub(vec3<i32>(a), vec3<i32>(b), vec3<i32>(c), vec3<i32>(d));
    return Wide(r.h.x, r.l.x);
}

fn wide3_add(a: Wide3, b: Wide3) -> Wide3 {
    return wide3_norm(a.h + b.h, a.l + b.l);
}

// a + s for |s| < 2^24.
fn wide3_add_small(a: Wide3, s: vec3<i32>) -> Wide3 {
    return wide3_norm(a.h, a.l + s);
}

fn wide3_max(a: Wide3, b: Wide3) -> Wide3 {
    let take_a = (a.h > b.h) | ((a.h == b.h) & (a.l >= b.l));
    return Wide3(select(b.h, a.h, take_a), select(b.l, a.l, take_a));
}

fn wide3_nonneg(a: Wide3) -> vec3<bool> {
    return a.h >= vec3<i32>(0);
}

fn wide_sign(a: Wide) -> i32 {
    if (a.h < 0) {
        return -1;
    }
    return select(1, 0, a.h == 0 && a.l == 0);
}

fn wide_to_f32(a: Wide) -> f32 {
    return f32(a.h) * 16777216.0 + f32(a.l);
}

fn wide3_to_f32(a: Wide3) -> vec3<f32> {
    return vec3<f32>(a.h) * 16777216.0 + vec3<f32>(a.l);
}
