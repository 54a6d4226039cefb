"""Materials from files, in the lecture's terms (6.3): ``k_a``, ``k_d``, ``k_s`` and the
shininess ``n``, or the physically based Cook-Torrance model, or unlit.

**Wavefront MTL** (an OBJ's material library). The MTL specification writes its
illumination models as sums over the lights; the mapping follows them:

=======  =============================================  ==========================
illum    MTL's model                                    material here
=======  =============================================  ==========================
0        ``color = Kd``                                 ``unlit``, ``k_d = Kd``
1        ``Ka Ia + Kd sum (N.L_j) I_j``                 ``k_s = 0``, no highlight
2        ``... + Ks sum (N.H_j)^Ns I_j``                ``blinn``, ``n = Ns``
3-10     2 plus ray-traced reflection, refraction, ...  as 2; the rest is not
                                                        simulated (one warning)
=======  =============================================  ==========================

So ``Ns`` is a *Blinn-Phong* exponent, on ``N.H``, and is used as it is with the
``blinn`` model: no conversion. (A Phong ``(R.V)^n`` highlight of about the same width
needs ``n ~ Ns / 4``, since the angle between R and V is about twice that between N
and H; VTK divides ``Ns`` by 4 for its Phong model for that reason.) ``Ka`` absent:
``k_a = Kd``, the ambient light reflecting as the diffuse does (what exporters that
omit it expect); ``Ns`` absent: 32; ``illum`` absent: 2.

The PBR extension keys ``Pr`` (roughness) and ``Pm`` (metallic), when present, make a
``cook_torrance`` material: ``k_d = Kd`` (the base colour), ``k_s = 0.04`` (F0 of a
dielectric; the metallic blend moves it towards ``k_d``), ``roughness = Pr``,
``metallic = Pm``, ``k_a = (1 - Pm) Kd`` unless ``Ka`` is given.

**glTF 2.0** metallic-roughness materials become ``cook_torrance``: ``k_d`` =
``baseColorFactor`` (RGB; its alpha is opacity, not simulated), ``k_s = 0.04`` (glTF's
dielectric F0), ``roughness = roughnessFactor``, ``metallic = metallicFactor`` (both 1
when absent, as glTF says), ``k_a = (1 - metallic) k_d`` (glTF has no ambient term: the
ambient light reflects as the diffuse does, and a metal reflects none of it).
``KHR_materials_unlit`` gives ``unlit`` with ``k_d`` = the base colour. A roughness of
0 (a perfect mirror, outside the GGX model's domain here) is raised to
:data:`MIN_ROUGHNESS`.
"""

from __future__ import annotations

from .scene import Material, ReflectionModel

#: Ns when an MTL material gives none.
DEFAULT_NS = 32.0
#: F0 of a dielectric (glTF 2.0, and the PBR MTL extension's metallic workflow).
DIELECTRIC_F0 = 0.04
#: The smallest roughness a file's material gets (GGX alpha = roughness^2 > 0).
MIN_ROUGHNESS = 0.02


def _rgb(v, default):
    return tuple(float(x) for x in v) if v is not None else default


def from_mtl(keys: dict) -> tuple[Material, str]:
    """One MTL material (``keys``: its statements, ``{"Kd": (r, g, b), "Ns": n,
    "illum": i, ...}`` as :mod:`gpu_shading.meshfiles.mtl` read them) as a material
    here, and the words of what it became (for ``--explain``)."""
    kd = _rgb(keys.get("Kd"), (0.8, 0.8, 0.8))
    illum = int(keys.get("illum", 2))
    if "Pr" in keys or "Pm" in keys:
        metallic = min(max(float(keys.get("Pm", 0.0)), 0.0), 1.0)
        m = Material(
            ka=_rgb(keys.get("Ka"), tuple((1.0 - metallic) * c for c in kd)),
            kd=kd,
            ks=(DIELECTRIC_F0,) * 3,
            model=ReflectionModel.COOK_TORRANCE,
            roughness=min(max(float(keys.get("Pr", 0.5)), MIN_ROUGHNESS), 1.0),
            metallic=metallic,
        )
        return m, "Pr/Pm: cook_torrance"
    if illum == 0:
        return Material(kd=kd, ka=kd, ks=0.0, model=ReflectionModel.UNLIT), "unlit"
    ks = _rgb(keys.get("Ks"), (0.0, 0.0, 0.0)) if illum >= 2 else (0.0, 0.0, 0.0)
    m = Material(
        ka=_rgb(keys.get("Ka"), kd),
        kd=kd,
        ks=ks,
        shininess=float(keys.get("Ns", DEFAULT_NS)),
        model=ReflectionModel.BLINN,
    )
    return m, "blinn, n = Ns" if illum >= 2 else "no highlight (illum 1)"


def from_gltf(
    base_color, metallic: float, roughness: float, unlit: bool
) -> tuple[Material, str]:
    """One glTF material (its ``pbrMetallicRoughness`` factors, and whether it is
    ``KHR_materials_unlit``) as a material here, and the words of what it became."""
    kd = tuple(float(c) for c in base_color[:3])
    if unlit:
        return Material(ka=kd, kd=kd, ks=0.0, model=ReflectionModel.UNLIT), "unlit"
    metallic = min(max(float(metallic), 0.0), 1.0)
    m = Material(
        ka=tuple((1.0 - metallic) * c for c in kd),
        kd=kd,
        ks=(DIELECTRIC_F0,) * 3,
        model=ReflectionModel.COOK_TORRANCE,
        roughness=min(max(float(roughness), MIN_ROUGHNESS), 1.0),
        metallic=metallic,
    )
    return m, "cook_torrance"


def describe(m: Material) -> str:
    """A material in one line of the lecture's symbols."""

    def v(x):
        return (
            f"{x[0]:.4g}"
            if x[0] == x[1] == x[2]
            else "(" + ", ".join(f"{c:.4g}" for c in x) + ")"
        )

    if m.model == ReflectionModel.UNLIT:
        return f"unlit, k_d {v(m.kd)}"
    if m.model == ReflectionModel.COOK_TORRANCE:
        return (
            f"cook_torrance, k_a {v(m.ka)}, base colour {v(m.kd)}, F0 {v(m.ks)}, "
            f"roughness {m.roughness:g}, metallic {m.metallic:g}"
        )
    return f"{m.model}, k_a {v(m.ka)}, k_d {v(m.kd)}, k_s {v(m.ks)}, n {m.shininess:g}"
