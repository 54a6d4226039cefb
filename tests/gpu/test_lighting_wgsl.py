"""common/lighting.wgsl: compiles alone, and each twin agrees with gpu_shading.lighting.

The twins run elementwise in a compute pass on float32 inputs; numpy evaluates the
same float32 values in float64. Inputs are random plus the edge cases the formulas
define explicitly: N.L = 0, L = 0, shininess 0 / 1e-3 / 1e4, a spot exactly at its
cutoff, c0 = 0 at d = 0.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path

import numpy as np
import pytest

import gpu_shading
from gpu_shading import compare, lighting
from gpu_shading.backends import reference
from gpu_shading.features import feature_key
from gpu_shading.gpu import packing
from gpu_shading.gpu.device import get_gpu
from gpu_shading.gpu.shaders import load, wgsl_source
from gpu_shading.mesh import prepare
from gpu_shading.scene import (
    AmbientLight,
    DirectionalLight,
    Material,
    PointLight,
    SpotLight,
)
from gpu_shading.scene.toml import load_scene

from support.imagecheck import check_against_oracle
from support.tolerances import TOLERANCES as TOL
from support.wgsl_compute import requires_gpu, run_compute

pytestmark = requires_gpu

RNG_SEED = 20240613


def test_lighting_wgsl_compiles_alone():
    source = wgsl_source("common/lighting.wgsl")
    assert "@group" not in source and "@binding" not in source  # no bindings
    module = get_gpu().device.create_shader_module(code=source)
    info = module.get_compilation_info()
    assert not [m for m in info if m.type == "error"]


def test_camera_wgsl_compiles_alone():
    get_gpu().device.create_shader_module(code=wgsl_source("common/camera.wgsl"))


def test_every_twin_names_its_python_function():
    source = wgsl_source("common/lighting.wgsl")
    for name in (
        "safe_normalize",
        "spec_power",
        "reflection_vector",
        "phong_specular",
        "blinn_specular",
        "attenuation",
        "spot_factor",
        "schlick_fresnel",
        "ggx_distribution",
        "smith_visibility",
        "cook_torrance",
    ):
        # The Mirrors line, then only comment lines, then the function.
        pattern = rf"// Mirrors gpu_shading\.lighting\.{name}\n(//[^\n]*\n)*fn {name}\("
        assert re.search(pattern, source), name


# ----------------------------------------------------------------- elementwise twins

#: Each case row holds K vec4 inputs; column meaning per twin is documented below.
K = 4

_TWIN_SHADER = """
@group(0) @binding(0) var<storage, read> cases: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i * 4u >= arrayLength(&cases)) {
        return;
    }
    let a = cases[4u * i];
    let b = cases[4u * i + 1u];
    let c = cases[4u * i + 2u];
    let d = cases[4u * i + 3u];
    out[i] = vec4<f32>(EXPR);
}
"""


def _twin(expr: str, rows: np.ndarray) -> np.ndarray:
    """Evaluate ``expr`` (WGSL, of a, b, c, d: vec4 rows) per case: float32 [n, 4]."""
    rows = np.ascontiguousarray(rows, np.float32)
    n = len(rows)
    source = load("common/lighting.wgsl") + _TWIN_SHADER.replace("EXPR", expr)
    raw = run_compute(source, [rows.reshape(n * K, 4)], n * 16, n)
    return np.frombuffer(raw, np.float32)[: n * 4].reshape(n, 4).astype(np.float64)


def _unit(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _rows(n, *columns):
    """Pack columns (arrays [n, <=4]) into float32 [n, K, 4] case rows."""
    rows = np.zeros((n, K, 4), np.float32)
    for j, col in enumerate(columns):
        col = np.asarray(col, np.float64).reshape(n, -1)
        rows[:, j, : col.shape[1]] = col
    return rows


def _f32(a):
    """The float32 values the GPU sees, as float64 for numpy."""
    return np.asarray(a, np.float32).astype(np.float64)


def _normal_light_view_cases(n_random=400):
    """(N, L, V, n) float64 of float32 values: random cases, then the edge cases."""
    rng = np.random.default_rng(RNG_SEED)
    N, L, V = _unit(rng, n_random), _unit(rng, n_random), _unit(rng, n_random)
    # Bias half of the cases towards the highlight, where pow matters most.
    h = n_random // 2
    V[:h] = lighting.safe_normalize(
        lighting.reflection_vector(L[:h], N[:h]) + 0.05 * rng.normal(size=(h, 3))
    )
    shin = rng.choice([0.0, 1e-3, 1.0, 8.0, 40.0, 200.0, 1e4], size=n_random)
    z, x, y = np.eye(3)[2], np.eye(3)[0], np.eye(3)[1]
    edge = [
        (z, x, z, 10.0),  # N.L = 0 exactly: no highlight on the terminator
        (z, np.zeros(3), z, 10.0),  # L = 0 (light at the point)
        (z, z, z, 0.0),  # shininess 0: 0^0 = 1 convention, base 1
        (z, z, -z, 0.0),  # shininess 0 with R.V < 0: still 1
        (z, z, x, 0.0),  # shininess 0, R.V = 0: 0^0 = 1
        (z, z, x, 1e-3),  # R.V = 0 with n > 0: 0
        (z, z, z, 1e4),  # exact mirror direction, huge n: 1
        (z, z, lighting.safe_normalize(np.array([0.0, 0.01, 1.0])), 1e4),
        (z, lighting.safe_normalize(np.array([1.0, 0.0, 1.0])), y, 1e-3),
        (-z, z, z, 5.0),  # back side: N.L < 0
    ]
    EN, EL, EV, En = (np.array([e[k] for e in edge]) for k in range(4))
    return (
        _f32(np.concatenate([N, EN])),
        _f32(np.concatenate([L, EL])),
        _f32(np.concatenate([V, EV])),
        _f32(np.concatenate([shin, En])),
    )


def _assert_pow_close(got, want, n, what):
    tol = TOL["twin_pow_abs"] + (
        TOL["twin_pow_rel"] + TOL["twin_pow_rel_per_n"] * np.maximum(n, 1.0)
    ) * np.abs(want)
    bad = np.abs(got - want) > tol
    assert not bad.any(), (
        f"{what}: {bad.sum()} cases off, e.g. got {got[bad][:3]} want {want[bad][:3]}"
        f" (n = {n[bad][:3]})"
    )


def test_safe_normalize_twin():
    rng = np.random.default_rng(RNG_SEED)
    v = np.concatenate(
        [
            rng.normal(size=(200, 3)) * 10.0 ** rng.uniform(-10, 10, size=(200, 1)),
            [[0.0, 0.0, 0.0], [1e-16, 0.0, 0.0], [3e-15, 0.0, 0.0], [0.0, -2e-15, 0.0]],
        ]
    )
    v = _f32(v)
    got = _twin("safe_normalize(a.xyz), 0.0", _rows(len(v), v))[:, :3]
    want = lighting.safe_normalize(v)
    np.testing.assert_allclose(got, want, atol=TOL["twin_vector_abs"], rtol=0)
    # Below LENGTH2_EPS (|v| = 1e-16, 1e-32 < 1e-30) the result is exactly zero.
    assert np.all(got[-3] == 0.0) and np.all(got[-4] == 0.0)
    assert np.allclose(got[-2], [1.0, 0.0, 0.0]) and np.allclose(got[-1], [0, -1, 0])


def test_spec_power_twin():
    rng = np.random.default_rng(RNG_SEED)
    base = np.concatenate(
        [rng.uniform(-0.2, 1.0, 300), [0.0, 0.0, 0.0, -0.5, -0.5, 1.0, 0.999, 1e-30]]
    )
    n = np.concatenate(
        [
            rng.choice([0.0, 1e-3, 0.5, 1.0, 32.0, 1e3, 1e4], 300),
            [0.0, 1e-3, 5.0, 0.0, 3.0, 1e4, 1e4, 0.0],
        ]
    )
    base, n = _f32(base), _f32(n)
    got = _twin("spec_power(a.x, a.y), 0.0, 0.0, 0.0", _rows(len(n), np.c_[base, n]))
    want = lighting.spec_power(base, n)
    _assert_pow_close(got[:, 0], want, n, "spec_power")
    # The defined corner cases are exact: 0^0 = 1, 0^n = 0, (-x)^0 = 1, (-x)^n = 0.
    np.testing.assert_array_equal(got[300:305, 0], [1.0, 0.0, 0.0, 1.0, 0.0])


def test_reflection_vector_twin():
    N, L, V, n = _normal_light_view_cases()
    got = _twin("reflection_vector(a.xyz, b.xyz), 0.0", _rows(len(N), L, N))[:, :3]
    want = lighting.reflection_vector(L, N)
    np.testing.assert_allclose(got, want, atol=TOL["twin_vector_abs"], rtol=0)


@pytest.mark.parametrize("name", ["phong_specular", "blinn_specular"])
def test_specular_twins(name):
    N, L, V, n = _normal_light_view_cases()
    expr = f"{name}(a.xyz, b.xyz, c.xyz, a.w), 0.0, 0.0, 0.0"
    got = _twin(expr, _rows(len(N), np.c_[N, n], L, V))[:, 0]
    want = getattr(lighting, name)(N, L, V, n)
    _assert_pow_close(got, want, n, name)
    e = len(N) - 10  # the edge cases, in _normal_light_view_cases' order
    assert got[e] == 0.0 and got[e + 1] == 0.0 and got[e + 9] == 0.0  # N.L <= 0, L=0
    assert got[e + 2] == 1.0 and got[e + 3] == 1.0 and got[e + 4] == 1.0  # n = 0
    if name == "phong_specular":
        assert got[e + 5] == 0.0  # R.V = 0, n > 0
        assert got[e + 6] == pytest.approx(1.0, abs=1e-6)  # exact mirror, n = 1e4


def test_attenuation_twin():
    rng = np.random.default_rng(RNG_SEED)
    d = np.concatenate([rng.uniform(0, 50, 300), [0.0, 0.0, 0.0, 1.0, 2.0]])
    c = np.concatenate(
        [
            rng.uniform(0, 1, (300, 3)) * rng.choice([0, 1], (300, 3)),
            [[0.0, 0.0, 0.0], [0.0, 1.0, 1.0], [1.0, 0, 0], [0.0, 0.5, 0.5], [0, 0, 2]],
        ]
    )
    d, c = _f32(d), _f32(c)
    got = _twin("attenuation(a.x, b.xyz), 0.0, 0.0, 0.0", _rows(len(d), d, c))[:, 0]
    want = lighting.attenuation(d, c.T)
    np.testing.assert_allclose(got, want, rtol=TOL["twin_pow_rel"], atol=0)
    # c0 = 0 at d = 0: defined as 1 (no division by zero).
    assert got[300] == 1.0 and got[301] == 1.0
    assert got[304] == pytest.approx(1.0 / 8.0, rel=1e-6)


def test_spot_factor_twin():
    rng = np.random.default_rng(RNG_SEED)
    n = 300
    axis = _unit(rng, n)
    L = -lighting.safe_normalize(axis + 0.6 * rng.normal(size=(n, 3)))
    cos_cut = np.cos(np.radians(rng.uniform(1, 90, n)))
    expo = rng.choice([0.0, 1.0, 4.0, 50.0], n)
    # Exactly at the cutoff: axis -z, L with L.z = cos_cutoff in float32, so that
    # -dot(L, axis) is the same float32 value on both sides (products with 0 exact).
    c32 = np.float32(0.6)
    s = np.sqrt(1 - np.float64(c32) ** 2)
    edge_axis = np.array([[0, 0, -1.0]] * 3)
    edge_L = np.array([[s, 0, c32], [s, 0, c32], [s, 0, c32]])
    edge_cut = np.array([c32, np.nextafter(c32, np.float32(1)), c32])
    edge_e = np.array([2.0, 2.0, 0.0])
    axis, L = _f32(np.r_[axis, edge_axis]), _f32(np.r_[L, edge_L])
    cos_cut, expo = _f32(np.r_[cos_cut, edge_cut]), _f32(np.r_[expo, edge_e])
    rows = _rows(len(L), np.c_[L, cos_cut], np.c_[axis, expo])
    got = _twin("spot_factor(a.xyz, b.xyz, a.w, b.w), 0.0, 0.0, 0.0", rows)[:, 0]
    want = lighting.spot_factor(L, axis, cos_cut, expo)
    _assert_pow_close(got, want, expo, "spot_factor")
    # At the cutoff the boundary is inside: cos^e; just beyond it, 0.
    assert got[n] == pytest.approx(float(c32) ** 2, rel=1e-6)
    assert got[n + 1] == 0.0
    assert got[n + 2] == 1.0


def _cook_torrance_cases(n_random=400):
    """(N, L, V, kd, F0, roughness, metallic) float64 of float32 values: random
    cases (half near the highlight), then edge cases."""
    N, L, V, _ = _normal_light_view_cases(n_random)
    rng = np.random.default_rng(RNG_SEED + 1)
    n = len(N)
    h = n_random // 2
    V[:h] = _f32(
        lighting.safe_normalize(
            lighting.reflection_vector(L[:h], N[:h]) + 0.1 * rng.normal(size=(h, 3))
        )
    )
    kd = _f32(rng.uniform(0, 1, (n, 3)))
    F0 = _f32(rng.choice([0.0, 0.04, 0.5, 1.0], (n, 1)) * np.ones((1, 3)))
    rough = _f32(rng.choice([0.05, 0.1, 0.3, 0.5, 0.8, 1.0], n))
    metal = _f32(rng.choice([0.0, 0.0, 0.5, 1.0], n))
    return N, L, V, kd, F0, rough, metal


def test_schlick_fresnel_twin():
    rng = np.random.default_rng(RNG_SEED)
    c = _f32(np.r_[rng.uniform(-0.2, 1.2, 300), [0.0, 1.0, -1.0, 2.0]])
    F0 = _f32(rng.uniform(0, 1, (len(c), 3)))
    got = _twin("schlick_fresnel(a.x, b.xyz), 0.0", _rows(len(c), c, F0))[:, :3]
    want = lighting.schlick_fresnel(c, F0)
    np.testing.assert_allclose(got, want, atol=TOL["twin_vector_abs"], rtol=0)
    np.testing.assert_array_equal(got[300], 1.0)  # F(0) = 1 exactly
    np.testing.assert_array_equal(got[301], F0[301].astype(np.float32))  # F(1) = F0


def test_ggx_and_smith_twins():
    N, L, V, _, _, rough, _ = _cook_torrance_cases()
    H = lighting.safe_normalize(L + V)
    nh, nl, nv = (
        _f32(np.sum(N * H, -1)),
        _f32(np.sum(N * L, -1)),
        _f32(np.sum(N * V, -1)),
    )
    ok = (nl > 1e-4) & (nv > 1e-4)  # smith_visibility's domain
    nl, nv = np.where(ok, nl, 1.0), np.where(ok, nv, 1.0)
    alpha = _f32(rough**2)
    rows = _rows(len(N), np.c_[nh, nl, nv, alpha])
    got = _twin(
        "ggx_distribution(a.x, a.w), smith_visibility(a.y, a.z, a.w), 0.0, 0.0", rows
    )
    D = lighting.ggx_distribution(nh, alpha)
    vis = lighting.smith_visibility(nl, nv, alpha)
    rel = TOL["twin_microfacet_rel"]
    np.testing.assert_allclose(got[:, 0], D, rtol=rel, atol=TOL["twin_pow_abs"])
    np.testing.assert_allclose(got[ok, 1], vis[ok], rtol=rel, atol=0)
    assert np.all(got[nh <= 0, 0] == 0.0)


def test_cook_torrance_twin():
    N, L, V, kd, F0, rough, metal = _cook_torrance_cases()
    rows = _rows(len(N), np.c_[N, rough], np.c_[L, metal], np.c_[V], np.c_[kd])
    rows[:, 3, :3] = kd
    # F0 goes in the fourth row's w and a fifth is not available: use grey F0.
    rows[:, 3, 3] = F0[:, 0]
    expr = "cook_torrance(a.xyz, b.xyz, c.xyz, d.xyz, vec3<f32>(d.w), a.w, b.w), 0.0"
    got = _twin(expr, rows)[:, :3]
    want = lighting.cook_torrance(N, L, V, kd, F0, rough, metal)
    # Here the GPU forms H and N.H itself: their float32 rounding (a few 1e-8) moves
    # ln D by d ln D / d(N.H) = 4 N.H (1 - alpha^2) / (N.H^2 (alpha^2 - 1) + 1), up to
    # 4 / alpha^2 at the peak (6e5 at roughness 0.05).
    H = lighting.safe_normalize(L + V)
    nh, a2 = np.clip(np.sum(N * H, -1), 0, 1), rough**4
    slope = 4 * nh * (1 - a2) / (nh * nh * (a2 - 1) + 1)
    rel = TOL["twin_microfacet_rel"] + TOL["twin_dot_abs"] * slope
    tol = TOL["twin_pow_abs"] + rel[:, None] * np.abs(want)
    bad = np.abs(got - want) > tol
    assert not bad.any(), f"{bad.sum()} off: got {got[bad][:3]}, want {want[bad][:3]}"
    e = len(N) - 10  # the edge cases: N.L = 0, L = 0, N.L < 0 give exactly zero
    assert np.all(got[[e, e + 1, e + 9]] == 0.0)


# ----------------------------------------------------------------- the whole model

_SHADE_SHADER = """
@group(0) @binding(0) var<storage, read> cases: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read> lights: array<Light>;
@group(0) @binding(2) var<storage, read> materials: array<Material>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i * 4u >= arrayLength(&cases)) {
        return;
    }
    let P = cases[4u * i].xyz;
    let m = materials[u32(cases[4u * i].w)];
    let N = cases[4u * i + 1u].xyz;
    let V = cases[4u * i + 2u].xyz;
    let color = cases[4u * i + 3u].xyz;
    let ka = vertex_colored(m.ka, m, color);
    let kd = vertex_colored(m.kd, m, color);
    var I = vec3<f32>(0.0);
    for (var l = 0u; l < arrayLength(&lights); l++) {
        if (lights[l].kind == LIGHT_AMBIENT) {
            I += ambient_term(lights[l], ka);
        } else {
            I += light_contribution(lights[l], P, N, V, m, kd);
        }
    }
    out[i] = vec4<f32>(shade_clamp(I), 0.0);
}
"""


def test_light_contribution_sum_matches_shade():
    """Looping light_contribution / ambient_term and clamping once equals
    lighting.shade, for every light kind and all three reflection models."""
    rng = np.random.default_rng(RNG_SEED)
    n = 600
    P = _f32(rng.uniform(-1.5, 1.5, (n, 3)))
    N = _f32(_unit(rng, n))
    N[:5] = 0.0  # undefined normal: ambient only
    V = _f32(lighting.safe_normalize(np.array([0.3, 0.5, 4.0]) - P))
    color = _f32(rng.uniform(0, 1, (n, 3)))
    lights = (
        AmbientLight(intensity=(0.05, 0.1, 0.15)),
        PointLight(position=(1.0, 1.0, 2.0), attenuation=(0.0, 0.3, 0.2)),
        DirectionalLight(direction=(-1.0, 0.5, 0.3), intensity=(0.3, 0.2, 0.4)),
        SpotLight(
            position=(0.0, 3.0, 0.5),
            direction=(0.0, -1.0, -0.1),
            cutoff_deg=35.0,
            exponent=6.0,
            attenuation=(1.0, 0.1, 0.0),
            intensity=(0.9, 0.8, 0.7),
        ),
        AmbientLight(intensity=(0.02, 0.02, 0.02)),
    )
    mats = (
        Material(ka=(0.3, 0.1, 0.1), kd=(0.6, 0.3, 0.2), ks=(0.5, 0.5, 0.5)),
        Material(model="blinn", shininess=120.0, vertex_colors=True),
        Material(ka=(1.0, 1.0, 1.0), kd=(1.0, 1.0, 1.0), ks=(1.0, 1.0, 1.0)),  # clamps
        Material(shininess=0.0, model="blinn"),
        Material(model="cook_torrance", ks=0.04, roughness=0.3, vertex_colors=True),
        Material(model="cook_torrance", kd=(0.9, 0.6, 0.2), roughness=0.6, metallic=1),
    )
    mid = rng.integers(0, len(mats), n)
    rows = _rows(n, np.c_[P, mid], N, V, color)
    source = load("common/lighting.wgsl") + _SHADE_SHADER
    raw = run_compute(
        source,
        [
            rows.reshape(n * K, 4),
            packing.pack_lights(lights),
            packing.pack_materials(mats),
        ],
        n * 16,
        n,
    )
    got = np.frombuffer(raw, np.float32)[: n * 4].reshape(n, 4)[:, :3]
    # numpy sees the same float32 light and material values the GPU does.
    packed = packing.pack_lights(lights)
    lights64 = (
        AmbientLight(intensity=tuple(_f32(packed["intensity"][0]))),
        PointLight(
            position=tuple(_f32(packed["position"][1])),
            intensity=tuple(_f32(packed["intensity"][1])),
            attenuation=tuple(_f32(packed["attenuation"][1])),
        ),
        lights[2],
        lights[3],
        lights[4],
    )
    table = lighting.MaterialArrays.table(mats)
    use_vc = np.array([m.vertex_colors is True for m in mats])[mid]
    want = lighting.shade(P, N, V, table.take(mid), lights64, color, use_vc)
    np.testing.assert_allclose(got, want, atol=TOL["twin_shade_abs"], rtol=0)
    assert (got == 1.0).any() and (want == 1.0).any()  # the clamp was exercised
    assert np.allclose(got[:5], want[:5], atol=1e-6)  # zero normal: ambient only


# ------------------------------------------------- Cook-Torrance images vs the oracle

CT_SCENE = Path(__file__).resolve().parents[2] / "demos" / "pbr" / "cook_torrance.toml"
#: Two thirds of the scene's size: 12 renders per backend, a few seconds on 2 cores.
CT_SIZE = (320, 134)
#: Per backend: (max LSB, allowed fraction > 1 LSB) -- the Phong tolerances.
CT_TOLERANCES = {
    "pipeline": (TOL["image_max_lsb"], TOL["image_over_1lsb_fraction"]),
    "compute": (TOL["compute_image_max_lsb"], TOL["compute_over_1lsb_fraction"]),
}


@functools.cache
def _ct_scene_and_draw():
    scene = load_scene(CT_SCENE).with_output(width=CT_SIZE[0], height=CT_SIZE[1])
    return scene, prepare(scene)


@functools.cache
def _renderer(backend):
    return gpu_shading.Renderer(backend=backend)


@functools.cache
def _oracle(mode, interpolation):
    scene, draw = _ct_scene_and_draw()
    scene = scene.with_shading(mode=mode, interpolation=interpolation)
    return reference.render(scene, draw)


#: The largest difference seen per (backend, mode, interpolation), for the report.
CT_MEASURED: dict = {}


@pytest.mark.parametrize("interpolation", ["perspective", "screen"])
@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
@pytest.mark.parametrize("backend", ["pipeline", "compute"])
def test_cook_torrance_matches_oracle(backend, mode, interpolation):
    """Cook-Torrance (three materials: rough and smooth plastic, gold) beside a
    Blinn-Phong sphere, under all four light kinds: within Phong's tolerances of the
    float64 oracle on both GPU backends, in every mode and interpolation."""
    scene, draw = _ct_scene_and_draw()
    scene = scene.with_shading(mode=mode, interpolation=interpolation)
    assert feature_key(scene).cook_torrance_model
    result = _renderer(backend).render(scene, outputs=("linear", "gbuffer"))
    oracle = _oracle(mode, interpolation)
    edges = compare.oracle_edge_mask(scene, draw, TOL["edge_distance_px"])
    max_lsb, frac = CT_TOLERANCES[backend]
    report = check_against_oracle(
        f"cook-torrance-{backend}-{mode}-{interpolation}",
        result,
        oracle,
        edges,
        max_lsb=max_lsb,
        max_fraction_over_1=frac,
    )
    assert report.compared > 0.2 * CT_SIZE[0] * CT_SIZE[1]
    CT_MEASURED[(backend, mode, interpolation)] = (report.max_abs, report.summary())


@pytest.mark.parametrize("backend", ["pipeline", "compute"])
def test_cook_torrance_general_path_equals_specialised(backend):
    """--no-specialize (every model compiled in, Material.model decides) gives the
    same bits as the key with COOK_TORRANCE_MODEL on and Phong off."""
    scene, _ = _ct_scene_and_draw()
    special = _renderer(backend).render(scene).image
    general = gpu_shading.Renderer(backend=backend, specialize=False).render(scene)
    np.testing.assert_array_equal(special, general.image)


def test_cook_torrance_is_not_in_the_lecture_scenes():
    """The demo scenes' key keeps COOK_TORRANCE_MODEL off, so their shaders (and the
    manifest's hashes) are those of before Cook-Torrance."""
    for path in sorted((CT_SCENE.parents[1] / "scenes").glob("*.toml")):
        key = feature_key(load_scene(path))
        assert not key.cook_torrance_model, path.name
        assert key.constants()["COOK_TORRANCE_MODEL"] == 0
