"""Colour models (lecture 6.1): transfer functions and gamma lookup tables.

Pure, vectorised numpy functions on float arrays of any shape, in pairs where there is an
inverse. Each one that runs on the GPU has a twin of the same name in ``wgsl/color.wgsl``.
"""

from __future__ import annotations

import numpy as np

# IEC 61966-2-1 (sRGB) transfer function constants.
SRGB_THRESHOLD_LINEAR = 0.0031308
SRGB_THRESHOLD_ENCODED = 0.04045


def linear_to_srgb(c):
    """Encode linear RGB with the sRGB transfer function (IEC 61966-2-1).

    Domain [0, 1] (values outside are clipped first), range [0, 1]. NaN stays NaN.
    In WGSL: ``linear_to_srgb``.
    """
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return np.where(
        c <= SRGB_THRESHOLD_LINEAR,
        12.92 * c,
        1.055 * np.power(c, 1.0 / 2.4) - 0.055,
    )


def srgb_to_linear(c):
    """Decode sRGB-encoded values to linear RGB (IEC 61966-2-1).

    Domain [0, 1] (clipped), range [0, 1]. NaN stays NaN. In WGSL: ``srgb_to_linear``.
    """
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return np.where(
        c <= SRGB_THRESHOLD_ENCODED,
        c / 12.92,
        np.power((c + 0.055) / 1.055, 2.4),
    )


def linear_to_gamma(c, gamma: float):
    """Plain power-law encoding ``c ** (1 / gamma)``; domain [0, 1] (clipped)."""
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return np.power(c, 1.0 / gamma)


def gamma_to_linear(c, gamma: float):
    """Plain power-law decoding ``c ** gamma``; domain [0, 1] (clipped)."""
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return np.power(c, gamma)


def encode(c, gamma):
    """Apply an output gamma: ``"srgb"``, ``"none"`` or a positive exponent."""
    if gamma == "srgb":
        return linear_to_srgb(c)
    if gamma == "none":
        return np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return linear_to_gamma(c, float(gamma))


def gamma_lut(gamma) -> np.ndarray:
    """The lecture's three arrays of length 256: ``uint8 [3, 256]``.

    Entry ``i`` of channel ``k`` is the 8-bit output for the 8-bit linear value ``i``:
    ``round(255 * encode(i / 255))``. All three channels use the same curve here; the
    table keeps one row per channel, as a display's colour LUT does.
    """
    i = np.arange(256, dtype=np.float64) / 255.0
    row = np.floor(encode(i, gamma) * 255.0 + 0.5).astype(np.uint8)
    return np.stack([row, row, row])


def quantize(c) -> np.ndarray:
    """Linear [0, 1] float -> 8-bit index, round half up: ``floor(clip(c) * 255 + 0.5)``.

    Same rounding as ``quantize`` in ``wgsl/color.wgsl``.
    """
    c = np.clip(np.nan_to_num(np.asarray(c, dtype=np.float64), nan=0.0), 0.0, 1.0)
    return np.floor(c * 255.0 + 0.5).astype(np.uint8)


def apply_lut(linear, lut: np.ndarray) -> np.ndarray:
    """Quantise linear RGB ``float [..., 3]`` to 8 bits and map each channel through
    its LUT row: ``uint8 [..., 3]``."""
    q = quantize(linear)
    out = np.empty_like(q)
    for k in range(3):
        out[..., k] = lut[k][q[..., k]]
    return out
