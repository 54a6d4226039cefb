"""The local illumination model (lecture 6.2-6.3) in float64 numpy: the oracle's
formulas.

For a surface point P with unit normal N, unit vector V towards the viewer and each
light l with unit vector L towards it::

    I = k_a I_a + sum_l f_att,l s_l I_l (k_d max(N.L, 0) + k_s spec_l)

    phong: spec = max(R.V, 0)^n,  R = 2 (L.N) N - L
    blinn: spec = max(N.H, 0)^n,  H = (L + V) / |L + V|
    spec = 0 where N.L <= 0 (no highlight on the dark side)

The physically based ``cook_torrance`` model replaces the bracket by
``pi f_r(L, V) max(N.L, 0)`` (:func:`cook_torrance`; the factor pi keeps the lecture's
units, in which a white Lambertian surface reflects ``I_l N.L``), with the microfacet
BRDF of Cook & Torrance (1982) in its modern form (Walter et al. 2007; Karis 2013)::

    f_r = w (1 - metallic) k_d / pi + D(N.H) Vis(N.L, N.V) F(V.H)
    D   = alpha^2 / (pi ((N.H)^2 (alpha^2 - 1) + 1)^2)        GGX / Trowbridge-Reitz
    Vis = G2 / (4 N.L N.V), G2 = 1 / (1 + Lambda(V) + Lambda(L))   Smith,
          height-correlated (Heitz 2014, eq. 99)
    F   = F0 + (1 - F0) (1 - V.H)^5,  F0 = mix(k_s, k_d, metallic)   Schlick (1994)
    w   = (1 - F(N.L)) (1 - F(N.V))   the energy the specular layer keeps from the
                                      diffuse one, on the way in and on the way out
    alpha = roughness^2   (Burley 2012)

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


def schlick_fresnel(cos_theta, F0):
    """Schlick's approximation of the Fresnel reflectance (Schlick 1994, eq. 24):
    ``F0 + (1 - F0) (1 - cos)^5`` with ``cos`` clamped to [0, 1]. ``cos_theta [...]``,
    ``F0 [..., 3]`` -> ``[..., 3]``; ``F(1) = F0``, ``F(0) = 1``."""
    c = 1.0 - np.clip(np.asarray(cos_theta, np.float64), 0.0, 1.0)
    c5 = (c * c) * (c * c) * c  # the WGSL twin multiplies in the same order
    return F0 + (1.0 - F0) * c5[..., None]


def ggx_distribution(n_dot_h, alpha):
    """GGX / Trowbridge-Reitz normal distribution (Walter et al. 2007, eq. 33):
    ``D = alpha^2 / (pi ((N.H)^2 (alpha^2 - 1) + 1)^2)``, 0 where ``N.H <= 0``.
    Normalised so that the projected microfacet area is one:
    ``integral D(h) (N.H) dw_h = 1``; ``D(1) = 1 / (pi alpha^2)``."""
    nh = np.asarray(n_dot_h, np.float64)
    a2 = np.asarray(alpha, np.float64) ** 2
    d = nh * nh * (a2 - 1.0) + 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        D = a2 / (np.pi * d * d)
    return np.where(nh > 0.0, D, 0.0)


def smith_lambda(cos_theta, alpha):
    """Smith's Lambda for GGX (Heitz 2014, eq. 72):
    ``(-1 + sqrt(1 + alpha^2 tan^2 theta)) / 2``; masking ``G1 = 1 / (1 + Lambda)``."""
    c2 = np.asarray(cos_theta, np.float64) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        tan2 = (1.0 - c2) / c2
    return 0.5 * (-1.0 + np.sqrt(1.0 + np.asarray(alpha, np.float64) ** 2 * tan2))


def smith_visibility(n_dot_l, n_dot_v, alpha):
    """``Vis = G2 / (4 N.L N.V)`` with the height-correlated Smith masking-shadowing
    ``G2 = 1 / (1 + Lambda(L) + Lambda(V))`` of GGX (Heitz 2014, eq. 99), in the
    algebraically equal form without tangents (Lagarde & de Rousiers 2014, listing 2):
    ``0.5 / (N.L sqrt((N.V)^2 (1 - a^2) + a^2) + N.V sqrt((N.L)^2 (1 - a^2) + a^2))``.
    For ``N.L, N.V > 0``."""
    nl = np.asarray(n_dot_l, np.float64)
    nv = np.asarray(n_dot_v, np.float64)
    a2 = np.asarray(alpha, np.float64) ** 2
    gv = nl * np.sqrt(nv * nv * (1.0 - a2) + a2)
    gl = nv * np.sqrt(nl * nl * (1.0 - a2) + a2)
    return 0.5 / (gv + gl)


#: ``N.V`` is clamped to at least this in :func:`cook_torrance`: interpolated normals
#: turn slightly away from the viewer at silhouettes, where Vis (a division by N.V)
#: is undefined. Mirrors NV_MIN in common/lighting.wgsl.
NV_MIN = 1e-4


def cook_torrance(N, L, V, kd, F0, roughness, metallic):
    """``pi f_r max(N.L, 0)`` [..., 3] of the Cook-Torrance microfacet model (module
    docstring): what multiplies ``f_att s I_l``, in place of ``k_d max(N.L, 0) + k_s
    spec``. ``N, L, V, kd, F0 [..., 3]`` (``F0 = k_s``), ``roughness, metallic
    [...]``. Zero where ``N.L <= 0``; ``N.V`` clamped to :data:`NV_MIN`.

    Energy: with ``kd = 1`` the directional albedo ``(1/pi) integral (result) dw_L``
    stays <= 1 at every roughness and view angle (the white-furnace test,
    tests/unit/test_lighting.py); the popular split ``w = 1 - F(V.H)`` exceeds it by up
    to 44 % at grazing views, which is why both directions' Fresnel factors weight the
    diffuse term, as in the coupled models of Ashikhmin & Shirley (2000) and Kelemen &
    Szirmay-Kalos (2001).
    """
    nl = dot(N, L)
    nv = np.maximum(dot(N, V), NV_MIN)
    H = safe_normalize(L + V)
    nh = dot(N, H)
    vh = dot(V, H)
    alpha = np.asarray(roughness, np.float64) ** 2
    m = np.asarray(metallic, np.float64)[..., None]
    F0 = (1.0 - m) * F0 + m * kd
    nl_c = np.maximum(nl, NV_MIN)  # the value is discarded where N.L <= 0
    spec = (np.pi * ggx_distribution(nh, alpha) * smith_visibility(nl_c, nv, alpha))[
        ..., None
    ] * schlick_fresnel(vh, F0)
    w = (1.0 - schlick_fresnel(nl_c, F0)) * (1.0 - schlick_fresnel(nv, F0))
    term = (w * ((1.0 - m) * kd) + spec) * nl_c[..., None]
    return np.where((nl > 0.0)[..., None], term, 0.0)


@dataclass(frozen=True)
class MaterialArrays:
    """Materials gathered per shaded point: ka, kd, ks [..., 3], shininess [...],
    blinn [...] bool; cook_torrance [...] bool with roughness, metallic [...];
    unlit [...] bool (the colour kd shown as it is)."""

    ka: np.ndarray
    kd: np.ndarray
    ks: np.ndarray
    shininess: np.ndarray
    blinn: np.ndarray
    cook_torrance: np.ndarray | None = None
    roughness: np.ndarray | None = None
    metallic: np.ndarray | None = None
    unlit: np.ndarray | None = None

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
            cook_torrance=np.array([m.model == "cook_torrance" for m in materials]),
            roughness=np.array([m.roughness for m in materials], np.float64),
            metallic=np.array([m.metallic for m in materials], np.float64),
            unlit=np.array([m.model == "unlit" for m in materials]),
        )

    def take(self, index: np.ndarray) -> MaterialArrays:
        def opt(a):
            return None if a is None else a[index]

        return MaterialArrays(
            self.ka[index],
            self.kd[index],
            self.ks[index],
            self.shininess[index],
            self.blinn[index],
            opt(self.cook_torrance),
            opt(self.roughness),
            opt(self.metallic),
            opt(self.unlit),
        )


def shade(
    P, N, V, mat: MaterialArrays, lights, vertex_color=None, use_vertex_color=None
) -> np.ndarray:
    """Evaluate the illumination model at points ``P [..., 3]`` with unit normals
    ``N [..., 3]`` (or zero) and unit view vectors ``V [..., 3]``.

    ``vertex_color [..., 3]`` multiplies k_a and k_d where ``use_vertex_color [...]``.
    Returns linear RGB ``float64 [..., 3]``, clamped to [0, 1]. An unlit material's
    point is its k_d (times the vertex colour), clamped: no light reaches the sum.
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
        if mat.cook_torrance is not None and np.any(mat.cook_torrance):
            ct = cook_torrance(N, L, V, kd, mat.ks, mat.roughness, mat.metallic)
            term = np.where(np.asarray(mat.cook_torrance)[..., None], ct, term)
        I = I + np.asarray(f)[..., None] * np.asarray(light.intensity) * term
    if mat.unlit is not None and np.any(mat.unlit):
        I = np.where(np.asarray(mat.unlit)[..., None], kd, I)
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
    "cook_torrance",
    "ggx_distribution",
    "phong_specular",
    "reflection_vector",
    "safe_normalize",
    "schlick_fresnel",
    "shade",
    "smith_lambda",
    "smith_visibility",
    "spec_power",
    "spot_factor",
]
