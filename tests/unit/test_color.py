"""Tests for gpu_shading/color.py and its WGSL twins in wgsl/common/color.wgsl.

numpy part: known values for every conversion, float64 round trips, n-dimensional
shapes, and every combination of {-1, 0, 1, -inf, inf, nan} per channel.
GPU part: each twin against numpy on dense grids, and exhaustive 8-bit checks over all
2^24 RGB colours in one compute pass.
"""

import itertools
import warnings

import numpy as np
import pytest

from gpu_shading import color
from gpu_shading.gpu.shaders import wgsl_source

from support.color_cases import (
    SHARMA,
    finite_combos,
    hue_diff,
)

# --------------------------------------------------------------------------------------
# Tolerances, in one place.
# --------------------------------------------------------------------------------------

#: float64 round trips: the conversions are a few dozen flops each on values of order
#: 1-400 (L*a*b*, degrees), so 1e-12 leaves ~3 orders of magnitude over the rounding.
ROUND_TRIP_ATOL = 1e-12


#: The Wyman et al. multi-lobe fit against the tabulated CIE 1931 CMFs: the paper
#: reports it close to the data, the worst of the points below is 0.0095.
CMF_FIT_ATOL = 0.015
#: Chromaticity of the fit's spectral locus against the CIE 1931 locus over 420-640 nm
#: (worst measured: 0.016 at 520 nm). Outside that range the CMFs are tiny and the
#: fit's ratios drift (0.1 at 680 nm), which demos/color_demos.py avoids.
CMF_LOCUS_ATOL = 0.02
#: CMF peak positions of the fit vs the CIE data (599, 555, 446 nm): the fit's zbar
#: peak sits at 448 nm.
CMF_PEAK_ATOL_NM = 2.5

#: Published values rounded to 4 decimals (Sharma et al. 2005; IEC sRGB matrix).
PUBLISHED_4DP_ATOL = 5e-5
#: Published L*a*b* of the sRGB primaries use Lindbloom's D65 (0.95047, 1, 1.08883)
#: rather than D65 from its xy chromaticity: the values differ in the 3rd decimal.
LAB_PRIMARIES_ATOL = 1e-2

NONFINITE_VALUES = (-1.0, 0.0, 1.0, -np.inf, np.inf, np.nan)

# --------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------


def combos(n: int) -> np.ndarray:
    """Every combination of NONFINITE_VALUES over n channels: float64 [6^n, n]."""
    return np.array(list(itertools.product(NONFINITE_VALUES, repeat=n)))


def no_warnings(fn, *args):
    """Call fn and fail on any warning (RuntimeWarning spam from numpy included)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return fn(*args)


# (numpy function, its inverse, number of input channels)
PAIRS = {
    "hsv": (color.rgb_to_hsv, color.hsv_to_rgb, 3),
    "cmy": (color.rgb_to_cmy, color.cmy_to_rgb, 3),
    "cmyk": (color.rgb_to_cmyk, color.cmyk_to_rgb, 3),
    "xyz": (color.rgb_to_xyz, color.xyz_to_rgb, 3),
    "xyy": (color.xyz_to_xyy, color.xyy_to_xyz, 3),
    "lab": (color.xyz_to_lab, color.lab_to_xyz, 3),
    "lch": (color.lab_to_lch, color.lch_to_lab, 3),
}

#: Every colour function with its input channel count (CMYK in: 4).
CONVERSIONS = [
    (color.rgb_to_hsv, 3),
    (color.hsv_to_rgb, 3),
    (color.rgb_to_cmy, 3),
    (color.cmy_to_rgb, 3),
    (color.rgb_to_cmyk, 3),
    (color.cmyk_to_rgb, 4),
    (color.rgb_to_xyz, 3),
    (color.xyz_to_rgb, 3),
    (color.xyz_to_xyy, 3),
    (color.xyy_to_xyz, 3),
    (color.xyz_to_lab, 3),
    (color.lab_to_xyz, 3),
    (color.lab_to_lch, 3),
    (color.lch_to_lab, 3),
]
CONVERSION_IDS = [f.__name__ for f, _ in CONVERSIONS]

# --------------------------------------------------------------------------------------
# Known values
# --------------------------------------------------------------------------------------

RGB_HSV = [
    # primaries, secondaries, white, black, greys, and one colour per sextant
    ((1, 0, 0), (0, 1, 1)),
    ((0, 1, 0), (120, 1, 1)),
    ((0, 0, 1), (240, 1, 1)),
    ((1, 1, 0), (60, 1, 1)),
    ((0, 1, 1), (180, 1, 1)),
    ((1, 0, 1), (300, 1, 1)),
    ((1, 1, 1), (0, 0, 1)),
    ((0, 0, 0), (0, 0, 0)),
    ((0.5, 0.5, 0.5), (0, 0, 0.5)),
    ((0.2, 0.2, 0.2), (0, 0, 0.2)),
    ((1, 0.5, 0), (30, 1, 1)),
    ((0.5, 1, 0), (90, 1, 1)),
    ((0, 1, 0.5), (150, 1, 1)),
    ((0, 0.5, 1), (210, 1, 1)),
    ((0.5, 0, 1), (270, 1, 1)),
    ((1, 0, 0.5), (330, 1, 1)),
    ((0.8, 0.4, 0.4), (0, 0.5, 0.8)),
]


@pytest.mark.parametrize("rgb, hsv", RGB_HSV)
def test_rgb_to_hsv_known_values(rgb, hsv):
    got = color.rgb_to_hsv(rgb)
    assert hue_diff(got[0], hsv[0]) < 1e-12
    np.testing.assert_allclose(got[1:], hsv[1:], atol=1e-15)


@pytest.mark.parametrize("rgb, hsv", RGB_HSV)
def test_hsv_to_rgb_known_values(rgb, hsv):
    np.testing.assert_allclose(color.hsv_to_rgb(hsv), rgb, atol=1e-15)


def test_hsv_to_rgb_last_sextant_is_h_i_5():
    # H in [300, 360): floor(H / 60) mod 6 = 5 -> (V, p, q); the lecture prints "6".
    np.testing.assert_allclose(color.hsv_to_rgb([345.0, 1.0, 1.0]), [1, 0, 0.25])


def test_hsv_hue_wraps():
    base = color.hsv_to_rgb([[0, 0.6, 0.9], [240, 0.6, 0.9], [30, 0.6, 0.9]])
    wrapped = color.hsv_to_rgb(
        [[360, 0.6, 0.9], [-120, 0.6, 0.9], [30 + 720, 0.6, 0.9]]
    )
    np.testing.assert_allclose(wrapped, base, atol=1e-12)
    # A hue a hair below 0 must come out as ~0, never as 360.
    h = color.rgb_to_hsv([1.0, 0.0, 1e-17])[0]
    assert 0.0 <= h < 360.0 and hue_diff(h, 0.0) < 1e-12


def test_cmy_known_values():
    rgb = np.array(
        [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1], [0, 0, 0], [0.25, 0.5, 1]]
    )
    cmy = np.array(
        [[0, 1, 1], [1, 0, 1], [1, 1, 0], [0, 0, 0], [1, 1, 1], [0.75, 0.5, 0]]
    )
    np.testing.assert_array_equal(color.rgb_to_cmy(rgb), cmy)
    np.testing.assert_array_equal(color.cmy_to_rgb(cmy), rgb)


CMYK_KNOWN = [
    ((0, 0, 0), (0, 0, 0, 1)),  # black: no ink but K
    ((1, 1, 1), (0, 0, 0, 0)),
    ((1, 0, 0), (0, 1, 1, 0)),
    ((0, 1, 0), (1, 0, 1, 0)),
    ((0, 0, 1), (1, 1, 0, 0)),
    ((1, 1, 0), (0, 0, 1, 0)),
    ((0.5, 0.5, 0.5), (0, 0, 0, 0.5)),
    ((0.5, 0.25, 0), (0, 0.5, 1, 0.5)),
]


@pytest.mark.parametrize("rgb, cmyk", CMYK_KNOWN)
def test_cmyk_known_values(rgb, cmyk):
    np.testing.assert_allclose(color.rgb_to_cmyk(rgb), cmyk, atol=1e-15)
    np.testing.assert_allclose(color.cmyk_to_rgb(cmyk), rgb, atol=1e-15)


def test_xyz_matrix_matches_iec_61966_2_1():
    published = [
        [0.4124, 0.3576, 0.1805],
        [0.2126, 0.7152, 0.0722],
        [0.0193, 0.1192, 0.9505],
    ]
    np.testing.assert_allclose(
        color.XYZ_FROM_LINEAR_SRGB, published, atol=PUBLISHED_4DP_ATOL
    )
    np.testing.assert_allclose(
        color.XYZ_FROM_LINEAR_SRGB @ color.LINEAR_SRGB_FROM_XYZ, np.eye(3), atol=1e-15
    )


def test_rgb_to_xyz_known_values():
    # Columns of the matrix are the primaries; white is the D65 white with Y = 1.
    np.testing.assert_allclose(
        color.rgb_to_xyz(np.eye(3)), color.XYZ_FROM_LINEAR_SRGB.T, atol=0
    )
    np.testing.assert_allclose(
        color.rgb_to_xyz([1, 1, 1]), [0.95045593, 1.0, 1.08905775], atol=1e-8
    )
    np.testing.assert_array_equal(color.rgb_to_xyz([0, 0, 0]), [0, 0, 0])
    # Y of the primaries: the BT.709 luma weights.
    np.testing.assert_allclose(
        color.rgb_to_xyz(np.eye(3))[:, 1], [0.2126, 0.7152, 0.0722], atol=1e-4
    )
    np.testing.assert_allclose(
        color.xyz_to_rgb(color.D65_WHITE_XYZ), [1, 1, 1], atol=1e-15
    )


def test_xyy_known_values():
    xyy = color.xyz_to_xyy(color.rgb_to_xyz(np.eye(3)))
    # The matrix is derived from the primaries' chromaticities, so they come back.
    np.testing.assert_allclose(xyy[:, :2], color.SRGB_PRIMARIES_XY, atol=1e-15)
    np.testing.assert_allclose(
        color.xyz_to_xyy(color.rgb_to_xyz([1, 1, 1])), [0.3127, 0.3290, 1], atol=1e-15
    )
    # Black takes the white point's chromaticity and Y = 0.
    np.testing.assert_allclose(color.xyz_to_xyy([0, 0, 0]), [0.3127, 0.3290, 0])
    np.testing.assert_array_equal(color.xyy_to_xyz([0.3, 0.0, 0.5]), [0, 0, 0])
    np.testing.assert_allclose(
        color.xyy_to_xyz([1 / 3, 1 / 3, 0.5]), [0.5, 0.5, 0.5], atol=1e-15
    )


def test_lab_known_values():
    white = color.xyz_to_lab(color.rgb_to_xyz([1.0, 1.0, 1.0]))
    assert abs(white[0] - 100.0) < 1e-12
    assert np.all(np.abs(white[1:]) <= 1e-7)  # one white point and one matrix
    np.testing.assert_array_equal(color.xyz_to_lab([0, 0, 0]), [0, 0, 0])
    np.testing.assert_allclose(
        color.lab_to_xyz([100, 0, 0]), color.D65_WHITE_XYZ, atol=1e-15
    )
    np.testing.assert_array_equal(color.lab_to_xyz([0, 0, 0]), [0, 0, 0])
    # L* = 50 at Y = (66/116)^3, and every grey is neutral.
    Y50 = (66.0 / 116.0) ** 3
    np.testing.assert_allclose(
        color.xyz_to_lab(Y50 * color.D65_WHITE_XYZ), [50, 0, 0], atol=1e-12
    )
    # The linear segment: Y = epsilon / 2 -> L* = kappa * epsilon / 2.
    L = color.xyz_to_lab([0, color.CIE_EPSILON / 2, 0])[0]
    assert abs(L - color.CIE_KAPPA * color.CIE_EPSILON / 2) < 1e-12
    primaries = color.xyz_to_lab(color.rgb_to_xyz(np.eye(3)))
    published = [
        [53.2408, 80.0925, 67.2032],
        [87.7347, -86.1827, 83.1793],
        [32.2970, 79.1875, -107.8602],
    ]
    np.testing.assert_allclose(primaries, published, atol=LAB_PRIMARIES_ATOL)


def test_lab_pieces_meet_at_epsilon():
    # The exact epsilon and kappa make f(t) continuous at t = epsilon.
    eps = color.CIE_EPSILON
    below = color.xyz_to_lab([0, eps * (1 - 1e-12), 0])[0]
    above = color.xyz_to_lab([0, eps * (1 + 1e-12), 0])[0]
    assert abs(above - below) < 1e-8


def test_lch_known_values():
    lab = np.array([[50, 3, 4], [50, 0, -2], [50, -1, 0], [50, 0, 0], [70, 0, 5]])
    lch = np.array(
        [
            [50, 5, 53.13010235415598],
            [50, 2, 270],
            [50, 1, 180],
            [50, 0, 0],
            [70, 5, 90],
        ]
    )
    got = color.lab_to_lch(lab)
    np.testing.assert_allclose(got[:, :2], lch[:, :2], atol=1e-14)
    assert np.all(hue_diff(got[:, 2], lch[:, 2]) < 1e-12)
    np.testing.assert_allclose(color.lch_to_lab(lch), lab, atol=1e-14)
    # Negative hue and hue >= 360 wrap.
    np.testing.assert_allclose(
        color.lch_to_lab([[50, 2, -90], [50, 2, 450]]),
        [[50, 0, -2], [50, 0, 2]],
        atol=1e-14,
    )


def test_delta_e_76_known_values():
    assert color.delta_e_76([50, 0, 0], [53, 4, 0]) == 5.0
    np.testing.assert_array_equal(
        color.delta_e_76([[0, 0, 0], [10, 10, 10]], [0, 0, 0]), [0, np.sqrt(300)]
    )


def test_delta_e_2000_sharma_2005_table():
    got = color.delta_e_2000(SHARMA[:, 0:3], SHARMA[:, 3:6])
    np.testing.assert_allclose(got, SHARMA[:, 6], atol=PUBLISHED_4DP_ATOL, rtol=0)
    # Symmetric, as the published pairs 7 and 8 show.
    swapped = color.delta_e_2000(SHARMA[:, 3:6], SHARMA[:, 0:3])
    np.testing.assert_allclose(swapped, got, atol=1e-12, rtol=0)


def test_delta_e_2000_is_zero_for_identical_and_weights_scale():
    lab = np.array([[50, 2.5, 0], [0, 0, 0], [100, 0, 0], [35, -44, 3.8]])
    np.testing.assert_array_equal(color.delta_e_2000(lab, lab), 0.0)
    # Pure lightness difference around L' = 50: S_L = 1, so dE00 = dL / k_L.
    assert abs(color.delta_e_2000([49, 0, 0], [51, 0, 0]) - 2.0) < 1e-12
    assert abs(color.delta_e_2000([49, 0, 0], [51, 0, 0], k_L=2.0) - 1.0) < 1e-12
    # Pure chroma difference on the a* axis where G and S_C are known in closed form.
    assert color.delta_e_2000([50, 10, 0], [50, 20, 0]) < color.delta_e_76(
        [50, 10, 0], [50, 20, 0]
    )


def test_cie1931_cmf_fit():
    # Tabulated CIE 1931 2-degree CMFs (as in CIE 15:2004).
    table = {
        450: (0.33620, 0.03800, 1.77211),
        500: (0.00490, 0.32300, 0.27200),
        550: (0.43345, 0.99500, 0.00875),
        600: (1.06220, 0.63100, 0.00080),
        650: (0.28350, 0.10700, 0.00000),
    }
    got = color.cie1931_cmf(np.array(list(table)))
    np.testing.assert_allclose(got, list(table.values()), atol=CMF_FIT_ATOL, rtol=0)
    assert abs(color.cie1931_cmf(600.0)[0] - 1.06) < 0.01
    lam = np.arange(360.0, 830.0, 0.1)
    peaks = lam[np.argmax(color.cie1931_cmf(lam), axis=0)]
    np.testing.assert_allclose(peaks, [599, 555, 446], atol=CMF_PEAK_ATOL_NM)
    assert color.cie1931_cmf(lam).shape == lam.shape + (3,)
    assert np.all(color.cie1931_cmf(lam) >= 0.0)  # the -0.065 lobe stays hidden
    # The CIE 1931 spectral locus, chromaticities as tabulated with the CMFs.
    locus = {
        420: (0.17141, 0.00510),
        440: (0.16441, 0.01086),
        460: (0.14396, 0.02970),
        480: (0.09129, 0.13270),
        500: (0.00817, 0.53842),
        520: (0.07430, 0.83380),
        540: (0.22962, 0.75433),
        560: (0.37310, 0.62445),
        580: (0.51249, 0.48659),
        600: (0.62704, 0.37249),
        620: (0.69150, 0.30834),
        640: (0.71903, 0.28093),
    }
    xy = color.xyz_to_xyy(color.cie1931_cmf(np.array(list(locus))))[:, :2]
    distance = np.hypot(*(xy - np.array(list(locus.values()))).T)
    assert distance.max() < CMF_LOCUS_ATOL, distance


def test_constants_are_read_only():
    with pytest.raises(ValueError):
        color.XYZ_FROM_LINEAR_SRGB[0, 0] = 1.0


# --------------------------------------------------------------------------------------
# Round trips, shapes, bad shapes
# --------------------------------------------------------------------------------------


def _domain_sample(kind: str, rng) -> np.ndarray:
    rgb = rng.random((2000, 3))
    rgb[:8] = [
        [0, 0, 0],
        [1, 1, 1],
        [1, 0, 0],
        [0, 1, 0],
        [0, 0, 1],
        [0.5, 0.5, 0.5],
        [1e-9, 0, 0],
        [1, 1, 0],
    ]
    if kind in ("hsv", "cmy", "cmyk", "xyz"):
        return rgb
    if kind in ("xyy", "lab"):
        return color.rgb_to_xyz(rgb)
    return color.xyz_to_lab(color.rgb_to_xyz(rgb))  # lch


@pytest.mark.parametrize("kind", list(PAIRS))
def test_round_trip_float64(kind):
    forward, inverse, _ = PAIRS[kind]
    x = _domain_sample(kind, np.random.default_rng(5))
    back = inverse(forward(x))
    np.testing.assert_allclose(back, x, atol=ROUND_TRIP_ATOL, rtol=0)


def test_round_trip_transfer_functions():
    c = np.linspace(0.0, 1.0, 10001)
    back = color.srgb_to_linear(color.linear_to_srgb(c))
    np.testing.assert_allclose(back, c, atol=ROUND_TRIP_ATOL, rtol=0)
    for g in (1.8, 2.2, 2.4):
        back = color.gamma_to_linear(color.linear_to_gamma(c, g), g)
        np.testing.assert_allclose(back, c, atol=ROUND_TRIP_ATOL, rtol=0)


def test_round_trip_hsv_out_of_domain():
    # HSV inverts any finite RGB except V = 0 with Delta > 0, which becomes black.
    rng = np.random.default_rng(9)
    rgb = rng.uniform(-2.0, 3.0, (5000, 3))
    np.testing.assert_allclose(
        color.hsv_to_rgb(color.rgb_to_hsv(rgb)), rgb, atol=1e-11, rtol=0
    )


@pytest.mark.parametrize("fn, n", CONVERSIONS, ids=CONVERSION_IDS)
def test_n_dimensional_shapes(fn, n):
    rng = np.random.default_rng(3)
    x = rng.random((2, 3, 4, n))
    flat = fn(x.reshape(-1, n))
    got = fn(x)
    assert got.shape == (2, 3, 4, flat.shape[-1])
    np.testing.assert_array_equal(got, flat.reshape(2, 3, 4, -1))
    single = fn(x[1, 2, 3])
    assert single.shape == (flat.shape[-1],)
    np.testing.assert_array_equal(single, got[1, 2, 3])
    assert fn(x[:0]).shape == (0, 3, 4, flat.shape[-1])


def test_delta_e_broadcasts():
    lab1 = np.random.default_rng(4).random((5, 1, 3)) * 50
    lab2 = np.random.default_rng(6).random((7, 3)) * 50
    for fn in (color.delta_e_76, color.delta_e_2000):
        got = fn(lab1, lab2)
        assert got.shape == (5, 7)
        assert got[3, 4] == fn(lab1[3, 0], lab2[4])


@pytest.mark.parametrize("fn, n", CONVERSIONS, ids=CONVERSION_IDS)
def test_wrong_last_axis_raises(fn, n):
    with pytest.raises(ValueError, match=rf"{fn.__name__}: .* \(\.\.\., {n}\)"):
        fn(np.zeros((4, n + 1)))
    with pytest.raises(ValueError):
        fn(1.0)


# --------------------------------------------------------------------------------------
# Every combination of {-1, 0, 1, -inf, inf, nan} per channel
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("fn, n", CONVERSIONS, ids=CONVERSION_IDS)
def test_nonfinite_combinations(fn, n):
    x = combos(n)
    out = no_warnings(fn, x)
    bad = ~np.all(np.isfinite(x), axis=1)
    assert np.all(np.isnan(out[bad]))
    assert np.all(np.isfinite(out[~bad]))
    # The NaN rows do not leak into the finite ones (whose documented values are
    # checked in test_finite_combinations_documented_values).
    np.testing.assert_array_equal(out[~bad], fn(finite_combos(n)))


def test_finite_combinations_documented_values():
    rgb = finite_combos(3)
    V = rgb.max(axis=1)
    delta = V - rgb.min(axis=1)
    # HSV and CMYK invert every finite RGB but V = 0 with Delta > 0 (-> black).
    lost = (V == 0) & (delta > 0)
    expect = np.where(lost[:, None], 0.0, rgb)
    for forward, inverse in (
        (color.rgb_to_hsv, color.hsv_to_rgb),
        (color.rgb_to_cmyk, color.cmyk_to_rgb),
    ):
        np.testing.assert_allclose(inverse(forward(rgb)), expect, atol=1e-15)
    hsv = color.rgb_to_hsv(rgb)
    assert np.all((hsv[:, 0] >= 0) & (hsv[:, 0] < 360))
    assert np.all(hsv[delta == 0, 0] == 0)  # greys: H = 0
    assert np.all(hsv[V == 0, 1] == 0)  # V = 0: S = 0
    cmyk = color.rgb_to_cmyk(rgb)
    np.testing.assert_array_equal(
        cmyk[V == 0], np.tile([0, 0, 0, 1.0], ((V == 0).sum(), 1))
    )
    # XYZ and L*a*b* invert every finite value; xyY all with Y != 0 and X+Y+Z != 0.
    for forward, inverse in (
        (color.rgb_to_xyz, color.xyz_to_rgb),
        (color.xyz_to_lab, color.lab_to_xyz),
        (color.lab_to_lch, color.lch_to_lab),
    ):
        np.testing.assert_allclose(inverse(forward(rgb)), rgb, atol=1e-13)
    xyz = rgb
    keep = (xyz[:, 1] != 0) & (xyz.sum(axis=1) != 0)
    np.testing.assert_allclose(
        color.xyy_to_xyz(color.xyz_to_xyy(xyz))[keep], xyz[keep], atol=1e-15
    )
    xyy = color.xyz_to_xyy(xyz)
    np.testing.assert_array_equal(
        xyy[xyz.sum(axis=1) == 0, :2],
        np.tile(color.D65_XY, (np.sum(xyz.sum(axis=1) == 0), 1)),
    )


def test_nonfinite_delta_e():
    lab = combos(3)
    bad = ~np.all(np.isfinite(lab), axis=1)
    for fn in (color.delta_e_76, color.delta_e_2000):
        out = no_warnings(fn, lab[:, None, :], lab[None, :, :])
        assert out.shape == (216, 216)
        either = bad[:, None] | bad[None, :]
        assert np.all(np.isnan(out[either]))
        assert np.all(np.isfinite(out[~either])) and np.all(out[~either] >= 0)
        np.testing.assert_allclose(out[~either], out.T[~either], atol=1e-12)
        assert np.all(np.diag(out)[~bad] == 0)


def test_nonfinite_transfer_functions_clip():
    # The transfer functions clip to [0, 1] first (documented): -inf -> 0, +inf -> 1.
    x = np.array(NONFINITE_VALUES)
    for fn in (
        color.linear_to_srgb,
        color.srgb_to_linear,
        lambda c: color.linear_to_gamma(c, 2.2),
        lambda c: color.gamma_to_linear(c, 2.2),
    ):
        out = no_warnings(fn, x)
        # (1.055 * 1 - 0.055 is 1 - 1.1e-16 in float64.)
        np.testing.assert_allclose(out, [0, 0, 1, 0, 1, np.nan], atol=1e-15, rtol=0)
    np.testing.assert_array_equal(
        no_warnings(color.quantize, x), [0, 0, 255, 0, 255, 0]
    )
    out = no_warnings(color.cie1931_cmf, x)
    assert np.all(np.isnan(out[3:])) and np.all(np.isfinite(out[:3]))


# --------------------------------------------------------------------------------------
# LUTs and quantisation
# --------------------------------------------------------------------------------------


def test_quantize_and_lut():
    codes = np.arange(256)
    np.testing.assert_array_equal(color.quantize(codes / 255.0), codes)
    # Round half up, away from ties: 0.499 / 255 -> 0 and 0.501 / 255 -> 1.
    np.testing.assert_array_equal(color.quantize([0.499 / 255, 0.501 / 255]), [0, 1])
    lut = color.gamma_lut("srgb")
    assert lut.shape == (3, 256) and lut.dtype == np.uint8
    assert lut[0, 0] == 0 and lut[0, 255] == 255 and lut[0, 1] == 13
    assert np.all(np.diff(lut[0].astype(int)) >= 0)
    np.testing.assert_array_equal(color.gamma_lut("none")[1], codes)
    rgb = np.array([[[0.0, 0.5, 1.0], [1 / 255, 0.2, 0.9]]])
    np.testing.assert_array_equal(
        color.apply_lut(rgb, lut), lut[0][color.quantize(rgb)]
    )


# --------------------------------------------------------------------------------------
# GPU twins (wgsl/common/color.wgsl) against numpy
# --------------------------------------------------------------------------------------

#: The only functions of color.py without a twin: they build tables or pick a curve
#: by name on the host.
HOST_ONLY = {"encode", "gamma_lut", "apply_lut", "Gamma"}


@pytest.fixture(scope="module")
def color_wgsl():
    return wgsl_source("common/color.wgsl")


def test_every_function_has_a_wgsl_twin(color_wgsl):
    public = {
        name
        for name, obj in vars(color).items()
        if callable(obj)
        and not name.startswith("_")
        and obj.__module__ == color.__name__
    }
    for name in sorted(public - HOST_ONLY):
        assert f"fn {name}(" in color_wgsl, f"color.wgsl has no twin for {name}"
        assert f"// Mirrors gpu_shading.color.{name}\n" in color_wgsl, name
    assert color_wgsl.startswith("// Provides ")


# --------------------------------------------------------------------------------------
# Exhaustive 8-bit checks: all 2^24 RGB colours in one compute pass
# --------------------------------------------------------------------------------------
