// Provides Wide / Wide3: exact signed integers of up to 49 bits for the edge functions,
// here as i64 (adapter feature shader-int64). wide32.wgsl provides the same
// functions with pairs of i32 for adapters without it; both give bit-identical
// results, including the float conversion (split at bit 24 in both).
//
// Operands of the products are below 2^24 in magnitude (snapped coordinates and their
// differences, raster rule 5 of gpu_shading/backends/reference), so products stay
// below 2^48.

alias Wide = i64;
alias Wide3 = vec3<i64>;

// a b - c d, exactly.
fn wide_mul_sub(a: i32, b: i32, c: i32, d: i32) -> Wide {
    return i64(a) * i64(b) - i64(c) * i64(d);
}

fn wide3_mul_sub(a: vec3<i32>, b: vec3<i32>, c: vec3<i32>, d: vec3<i32>) -> Wide3 {
    return vec3<i64>(a) * vec3<i64>(b) - vec3<i64>(c) * vec3<i64>(d);
}

fn wide3_add(a: Wide3, b: Wide3) -> Wide3 {
    return a + b;
}

fn wide3_add_small(a: Wide3, s: vec3<i32>) -> Wide3 {
    return a + vec3<i64>(s);
}

fn wide3_max(a: Wide3, b: Wide3) -> Wide3 {
    return max(a, b);
}

fn wide3_nonneg(a: Wide3) -> vec3<bool> {
    return a >= vec3<i64>(0li);
}

fn wide_sign(a: Wide) -> i32 {
    return select(select(0, 1, a > 0li), -1, a < 0li);
}

// To f32 as f32(a >> 24) 2^24 + f32(a & (2^24 - 1)), the same roundings as the i32
// pair representation.
fn wide_to_f32(a: Wide) -> f32 {
    return f32(i32(a >> 24u)) * 16777216.0 + f32(i32(a & 0xffffffli));
}

fn wide3_to_f32(a: Wide3) -> vec3<f32> {
    let h = vec3<f32>(vec3<i32>(a >> vec3<u32>(24u)));
    let l = vec3<f32>(vec3<i32>(a & vec3<i64>(0xffffffli)));
    return h * 16777216.0 + l;
}
