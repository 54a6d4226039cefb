// Provides the local illumination model (lecture 6.2-6.3) for every GPU backend:
// structs Light and Material, the specialisation overrides (SPECULAR, PHONG_MODEL,
// BLINN_MODEL, COOK_TORRANCE_MODEL, ATTENUATION, VERTEX_COLORS), the twins of
// gpu_shading.lighting (safe_normalize, spec_power, reflection_vector, phong_specular,
// blinn_specular, attenuation, spot_factor, schlick_fresnel, ggx_distribution,
// smith_visibility, cook_torrance; reference.view_vectors as view_vector), one contribution
// function per light kind, light_contribution (dispatch on Light.kind), ambient_term,
// vertex_colored and shade_clamp.
//
// Declares no bindings and no entry points: each backend declares its own buffers
// (pipeline/bindings.wgsl, compute/shade_bindings.wgsl); common/lighting_loop.wgsl's
// shade_point() loops over them, in array order, as
// gpu_shading.lighting.shade does:
//
//     var I = vec3<f32>(0.0);
//     for each light:  I += ambient_term(...)        if kind == LIGHT_AMBIENT
//                      I += light_contribution(...)  otherwise
//     colour = shade_clamp(I);                        // the one explicit final clamp
//
// Struct layouts are mirrored by LIGHT_DTYPE / MATERIAL_DTYPE in
// gpu_shading/gpu/packing.py (tests/gpu/test_packing.py round-trips them through a shader).
//
// Specialisation (gpu_shading.features.FeatureKey.constants): the override constants
// below leave out the terms a scene does not use. Each guards its term with an `if`
// that folds when the pipeline is created, and Mesa removes the dead branch (measured:
// see gpu_shading/features.py). Every term left out is one the general path evaluates
// to an exact 0 (k_s spec with k_s = 0) or an exact 1 (f_att for (1, 0, 0)), so both
// give the same bits. The defaults are the general path: every term compiled in, the
// uniforms (Material.ks, .model, .vertex_colors, Light.attenuation) decide.
//
// Numerics: WGSL leaves some builtins undefined on part of their domain, so every guard
// sits *before* the call, as a branch (select() would evaluate both sides):
//   pow(x, y)     undefined for x < 0, and for x = 0 with y <= 0   -> spec_power
//   normalize(v)  undefined (division by zero) for v = 0           -> safe_normalize
//   1.0 / x       inf/NaN for x = 0                                 -> attenuation

const LIGHT_AMBIENT: u32 = 0u;
const LIGHT_DIRECTIONAL: u32 = 1u;
const LIGHT_POINT: u32 = 2u;
const LIGHT_SPOT: u32 = 3u;

const MODEL_PHONG: u32 = 0u;
const MODEL_BLINN: u32 = 1u;
const MODEL_COOK_TORRANCE: u32 = 2u;
const MODEL_UNLIT: u32 = 3u;

// false: no material has k_s > 0 -- reflected() is k_d max(N.L, 0) alone.
override SPECULAR: bool = true;
// Some material with k_s > 0 uses (R.V)^n / (N.H)^n; with only one of them true the
// per-material branch on Material.model is compiled out.
override PHONG_MODEL: bool = true;
override BLINN_MODEL: bool = true;
// Some material uses the Cook-Torrance model (whatever its k_s: Schlick's Fresnel
// reflects at grazing angles even with F0 = 0). false: the per-material branch to
// cook_torrance() is compiled out, and the other models run exactly as without it.
override COOK_TORRANCE_MODEL: bool = true;
// false: every point and spot light has attenuation (1, 0, 0), i.e. f_att = 1.
override ATTENUATION: bool = true;
// false: no material multiplies k_a, k_d by the vertex colour.
override VERTEX_COLORS: bool = true;
// Some material is unlit (its k_d shown as it is, times the vertex colour).
// false: the per-material branch in shade_point (lighting_loop.wgsl) is compiled out.
override UNLIT_MODEL: bool = true;

// Mirrors gpu_shading.lighting.LENGTH2_EPS (a normal f32: the smallest is ~1.2e-38).
const LENGTH2_EPS: f32 = 1e-30;
// Mirrors gpu_shading.lighting.NV_MIN: the smallest N.V (and N.L) cook_torrance uses.
const NV_MIN: f32 = 1e-4;
const PI: f32 = 3.14159265358979;

struct Light {
    // point/spot: world position; directional: unit direction towards the light.
    position: vec3<f32>,
    kind: u32,
    // spot: unit axis from the light outwards (unused by other kinds).
    direction: vec3<f32>,
    cos_cutoff: f32,
    intensity: vec3<f32>,
    exponent: f32,
    // (c0, c1, c2) of f_att = min(1, 1 / (c0 + c1 d + c2 d^2)).
    attenuation: vec3<f32>,
    _pad: f32,
}

struct Material {
    ka: vec3<f32>,
    shininess: f32,
    kd: vec3<f32>,
    model: u32,          // MODEL_PHONG, MODEL_BLINN, MODEL_COOK_TORRANCE, MODEL_UNLIT
    ks: vec3<f32>,       // Cook-Torrance: F0
    vertex_colors: u32,  // 1: ka and kd are multiplied by the vertex colour
    roughness: f32,      // Cook-Torrance only (alpha = roughness^2)
    metallic: f32,       // Cook-Torrance only
    _pad: vec2<f32>,
}

// Mirrors gpu_shading.lighting.safe_normalize
fn safe_normalize(v: vec3<f32>) -> vec3<f32> {
    let l2 = dot(v, v);
    // normalize(0) divides by zero: guard first; also catches NaN (comparison false).
    if (!(l2 > LENGTH2_EPS)) {
        return vec3<f32>(0.0);
    }
    return v / sqrt(l2);
}

// Mirrors gpu_shading.backends.reference.view_vectors: the unit vector V from P towards the
// viewer; an orthographic camera (orthographic != 0) has its viewer at infinity, in the
// constant direction view_dir (Frame.eye / .orthographic / .view_dir, camera.wgsl).
fn view_vector(P: vec3<f32>, eye: vec3<f32>, orthographic: u32, view_dir: vec3<f32>)
    -> vec3<f32> {
    if (orthographic != 0u) {
        return view_dir;
    }
    return safe_normalize(eye - P);
}

// Mirrors gpu_shading.lighting.spec_power
// In Python: 1 if n == 0 else (max(base, 0) ** n if base > 0 else 0).
fn spec_power(base: f32, n: f32) -> f32 {
    if (n == 0.0) {
        return 1.0;  // 0^0 = 1 by the lecture's convention
    }
    // pow(x, y) is undefined for x < 0 and for x = 0, y <= 0 (WGSL builtin domain).
    if (!(base > 0.0)) {
        return 0.0;
    }
    return pow(base, n);
}

// Mirrors gpu_shading.lighting.reflection_vector
fn reflection_vector(L: vec3<f32>, N: vec3<f32>) -> vec3<f32> {
    return 2.0 * dot(L, N) * N - L;
}

// Mirrors gpu_shading.lighting.phong_specular
fn phong_specular(N: vec3<f32>, L: vec3<f32>, V: vec3<f32>, n: f32) -> f32 {
    if (!(dot(N, L) > 0.0)) {
        return 0.0;  // no highlight on the dark side
    }
    return spec_power(dot(reflection_vector(L, N), V), n);
}

// Mirrors gpu_shading.lighting.blinn_specular
fn blinn_specular(N: vec3<f32>, L: vec3<f32>, V: vec3<f32>, n: f32) -> f32 {
    if (!(dot(N, L) > 0.0)) {
        return 0.0;
    }
    let H = safe_normalize(L + V);
    return spec_power(dot(N, H), n);
}

// Mirrors gpu_shading.lighting.attenuation
fn attenuation(d: f32, c: vec3<f32>) -> f32 {
    let denom = c.x + c.y * d + c.z * d * d;
    // Divide only where the result is < 1; this also keeps c0 = 0 at d = 0 defined.
    if (denom > 1.0) {
        return 1.0 / denom;
    }
    return 1.0;
}

// Mirrors gpu_shading.lighting.spot_factor
fn spot_factor(L: vec3<f32>, axis: vec3<f32>, cos_cutoff: f32, exponent: f32) -> f32 {
    let cos_a = -dot(L, axis);
    if (cos_a >= cos_cutoff) {  // the cone's boundary is inside
        return spec_power(cos_a, exponent);
    }
    return 0.0;
}

// Mirrors gpu_shading.lighting.schlick_fresnel
// In Python: F0 + (1 - F0) (1 - clip(cos, 0, 1))^5  (Schlick 1994).
fn schlick_fresnel(cos_theta: f32, F0: vec3<f32>) -> vec3<f32> {
    let c = 1.0 - clamp(cos_theta, 0.0, 1.0);
    let c5 = (c * c) * (c * c) * c;  // not pow(): undefined for c = 0
    return F0 + (1.0 - F0) * c5;
}

// Mirrors gpu_shading.lighting.ggx_distribution
// GGX / Trowbridge-Reitz (Walter et al. 2007, eq. 33); 0 where N.H <= 0.
fn ggx_distribution(n_dot_h: f32, alpha: f32) -> f32 {
    if (!(n_dot_h > 0.0)) {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let d = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;  // >= a2 > 0 for N.H in (0, 1]
    return a2 / (PI * d * d);
}

// Mirrors gpu_shading.lighting.smith_visibility
// G2 / (4 N.L N.V), height-correlated Smith for GGX (Heitz 2014, eq. 99), in the form
// without tangents (Lagarde & de Rousiers 2014); N.L, N.V > 0.
fn smith_visibility(n_dot_l: f32, n_dot_v: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let gv = n_dot_l * sqrt(n_dot_v * n_dot_v * (1.0 - a2) + a2);
    let gl = n_dot_v * sqrt(n_dot_l * n_dot_l * (1.0 - a2) + a2);
    return 0.5 / (gv + gl);
}

// Mirrors gpu_shading.lighting.cook_torrance
// pi f_r max(N.L, 0): the diffuse layer weighted by what the specular one lets through
// both ways, (1 - F(N.L)) (1 - F(N.V)), plus pi D Vis F(V.H); zero where N.L <= 0.
fn cook_torrance(
    N: vec3<f32>, L: vec3<f32>, V: vec3<f32>, kd: vec3<f32>, ks: vec3<f32>,
    roughness: f32, metallic: f32
) -> vec3<f32> {
    let nl = dot(N, L);
    if (!(nl > 0.0)) {
        return vec3<f32>(0.0);
    }
    let nl_c = max(nl, NV_MIN);
    // Interpolated normals turn slightly away from the viewer at silhouettes.
    let nv = max(dot(N, V), NV_MIN);
    let H = safe_normalize(L + V);
    let alpha = roughness * roughness;
    let F0 = (1.0 - metallic) * ks + metallic * kd;
    let spec = (PI * ggx_distribution(dot(N, H), alpha) * smith_visibility(nl_c, nv, alpha))
        * schlick_fresnel(dot(V, H), F0);
    let w = (1.0 - schlick_fresnel(nl_c, F0)) * (1.0 - schlick_fresnel(nv, F0));
    return (w * ((1.0 - metallic) * kd) + spec) * nl_c;
}

// ka or kd, multiplied per channel by the vertex colour when the material asks for it.
// In Python: np.where(use_vertex_color, k * vertex_color, k)  (lighting.shade).
fn vertex_colored(k: vec3<f32>, m: Material, color: vec3<f32>) -> vec3<f32> {
    if (VERTEX_COLORS && m.vertex_colors != 0u) {
        return k * color;
    }
    return k;
}

// k_d max(N.L, 0) + k_s spec for a unit L: the part shared by every non-ambient kind.
// A Cook-Torrance material replaces the whole bracket (cook_torrance).
fn reflected(N: vec3<f32>, L: vec3<f32>, V: vec3<f32>, m: Material, kd_eff: vec3<f32>)
    -> vec3<f32> {
    if (COOK_TORRANCE_MODEL && m.model == MODEL_COOK_TORRANCE) {
        return cook_torrance(N, L, V, kd_eff, m.ks, m.roughness, m.metallic);
    }
    let diffuse = max(dot(N, L), 0.0);
    if (!SPECULAR) {
        return kd_eff * diffuse;  // the general path adds k_s spec = 0 exactly
    }
    var spec: f32;
    if (BLINN_MODEL && (!PHONG_MODEL || m.model == MODEL_BLINN)) {
        spec = blinn_specular(N, L, V, m.shininess);
    } else {
        spec = phong_specular(N, L, V, m.shininess);
    }
    return kd_eff * diffuse + m.ks * spec;
}

// k_a I_a (lighting.shade's AmbientLight branch); ka_eff = vertex_colored(m.ka, ...).
fn ambient_term(light: Light, ka_eff: vec3<f32>) -> vec3<f32> {
    return ka_eff * light.intensity;
}

// Directional light: L = light.position (unit, towards the light), f_att = 1.
fn directional_contribution(
    light: Light, N: vec3<f32>, V: vec3<f32>, m: Material, kd_eff: vec3<f32>
) -> vec3<f32> {
    return light.intensity * reflected(N, light.position, V, m, kd_eff);
}

// Point light: L = normalize(position - P), f = f_att(d).
fn point_contribution(
    light: Light, P: vec3<f32>, N: vec3<f32>, V: vec3<f32>, m: Material,
    kd_eff: vec3<f32>
) -> vec3<f32> {
    let to_light = light.position - P;
    let L = safe_normalize(to_light);
    var f = 1.0;
    if (ATTENUATION) {
        f = attenuation(sqrt(dot(to_light, to_light)), light.attenuation);
    }
    return (f * light.intensity) * reflected(N, L, V, m, kd_eff);
}

// Spot light: a point light times the cone factor, f = f_att(d) s.
fn spot_contribution(
    light: Light, P: vec3<f32>, N: vec3<f32>, V: vec3<f32>, m: Material,
    kd_eff: vec3<f32>
) -> vec3<f32> {
    let to_light = light.position - P;
    let L = safe_normalize(to_light);
    var f = 1.0;
    if (ATTENUATION) {
        f = attenuation(sqrt(dot(to_light, to_light)), light.attenuation);
    }
    f *= spot_factor(L, light.direction, light.cos_cutoff, light.exponent);
    return (f * light.intensity) * reflected(N, L, V, m, kd_eff);
}

// f_att s I_l (k_d max(N.L, 0) + k_s spec) for one non-ambient light (zero for an
// ambient one: use ambient_term). P: world position, N: unit normal (or zero), V: unit
// vector towards the viewer, kd_eff = vertex_colored(m.kd, m, colour).
fn light_contribution(
    light: Light, P: vec3<f32>, N: vec3<f32>, V: vec3<f32>, m: Material,
    kd_eff: vec3<f32>
) -> vec3<f32> {
    switch light.kind {
        case LIGHT_DIRECTIONAL: {
            return directional_contribution(light, N, V, m, kd_eff);
        }
        case LIGHT_POINT: {
            return point_contribution(light, P, N, V, m, kd_eff);
        }
        case LIGHT_SPOT: {
            return spot_contribution(light, P, N, V, m, kd_eff);
        }
        default: {
            return vec3<f32>(0.0);
        }
    }
}

// The explicit final clamp of gpu_shading.lighting.shade, once, after the sum.
fn shade_clamp(I: vec3<f32>) -> vec3<f32> {
    return clamp(I, vec3<f32>(0.0), vec3<f32>(1.0));
}
