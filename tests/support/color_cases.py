"""What the colour tests share: the WGSL twins' tolerances (with what was measured),
the exhaustive 8-bit limits, input grids and published reference pairs."""

from __future__ import annotations

import itertools

import numpy as np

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


def finite_combos(n: int) -> np.ndarray:
    """Every combination of {-1, 0, 1} over n channels: float64 [3^n, n]."""
    return np.array(list(itertools.product((-1.0, 0.0, 1.0), repeat=n)))


def grid(*axes) -> np.ndarray:
    """The Cartesian product of 1D axes as float64 [n, len(axes)]."""
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=-1)


def hue_diff(h1, h2):
    """Absolute difference of angles in degrees, the short way round."""
    d = np.abs(np.asarray(h1, dtype=np.float64) - h2) % 360.0
    return np.minimum(d, 360.0 - d)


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
