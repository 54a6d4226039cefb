// Provides the precision study's kernel `shade_pixels`: the illumination model of
// gpu_shading.lighting.shade (lecture 6.2-6.3) for one ambient, one point (with
// attenuation) and one directional light and a Phong (R.V)^n material, evaluated per
// pixel in the scalar type `real` of one of the two files below
// (benchmarks/precision.py loads precision_f32.wgsl and precision_f64.wgsl and compares
// both with the float64 numpy formulas on the same inputs).
//
// Why its own copy of the formulas rather than lighting.wgsl: that file is float32
// throughout, and Vulkan's pow/exp2/log2 have no 64-bit form, so x^n here is repeated
// squaring over the integer shininess n -- the same operations in both precisions.
//
// #include real_f32.wgsl | real_f64.wgsl

// Per pixel: surface point P and unit normal N (3 reals each, world space).
@group(0) @binding(0) var<storage, read> points: array<real>;
@group(0) @binding(1) var<storage, read> normals: array<real>;
// eye(3), light position(3), light intensity(3), attenuation c0 c1 c2(3), unit
// direction towards the directional light(3), its intensity(3), ambient intensity(3),
// ka(3), kd(3), ks(3), shininess n (an integer), pixel count.
@group(0) @binding(2) var<storage, read> params: array<real>;
// Per pixel: linear RGB clamped to [0, 1] (3 reals).
@group(0) @binding(3) var<storage, read_write> colors: array<real>;

// Mirrors gpu_shading.lighting.LENGTH2_EPS (an abstract constant: exact in either type).
const LENGTH2_EPS = 1e-30;

fn p3(k: u32) -> real3 {
    return real3(params[k], params[k + 1u], params[k + 2u]);
}

fn point_at(i: u32) -> real3 {
    return real3(points[3u * i], points[3u * i + 1u], points[3u * i + 2u]);
}

fn normal_at(i: u32) -> real3 {
    return real3(normals[3u * i], normals[3u * i + 1u], normals[3u * i + 2u]);
}

// Mirrors gpu_shading.lighting.safe_normalize.
fn safe_normalize_r(v: real3) -> real3 {
    let l2 = dot(v, v);
    if (l2 > real(LENGTH2_EPS)) {
        return v / sqrt(l2);
    }
    return real3(0.0);
}

// Mirrors gpu_shading.lighting.spec_power for an integer exponent n >= 0:
// max(base, 0)^n with 0^0 = 1, by repeated squaring.
fn spec_power_int(base: real, n: u32) -> real {
    if (n == 0u) {
        return real(1.0);
    }
    if (base <= real(0.0)) {
        return real(0.0);
    }
    var result = real(1.0);
    var b = base;
    var e = n;
    loop {
        if (e == 0u) {
            break;
        }
        if ((e & 1u) == 1u) {
            result = result * b;
        }
        b = b * b;
        e = e >> 1u;
    }
    return result;
}

// Mirrors gpu_shading.lighting.phong_specular (integer n).
fn phong_spec(N: real3, L: real3, V: real3, n: u32) -> real {
    let ndl = dot(N, L);
    if (ndl <= real(0.0)) {
        return real(0.0);
    }
    let R = real(2.0) * ndl * N - L;
    return spec_power_int(dot(R, V), n);
}

// Mirrors gpu_shading.lighting.attenuation.
fn attenuation_r(d: real, c: real3) -> real {
    let denom = c.x + c.y * d + c.z * d * d;
    if (denom > real(1.0)) {
        return real(1.0) / denom;
    }
    return real(1.0);
}

@compute @workgroup_size(64)
fn shade_pixels(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= u32(params[31])) {
        return;
    }
    let P = point_at(i);
    let N = normal_at(i);
    let eye = p3(0u);
    let ka = p3(21u);
    let kd = p3(24u);
    let ks = p3(27u);
    let n = u32(params[30]);
    // Where the precision is lost: differences of world coordinates.
    let V = safe_normalize_r(eye - P);
    var I = ka * p3(18u);
    // Point light.
    let to_light = p3(3u) - P;
    let L = safe_normalize_r(to_light);
    let f = attenuation_r(sqrt(dot(to_light, to_light)), p3(9u));
    I += f * p3(6u) * (kd * max(dot(N, L), real(0.0)) + ks * phong_spec(N, L, V, n));
    // Directional light.
    let Ld = p3(12u);
    I += p3(15u) * (kd * max(dot(N, Ld), real(0.0)) + ks * phong_spec(N, Ld, V, n));
    let c = clamp(I, real3(0.0), real3(1.0));
    colors[3u * i] = c.x;
    colors[3u * i + 1u] = c.y;
    colors[3u * i + 2u] = c.z;
}
