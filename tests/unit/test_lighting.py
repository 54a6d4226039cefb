"""Lighting terms against hand-computed values from the lecture's formulas."""

from __future__ import annotations

import numpy as np
import pytest

from gpu_shading import lighting
from gpu_shading.lighting import (
    MaterialArrays,
    attenuation,
    blinn_specular,
    phong_specular,
    shade,
    spec_power,
    spot_factor,
)
from gpu_shading.scene import (
    AmbientLight,
    DirectionalLight,
    Material,
    PointLight,
    SpotLight,
)

N = np.array([0.0, 0.0, 1.0])
S60, C60 = np.sin(np.radians(60)), np.cos(np.radians(60))
L60 = np.array([S60, 0.0, C60])  # 60 degrees from the normal: N.L = 0.5


def mat(**kw):
    return MaterialArrays.table((Material(**kw),)).take(0)


def test_diffuse_is_intensity_times_kd_times_n_dot_l():
    m = mat(ka=0.0, kd=(0.8, 0.4, 0.2), ks=0.0)
    light = DirectionalLight(tuple(L60), (1.0, 0.5, 1.0))
    c = shade(np.zeros(3), N, N, m, [light])
    np.testing.assert_allclose(c, [0.8 * 1.0 * 0.5, 0.4 * 0.5 * 0.5, 0.2 * 1.0 * 0.5])


def test_ambient_is_ka_times_ia():
    c = shade(
        np.zeros(3),
        N,
        N,
        mat(ka=(0.5, 0.2, 1.0), kd=0, ks=0),
        [AmbientLight((0.2, 0.5, 0.1))],
    )
    np.testing.assert_allclose(c, [0.1, 0.1, 0.1])


def test_phong_specular_r_dot_v_power_n():
    V_mirror = np.array([-S60, 0.0, C60])
    assert phong_specular(N, L60, V_mirror, 10.0) == pytest.approx(1.0)
    # V along N: R = 2 (L.N) N - L = (-sin60, 0, 0.5), R.V = 0.5
    assert phong_specular(N, L60, N, 3.0) == pytest.approx(0.125)


def test_blinn_specular_n_dot_h_power_n():
    # H = normalize(L + N) bisects 60 degrees: N.H = cos(30 degrees)
    assert blinn_specular(N, L60, N, 4.0) == pytest.approx(np.cos(np.radians(30)) ** 4)


def test_no_specular_where_n_dot_l_is_not_positive():
    L = np.array([1.0, 0.0, 0.0])  # N.L = 0 exactly
    assert phong_specular(N, L, np.array([-1.0, 0, 0]), 1.0) == 0.0
    assert blinn_specular(N, L, np.array([0.0, 0, 1.0]), 1.0) == 0.0
    L = np.array([1.0, 0.0, -1e-9])
    assert phong_specular(N, lighting.safe_normalize(L), N, 0.0) == 0.0


def test_spec_power_edge_cases():
    assert spec_power(0.0, 0.0) == 1.0  # 0^0 = 1
    assert spec_power(0.0, 5.0) == 0.0
    assert spec_power(-0.5, 2.0) == 0.0  # clamped base
    assert spec_power(0.999, 1e6) == pytest.approx(0.999**1e6, rel=1e-9)
    assert np.isfinite(spec_power(1e-300, 1e-3))


def test_attenuation_foley():
    c = (1.0, 0.5, 0.25)
    assert attenuation(2.0, c) == pytest.approx(1.0 / (1 + 1 + 1))
    assert attenuation(0.0, (0.0, 0.0, 1.0)) == 1.0  # c0 = 0 at d = 0: min(1, inf)
    assert attenuation(0.5, (0.0, 0.0, 1.0)) == 1.0  # 1/0.25 = 4 -> clamped to 1


def test_spot_cutoff_and_exponent():
    axis = np.array([0.0, 0.0, -1.0])
    cos30 = np.cos(np.radians(30))
    for deg, expect in [(0, 1.0), (20, np.cos(np.radians(20)) ** 2), (31, 0.0)]:
        a = np.radians(deg)
        L = -np.array([np.sin(a), 0.0, -np.cos(a)])  # from the point to the light
        assert spot_factor(L, axis, cos30, 2.0) == pytest.approx(expect)
    # Exactly at the cutoff: inside (the boundary is included).
    L_at = -np.array([0.5, 0.0, -np.sqrt(0.75)])
    assert spot_factor(L_at, axis, np.dot(-L_at, axis), 1.0) > 0


def test_point_light_with_attenuation_and_spot():
    m = mat(ka=0.0, kd=1.0, ks=0.0)
    P = np.zeros(3)
    pl = PointLight((0.0, 0.0, 2.0), (1.0, 1.0, 1.0), (0.0, 0.0, 1.0))
    np.testing.assert_allclose(shade(P, N, N, m, [pl]), 0.25)
    sp = SpotLight(
        (0.0, 0.0, 2.0), (0.0, 0.0, -1.0), 10.0, 1.0, (1.0,) * 3, (1.0, 0.0, 0.0)
    )
    np.testing.assert_allclose(shade(P, N, N, m, [sp]), 1.0)
    sp_off = SpotLight((3.0, 0.0, 2.0), (0.0, 0.0, -1.0), 10.0, 1.0, (1.0,) * 3)
    np.testing.assert_allclose(shade(P, N, N, m, [sp_off]), 0.0)


def test_light_exactly_at_the_point_and_zero_normal_are_defined():
    m = mat(ka=0.1, kd=1.0, ks=1.0, shininess=0.0)
    pl = PointLight((0.0, 0.0, 0.0), (1.0,) * 3, (0.0, 0.0, 0.0))
    c = shade(np.zeros(3), N, N, m, [AmbientLight((1.0,) * 3), pl])
    np.testing.assert_allclose(c, 0.1)  # L = 0: no diffuse, no specular
    c = shade(
        np.zeros(3), np.zeros(3), N, m, [DirectionalLight((0.0, 0.0, 1.0), (1.0,) * 3)]
    )
    np.testing.assert_allclose(c, 0.0)


def test_sum_is_clamped_once_at_the_end():
    m = mat(ka=1.0, kd=1.0, ks=1.0, shininess=1.0)
    c = shade(
        np.zeros(3),
        N,
        N,
        m,
        [AmbientLight((1.0,) * 3), DirectionalLight((0, 0, 1.0), (2.0,) * 3)],
    )
    np.testing.assert_allclose(c, 1.0)


def test_shade_is_vectorised_over_any_shape():
    rng = np.random.default_rng(1)
    P = rng.normal(size=(4, 5, 3))
    Nn = lighting.safe_normalize(rng.normal(size=(4, 5, 3)))
    V = lighting.safe_normalize(rng.normal(size=(4, 5, 3)))
    m = MaterialArrays.table((Material(),)).take(np.zeros((4, 5), int))
    c = shade(P, Nn, V, m, [AmbientLight(), PointLight(), DirectionalLight()])
    assert c.shape == (4, 5, 3) and np.isfinite(c).all()
    one = shade(
        P[1, 2],
        Nn[1, 2],
        V[1, 2],
        mat(),
        [AmbientLight(), PointLight(), DirectionalLight()],
    )
    np.testing.assert_allclose(c[1, 2], one)


# ------------------------------------------------------------------ Cook-Torrance
# Published values and identities of the microfacet model: Walter et al. 2007
# ("Microfacet Models for Refraction through Rough Surfaces", eqs. 4 and 33), Heitz
# 2014 ("Understanding the Masking-Shadowing Function in Microfacet-Based BRDFs",
# eqs. 72 and 99), Schlick 1994 (eq. 24).

#: Stratified quadrature over the unit square: QUAD x QUAD cells. The integrals below
#: are smooth in the square's coordinates (importance-sampled), so this is ~1e-5 exact.
QUAD = 200


def _square(n=QUAD):
    u = (np.arange(n) + 0.5) / n
    return np.meshgrid(u, u, indexing="ij")


def _ggx_half_vectors(alpha, n=QUAD):
    """Half vectors distributed as D(h) (N.h) (Walter et al. 2007, eqs. 35-36): h
    [n, n, 3] with the normal +z and their quadrature weights [n, n] (sum 1).

    ``u1 = 1 - s^2`` (weight 2 s) smooths the integrable 1 / (N.h) singularity of the
    integrands below at the horizon, where the midpoint rule would converge slowly."""
    s, u2 = _square(n)
    u1 = 1.0 - s * s
    weight = 2.0 * s / (n * n)
    tan2 = alpha * alpha * u1 / (1.0 - u1)
    cos_t = 1.0 / np.sqrt(1.0 + tan2)
    sin_t = np.sqrt(1.0 - cos_t**2)
    phi = 2.0 * np.pi * u2
    h = np.stack([sin_t * np.cos(phi), sin_t * np.sin(phi), cos_t], -1)
    return h, weight


def _cosine_directions(n=QUAD):
    """Directions distributed as (N.l) / pi: l [n, n, 3], weight 1 / n^2 each."""
    u1, u2 = _square(n)
    r, phi = np.sqrt(u1), 2.0 * np.pi * u2
    return np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(1.0 - u1)], -1)


def _view(theta_deg):
    t = np.radians(theta_deg)
    return np.array([np.sin(t), 0.0, np.cos(t)])


def test_ggx_distribution_known_values():
    alpha = 0.3
    # At the peak: D(1) = 1 / (pi alpha^2).
    assert lighting.ggx_distribution(1.0, alpha) == pytest.approx(1 / (np.pi * 0.09))
    # alpha = 1 is the uniform distribution of microfacet normals: D = 1 / pi.
    nh = np.linspace(0.05, 1.0, 7)
    np.testing.assert_allclose(lighting.ggx_distribution(nh, 1.0), 1 / np.pi)
    # Walter eq. 33 with theta_m = 45 degrees, alpha = 0.5: cos^4 = 1/4, tan^2 = 1:
    # D = alpha^2 / (pi cos^4 (alpha^2 + tan^2)^2) = 0.25 / (pi 0.25 1.5625).
    c45 = np.cos(np.radians(45))
    assert lighting.ggx_distribution(c45, 0.5) == pytest.approx(1 / (np.pi * 1.5625))
    assert lighting.ggx_distribution(0.0, 0.5) == 0.0
    assert lighting.ggx_distribution(-0.3, 0.5) == 0.0


@pytest.mark.parametrize("alpha", [0.01, 0.1, 0.3, 0.6, 1.0])
def test_ggx_projected_area_is_one(alpha):
    """Walter et al. eq. 4: integral D(h) (N.h) dw_h = 1 (polar grid, dense near the
    peak: substitute t = tan^2 theta / (alpha^2 + tan^2 theta))."""
    t = (np.arange(200_000) + 0.5) / 200_000
    tan2 = alpha**2 * t / (1.0 - t)
    cos_t = 1.0 / np.sqrt(1.0 + tan2)
    # dw = sin dtheta dphi; d(tan^2) = alpha^2 dt / (1 - t)^2; tan^2 = s -> dtheta =
    # cos^2 ds / (2 tan).
    dtan2 = alpha**2 / (1.0 - t) ** 2 / len(t)
    dtheta = cos_t**2 * dtan2 / (2.0 * np.sqrt(tan2))
    sin_t = np.sqrt(1.0 - cos_t**2)
    integrand = lighting.ggx_distribution(cos_t, alpha) * cos_t * sin_t * 2 * np.pi
    assert np.sum(integrand * dtheta) == pytest.approx(1.0, abs=2e-3)


def test_smith_lambda_and_visibility_known_values():
    # Heitz eq. 72 at theta = 45 degrees, alpha = 1: Lambda = (sqrt(2) - 1) / 2,
    # G1 = 2 / (1 + sqrt(2)) = 0.828427.
    c45 = np.cos(np.radians(45))
    lam = lighting.smith_lambda(c45, 1.0)
    assert lam == pytest.approx((np.sqrt(2) - 1) / 2)
    assert 1 / (1 + lam) == pytest.approx(0.8284271247)
    assert lighting.smith_lambda(1.0, 0.7) == 0.0  # no masking at normal incidence
    # Vis = G2 / (4 N.L N.V) with G2 = 1 / (1 + Lambda(L) + Lambda(V)), eq. 99: the
    # tangent-free form equals the definition.
    for nl, nv, alpha in [(0.3, 0.8, 0.5), (0.9, 0.1, 0.05), (c45, c45, 1.0)]:
        g2 = 1 / (
            1 + lighting.smith_lambda(nl, alpha) + lighting.smith_lambda(nv, alpha)
        )
        vis = lighting.smith_visibility(nl, nv, alpha)
        assert vis == pytest.approx(g2 / (4 * nl * nv), rel=1e-12)
    # At normal incidence both ways G2 = 1: Vis = 1/4.
    assert lighting.smith_visibility(1.0, 1.0, 0.4) == pytest.approx(0.25)


def test_schlick_fresnel_known_values():
    F0 = np.array([0.04, 0.5, 1.0])
    np.testing.assert_allclose(lighting.schlick_fresnel(1.0, F0), F0)
    np.testing.assert_allclose(lighting.schlick_fresnel(0.0, F0), 1.0)
    # cos = 0.5: F0 + (1 - F0) / 32.
    np.testing.assert_allclose(lighting.schlick_fresnel(0.5, F0), F0 + (1 - F0) / 32)
    np.testing.assert_allclose(lighting.schlick_fresnel(-0.2, F0), 1.0)  # clamped


@pytest.mark.parametrize("alpha", [0.05, 0.3, 0.7, 1.0])
@pytest.mark.parametrize("theta_v", [0, 45, 75, 88])
def test_weak_white_furnace_masking(alpha, theta_v):
    """Heitz 2014, eq. 2: the visible projected area of the microsurface is the
    projected area of the macrosurface, integral G1(v, h) D(h) max(v.h, 0) / (N.v) dh
    = 1 -- D and Lambda belong together."""
    V = _view(theta_v)
    h, weight = _ggx_half_vectors(alpha, 600)  # finer: max(v.h, 0) has a kink
    vh = np.maximum(h @ V, 0.0)
    g1 = 1.0 / (1.0 + lighting.smith_lambda(V[2], alpha))
    integral = np.sum(weight * g1 * vh / V[2] / h[..., 2])
    assert integral == pytest.approx(1.0, abs=2e-3)


def _directional_albedo(V, kd, ks, roughness):
    """(1 / pi) integral cook_torrance(L) dw_L for the normal +z: the fraction of light
    from a uniform white sky reflected towards V, per channel [3]. The specular part
    is sampled by GGX half vectors, the diffuse part by cosine-weighted directions."""
    N = np.array([0.0, 0.0, 1.0])
    alpha = roughness**2
    kd, ks = np.broadcast_to(kd, (3,)), np.broadcast_to(ks, (3,))
    # Specular: l = reflect(-V, h), dw_l = 4 (v.h) dw_h, pdf(h) = D (N.h).
    h, weight = _ggx_half_vectors(alpha)
    L = 2.0 * (h @ V)[..., None] * h - V
    spec_only = lighting.cook_torrance(N, L, V, 0.0 * kd, ks, roughness, 0.0)
    D = lighting.ggx_distribution(h[..., 2], alpha)
    weight = weight * 4.0 * np.maximum(h @ V, 0.0) / (D * h[..., 2])
    spec = np.sum(spec_only * weight[..., None], axis=(0, 1)) / np.pi
    # Diffuse: the full result minus its specular part, at cosine-sampled l, where
    # (1 / pi) integral g dw = mean(g / (N.l)).
    L = _cosine_directions()
    full = lighting.cook_torrance(N, L, V, kd, ks, roughness, 0.0)
    only = lighting.cook_torrance(N, L, V, 0.0 * kd, ks, roughness, 0.0)
    diffuse = np.mean((full - only) / L[..., 2:3], axis=(0, 1))
    return spec + diffuse


@pytest.mark.parametrize("roughness", [0.05, 0.1, 0.2, 0.35, 0.5, 0.7, 0.85, 1.0])
def test_white_furnace_albedo_at_most_one(roughness):
    """The white furnace: a white material under a uniform white sky reflects at most
    what it receives, at every roughness and view angle -- specular alone (F0 = 1) and
    specular plus diffuse (k_d = 1, F0 = 0 / 0.04 / 0.5)."""
    worst = 0.0
    for theta_v in (0, 30, 60, 75, 85, 89):
        V = _view(theta_v)
        for ks in (1.0, 0.5, 0.04, 0.0):
            albedo = _directional_albedo(V, 1.0, ks, roughness)
            worst = max(worst, float(albedo.max()))
            assert np.all(albedo <= 1.0 + 2e-3), (theta_v, ks, albedo)
    # ... and it is not far below one either: the model loses energy only through
    # single-scattering masking (at most ~60 % at roughness 1, grazing views: Kulla &
    # Conty 2017); here, at some view, the white material keeps > 90 %.
    assert worst > 0.9, worst


def test_white_furnace_spec_alone_smooth_is_fresnel_weighted_one():
    """A smooth mirror-like F0 = 1 surface (roughness 0.05) reflects all of the sky at
    normal view: albedo = G2 ~ 1 (within 1 %)."""
    albedo = _directional_albedo(_view(0), 0.0, 1.0, 0.05)
    np.testing.assert_allclose(albedo, 1.0, atol=0.01)


def test_popular_v_dot_h_split_would_break_the_furnace():
    """Why the diffuse term is weighted by (1 - F(N.L)) (1 - F(N.V)): the common
    (1 - F(V.H)) weight gives a smooth white dielectric an albedo of ~1.4 at 89
    degrees (recorded in lighting.cook_torrance's docstring)."""
    V = _view(89)
    roughness, F0 = 0.2, np.full(3, 0.04)
    L = _cosine_directions()
    H = lighting.safe_normalize(L + V)
    popular = 1.0 - lighting.schlick_fresnel(H @ V, F0)
    diffuse = np.mean(popular, axis=(0, 1))  # (1 / pi) int w (N.l) dw, k_d = 1
    spec = _directional_albedo(V, 0.0, F0, roughness)
    assert (diffuse + spec).max() > 1.2


def test_cook_torrance_shade_values():
    """At normal incidence (L = V = N): pi D(1) Vis(1, 1) F0 + (1 - F0)^2 k_d."""
    r, F0, kd = 0.5, 0.04, np.array([0.5, 0.25, 1.0])
    m = mat(ka=0.0, kd=tuple(kd), ks=F0, model="cook_torrance", roughness=r)
    c = shade(np.zeros(3), N, N, m, [DirectionalLight((0.0, 0.0, 1.0), (0.5,) * 3)])
    alpha = r * r
    spec = np.pi * (1 / (np.pi * alpha**2)) * 0.25 * F0
    np.testing.assert_allclose(c, 0.5 * (spec + (1 - F0) ** 2 * kd))
    # Metallic 1: F0 = k_d, no diffuse term.
    m = mat(ka=0.0, kd=tuple(kd), ks=F0, model="cook_torrance", roughness=r, metallic=1)
    c = shade(np.zeros(3), N, N, m, [DirectionalLight((0.0, 0.0, 1.0), (0.2,) * 3)])
    np.testing.assert_allclose(c, 0.2 * np.pi / (np.pi * alpha**2) * 0.25 * kd)
    # Dark side and zero normal: nothing but ambient.
    back = shade(np.zeros(3), -N, N, m, [DirectionalLight((0.0, 0.0, 1.0))])
    zero = shade(np.zeros(3), 0 * N, N, m, [DirectionalLight((0.0, 0.0, 1.0))])
    assert np.all(back == 0.0) and np.all(zero == 0.0)
    # A view from below the surface is clamped to N.V = NV_MIN: finite.
    below = shade(np.zeros(3), N, -L60, m, [DirectionalLight(tuple(L60))])
    assert np.all(np.isfinite(below))


def test_cook_torrance_mixes_with_other_models_per_point():
    mats = MaterialArrays.table(
        (Material(model="blinn"), Material(model="cook_torrance", roughness=0.3))
    )
    idx = np.array([0, 1, 0, 1])
    P = np.zeros((4, 3))
    Ns = np.tile(N, (4, 1))
    V = np.tile(lighting.safe_normalize(np.array([0.2, 0.1, 1.0])), (4, 1))
    light = [DirectionalLight(tuple(L60))]
    both = shade(P, Ns, V, mats.take(idx), light)
    for k, i in enumerate(idx):
        one = shade(P[k], Ns[k], V[k], mats.take(i), light)
        np.testing.assert_allclose(both[k], one, rtol=1e-12)
    assert not np.allclose(both[0], both[1])


def test_cook_torrance_energy_note_counts_its_own_split():
    """--explain's energy note: ka + kd + ks for Phong and Blinn, ka + max(kd, ks)
    for Cook-Torrance (whose reflected light stays within what arrives)."""
    ct = Material(ka=0.1, kd=0.85, ks=0.04, model="cook_torrance")
    assert ct.energy_excess() == []
    assert Material(ka=0.1, kd=0.85, ks=0.2).energy_excess() == [0, 1, 2]
    assert Material(ka=0.2, kd=0.9, model="cook_torrance").energy_excess() == [0, 1, 2]
