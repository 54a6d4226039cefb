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
from support.twin import run_twin

from gpu_shading import color
from gpu_shading.gpu.shaders import wgsl_source

# --------------------------------------------------------------------------------------
# Tolerances, in one place.
# --------------------------------------------------------------------------------------

#: float64 round trips: the conversions are a few dozen flops each on values of order
#: 1-400 (L*a*b*, degrees), so 1e-12 leaves ~3 orders of magnitude over the rounding.
ROUND_TRIP_ATOL = 1e-12

#: |WGSL (f32, llvmpipe) - numpy (float64 on the same f32 inputs)| on the dense grids,
#: in the output's own units, one value or one per component. Each is about 4-10x the
#: largest error measured with lavapipe on x86 (in brackets). f32 has a relative
#: epsilon of 1.2e-7; the rest comes from llvmpipe's approximate pow (exp2 of log2),
#: atan and cos, amplified where the formula scales: a* = 500 (f_x - f_y), hue angles
#: in degrees (scale 360), xyY -> XYZ by 1 / y.
TWIN_ATOL = {
    "linear_to_srgb": 1e-6,  # [1.2e-7]
    "srgb_to_linear": 2e-6,  # [3.7e-7]
    "linear_to_gamma": 1e-6,  # [1.7e-7]
    "gamma_to_linear": 1e-6,  # [1.4e-7]
    "rgb_to_hsv": (2e-4, 1e-6, 1e-6),  # H in degrees [2.9e-5, 2.9e-8, 0]
    "hsv_to_rgb": 1e-6,  # [1.6e-7]
    "rgb_to_cmy": 1e-7,  # one correctly rounded subtraction [0]
    "cmy_to_rgb": 1e-7,  # [0]
    "rgb_to_cmyk": 1e-6,  # [2.9e-8]
    "cmyk_to_rgb": 2e-7,  # two subtractions and a product [0]
    "rgb_to_xyz": 1e-6,  # [1.6e-7]
    "xyz_to_rgb": 2e-6,  # outputs up to 3.6 [3.0e-7]
    "xyz_to_xyy": 1e-6,  # [8.8e-8]
    "xyy_to_xyz": 1e-5,  # outputs up to 18 [1.3e-6]
    "xyz_to_lab": (1e-4, 1e-3, 5e-4),  # [2.0e-5, 1.6e-4, 4.8e-5]
    "lab_to_xyz": 5e-6,  # [8.1e-7]
    "lab_to_lch": (1e-6, 5e-5, 1e-3),  # h in degrees [0, 7.2e-6, 1.9e-4]
    "lch_to_lab": 1e-4,  # outputs up to 150 [1.9e-5]
    "delta_e_76": 1e-4,  # distances up to 350, where one f32 ulp is 3e-5 [1.3e-5]
    "delta_e_2000": 2e-3,  # cos/sin/atan/exp in f32 [3.0e-4]
    "cie1931_cmf": 2e-6,  # [4.3e-7]
}

#: Exhaustive 8-bit checks: the HSV round trip must be exact; the L*a*b* round trips
#: and the sRGB LUT path may be off by one level where f32 lands next to a rounding
#: boundary (a .5 tie after scaling by 255).
HSV_8BIT_MISMATCHES = 0
LAB_8BIT_MAX_ERROR = 1
LUT_8BIT_MAX_ERROR = 1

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


def finite_combos(n: int) -> np.ndarray:
    """Every combination of {-1, 0, 1} over n channels: float64 [3^n, n]."""
    return np.array(list(itertools.product((-1.0, 0.0, 1.0), repeat=n)))


def grid(*axes) -> np.ndarray:
    """The Cartesian product of 1D axes as float64 [n, len(axes)]."""
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=-1)


def no_warnings(fn, *args):
    """Call fn and fail on any warning (RuntimeWarning spam from numpy included)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return fn(*args)


def hue_diff(h1, h2):
    """Absolute difference of angles in degrees, the short way round."""
    d = np.abs(np.asarray(h1, dtype=np.float64) - h2) % 360.0
    return np.minimum(d, 360.0 - d)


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


#: All 34 pairs of Sharma, Wu & Dalal (2005), Table 1: L1 a1 b1, L2 a2 b2, dE00.
SHARMA_2005 = [
    (50.0000, 2.6772, -79.7751, 50.0000, 0.0000, -82.7485, 2.0425),
    (50.0000, 3.1571, -77.2803, 50.0000, 0.0000, -82.7485, 2.8615),
    (50.0000, 2.8361, -74.0200, 50.0000, 0.0000, -82.7485, 3.4412),
    (50.0000, -1.3802, -84.2814, 50.0000, 0.0000, -82.7485, 1.0000),
    (50.0000, -1.1848, -84.8006, 50.0000, 0.0000, -82.7485, 1.0000),
    (50.0000, -0.9009, -85.5211, 50.0000, 0.0000, -82.7485, 1.0000),
    (50.0000, 0.0000, 0.0000, 50.0000, -1.0000, 2.0000, 2.3669),
    (50.0000, -1.0000, 2.0000, 50.0000, 0.0000, 0.0000, 2.3669),
    (50.0000, 2.4900, -0.0010, 50.0000, -2.4900, 0.0009, 7.1792),
    (50.0000, 2.4900, -0.0010, 50.0000, -2.4900, 0.0010, 7.1792),
    (50.0000, 2.4900, -0.0010, 50.0000, -2.4900, 0.0011, 7.2195),
    (50.0000, 2.4900, -0.0010, 50.0000, -2.4900, 0.0012, 7.2195),
    (50.0000, -0.0010, 2.4900, 50.0000, 0.0009, -2.4900, 4.8045),
    (50.0000, -0.0010, 2.4900, 50.0000, 0.0010, -2.4900, 4.8045),
    (50.0000, -0.0010, 2.4900, 50.0000, 0.0011, -2.4900, 4.7461),
    (50.0000, 2.5000, 0.0000, 50.0000, 0.0000, -2.5000, 4.3065),
    (50.0000, 2.5000, 0.0000, 73.0000, 25.0000, -18.0000, 27.1492),
    (50.0000, 2.5000, 0.0000, 61.0000, -5.0000, 29.0000, 22.8977),
    (50.0000, 2.5000, 0.0000, 56.0000, -27.0000, -3.0000, 31.9030),
    (50.0000, 2.5000, 0.0000, 58.0000, 24.0000, 15.0000, 19.4535),
    (50.0000, 2.5000, 0.0000, 50.0000, 3.1736, 0.5854, 1.0000),
    (50.0000, 2.5000, 0.0000, 50.0000, 3.2972, 0.0000, 1.0000),
    (50.0000, 2.5000, 0.0000, 50.0000, 1.8634, 0.5757, 1.0000),
    (50.0000, 2.5000, 0.0000, 50.0000, 3.2592, 0.3350, 1.0000),
    (60.2574, -34.0099, 36.2677, 60.4626, -34.1751, 39.4387, 1.2644),
    (63.0109, -31.0961, -5.8663, 62.8187, -29.7946, -4.0864, 1.2630),
    (61.2901, 3.7196, -5.3901, 61.4292, 2.2480, -4.9620, 1.8731),
    (35.0831, -44.1164, 3.7933, 35.0232, -40.0716, 1.5901, 1.8645),
    (22.7233, 20.0904, -46.6940, 23.0331, 14.9730, -42.5619, 2.0373),
    (36.4612, 47.8580, 18.3852, 36.2715, 50.5065, 21.2231, 1.4146),
    (90.8027, -2.0831, 1.4410, 91.1528, -1.6435, 0.0447, 1.4441),
    (90.9257, -0.5406, -0.9208, 88.6381, -0.8985, -0.7239, 1.5381),
    (6.7747, -0.2908, -2.4247, 5.8714, -0.0985, -2.2286, 0.6377),
    (2.0776, 0.0795, -1.1350, 0.9033, -0.0636, -0.5514, 0.9082),
]
SHARMA = np.array(SHARMA_2005)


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

unit = np.linspace(0.0, 1.0, 33)
unit17 = np.linspace(0.0, 1.0, 17)
degrees = np.arange(0.0, 360.0, 5.0)
ab = np.linspace(-128.0, 128.0, 33)
GRIDS = {
    "rgb": grid(unit, unit, unit),
    "hsv": grid(degrees, unit17, unit17),
    "lab": grid(np.linspace(0, 100, 21), ab, ab),
    "xyz": grid(*[np.linspace(0.0, 1.1, 23)] * 3),
    "xyy": grid(np.linspace(0.05, 0.75, 15), np.linspace(0.05, 0.85, 17), unit[::3]),
    "cmyk": grid(*[np.linspace(0.0, 1.0, 9)] * 4),
    "lch": grid(np.linspace(0, 100, 11), np.linspace(0, 150, 16), degrees),
}

#: (WGSL name, grid, WGSL argument type, WGSL result type, components that are hues)
TWINS = [
    ("linear_to_srgb", "rgb", "vec3<f32>", "vec3<f32>", ()),
    ("srgb_to_linear", "rgb", "vec3<f32>", "vec3<f32>", ()),
    ("rgb_to_hsv", "rgb", "vec3<f32>", "vec3<f32>", (0,)),
    ("hsv_to_rgb", "hsv", "vec3<f32>", "vec3<f32>", ()),
    ("rgb_to_cmy", "rgb", "vec3<f32>", "vec3<f32>", ()),
    ("cmy_to_rgb", "rgb", "vec3<f32>", "vec3<f32>", ()),
    ("rgb_to_cmyk", "rgb", "vec3<f32>", "vec4<f32>", ()),
    ("cmyk_to_rgb", "cmyk", "vec4<f32>", "vec3<f32>", ()),
    ("rgb_to_xyz", "rgb", "vec3<f32>", "vec3<f32>", ()),
    ("xyz_to_rgb", "xyz", "vec3<f32>", "vec3<f32>", ()),
    ("xyz_to_xyy", "xyz", "vec3<f32>", "vec3<f32>", ()),
    ("xyy_to_xyz", "xyy", "vec3<f32>", "vec3<f32>", ()),
    ("xyz_to_lab", "xyz", "vec3<f32>", "vec3<f32>", ()),
    ("lab_to_xyz", "lab", "vec3<f32>", "vec3<f32>", ()),
    ("lab_to_lch", "lab", "vec3<f32>", "vec3<f32>", (2,)),
    ("lch_to_lab", "lch", "vec3<f32>", "vec3<f32>", ()),
]
TWIN_IDS = [t[0] for t in TWINS]


@pytest.fixture(scope="module")
def color_wgsl():
    return wgsl_source("common/color.wgsl")


def assert_twin_close(name, got, ref, hue_components=()):
    """Compare a twin's f32 result with numpy's float64 one under TWIN_ATOL[name]."""
    got = np.asarray(got, dtype=np.float64)
    err = np.abs(got - ref)
    for k in hue_components:
        err[..., k] = hue_diff(got[..., k], ref[..., k])
    atol = np.asarray(TWIN_ATOL[name])  # one value, or one per component
    worst = err.max() if atol.ndim == 0 else err.reshape(-1, atol.size).max(axis=0)
    assert np.all(np.isfinite(got)), f"{name}: non-finite GPU results"
    assert np.all(worst <= atol), f"{name}: max |GPU - numpy| = {worst} > {atol}"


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


@pytest.mark.gpu
def test_color_wgsl_compiles_on_its_own(gpu, color_wgsl):
    gpu.device.create_shader_module(code=color_wgsl)


@pytest.mark.gpu
def test_wgsl_constants_match_python(gpu, color_wgsl):
    columns = run_twin(color_wgsl, "rgb_to_xyz", [np.eye(3)], gpu=gpu)
    np.testing.assert_allclose(columns.T, color.XYZ_FROM_LINEAR_SRGB, rtol=1e-7)
    inverse = run_twin(color_wgsl, "xyz_to_rgb", [np.eye(3)], gpu=gpu)
    np.testing.assert_allclose(inverse.T, color.LINEAR_SRGB_FROM_XYZ, rtol=1e-7)
    black = run_twin(color_wgsl, "xyz_to_xyy", [np.zeros(3)], gpu=gpu)
    np.testing.assert_allclose(black, [*color.D65_XY, 0], rtol=1e-7)
    white = run_twin(color_wgsl, "xyz_to_lab", [color.D65_WHITE_XYZ], gpu=gpu)
    np.testing.assert_allclose(white, [100, 0, 0], atol=1e-4)


@pytest.mark.gpu
@pytest.mark.parametrize(
    "name, grid_name, in_type, out_type, hues", TWINS, ids=TWIN_IDS
)
def test_twin_matches_numpy_on_dense_grid(
    gpu, color_wgsl, name, grid_name, in_type, out_type, hues
):
    x = GRIDS[grid_name].astype(np.float32)
    got = run_twin(color_wgsl, name, [x], [in_type], out_type, gpu=gpu)
    ref = getattr(color, name)(x.astype(np.float64))
    assert_twin_close(name, got, ref, hues)


@pytest.mark.gpu
@pytest.mark.parametrize(
    "name, grid_name, in_type, out_type, hues", TWINS, ids=TWIN_IDS
)
def test_twin_finite_combinations(
    gpu, color_wgsl, name, grid_name, in_type, out_type, hues
):
    # Every finite input gives a finite result, equal to numpy's also outside the
    # domain (-1 channels), because the guards sit before the operations.
    x = finite_combos(4 if in_type == "vec4<f32>" else 3)
    got = run_twin(color_wgsl, name, [x], [in_type], out_type, gpu=gpu)
    assert_twin_close(name, got, getattr(color, name)(x), hues)


@pytest.mark.gpu
def test_twin_gamma_curves(gpu, color_wgsl):
    x = GRIDS["rgb"].astype(np.float32)
    for name in ("linear_to_gamma", "gamma_to_linear"):
        for g in (1.0, 1.8, 2.2, 2.4):
            got = run_twin(
                color_wgsl, name, [x, np.float32(g)], ["vec3<f32>", "f32"], gpu=gpu
            )
            assert_twin_close(name, got, getattr(color, name)(x.astype(np.float64), g))


@pytest.mark.gpu
def test_twin_cie1931_cmf(gpu, color_wgsl):
    lam = np.linspace(360.0, 830.0, 4701, dtype=np.float32)
    got = run_twin(color_wgsl, "cie1931_cmf", [lam], ["f32"], "vec3<f32>", gpu=gpu)
    assert_twin_close("cie1931_cmf", got, color.cie1931_cmf(lam.astype(np.float64)))
    far = np.array([-1e30, -1.0, 0.0, 1e30], dtype=np.float32)
    assert np.all(
        np.isfinite(run_twin(color_wgsl, "cie1931_cmf", [far], ["f32"], gpu=gpu))
    )


@pytest.mark.gpu
def test_twin_delta_e(gpu, color_wgsl):
    # Random pairs: small differences (the formula's purpose) and arbitrary ones.
    rng = np.random.default_rng(1)
    n = 20000
    base = np.column_stack([rng.uniform(0, 100, n), rng.uniform(-128, 128, (n, 2))])
    near = base + rng.normal(0.0, 5.0, (n, 3))
    far = np.column_stack([rng.uniform(0, 100, n), rng.uniform(-128, 128, (n, 2))])
    lab1 = np.vstack([base, base]).astype(np.float32)
    lab2 = np.vstack([near, far]).astype(np.float32)
    for name in ("delta_e_76", "delta_e_2000"):
        got = run_twin(color_wgsl, name, [lab1, lab2], out_type="f32", gpu=gpu)
        ref = getattr(color, name)(lab1.astype(np.float64), lab2.astype(np.float64))
        assert_twin_close(name, got, ref)
        pairs = finite_combos(3) * 50.0
        got = run_twin(
            color_wgsl, name, [pairs[:, None], pairs[None]], out_type="f32", gpu=gpu
        )
        assert_twin_close(name, got, getattr(color, name)(pairs[:, None], pairs[None]))
    sharma = run_twin(
        color_wgsl,
        "delta_e_2000",
        [SHARMA[:, 0:3], SHARMA[:, 3:6]],
        out_type="f32",
        gpu=gpu,
    )
    np.testing.assert_allclose(
        sharma, SHARMA[:, 6], atol=TWIN_ATOL["delta_e_2000"], rtol=0
    )


@pytest.mark.gpu
def test_twin_quantize(gpu, color_wgsl):
    # Values near but not on the .5 ties (a tie may round either way in f32).
    k = np.arange(255.0)
    c = np.concatenate(
        [
            np.arange(256) / 255.0,
            (k + 0.499) / 255.0,
            (k + 0.501) / 255.0,
            [-1, 2, -0.0],
        ]
    )
    got = run_twin(color_wgsl, "quantize", [c], ["f32"], "u32", gpu=gpu)
    np.testing.assert_array_equal(got, color.quantize(c))


# --------------------------------------------------------------------------------------
# Exhaustive 8-bit checks: all 2^24 RGB colours in one compute pass
# --------------------------------------------------------------------------------------

#: Test-only WGSL (valid on its own once composed after color.wgsl): colour index ->
#: packed 8-bit results of four paths, one per component.
EXHAUSTIVE_WGSL = """
fn unpack_rgb8(i: u32) -> vec3<f32> {
    return vec3<f32>(f32(i >> 16u), f32((i >> 8u) & 255u), f32(i & 255u)) / 255.0;
}

fn pack_rgb8(c: vec3<f32>) -> u32 {
    return (quantize(c.r) << 16u) | (quantize(c.g) << 8u) | quantize(c.b);
}

fn all_paths(i: u32) -> vec4<u32> {
    let rgb = unpack_rgb8(i);
    // x: rgb -> hsv -> rgb.
    let hsv = pack_rgb8(hsv_to_rgb(rgb_to_hsv(rgb)));
    // y: 8-bit linear rgb -> xyz -> lab -> xyz -> rgb.
    let lab_linear = pack_rgb8(xyz_to_rgb(lab_to_xyz(xyz_to_lab(rgb_to_xyz(rgb)))));
    // z: the same for 8-bit sRGB-encoded colours, decoded and re-encoded.
    let lab = xyz_to_lab(rgb_to_xyz(srgb_to_linear(rgb)));
    let lab_srgb = pack_rgb8(linear_to_srgb(xyz_to_rgb(lab_to_xyz(lab))));
    // w: 8-bit linear -> sRGB encoding in float -> 8 bits (what the LUT tabulates).
    let lut = pack_rgb8(linear_to_srgb(rgb));
    return vec4<u32>(hsv, lab_linear, lab_srgb, lut);
}
"""

ALL_COLOURS = np.arange(2**24, dtype=np.uint32)


def unpack(packed: np.ndarray) -> np.ndarray:
    """uint32 0xRRGGBB -> int16 [..., 3]."""
    return np.stack([(packed >> s) & 255 for s in (16, 8, 0)], axis=-1).astype(np.int16)


@pytest.fixture(scope="module")
def all_paths(gpu, color_wgsl):
    return run_twin(
        color_wgsl + EXHAUSTIVE_WGSL,
        "all_paths",
        [ALL_COLOURS],
        ["u32"],
        "vec4<u32>",
        gpu=gpu,
    )


@pytest.mark.gpu
def test_hsv_round_trip_all_8bit_colours(all_paths):
    mismatches = int(np.count_nonzero(all_paths[:, 0] != ALL_COLOURS))
    assert mismatches == HSV_8BIT_MISMATCHES, f"{mismatches} of 2^24 colours changed"


@pytest.mark.gpu
@pytest.mark.parametrize("column, path", [(1, "linear"), (2, "sRGB-encoded")])
def test_lab_round_trip_all_8bit_colours(all_paths, column, path):
    err = np.abs(unpack(all_paths[:, column]) - unpack(ALL_COLOURS))
    worst = int(err.max())
    changed = int(np.count_nonzero(err.max(axis=1)))
    print(
        f"Lab round trip ({path}): max 8-bit error {worst}, {changed} colours changed"
    )
    assert worst <= LAB_8BIT_MAX_ERROR


@pytest.mark.gpu
def test_srgb_lut_path_all_8bit_colours(all_paths):
    lut = color.gamma_lut("srgb")
    # apply_lut(code / 255, lut) == lut[k][code] because quantize(code / 255) == code
    # (test_quantize_and_lut), so index the LUT with the codes directly.
    codes = unpack(ALL_COLOURS)
    expect = np.stack([lut[k][codes[:, k]] for k in range(3)], axis=-1).astype(np.int16)
    np.testing.assert_array_equal(
        color.apply_lut(codes[:4096] / 255.0, lut), expect[:4096]
    )
    err = np.abs(unpack(all_paths[:, 3]) - expect)
    worst = int(err.max())
    print(
        f"sRGB LUT path: max 8-bit error {worst}, {int(np.count_nonzero(err))} channels"
    )
    assert worst <= LUT_8BIT_MAX_ERROR


@pytest.mark.gpu
def test_srgb_decode_encode_all_8bit_codes(gpu, color_wgsl):
    # Per channel, so 256 codes are exhaustive; all three lanes see every code.
    codes = np.arange(256)
    rgb = np.stack([codes, codes[::-1], np.roll(codes, 85)], axis=-1) / 255.0
    src = (
        color_wgsl + "fn srgb_round_trip(c: vec3<f32>) -> vec3<f32> {\n"
        "    return linear_to_srgb(srgb_to_linear(c));\n}\n"
    )
    back = run_twin(src, "srgb_round_trip", [rgb], gpu=gpu)
    np.testing.assert_array_equal(color.quantize(back), color.quantize(rgb))
