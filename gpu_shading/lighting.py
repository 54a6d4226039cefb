"""The local illumination model (lecture 6.2-6.3) in float64 numpy: the oracle's
formulas.

For a surface point P with unit normal N, unit vector V towards the viewer and each
light l with unit vector L towards it::

    I = k_a I_a + sum_l f_att,l s_l I_l (k_d max(N.L, 0) + k_s spec_l)

    phong: spec = max(R.V, 0)^n,  R = 2 (L.N) N - L
    blinn: spec = max(N.H, 0)^n,  H = (L + V) / |L + V|
    spec = 0 where N.L <= 0 (no highlight on the dark side)

    f_att = min(1, 1 / (c0 + c1 d + c2 d^2))     (Foley et al. eq. 16.8; 1 for
                                                   directional lights)
    s     = cos(alpha)^e if cos(alpha) >= cos(cutoff) else 0   (spot lights, alpha the
            angle between the spot axis and -L; 1 for other lights)

The sum is clamped to [0, 1] per channel, explicitly, once, at the end: the same clamp
in every backend. Degenerate inputs have defined results: a zero normal or L = 0 (light
exactly at the point) gives no diffuse or specular term; ``0^0 = 1``.

Each function has a twin of the same name in ``wgsl/common/lighting.wgsl``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .scene import AmbientLight, DirectionalLight, Material, PointLight, SpotLight

#: Squared length under which a vector is treated as zero by :func:`safe_normalize`.
#: Mirrors LENGTH2_EPS in common/lighting.wgsl (float32 there, whose smallest normal
#: is 1e-38).
LENGTH2_EPS = 1e-30


def dot(a, b):
    return np.sum(a * b, axis=-1)


def safe_normalize(v):
    """``v / |v|``, or the zero vector where ``|v|^2 <= LENGTH2_EPS``. [..., 3]"""
    v = np.asarray(v, dtype=np.float64)
    l2 = dot(v, v)[..., None]
    ok = l2 > LENGTH2_EPS
    return np.where(ok, v / np.sqrt(np.where(ok, l2, 1.0)), 0.0)


def spec_power(base, n):
    """``max(base, 0) ** n`` with ``0 ** 0 = 1`` (and ``0 ** n = 0`` for n > 0)."""
    base = np.maximum(np.asarray(base, dtype=np.float64), 0.0)
    n = np.asarray(n, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        p = np.where(base > 0.0, np.power(np.where(base > 0.0, base, 1.0), n), 0.0)
    return np.where(n == 0.0, 1.0, p)


def reflection_vector(L, N):
    """Mirror direction of L about N: ``R = 2 (L.N) N - L`` (lecture 6.3)."""
    return 2.0 * dot(L, N)[..., None] * N - L


def phong_specular(N, L, V, n):
    """``max(R.V, 0)^n`` with ``R = 2 (L.N) N - L``; zero where ``N.L <= 0``."""
    spec = spec_power(dot(reflection_vector(L, N), V), n)
    return np.where(dot(N, L) > 0.0, spec, 0.0)


def blinn_specular(N, L, V, n):
    """``max(N.H, 0)^n`` with the halfway vector ``H = (L + V)/|L + V|``; zero where
    ``N.L <= 0``."""
    H = safe_normalize(L + V)
    spec = spec_power(dot(N, H), n)
    return np.where(dot(N, L) > 0.0, spec, 0.0)


def attenuation(d, c):
    """``min(1, 1 / (c0 + c1 d + c2 d^2))``; 1 where the denominator is <= 1
    (so ``c0 = 0`` at ``d = 0`` is defined)."""
    denom = c[0] + c[1] * d + c[2] * d * d
    return np.where(denom > 1.0, 1.0 / np.where(denom > 1.0, denom, 1.0), 1.0)


def spot_factor(L, axis, cos_cutoff, exponent):
    """Spot cone: ``cos(alpha)^e`` inside the cone (``cos(alpha) >= cos(cutoff)``,
    the boundary included), else 0. ``alpha`` is the angle between the unit spot axis
    and ``-L``."""
    cos_a = -dot(L, axis)
    inside = cos_a >= cos_cutoff
    return np.where(inside, spec_power(cos_a, exponent), 0.0)


@dataclass(frozen=True)
class MaterialArrays:
    """Materials gathered per shaded point: ka, kd, ks [..., 3], shininess [...],
    blinn [...] bool."""

    ka: np.ndarray
    kd: np.ndarray
    ks: np.ndarray
    shininess: np.ndarray
    blinn: np.ndarray

    @staticmethod
    def table(materials: tuple[Material, ...]) -> MaterialArrays:
        if not materials:
            materials = (Material(),)
        return MaterialArrays(
            ka=np.array([m.ka for m in materials], np.float64),
            kd=np.array([m.kd for m in materials], np.float64),
            ks=np.array([m.ks for m in materials], np.float64),
            shininess=np.array([m.shininess for m in materials], np.float64),
            blinn=np.array([m.model == "blinn" for m in materials]),
        )

    def take(self, index: np.ndarray) -> MaterialArrays:
        return MaterialArrays(
            self.ka[index],
            self.kd[index],
            self.ks[index],
            self.shininess[index],
            self.blinn[index],
        )


def shade(
    P, N, V, mat: MaterialArrays, lights, vertex_color=None, use_vertex_color=None
) -> np.ndarray:
    """Evaluate the illumination model at points ``P [..., 3]`` with unit normals
    ``N [..., 3]`` (or zero) and unit view vectors ``V [..., 3]``.

    ``vertex_color [..., 3]`` multiplies k_a and k_d where ``use_vertex_color [...]``.
    Returns linear RGB ``float64 [..., 3]``, clamped to [0, 1].
    """
    ka, kd = mat.ka, mat.kd
    if vertex_color is not None and use_vertex_color is not None:
        mask = np.asarray(use_vertex_color)[..., None]
        ka = np.where(mask, ka * vertex_color, ka)
        kd = np.where(mask, kd * vertex_color, kd)
    n = mat.shininess
    I = np.zeros(np.broadcast_shapes(np.shape(P), np.shape(N)))
    for light in lights:
        if isinstance(light, AmbientLight):
            I = I + ka * np.asarray(light.intensity)
            continue
        if isinstance(light, DirectionalLight):
            L = np.broadcast_to(safe_normalize(np.asarray(light.direction)), I.shape)
            f = 1.0
        else:
            to_light = np.asarray(light.position) - P
            d = np.sqrt(dot(to_light, to_light))
            L = safe_normalize(to_light)
            f = attenuation(d, light.attenuation)
            if isinstance(light, SpotLight):
                axis = safe_normalize(np.asarray(light.direction))
                f = f * spot_factor(
                    L, axis, np.cos(np.radians(light.cutoff_deg)), light.exponent
                )
        ndl = dot(N, L)
        diffuse = np.maximum(ndl, 0.0)
        spec = np.where(
            mat.blinn, blinn_specular(N, L, V, n), phong_specular(N, L, V, n)
        )
        term = kd * diffuse[..., None] + mat.ks * spec[..., None]
        I = I + np.asarray(f)[..., None] * np.asarray(light.intensity) * term
    return np.clip(I, 0.0, 1.0)


def light_kinds(lights) -> dict[str, int]:
    """How many lights of each kind: ``{"ambient": 1, "point": 2, ...}``."""
    out: dict[str, int] = {}
    for light in lights:
        out[light.kind] = out.get(light.kind, 0) + 1
    return out


__all__ = [
    "AmbientLight",
    "DirectionalLight",
    "PointLight",
    "SpotLight",
    "MaterialArrays",
    "attenuation",
    "blinn_specular",
    "phong_specular",
    "reflection_vector",
    "safe_normalize",
    "shade",
    "spec_power",
    "spot_factor",
]
