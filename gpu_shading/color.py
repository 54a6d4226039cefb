"""Colour models (lecture 6.1): RGB, HSV, CMY/CMYK, CIE XYZ, xyY, L*a*b*, LCh, gamma
and lookup tables, colour differences, and the CIE 1931 colour-matching functions.

Pure, vectorised numpy functions on float arrays of any shape, in pairs where there is
an inverse. Colour arrays are ``float64 [..., 3]`` (CMYK: ``[..., 4]``); the leading
axes are free and broadcast where a function takes two arrays. Each function that runs
on the GPU has a twin of the same name and argument order in ``wgsl/common/color.wgsl``.

Conventions shared by every conversion here:

* RGB is *linear* sRGB (ITU-R BT.709 primaries, D65 white), except where a function says
  it takes or returns sRGB-encoded values. Conversions do not clip: values outside the
  stated domain go through the same formulas, as documented per function.
* Non-finite input (NaN, +-inf) in any component of a colour gives NaN in every
  component of its result, without warnings. The transfer functions and ``quantize``
  that predate this rule keep their own, documented behaviour (they clip first).
* One white point (D65 from its xy chromaticity, ``D65_XY``) and one matrix derived from
  it are used by XYZ, xyY and L*a*b* alike, so RGB white maps to a* = b* = 0.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .enums import Choice


class Gamma(Choice):
    """The named output encodings: the sRGB curve, or none (linear values quantised
    as they are). A plain power law is given as its exponent, a float."""

    SRGB = "srgb"
    NONE = "none"


# IEC 61966-2-1 (sRGB) transfer function constants.
SRGB_THRESHOLD_LINEAR = 0.0031308
SRGB_THRESHOLD_ENCODED = 0.04045

#: Chromaticities (x, y) of the sRGB / BT.709 primaries R, G, B (IEC 61966-2-1).
SRGB_PRIMARIES_XY = np.array([[0.64, 0.33], [0.30, 0.60], [0.15, 0.06]])
#: Chromaticity (x, y) of CIE standard illuminant D65 as IEC 61966-2-1 rounds it.
D65_XY = np.array([0.3127, 0.3290])
#: Chromaticity of the equal-energy illuminant E.
E_XY = np.array([1.0 / 3.0, 1.0 / 3.0])

#: CIE constants for L*a*b* in their exact rational form (CIE 15:2004, the standard's
#: intent; the rounded 0.008856 / 903.3 leave a kink at the junction of the two pieces).
CIE_EPSILON = 216.0 / 24389.0
CIE_KAPPA = 24389.0 / 27.0

for _constant in (SRGB_PRIMARIES_XY, D65_XY, E_XY):
    _constant.setflags(write=False)


def _xy_to_xyz_unit_y(xy: np.ndarray) -> np.ndarray:
    """Chromaticity ``[..., 2]`` -> XYZ with Y = 1: ``(x / y, 1, (1 - x - y) / y)``."""
    x, y = xy[..., 0], xy[..., 1]
    return np.stack([x / y, np.ones_like(x), (1.0 - x - y) / y], axis=-1)


def _xyz_from_rgb_matrix(primaries_xy: np.ndarray, white_xy: np.ndarray) -> np.ndarray:
    """The RGB -> XYZ matrix of an RGB space from its primaries and white point.

    Columns are the primaries' XYZ (Y = 1) scaled by S so that RGB (1, 1, 1) maps to
    the white point with Y = 1: ``M = P diag(S)`` with ``P S = W`` (SMPTE RP 177-1993).
    """
    P = _xy_to_xyz_unit_y(primaries_xy).T
    W = _xy_to_xyz_unit_y(white_xy)
    S = np.linalg.solve(P, W)
    return P * S


#: XYZ of the D65 white with Y = 1 (the L*a*b* reference white X_n, Y_n, Z_n).
D65_WHITE_XYZ = _xy_to_xyz_unit_y(D65_XY)
#: Linear sRGB -> CIE XYZ (D65), destination-from-source: ``xyz = M @ rgb``.
XYZ_FROM_LINEAR_SRGB = _xyz_from_rgb_matrix(SRGB_PRIMARIES_XY, D65_XY)
#: CIE XYZ (D65) -> linear sRGB, the exact inverse of ``XYZ_FROM_LINEAR_SRGB``.
LINEAR_SRGB_FROM_XYZ = np.linalg.inv(XYZ_FROM_LINEAR_SRGB)

for _constant in (D65_WHITE_XYZ, XYZ_FROM_LINEAR_SRGB, LINEAR_SRGB_FROM_XYZ):
    _constant.setflags(write=False)


# --------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------


def _colour(x: ArrayLike, n: int, name: str, what: str) -> np.ndarray:
    """``x`` as float64 with a last axis of length ``n``; ValueError otherwise."""
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 0 or a.shape[-1] != n:
        raise ValueError(
            f"{name}: {what} must have shape (..., {n}), got shape {a.shape}"
        )
    return a


def _nan_where_nonfinite(out: np.ndarray, *inputs: np.ndarray) -> np.ndarray:
    """Set every component of ``out[..., :]`` to NaN where a colour in ``inputs`` has a
    non-finite component (``out`` has the inputs' broadcast leading shape, with or
    without a trailing component axis)."""
    bad = np.zeros((), dtype=bool)
    for a in inputs:
        bad = bad | ~np.all(np.isfinite(a), axis=-1)
    if out.ndim > bad.ndim:
        bad = bad[..., None]
    return np.where(bad, np.nan, out)


def _matrix_times(M: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``M @ v`` for each colour ``v[..., :]`` as a sum of scaled columns, which rounds
    the same way for every shape (a BLAS matmul does not) and as the WGSL ``M * v``."""
    return v[..., 0:1] * M[:, 0] + v[..., 1:2] * M[:, 1] + v[..., 2:3] * M[:, 2]


def _wrap_degrees(h: np.ndarray) -> np.ndarray:
    """Angle in degrees -> [0, 360). ``np.mod`` alone returns 360.0 for tiny negative
    angles (e.g. -1e-20), so that case is folded back to 0."""
    h = np.mod(h, 360.0)
    return np.where(h >= 360.0, h - 360.0, h)


# --------------------------------------------------------------------------------------
# Transfer functions, gamma, lookup tables (the lecture's "gamma correction")
# --------------------------------------------------------------------------------------


def linear_to_srgb(c: ArrayLike) -> np.ndarray:
    """Encode linear RGB with the sRGB transfer function (IEC 61966-2-1).

    ``c``: float array, any shape (each element is one channel).

    Domain [0, 1]; values outside are clipped first, so -inf -> 0 and +inf -> 1. Range
    [0, 1]. NaN stays NaN. In WGSL: ``linear_to_srgb`` (on ``vec3<f32>``).
    """
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return np.where(
        c <= SRGB_THRESHOLD_LINEAR,
        12.92 * c,
        1.055 * np.power(c, 1.0 / 2.4) - 0.055,
    )


def srgb_to_linear(c: ArrayLike) -> np.ndarray:
    """Decode sRGB-encoded values to linear RGB (IEC 61966-2-1).

    Domain [0, 1] (clipped, so +-inf -> 1 / 0), range [0, 1]. NaN stays NaN.
    In WGSL: ``srgb_to_linear`` (on ``vec3<f32>``).
    """
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return np.where(
        c <= SRGB_THRESHOLD_ENCODED,
        c / 12.92,
        np.power((c + 0.055) / 1.055, 2.4),
    )


def linear_to_gamma(c: ArrayLike, gamma: float) -> np.ndarray:
    """Plain power-law encoding ``c ** (1 / gamma)``.

    Domain [0, 1] (clipped) and gamma > 0; range [0, 1]; NaN stays NaN.
    In WGSL: ``linear_to_gamma(c, gamma)``. Lecture 6.1 (gamma correction).
    """
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return np.power(c, 1.0 / gamma)


def gamma_to_linear(c: ArrayLike, gamma: float) -> np.ndarray:
    """Plain power-law decoding ``c ** gamma``.

    Domain [0, 1] (clipped) and gamma > 0; range [0, 1]; NaN stays NaN.
    In WGSL: ``gamma_to_linear(c, gamma)``. Lecture 6.1 (gamma correction).
    """
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return np.power(c, gamma)


def encode(c: ArrayLike, gamma: str | float) -> np.ndarray:
    """Apply an output gamma: ``"srgb"``, ``"none"`` or a positive exponent."""
    if gamma == "srgb":
        return linear_to_srgb(c)
    if gamma == "none":
        return np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return linear_to_gamma(c, float(gamma))


def gamma_lut(gamma: str | float) -> np.ndarray:
    """The lecture's three arrays of length 256: ``uint8 [3, 256]``.

    Entry ``i`` of channel ``k`` is the 8-bit output for the 8-bit linear value ``i``:
    ``round(255 * encode(i / 255))``. All three channels use the same curve here; the
    table keeps one row per channel, as a display's colour LUT does.
    """
    i = np.arange(256, dtype=np.float64) / 255.0
    row = np.floor(encode(i, gamma) * 255.0 + 0.5).astype(np.uint8)
    return np.stack([row, row, row])


def quantize(c: ArrayLike) -> np.ndarray:
    """Linear [0, 1] float -> 8-bit index, round half up.

    ``floor(clip(c, 0, 1) * 255 + 0.5)`` as uint8, any shape. NaN -> 0, -inf -> 0,
    +inf -> 255. Same rounding as ``quantize`` in ``wgsl/common/color.wgsl``.
    """
    c = np.clip(np.nan_to_num(np.asarray(c, dtype=np.float64), nan=0.0), 0.0, 1.0)
    return np.floor(c * 255.0 + 0.5).astype(np.uint8)


def apply_lut(linear: ArrayLike, lut: np.ndarray) -> np.ndarray:
    """Quantise linear RGB ``float [..., 3]`` to 8 bits and map each channel through
    its LUT row: ``uint8 [..., 3]``."""
    q = quantize(linear)
    out = np.empty_like(q)
    for k in range(3):
        out[..., k] = lut[k][q[..., k]]
    return out


# --------------------------------------------------------------------------------------
# HSV (hexcone model, Smith 1978)
# --------------------------------------------------------------------------------------


def rgb_to_hsv(rgb: ArrayLike) -> np.ndarray:
    """RGB -> HSV with the lecture's hexcone formulas (lecture 6.1; Smith 1978).

    ``rgb``: float ``[..., 3]``. Returns float64 ``[..., 3]`` = (H, S, V).

    V = max(R, G, B), Delta = V - min(R, G, B), S = Delta / V, and
    H = 60 (G - B) / Delta (mod 360) where V = R, 60 ((B - R) / Delta + 2) where V = G,
    60 ((R - G) / Delta + 4) where V = B (ties resolved in that order).

    Domain: RGB in [0, 1]; other finite RGB are not clipped but go through the same
    formulas, and ``hsv_to_rgb`` inverts them except where V = 0 with Delta > 0,
    which maps to black. Range: H in [0, 360) degrees, S and V in [0, 1] (S and V
    leave [0, 1] only for RGB outside it). Greys (Delta = 0) get H = 0, black (V = 0)
    gets S = 0. Non-finite -> NaN.

    References: A. R. Smith, "Color gamut transform pairs", SIGGRAPH 1978.

    >>> rgb_to_hsv([1.0, 0.5, 0.0]).tolist()
    [30.0, 1.0, 1.0]
    """
    rgb = _colour(rgb, 3, "rgb_to_hsv", "rgb")
    R, G, B = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    with np.errstate(all="ignore"):
        V = np.max(rgb, axis=-1)
        delta = V - np.min(rgb, axis=-1)
        S = np.where(V != 0.0, delta / np.where(V != 0.0, V, 1.0), 0.0)
        safe_delta = np.where(delta > 0.0, delta, 1.0)
        H = np.where(
            V == R,
            60.0 * ((G - B) / safe_delta),
            np.where(
                V == G,
                60.0 * ((B - R) / safe_delta + 2.0),
                60.0 * ((R - G) / safe_delta + 4.0),
            ),
        )
        H = np.where(delta > 0.0, _wrap_degrees(H), 0.0)
        out = np.stack([H, S, V], axis=-1)
    return _nan_where_nonfinite(out, rgb)


def hsv_to_rgb(hsv: ArrayLike) -> np.ndarray:
    """HSV -> RGB with the lecture's table (lecture 6.1; Smith 1978).

    ``hsv``: float ``[..., 3]`` = (H degrees, S, V). Returns float64 ``[..., 3]``.

    H is wrapped into [0, 360) first (H = 360 -> 0, negative H wraps), then
    h_i = floor(H / 60) mod 6, f = H / 60 - floor(H / 60), p = V (1 - S),
    q = V (1 - S f), t = V (1 - S (1 - f)) and

    ===  =========
    h_i  (R, G, B)
    ===  =========
    0    (V, t, p)
    1    (q, V, p)
    2    (p, V, t)
    3    (p, q, V)
    4    (t, p, V)
    5    (V, p, q)
    ===  =========

    The lecture's table prints the last row as h_i = 6; since h_i = floor(H/60) mod 6
    for H in [0, 360), that row is h_i = 5.

    Domain: any finite H (wrapped), S and V in [0, 1]; other finite S, V go through
    the same formulas, not clipped. Range: RGB in [0, 1] for S, V in [0, 1].
    Non-finite -> NaN.

    >>> hsv_to_rgb([30.0, 1.0, 1.0]).tolist()
    [1.0, 0.5, 0.0]
    """
    hsv = _colour(hsv, 3, "hsv_to_rgb", "hsv")
    with np.errstate(all="ignore"):
        finite = np.all(np.isfinite(hsv), axis=-1)
        H = _wrap_degrees(np.where(finite, hsv[..., 0], 0.0))
        S, V = hsv[..., 1], hsv[..., 2]
        h60 = H / 60.0
        h_floor = np.floor(h60)
        h_i = h_floor.astype(np.int64) % 6
        f = h60 - h_floor
        p = V * (1.0 - S)
        q = V * (1.0 - S * f)
        t = V * (1.0 - S * (1.0 - f))
        cases = [h_i == k for k in range(5)]
        R = np.select(cases, [V, q, p, p, t], default=V)
        G = np.select(cases, [t, V, V, q, p], default=p)
        B = np.select(cases, [p, p, t, V, V], default=q)
        out = np.stack([R, G, B], axis=-1)
    return _nan_where_nonfinite(out, hsv)


# --------------------------------------------------------------------------------------
# CMY and CMYK (subtractive models)
# --------------------------------------------------------------------------------------


def rgb_to_cmy(rgb: ArrayLike) -> np.ndarray:
    """RGB -> CMY: ``(C, M, Y) = 1 - (R, G, B)`` (lecture 6.1).

    ``rgb``: float ``[..., 3]``; returns float64 ``[..., 3]``. Domain: any finite
    value. Range: CMY in [0, 1] for RGB in [0, 1]. Non-finite -> NaN.

    >>> rgb_to_cmy([1.0, 0.0, 0.0]).tolist()
    [0.0, 1.0, 1.0]
    """
    rgb = _colour(rgb, 3, "rgb_to_cmy", "rgb")
    return _nan_where_nonfinite(1.0 - rgb, rgb)


def cmy_to_rgb(cmy: ArrayLike) -> np.ndarray:
    """CMY -> RGB: ``(R, G, B) = 1 - (C, M, Y)``; the inverse of ``rgb_to_cmy``.

    ``cmy``: float ``[..., 3]``; returns float64 ``[..., 3]``. Domain: any finite
    value. Range: RGB in [0, 1] for CMY in [0, 1]. Non-finite -> NaN.
    """
    cmy = _colour(cmy, 3, "cmy_to_rgb", "cmy")
    return _nan_where_nonfinite(1.0 - cmy, cmy)


def rgb_to_cmyk(rgb: ArrayLike) -> np.ndarray:
    """RGB -> CMYK with full black generation (lecture 6.1).

    ``rgb``: float ``[..., 3]``; returns float64 ``[..., 4]`` = (C, M, Y, K).

    K = 1 - max(R, G, B) and C = (1 - R - K) / (1 - K) (M, Y likewise), computed as
    (V - R) / V with V = max(R, G, B) = 1 - K so that dark colours keep their
    precision. Black (V = 0) gives C = M = Y = 0, K = 1.

    Domain: RGB in [0, 1]; other finite RGB go through the same formulas, and
    ``cmyk_to_rgb`` inverts them except where V = 0 with non-zero channels, which
    maps to black. Range: CMYK in [0, 1] for RGB in [0, 1]. Non-finite -> NaN.

    >>> rgb_to_cmyk([0.5, 0.25, 0.0]).tolist()
    [0.0, 0.5, 1.0, 0.5]
    """
    rgb = _colour(rgb, 3, "rgb_to_cmyk", "rgb")
    with np.errstate(all="ignore"):
        V = np.max(rgb, axis=-1)
        K = 1.0 - V
        safe_V = np.where(V != 0.0, V, 1.0)[..., None]
        CMY = np.where((V != 0.0)[..., None], (safe_V - rgb) / safe_V, 0.0)
        out = np.concatenate([CMY, K[..., None]], axis=-1)
    return _nan_where_nonfinite(out, rgb)


def cmyk_to_rgb(cmyk: ArrayLike) -> np.ndarray:
    """CMYK -> RGB: ``R = (1 - C)(1 - K)`` (G, B likewise); inverse of ``rgb_to_cmyk``.

    ``cmyk``: float ``[..., 4]``; returns float64 ``[..., 3]``. Domain: any finite
    value. Range: RGB in [0, 1] for CMYK in [0, 1]. Non-finite -> NaN.
    """
    cmyk = _colour(cmyk, 4, "cmyk_to_rgb", "cmyk")
    with np.errstate(all="ignore"):
        out = (1.0 - cmyk[..., :3]) * (1.0 - cmyk[..., 3:4])
    return _nan_where_nonfinite(out, cmyk)


# --------------------------------------------------------------------------------------
# CIE XYZ, xyY
# --------------------------------------------------------------------------------------


def rgb_to_xyz(rgb: ArrayLike) -> np.ndarray:
    """Linear sRGB -> CIE 1931 XYZ (D65): ``xyz = XYZ_FROM_LINEAR_SRGB @ rgb``.

    ``rgb``: float ``[..., 3]``; returns float64 ``[..., 3]``. The matrix is derived
    from the sRGB primaries and the D65 chromaticity (IEC 61966-2-1), normalised so
    that white (1, 1, 1) has Y = 1 and maps to ``D65_WHITE_XYZ``.

    Domain: any finite value (linear, not gamma-encoded). Range: for RGB in [0, 1],
    X in [0, 0.9505], Y in [0, 1], Z in [0, 1.0891]. Non-finite -> NaN.

    >>> np.round(rgb_to_xyz([1.0, 1.0, 1.0]), 6).tolist()
    [0.950456, 1.0, 1.089058]
    """
    rgb = _colour(rgb, 3, "rgb_to_xyz", "rgb")
    with np.errstate(all="ignore"):
        out = _matrix_times(XYZ_FROM_LINEAR_SRGB, rgb)
    return _nan_where_nonfinite(out, rgb)


def xyz_to_rgb(xyz: ArrayLike) -> np.ndarray:
    """CIE XYZ (D65) -> linear sRGB: ``rgb = LINEAR_SRGB_FROM_XYZ @ xyz``.

    ``xyz``: float ``[..., 3]``; returns float64 ``[..., 3]``. Domain: any finite
    value. Range: [0, 1] for colours inside the sRGB gamut with Y <= 1; others give
    components outside [0, 1] (not clipped). Non-finite -> NaN.
    """
    xyz = _colour(xyz, 3, "xyz_to_rgb", "xyz")
    with np.errstate(all="ignore"):
        out = _matrix_times(LINEAR_SRGB_FROM_XYZ, xyz)
    return _nan_where_nonfinite(out, xyz)


def xyz_to_xyy(xyz: ArrayLike) -> np.ndarray:
    """CIE XYZ -> xyY: ``x = X / (X + Y + Z)``, ``y = Y / (X + Y + Z)``, Y.

    ``xyz``: float ``[..., 3]``; returns float64 ``[..., 3]`` = (x, y, Y).

    Domain: any finite value. Range: x, y in [0, 1] for real colours (non-negative
    XYZ), Y unchanged. Where X + Y + Z = 0 (black) the chromaticity is that of the
    white point, ``D65_XY``, and Y passes through (0 for black). Non-finite -> NaN.

    References: CIE 15:2004, Colorimetry, 3rd ed. (chromaticity coordinates).
    """
    xyz = _colour(xyz, 3, "xyz_to_xyy", "xyz")
    with np.errstate(all="ignore"):
        s = np.sum(xyz, axis=-1)
        safe_s = np.where(s != 0.0, s, 1.0)
        x = np.where(s != 0.0, xyz[..., 0] / safe_s, D65_XY[0])
        y = np.where(s != 0.0, xyz[..., 1] / safe_s, D65_XY[1])
        out = np.stack([x, y, xyz[..., 1]], axis=-1)
    return _nan_where_nonfinite(out, xyz)


def xyy_to_xyz(xyy: ArrayLike) -> np.ndarray:
    """xyY -> CIE XYZ: ``X = x Y / y``, ``Z = (1 - x - y) Y / y``.

    ``xyy``: float ``[..., 3]`` = (x, y, Y); returns float64 ``[..., 3]``.

    Domain: any finite value; where y = 0 the result is (0, 0, 0), so
    ``xyy_to_xyz(xyz_to_xyy(XYZ))`` returns XYZ wherever Y != 0. Range: non-negative
    XYZ for x, y >= 0 with x + y <= 1 and Y >= 0. Non-finite -> NaN.
    """
    xyy = _colour(xyy, 3, "xyy_to_xyz", "xyy")
    x, y, Y = xyy[..., 0], xyy[..., 1], xyy[..., 2]
    with np.errstate(all="ignore"):
        ok = y != 0.0
        Y_over_y = np.where(ok, Y / np.where(ok, y, 1.0), 0.0)
        out = np.stack(
            [x * Y_over_y, np.where(ok, Y, 0.0), (1.0 - x - y) * Y_over_y], axis=-1
        )
    return _nan_where_nonfinite(out, xyy)


# --------------------------------------------------------------------------------------
# CIE 1976 L*a*b* and its polar form LCh
# --------------------------------------------------------------------------------------


def xyz_to_lab(xyz: ArrayLike) -> np.ndarray:
    """CIE XYZ -> CIE 1976 L*a*b* relative to the D65 white ``D65_WHITE_XYZ``.

    ``xyz``: float ``[..., 3]`` (white has Y = 1); returns float64 ``[..., 3]``.

    With t = X / X_n (Y, Z likewise) and f(t) = t^(1/3) for t > epsilon, else
    (kappa t + 16) / 116: L* = 116 f_y - 16, a* = 500 (f_x - f_y), b* = 200 (f_y - f_z).
    epsilon = 216/24389, kappa = 24389/27 (CIE 15:2004 in exact form).

    Domain: any finite value (the linear piece also covers t <= 0). Range: L* in
    [0, 100] for 0 <= Y <= 1; for linear sRGB colours a* lies in [-86.2, 98.3] and b*
    in [-107.9, 94.5]; white gives (100, 0, 0). Non-finite -> NaN.

    References: CIE 15:2004 (CIELAB); B. Lindbloom, "XYZ to Lab".
    """
    xyz = _colour(xyz, 3, "xyz_to_lab", "xyz")
    with np.errstate(all="ignore"):
        t = xyz / D65_WHITE_XYZ
        f = np.where(t > CIE_EPSILON, np.cbrt(t), (CIE_KAPPA * t + 16.0) / 116.0)
        fx, fy, fz = f[..., 0], f[..., 1], f[..., 2]
        out = np.stack(
            [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)], axis=-1
        )
    return _nan_where_nonfinite(out, xyz)


def lab_to_xyz(lab: ArrayLike) -> np.ndarray:
    """CIE 1976 L*a*b* (D65) -> CIE XYZ; the inverse of ``xyz_to_lab``.

    ``lab``: float ``[..., 3]``; returns float64 ``[..., 3]``.

    f_y = (L* + 16) / 116, f_x = f_y + a* / 500, f_z = f_y - b* / 200;
    x_r = f_x^3 if f_x^3 > epsilon else (116 f_x - 16) / kappa (z_r likewise),
    y_r = f_y^3 if L* > kappa epsilon else L* / kappa;
    XYZ = (x_r X_n, y_r Y_n, z_r Z_n).

    Domain: any finite value. Range: Y in [0, 1] for L* in [0, 100]; X, Z may be
    negative for (a*, b*) outside the real colours. Non-finite -> NaN.

    References: CIE 15:2004 (CIELAB); B. Lindbloom, "Lab to XYZ".
    """
    lab = _colour(lab, 3, "lab_to_xyz", "lab")
    L, a, b = lab[..., 0], lab[..., 1], lab[..., 2]
    with np.errstate(all="ignore"):
        fy = (L + 16.0) / 116.0
        f = np.stack([fy + a / 500.0, fy, fy - b / 200.0], axis=-1)
        f3 = f**3
        r = np.where(f3 > CIE_EPSILON, f3, (116.0 * f - 16.0) / CIE_KAPPA)
        r[..., 1] = np.where(L > CIE_KAPPA * CIE_EPSILON, f3[..., 1], L / CIE_KAPPA)
        out = r * D65_WHITE_XYZ
    return _nan_where_nonfinite(out, lab)


def lab_to_lch(lab: ArrayLike) -> np.ndarray:
    """L*a*b* -> LCh(ab): ``C = sqrt(a^2 + b^2)``, ``h = atan2(b, a)`` in degrees.

    ``lab``: float ``[..., 3]``; returns float64 ``[..., 3]`` = (L*, C*, h).
    Domain: any finite value. Range: L* unchanged, C* >= 0, h in [0, 360) degrees,
    h = 0 where C* = 0 (achromatic). Non-finite -> NaN.

    References: CIE 15:2004 (CIELAB, CIE 1976 hue angle and chroma).
    """
    lab = _colour(lab, 3, "lab_to_lch", "lab")
    L, a, b = lab[..., 0], lab[..., 1], lab[..., 2]
    with np.errstate(all="ignore"):
        C = np.hypot(a, b)
        h = np.where(C > 0.0, _wrap_degrees(np.degrees(np.arctan2(b, a))), 0.0)
        out = np.stack([L, C, h], axis=-1)
    return _nan_where_nonfinite(out, lab)


def lch_to_lab(lch: ArrayLike) -> np.ndarray:
    """LCh(ab) -> L*a*b*: ``a = C cos h``, ``b = C sin h`` (h in degrees).

    ``lch``: float ``[..., 3]``; returns float64 ``[..., 3]``. Domain: any finite
    value (any h; negative C is a rotation by 180 degrees). Range: L* unchanged,
    a*, b* in [-|C|, |C|]. Non-finite -> NaN.

    References: CIE 15:2004 (CIELAB, CIE 1976 hue angle and chroma).
    """
    lch = _colour(lch, 3, "lch_to_lab", "lch")
    L, C, h = lch[..., 0], lch[..., 1], lch[..., 2]
    with np.errstate(all="ignore"):
        h_rad = np.radians(_wrap_degrees(np.where(np.isfinite(h), h, 0.0)))
        out = np.stack([L, C * np.cos(h_rad), C * np.sin(h_rad)], axis=-1)
    return _nan_where_nonfinite(out, lch)


# --------------------------------------------------------------------------------------
# Colour differences
# --------------------------------------------------------------------------------------


def delta_e_76(lab1: ArrayLike, lab2: ArrayLike) -> np.ndarray:
    """CIE 1976 colour difference: the Euclidean distance in L*a*b*.

    ``lab1``, ``lab2``: float ``[..., 3]``, broadcast against each other; returns
    float64 ``[...]``. Domain: any finite value; range [0, inf). Non-finite -> NaN.

    References: CIE 15:2004 (CIELAB colour difference Delta E*ab).
    """
    lab1 = _colour(lab1, 3, "delta_e_76", "lab1")
    lab2 = _colour(lab2, 3, "delta_e_76", "lab2")
    with np.errstate(all="ignore"):
        d = lab1 - lab2
        out = np.sqrt(np.sum(d * d, axis=-1))
    return _nan_where_nonfinite(out, lab1, lab2)


def _sqrt_c7_ratio(C: np.ndarray) -> np.ndarray:
    """``sqrt(C^7 / (C^7 + 25^7))`` without overflow: with q = C / 25 it is
    ``q^7 / (q^7 + 1)`` for q <= 1 and ``1 / (1 + q^-7)`` above."""
    q = np.abs(C) / 25.0
    small = q <= 1.0
    q7 = np.where(small, q, 1.0) ** 7
    inv_q7 = (1.0 / np.where(small, 1.0, q)) ** 7
    return np.sqrt(np.where(small, q7 / (q7 + 1.0), 1.0 / (1.0 + inv_q7)))


def delta_e_2000(
    lab1: ArrayLike,
    lab2: ArrayLike,
    *,
    k_L: float = 1.0,
    k_C: float = 1.0,
    k_H: float = 1.0,
) -> np.ndarray:
    """CIEDE2000 colour difference Delta E_00 (CIE 142-2001), as written out by
    Sharma, Wu & Dalal (2005) in their three steps, with their symbols.

    ``lab1``, ``lab2``: float ``[..., 3]``, broadcast; returns float64 ``[...]``.
    ``k_L, k_C, k_H``: parametric weights (1 for the reference conditions; the WGSL
    twin ``delta_e_2000(lab1, lab2)`` uses 1).

    Hue angles h' are 0 where C' = 0; the mean hue and the hue difference take the
    short way round the circle as in their steps 2 and 3, including the documented
    discontinuity where |h1' - h2'| = 180 degrees. Domain: any finite value; range
    [0, inf); symmetric in its arguments. Non-finite -> NaN.

    References: G. Sharma, W. Wu, E. N. Dalal, "The CIEDE2000 color-difference
    formula: implementation notes, supplementary test data, and mathematical
    observations", Color Res. Appl. 30(1), 21-30, 2005.
    """
    lab1 = _colour(lab1, 3, "delta_e_2000", "lab1")
    lab2 = _colour(lab2, 3, "delta_e_2000", "lab2")
    L1, a1, b1 = lab1[..., 0], lab1[..., 1], lab1[..., 2]
    L2, a2, b2 = lab2[..., 0], lab2[..., 1], lab2[..., 2]
    with np.errstate(all="ignore"):
        # Step 1: chroma-dependent rescaling of a* (G), then C' and h'.
        C_bar = 0.5 * (np.hypot(a1, b1) + np.hypot(a2, b2))
        G = 0.5 * (1.0 - _sqrt_c7_ratio(C_bar))
        a1p, a2p = (1.0 + G) * a1, (1.0 + G) * a2
        C1p, C2p = np.hypot(a1p, b1), np.hypot(a2p, b2)
        h1p = np.where(C1p > 0.0, _wrap_degrees(np.degrees(np.arctan2(b1, a1p))), 0.0)
        h2p = np.where(C2p > 0.0, _wrap_degrees(np.degrees(np.arctan2(b2, a2p))), 0.0)

        # Step 2: the differences dL', dC', dH'.
        dLp = L2 - L1
        dCp = C2p - C1p
        dh = h2p - h1p
        zero_chroma = C1p * C2p == 0.0
        dhp = np.where(
            zero_chroma,
            0.0,
            np.where(dh > 180.0, dh - 360.0, np.where(dh < -180.0, dh + 360.0, dh)),
        )
        dHp = 2.0 * np.sqrt(C1p * C2p) * np.sin(np.radians(dhp) / 2.0)

        # Step 3: means (the mean hue takes the short arc), ...
        Lp_bar = 0.5 * (L1 + L2)
        Cp_bar = 0.5 * (C1p + C2p)
        h_sum = h1p + h2p
        hp_bar = np.where(
            zero_chroma,
            h_sum,
            np.where(
                np.abs(h1p - h2p) <= 180.0,
                0.5 * h_sum,
                np.where(h_sum < 360.0, 0.5 * (h_sum + 360.0), 0.5 * (h_sum - 360.0)),
            ),
        )

        # ... the weighting functions S_L, S_C, S_H and the rotation term R_T.
        T = (
            1.0
            - 0.17 * np.cos(np.radians(hp_bar - 30.0))
            + 0.24 * np.cos(np.radians(2.0 * hp_bar))
            + 0.32 * np.cos(np.radians(3.0 * hp_bar + 6.0))
            - 0.20 * np.cos(np.radians(4.0 * hp_bar - 63.0))
        )
        d_theta = 30.0 * np.exp(-(((hp_bar - 275.0) / 25.0) ** 2))
        R_C = 2.0 * _sqrt_c7_ratio(Cp_bar)
        Lm50_sq = (Lp_bar - 50.0) ** 2
        S_L = 1.0 + 0.015 * Lm50_sq / np.sqrt(20.0 + Lm50_sq)
        S_C = 1.0 + 0.045 * Cp_bar
        S_H = 1.0 + 0.015 * Cp_bar * T
        R_T = -np.sin(np.radians(2.0 * d_theta)) * R_C

        tL = dLp / (k_L * S_L)
        tC = dCp / (k_C * S_C)
        tH = dHp / (k_H * S_H)
        # |R_T| <= 2 keeps the form non-negative; max() only absorbs rounding.
        out = np.sqrt(np.maximum(tL * tL + tC * tC + tH * tH + R_T * tC * tH, 0.0))
    return _nan_where_nonfinite(out, lab1, lab2)


# --------------------------------------------------------------------------------------
# CIE 1931 colour-matching functions (analytic fit)
# --------------------------------------------------------------------------------------

#: The multi-lobe piecewise-Gaussian fit of Wyman, Sloan & Shirley (2013):
#: per CMF, rows of (alpha, mu, sigma below mu, sigma above mu), wavelengths in nm.
WYMAN_2013_CMF_LOBES = (
    (
        (1.056, 599.8, 37.9, 31.0),
        (0.362, 442.0, 16.0, 26.7),
        (-0.065, 501.1, 20.4, 26.2),
    ),
    ((0.821, 568.8, 46.9, 40.5), (0.286, 530.9, 16.3, 31.1)),
    ((1.217, 437.0, 11.8, 36.0), (0.681, 459.0, 26.0, 13.8)),
)


def cie1931_cmf(wavelength_nm: ArrayLike) -> np.ndarray:
    """CIE 1931 2-degree colour-matching functions xbar, ybar, zbar (analytic fit).

    ``wavelength_nm``: float array, any shape; returns float64 ``[..., 3]``.

    Each CMF is a sum of piecewise Gaussians
    ``alpha exp(-(lambda - mu)^2 / (2 sigma^2))`` with sigma = sigma_1 below mu and
    sigma_2 above (``WYMAN_2013_CMF_LOBES``). The CIE data peak at 599 nm (xbar 1.06),
    555 nm (ybar 1.0) and 446 nm (zbar 1.78); the fit's peaks lie within 2.5 nm of
    these and its values within 0.01 of the tables at 450-650 nm. Its chromaticity
    follows the CIE locus within 0.016 over 420-640 nm and drifts beyond, where all
    three CMFs are close to 0.

    Domain: any finite wavelength (meaningful over 360-830 nm; the values decay to 0
    outside). Range: xbar in [0, 1.06], ybar in [0, 1.0], zbar in [0, 1.79].
    Non-finite -> NaN.

    References: C. Wyman, P.-P. Sloan, P. Shirley, "Simple analytic approximations to
    the CIE XYZ color matching functions", JCGT 2(2), 1-11, 2013.
    """
    lam = np.asarray(wavelength_nm, dtype=np.float64)
    out = np.zeros(lam.shape + (3,))
    with np.errstate(all="ignore"):
        for k, lobes in enumerate(WYMAN_2013_CMF_LOBES):
            for alpha, mu, sigma_1, sigma_2 in lobes:
                t = (lam - mu) / np.where(lam < mu, sigma_1, sigma_2)
                out[..., k] += alpha * np.exp(-0.5 * t * t)
    return np.where(np.isfinite(lam)[..., None], out, np.nan)
