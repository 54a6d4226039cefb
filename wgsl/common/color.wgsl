// Provides the colour models of lecture 6.1 on the GPU, each the twin of the numpy
// function of the same name in gpu_shading/color.py (same argument order):
//   linear_to_srgb, srgb_to_linear, linear_to_gamma, gamma_to_linear, quantize,
//   rgb_to_hsv, hsv_to_rgb, rgb_to_cmy, cmy_to_rgb, rgb_to_cmyk, cmyk_to_rgb,
//   rgb_to_xyz, xyz_to_rgb, xyz_to_xyy, xyy_to_xyz, xyz_to_lab, lab_to_xyz,
//   lab_to_lch, lch_to_lab, delta_e_76, delta_e_2000, cie1931_cmf.
// Colours are vec3<f32> (CMYK vec4<f32>); RGB is linear sRGB unless a name says srgb.
//
// Numerics. WGSL's finite math assumption (WGSL spec 15.7.2, 15.7.3) lets an
// implementation assume no infinity or NaN arises at run time: an operation whose
// intermediate result would be one (x / 0, log2(0), overflow) yields an indeterminate
// value, and builtins are only specified on their domains (15.7.7; e.g. pow(x, y) is
// inherited from exp2(y * log2(x)), so it needs x > 0; x / y is specified for |y| in
// [2^-126, 2^126]; atan2(y, x) for |x| in that range; cos/sin for angles in [-pi, pi]).
// So every function below moves its operands into the domain before the call --
// clamping the base of pow, replacing a divisor that could be 0 -- and only then picks
// the branch. select() evaluates both of its value arguments, so it may choose between
// results but must never be the guard itself. Every finite input then gives a finite,
// defined result, provided the intermediate values stay within the f32 range.

// Smallest positive normal f32, 2^-126: below it divisions and atan2 are unspecified
// (and subnormals may be flushed to zero, 15.7.2).
const COLOR_TINY: f32 = 1.17549435e-38;

const SRGB_THRESHOLD_LINEAR: f32 = 0.0031308;
const SRGB_THRESHOLD_ENCODED: f32 = 0.04045;

// CIE L*a*b* constants in exact rational form (epsilon = 216/24389, kappa = 24389/27).
const CIE_EPSILON: f32 = 0.008856452;
const CIE_KAPPA: f32 = 903.2963;

// D65 chromaticity (IEC 61966-2-1) and its XYZ with Y = 1.
// In Python: color.D65_XY, color.D65_WHITE_XYZ.
const D65_XY: vec2<f32> = vec2<f32>(0.3127, 0.329);
const D65_WHITE_XYZ: vec3<f32> = vec3<f32>(0.95045593, 1.0, 1.0890578);

// Linear sRGB -> XYZ and back, derived from the sRGB primaries and D65 in color.py and
// rounded to f32. mat3x3 takes columns. In Python: color.XYZ_FROM_LINEAR_SRGB and
// color.LINEAR_SRGB_FROM_XYZ (a test checks these digits against them).
const XYZ_FROM_LINEAR_SRGB: mat3x3<f32> = mat3x3<f32>(
    vec3<f32>(0.41239080, 0.21263901, 0.019330818),
    vec3<f32>(0.35758433, 0.71516865, 0.11919478),
    vec3<f32>(0.18048079, 0.072192319, 0.95053214),
);
const LINEAR_SRGB_FROM_XYZ: mat3x3<f32> = mat3x3<f32>(
    vec3<f32>(3.2409699, -0.96924364, 0.055630080),
    vec3<f32>(-1.5373832, 1.8759675, -0.20397696),
    vec3<f32>(-0.49861076, 0.041555058, 1.0569715),
);

// ---------------------------------------------------------------------------------
// Helpers (not twins)
// ---------------------------------------------------------------------------------

// sqrt(x) for x >= 0, 0 for x <= 0. sqrt is inherited from 1 / inverseSqrt(x), which
// is infinite at 0, so the argument is kept >= 2^-126 and the 0 case picked after.
fn color_safe_sqrt(x: f32) -> f32 {
    let s = sqrt(max(x, COLOR_TINY));
    return select(s, 0.0, x <= 0.0);
}

// Angle in degrees -> [0, 360). In Python: color._wrap_degrees.
fn color_wrap_degrees(h: f32) -> f32 {
    let w = h - 360.0 * floor(h / 360.0);
    return select(w, w - 360.0, w >= 360.0);
}

// cos / sin of an angle in degrees, reduced to [-180, 180] first because WGSL only
// specifies their accuracy on [-pi, pi].
fn color_cos_deg(d: f32) -> f32 {
    return cos(radians(d - 360.0 * round(d / 360.0)));
}
fn color_sin_deg(d: f32) -> f32 {
    return sin(radians(d - 360.0 * round(d / 360.0)));
}

// atan2(b, a) in degrees in [0, 360), 0 where (a, b) = (0, 0). atan2 is specified
// only for |a| >= 2^-126, so where |b| > |a| it uses the identity
// atan2(b, a) = sign(b) * 90 - atan(a / b) with |a / b| <= 1 instead.
fn color_hue_deg(a: f32, b: f32) -> f32 {
    let big = max(abs(a), abs(b));
    if (big < COLOR_TINY) {
        return 0.0;
    }
    var h: f32;
    if (abs(a) >= abs(b)) {
        h = degrees(atan2(b, a));
    } else {
        h = select(-90.0, 90.0, b > 0.0) - degrees(atan(a / b));
    }
    return color_wrap_degrees(h);
}

// sqrt(C^7 / (C^7 + 25^7)) without overflow. In Python: color._sqrt_c7_ratio.
fn color_sqrt_c7_ratio(c: f32) -> f32 {
    let q = abs(c) / 25.0;
    if (q <= 1.0) {
        let q7 = q * q * q * q * q * q * q;
        return color_safe_sqrt(q7 / (q7 + 1.0));
    }
    let r = 1.0 / q;
    let r7 = r * r * r * r * r * r * r;
    return sqrt(1.0 / (1.0 + r7));
}

// ---------------------------------------------------------------------------------
// Transfer functions and quantisation
// ---------------------------------------------------------------------------------

// Mirrors gpu_shading.color.linear_to_srgb
// In Python: 12.92 c if c <= 0.0031308 else 1.055 c^(1/2.4) - 0.055, c clipped to [0, 1].
fn linear_to_srgb(c: vec3<f32>) -> vec3<f32> {
    let x = clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
    // pow's base is clamped to the branch's own domain (x > threshold > 0).
    let curve = 1.055 * pow(max(x, vec3<f32>(SRGB_THRESHOLD_LINEAR)), vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(curve, 12.92 * x, x <= vec3<f32>(SRGB_THRESHOLD_LINEAR));
}

// Mirrors gpu_shading.color.srgb_to_linear
// In Python: c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055)^2.4, c clipped.
fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    let x = clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
    // (x + 0.055) / 1.055 >= 0.052 > 0: pow's base is always in its domain here.
    let curve = pow((x + 0.055) / 1.055, vec3<f32>(2.4));
    return select(curve, x / 12.92, x <= vec3<f32>(SRGB_THRESHOLD_ENCODED));
}

// Mirrors gpu_shading.color.linear_to_gamma
// In Python: clip(c, 0, 1) ** (1 / gamma). Here gamma is clamped to [2^-10, 2^10] and
// pow's base to >= 2^-126 (0 is picked after), so y * log2(x) stays finite.
fn linear_to_gamma(c: vec3<f32>, gamma: f32) -> vec3<f32> {
    let x = clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
    let g = clamp(gamma, 0.0009765625, 1024.0);
    let curve = pow(max(x, vec3<f32>(COLOR_TINY)), vec3<f32>(1.0 / g));
    return select(curve, vec3<f32>(0.0), x <= vec3<f32>(0.0));
}

// Mirrors gpu_shading.color.gamma_to_linear
// In Python: clip(c, 0, 1) ** gamma, with the same guards as linear_to_gamma.
fn gamma_to_linear(c: vec3<f32>, gamma: f32) -> vec3<f32> {
    let x = clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
    let g = clamp(gamma, 0.0009765625, 1024.0);
    let curve = pow(max(x, vec3<f32>(COLOR_TINY)), vec3<f32>(g));
    return select(curve, vec3<f32>(0.0), x <= vec3<f32>(0.0));
}

// Mirrors gpu_shading.color.quantize
// In Python: floor(clip(c, 0, 1) * 255 + 0.5) as uint8 (round half up).
fn quantize(c: f32) -> u32 {
    return u32(floor(clamp(c, 0.0, 1.0) * 255.0 + 0.5));
}

// ---------------------------------------------------------------------------------
// HSV (hexcone model, Smith 1978)
// ---------------------------------------------------------------------------------

// Mirrors gpu_shading.color.rgb_to_hsv
// Returns (H degrees in [0, 360), S, V); greys get H = 0, black S = 0.
fn rgb_to_hsv(rgb: vec3<f32>) -> vec3<f32> {
    let v = max(rgb.r, max(rgb.g, rgb.b));
    let delta = v - min(rgb.r, min(rgb.g, rgb.b));
    // Divisors replaced before dividing; the zero cases are chosen after.
    let v_ok = abs(v) >= COLOR_TINY;
    let s = select(0.0, delta / select(1.0, v, v_ok), v_ok);
    let d_ok = delta >= COLOR_TINY;
    let d = select(1.0, delta, d_ok);
    var h: f32;
    if (v == rgb.r) {
        h = 60.0 * ((rgb.g - rgb.b) / d);
    } else if (v == rgb.g) {
        h = 60.0 * ((rgb.b - rgb.r) / d + 2.0);
    } else {
        h = 60.0 * ((rgb.r - rgb.g) / d + 4.0);
    }
    return vec3<f32>(select(0.0, color_wrap_degrees(h), d_ok), s, v);
}

// Mirrors gpu_shading.color.hsv_to_rgb
// h_i = floor(H / 60) mod 6 on H wrapped to [0, 360); the lecture's "h_i = 6" row is 5.
fn hsv_to_rgb(hsv: vec3<f32>) -> vec3<f32> {
    let h60 = color_wrap_degrees(hsv.x) / 60.0;
    let h_floor = floor(h60);
    let h_i = u32(h_floor) % 6u;
    let f = h60 - h_floor;
    let s = hsv.y;
    let v = hsv.z;
    let p = v * (1.0 - s);
    let q = v * (1.0 - s * f);
    let t = v * (1.0 - s * (1.0 - f));
    switch h_i {
        case 0u: { return vec3<f32>(v, t, p); }
        case 1u: { return vec3<f32>(q, v, p); }
        case 2u: { return vec3<f32>(p, v, t); }
        case 3u: { return vec3<f32>(p, q, v); }
        case 4u: { return vec3<f32>(t, p, v); }
        default: { return vec3<f32>(v, p, q); }
    }
}

// ---------------------------------------------------------------------------------
// CMY and CMYK
// ---------------------------------------------------------------------------------

// Mirrors gpu_shading.color.rgb_to_cmy
fn rgb_to_cmy(rgb: vec3<f32>) -> vec3<f32> {
    return 1.0 - rgb;
}

// Mirrors gpu_shading.color.cmy_to_rgb
fn cmy_to_rgb(cmy: vec3<f32>) -> vec3<f32> {
    return 1.0 - cmy;
}

// Mirrors gpu_shading.color.rgb_to_cmyk
// K = 1 - V, (C, M, Y) = (V - RGB) / V with V = max(R, G, B); black -> (0, 0, 0, 1).
fn rgb_to_cmyk(rgb: vec3<f32>) -> vec4<f32> {
    let v = max(rgb.r, max(rgb.g, rgb.b));
    let v_ok = abs(v) >= COLOR_TINY;
    let safe_v = select(1.0, v, v_ok);
    let cmy = select(vec3<f32>(0.0), (safe_v - rgb) / safe_v, v_ok);
    return vec4<f32>(cmy, 1.0 - v);
}

// Mirrors gpu_shading.color.cmyk_to_rgb
fn cmyk_to_rgb(cmyk: vec4<f32>) -> vec3<f32> {
    return (1.0 - cmyk.xyz) * (1.0 - cmyk.w);
}

// ---------------------------------------------------------------------------------
// CIE XYZ, xyY
// ---------------------------------------------------------------------------------

// Mirrors gpu_shading.color.rgb_to_xyz
fn rgb_to_xyz(rgb: vec3<f32>) -> vec3<f32> {
    return XYZ_FROM_LINEAR_SRGB * rgb;
}

// Mirrors gpu_shading.color.xyz_to_rgb
fn xyz_to_rgb(xyz: vec3<f32>) -> vec3<f32> {
    return LINEAR_SRGB_FROM_XYZ * xyz;
}

// Mirrors gpu_shading.color.xyz_to_xyy
// Where X + Y + Z = 0 the chromaticity is D65's and Y passes through.
fn xyz_to_xyy(xyz: vec3<f32>) -> vec3<f32> {
    let sum = xyz.x + xyz.y + xyz.z;
    let ok = abs(sum) >= COLOR_TINY;
    let xy = select(D65_XY, xyz.xy / select(1.0, sum, ok), ok);
    return vec3<f32>(xy, xyz.y);
}

// Mirrors gpu_shading.color.xyy_to_xyz
// Where y = 0 the result is (0, 0, 0).
fn xyy_to_xyz(xyy: vec3<f32>) -> vec3<f32> {
    let ok = abs(xyy.y) >= COLOR_TINY;
    let y_over_y = select(0.0, xyy.z / select(1.0, xyy.y, ok), ok);
    return vec3<f32>(
        xyy.x * y_over_y,
        select(0.0, xyy.z, ok),
        (1.0 - xyy.x - xyy.y) * y_over_y,
    );
}

// ---------------------------------------------------------------------------------
// CIE 1976 L*a*b* and LCh
// ---------------------------------------------------------------------------------

// Mirrors gpu_shading.color.xyz_to_lab
// f(t) = t^(1/3) if t > epsilon else (kappa t + 16) / 116, t = XYZ / white.
fn xyz_to_lab(xyz: vec3<f32>) -> vec3<f32> {
    let t = xyz / D65_WHITE_XYZ;
    // pow's base clamped to the cube-root branch's own domain (t > epsilon > 0).
    let cube_root = pow(max(t, vec3<f32>(CIE_EPSILON)), vec3<f32>(1.0 / 3.0));
    let f = select((CIE_KAPPA * t + 16.0) / 116.0, cube_root, t > vec3<f32>(CIE_EPSILON));
    return vec3<f32>(116.0 * f.y - 16.0, 500.0 * (f.x - f.y), 200.0 * (f.y - f.z));
}

// Mirrors gpu_shading.color.lab_to_xyz
fn lab_to_xyz(lab: vec3<f32>) -> vec3<f32> {
    let fy = (lab.x + 16.0) / 116.0;
    let f = vec3<f32>(fy + lab.y / 500.0, fy, fy - lab.z / 200.0);
    let f3 = f * f * f;
    var r = select((116.0 * f - 16.0) / CIE_KAPPA, f3, f3 > vec3<f32>(CIE_EPSILON));
    r.y = select(lab.x / CIE_KAPPA, f3.y, lab.x > CIE_KAPPA * CIE_EPSILON);
    return r * D65_WHITE_XYZ;
}

// Mirrors gpu_shading.color.lab_to_lch
// (L, C, h degrees in [0, 360)); h = 0 where C = 0.
fn lab_to_lch(lab: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(lab.x, length(lab.yz), color_hue_deg(lab.y, lab.z));
}

// Mirrors gpu_shading.color.lch_to_lab
fn lch_to_lab(lch: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(lch.x, lch.y * color_cos_deg(lch.z), lch.y * color_sin_deg(lch.z));
}

// ---------------------------------------------------------------------------------
// Colour differences
// ---------------------------------------------------------------------------------

// Mirrors gpu_shading.color.delta_e_76
fn delta_e_76(lab1: vec3<f32>, lab2: vec3<f32>) -> f32 {
    let d = lab1 - lab2;
    return color_safe_sqrt(dot(d, d));
}

// Mirrors gpu_shading.color.delta_e_2000
// CIEDE2000 with k_L = k_C = k_H = 1; Sharma, Wu & Dalal (2005), steps 1-3.
fn delta_e_2000(lab1: vec3<f32>, lab2: vec3<f32>) -> f32 {
    let c_bar = 0.5 * (length(lab1.yz) + length(lab2.yz));
    let g = 0.5 * (1.0 - color_sqrt_c7_ratio(c_bar));
    let a1p = (1.0 + g) * lab1.y;
    let a2p = (1.0 + g) * lab2.y;
    let c1p = length(vec2<f32>(a1p, lab1.z));
    let c2p = length(vec2<f32>(a2p, lab2.z));
    let h1p = color_hue_deg(a1p, lab1.z);
    let h2p = color_hue_deg(a2p, lab2.z);

    let dlp = lab2.x - lab1.x;
    let dcp = c2p - c1p;
    let zero_chroma = c1p * c2p == 0.0;
    var dhp = h2p - h1p;
    if (dhp > 180.0) {
        dhp -= 360.0;
    } else if (dhp < -180.0) {
        dhp += 360.0;
    }
    dhp = select(dhp, 0.0, zero_chroma);
    let d_hp = 2.0 * color_safe_sqrt(c1p * c2p) * color_sin_deg(0.5 * dhp);

    let lp_bar = 0.5 * (lab1.x + lab2.x);
    let cp_bar = 0.5 * (c1p + c2p);
    let h_sum = h1p + h2p;
    var hp_bar = 0.5 * h_sum;
    if (zero_chroma) {
        hp_bar = h_sum;
    } else if (abs(h1p - h2p) > 180.0) {
        hp_bar = select(0.5 * (h_sum - 360.0), 0.5 * (h_sum + 360.0), h_sum < 360.0);
    }

    let t = 1.0 - 0.17 * color_cos_deg(hp_bar - 30.0) + 0.24 * color_cos_deg(2.0 * hp_bar)
        + 0.32 * color_cos_deg(3.0 * hp_bar + 6.0) - 0.20 * color_cos_deg(4.0 * hp_bar - 63.0);
    let e = (hp_bar - 275.0) / 25.0;
    let d_theta = 30.0 * exp(-e * e);
    let r_c = 2.0 * color_sqrt_c7_ratio(cp_bar);
    let lm50_sq = (lp_bar - 50.0) * (lp_bar - 50.0);
    let s_l = 1.0 + 0.015 * lm50_sq / sqrt(20.0 + lm50_sq);
    let s_c = 1.0 + 0.045 * cp_bar;
    let s_h = 1.0 + 0.015 * cp_bar * t;
    let r_t = -color_sin_deg(2.0 * d_theta) * r_c;

    let tl = dlp / s_l;
    let tc = dcp / s_c;
    let th = d_hp / s_h;
    return color_safe_sqrt(tl * tl + tc * tc + th * th + r_t * tc * th);
}

// ---------------------------------------------------------------------------------
// CIE 1931 colour-matching functions (Wyman, Sloan & Shirley 2013, multi-lobe fit)
// ---------------------------------------------------------------------------------

// One piecewise Gaussian lobe: alpha exp(-((lambda - mu) / sigma)^2 / 2), sigma =
// sigma_1 below mu, sigma_2 above. In Python: color.WYMAN_2013_CMF_LOBES.
// t is clamped to +-64 (exp(-2048) is 0 in f32 anyway) so t * t cannot overflow.
fn color_cmf_lobe(lambda_nm: f32, alpha: f32, mu: f32, sigma_1: f32, sigma_2: f32) -> f32 {
    let t = clamp((lambda_nm - mu) / select(sigma_2, sigma_1, lambda_nm < mu), -64.0, 64.0);
    return alpha * exp(-0.5 * t * t);
}

// Mirrors gpu_shading.color.cie1931_cmf
fn cie1931_cmf(wavelength_nm: f32) -> vec3<f32> {
    let l = wavelength_nm;
    let x = color_cmf_lobe(l, 1.056, 599.8, 37.9, 31.0) + color_cmf_lobe(l, 0.362, 442.0, 16.0, 26.7)
        + color_cmf_lobe(l, -0.065, 501.1, 20.4, 26.2);
    let y = color_cmf_lobe(l, 0.821, 568.8, 46.9, 40.5) + color_cmf_lobe(l, 0.286, 530.9, 16.3, 31.1);
    let z = color_cmf_lobe(l, 1.217, 437.0, 11.8, 36.0) + color_cmf_lobe(l, 0.681, 459.0, 26.0, 13.8);
    return vec3<f32>(x, y, z);
}
