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
