"""Which effects a scene calls for: the shader specialisation key.

A scene with one directional light, no specular term and flat shading should not pay
for spot cones, attenuation, a loop over every kind of light, normal interpolation or
a gamma pass it does not use. :func:`feature_key` reads a
:class:`~gpu_shading.scene.Scene` and returns a frozen, hashable :class:`FeatureKey`;
both GPU backends build their shaders from it and use it as the key of their pipeline
cache, so changing a light's colour reuses the compiled pipelines while changing the
kinds of light recompiles them.

How a key becomes a shader: :meth:`FeatureKey.constants` gives the WGSL ``override``
constants of ``wgsl/common/lighting.wgsl`` and ``wgsl/common/lighting_loop.wgsl`` (the
backends add their own: shading mode, interpolation, gamma LUT). A term whose constant
is false sits behind an ``if`` on that constant, which folds when the pipeline is
created; Mesa's compiler then removes the dead branch, and a loop over ``N_SPOT = 0``
spot lights disappears with it.

Overrides rather than composed per-term files: the same GPU time, one file per term
instead of one per combination (measured in docs/backends.md).

:func:`general_key` is the key of the general path (every effect compiled in, driven by
uniforms) that ``render(scene, specialize=False)`` / ``--no-specialize`` selects.

Both paths sum the lights in the same order -- grouped by kind (ambient, directional,
point, spot; scene order within a kind, :func:`shader_lights`) -- so that a specialised
image can be compared with the general one bit for bit: every term left out is one the
general path evaluates to an exact zero (``k_s spec`` with ``k_s = 0``, ``k_a I_a`` with
``I_a = 0``) or an exact one (``f_att = 1`` for attenuation ``(1, 0, 0)``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from .mesh import prepare
from .scene import Material, Scene
from .shading import ShadingMode

#: Light counts of the general key: the general shader loops over ``Frame.n_lights``
#: lights of any kind, so its pipeline does not depend on how many there are.
ANY = -1

NO_ATTENUATION = (1.0, 0.0, 0.0)

#: The order in which both shaders sum the lights (``wgsl/common/lighting_loop.wgsl``).
LIGHT_ORDER = ("ambient", "directional", "point", "spot")


@dataclass(frozen=True)
class FeatureKey:
    """The effects a scene calls for (hashable; the pipeline-cache key).

    Light counts are per kind; ``n_ambient`` counts ambient lights with a non-zero
    intensity (one of zero adds exactly nothing). Booleans say whether a term is
    compiled in. ``gamma``: ``srgb`` or ``power`` (an 8-bit LUT after quantisation),
    ``none`` (no LUT at all), ``lut`` (the general path: the LUT always runs, with the
    scene's table as data). ``precision``: the linear colour the shaders compute and
    the backends read back (float32 everywhere; the 8-bit image is quantised from it).
    """

    shading: ShadingMode
    flat_sample: str  # centroid | first_vertex (flat only; "" otherwise)
    interpolation: str  # perspective | screen
    n_ambient: int
    n_directional: int
    n_point: int
    n_spot: int
    specular: bool  # some material has k_s > 0 (and a non-ambient light exists)
    attenuation: bool  # some point/spot light attenuates with distance
    phong_model: bool  # some material with k_s > 0 uses (R.V)^n
    blinn_model: bool  # some material with k_s > 0 uses (N.H)^n
    vertex_colors: bool  # some material multiplies k_a, k_d by vertex colours
    gamma: str  # srgb | power | none | lut
    cull_backfaces: bool
    precision: str = "f32"
    general: bool = False  # True: every effect compiled in, uniforms decide
    # Some material uses Cook-Torrance (with a non-ambient light). Last, with a
    # default, so that keys written before it still construct.
    cook_torrance_model: bool = False
    # Every object has the same material: the shaders read table entry 0, the same
    # address for every pixel, instead of a per-face index and then its entry
    # (lighting_loop.wgsl ONE_MATERIAL). A default, like cook_torrance_model.
    one_material: bool = False
    # Some material is unlit (no light reaches it; lighting_loop.wgsl UNLIT_MODEL).
    unlit_model: bool = False

    def __post_init__(self):
        object.__setattr__(self, "shading", ShadingMode(self.shading))

    @property
    def ambient(self) -> bool:
        return self.n_ambient != 0

    @property
    def n_lights(self) -> int:
        """Non-ambient lights the specialised loop visits (ANY for the general key)."""
        if self.general:
            return ANY
        return self.n_directional + self.n_point + self.n_spot

    @property
    def needs_normals(self) -> bool:
        """Per-vertex normals are needed by Gouraud and Phong, not by flat shading."""
        return self.shading.uses_vertex_normals

    @property
    def needs_vertex_lighting(self) -> bool:
        return self.shading.per_vertex

    @property
    def needs_gamma_pass(self) -> bool:
        return self.gamma != "none"

    def constants(self) -> dict[str, int]:
        """The ``override`` constants of ``common/lighting.wgsl`` and
        ``common/lighting_loop.wgsl`` for this key (0 / 1 for booleans, as wgpu passes
        numbers)."""
        if self.general:
            # The WGSL defaults, spelled out: one loop over any lights, every term.
            return {
                "GENERAL": 1,
                "N_AMBIENT": 0,
                "N_DIRECTIONAL": 0,
                "N_POINT": 0,
                "N_SPOT": 0,
                "SPECULAR": 1,
                "PHONG_MODEL": 1,
                "BLINN_MODEL": 1,
                "COOK_TORRANCE_MODEL": 1,
                "ATTENUATION": 1,
                "VERTEX_COLORS": 1,
                "ONE_MATERIAL": 0,
                "UNLIT_MODEL": 1,
            }
        return {
            "GENERAL": 0,
            "N_AMBIENT": self.n_ambient,
            "N_DIRECTIONAL": self.n_directional,
            "N_POINT": self.n_point,
            "N_SPOT": self.n_spot,
            "SPECULAR": int(self.specular),
            "PHONG_MODEL": int(self.phong_model),
            "BLINN_MODEL": int(self.blinn_model),
            "COOK_TORRANCE_MODEL": int(self.cook_torrance_model),
            "ATTENUATION": int(self.attenuation),
            "VERTEX_COLORS": int(self.vertex_colors),
            "ONE_MATERIAL": int(self.one_material),
            "UNLIT_MODEL": int(self.unlit_model),
        }

    def enabled(self) -> dict[str, object]:
        """Effect name -> value, in a stable order (for ``--explain``)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    def switched_on(self) -> list[str]:
        """The effects the compiled shader contains, in words."""
        if self.general:
            return [
                "every light kind (one loop over Frame.n_lights, switch on the kind)",
                "ambient, specular (Phong, Blinn, Cook-Torrance), attenuation, "
                "spot cones, vertex colours, unlit materials (uniforms decide)",
                "gamma LUT",
                f"{self.shading} shading",
            ]
        on = []
        kinds = (
            ("ambient", self.n_ambient),
            ("directional", self.n_directional),
            ("point", self.n_point),
            ("spot", self.n_spot),
        )
        lights = [f"{n} {kind}" for kind, n in kinds if n]
        on.append("lights: " + (", ".join(lights) if lights else "none"))
        on.append("diffuse term" if self.n_lights else "no direct light")
        if self.specular:
            pairs = (("Phong", self.phong_model), ("Blinn-Phong", self.blinn_model))
            models = [m for m, used in pairs if used]
            on.append("specular term (" + " and ".join(models) + ")")
        if self.cook_torrance_model:
            on.append("Cook-Torrance (GGX, Smith, Schlick)")
        if self.attenuation:
            on.append("distance attenuation")
        if self.n_spot:
            on.append("spot cones")
        if self.vertex_colors:
            on.append("vertex colours")
        if self.unlit_model:
            on.append("unlit materials (their colour as it is)")
        on.append(f"{self.shading} shading, {self.interpolation} interpolation")
        if self.needs_gamma_pass:
            on.append(f"gamma LUT ({self.gamma})")
        return on

    def left_out(self) -> list[str]:
        """The effects the compiled shader omits."""
        if self.general:
            return []
        out = []
        if not self.ambient:
            out.append("ambient term")
        if not self.specular:
            out.append("specular term")
        if not self.attenuation:
            out.append("distance attenuation")
        if self.n_spot == 0:
            out.append("spot cones")
        if self.n_point == 0 and self.n_spot == 0:
            out.append("positional lights")
        if self.n_directional == 0:
            out.append("directional lights")
        if not self.phong_model:
            out.append("Phong (R.V)^n")
        if not self.blinn_model:
            out.append("Blinn-Phong (N.H)^n")
        if not self.cook_torrance_model:
            out.append("Cook-Torrance")
        if not self.vertex_colors:
            out.append("vertex colours")
        if not self.unlit_model:
            out.append("unlit materials")
        if self.one_material:
            out.append("per-face material lookup (one material)")
        if not self.needs_normals:
            out.append("normal interpolation")
        if not self.needs_vertex_lighting:
            out.append("per-vertex lighting pass")
        if not self.needs_gamma_pass:
            out.append("gamma pass")
        out.append("the general light loop (switch on the light kind)")
        return out


def _gamma_kind(gamma) -> str:
    if gamma in ("srgb", "none"):
        return gamma
    return "power"


def _lit_ambient(light) -> bool:
    return light.kind == "ambient" and any(v != 0 for v in light.intensity)


def feature_key(scene: Scene, materials: tuple | None = None) -> FeatureKey:
    """The effects ``scene`` calls for. ``materials``: the prepared mesh's
    (``DrawData.materials``: every face's material, the files' own included, with
    ``vertex_colors`` resolved to what the meshes have); default: the scene's
    prepared here (:func:`gpu_shading.mesh.prepare`), which loads its meshes."""
    if materials is None:
        materials = prepare(scene).materials
    kinds = {"ambient": 0, "directional": 0, "point": 0, "spot": 0}
    attenuation = False
    for light in scene.lights:
        if light.kind == "ambient":
            kinds["ambient"] += _lit_ambient(light)
            continue
        kinds[light.kind] += 1
        if (
            light.kind in ("point", "spot")
            and tuple(light.attenuation) != NO_ATTENUATION
        ):
            attenuation = True
    mats = list(materials) or [Material()]
    direct = kinds["directional"] + kinds["point"] + kinds["spot"] > 0
    # Cook-Torrance materials are not counted as shiny: their branch replaces the
    # whole reflected term (Schlick's F reflects at grazing angles even for F0 = 0);
    # nor are unlit ones, which reflect nothing.
    shiny = (
        [
            m
            for m in mats
            if any(v != 0 for v in m.ks) and m.model not in ("cook_torrance", "unlit")
        ]
        if direct
        else []
    )
    return FeatureKey(
        shading=scene.shading.mode,
        flat_sample=scene.shading.flat_sample if scene.shading.mode.per_face else "",
        interpolation=scene.shading.interpolation,
        n_ambient=kinds["ambient"],
        n_directional=kinds["directional"],
        n_point=kinds["point"],
        n_spot=kinds["spot"],
        specular=bool(shiny),
        attenuation=attenuation,
        phong_model=any(m.model == "phong" for m in shiny),
        blinn_model=any(m.model == "blinn" for m in shiny),
        vertex_colors=any(m.vertex_colors is True for m in mats),
        gamma=_gamma_kind(scene.output.gamma),
        cull_backfaces=scene.shading.cull_backfaces,
        cook_torrance_model=direct and any(m.model == "cook_torrance" for m in mats),
        one_material=all(m == mats[0] for m in mats),
        unlit_model=any(m.model == "unlit" for m in mats),
    )


def general_key(scene: Scene, materials: tuple | None = None) -> FeatureKey:
    """The general path's key: every effect compiled in, light counts from uniforms.

    Only what changes the pipeline's shape stays from the scene (shading mode, flat
    sample point, interpolation, culling).
    """
    k = feature_key(scene, () if materials is None else materials)
    return dataclasses.replace(
        k,
        n_ambient=ANY,
        n_directional=ANY,
        n_point=ANY,
        n_spot=ANY,
        specular=True,
        attenuation=True,
        phong_model=True,
        blinn_model=True,
        cook_torrance_model=True,
        vertex_colors=True,
        one_material=False,
        unlit_model=True,
        gamma="lut",  # the LUT pass always runs, with the scene's table as data
        general=True,
    )


def key_for(
    scene: Scene, specialize: bool = True, materials: tuple | None = None
) -> FeatureKey:
    """:func:`feature_key` or, with ``specialize=False``, :func:`general_key`
    (``materials``: the prepared mesh's, see :func:`feature_key`)."""
    if specialize:
        return feature_key(scene, materials)
    return general_key(scene, materials)


def shader_lights(lights, key: FeatureKey) -> tuple:
    """The lights as the shaders see them: grouped by kind in :data:`LIGHT_ORDER`,
    scene order within a kind; the specialised path drops ambient lights of zero
    intensity (the key does not count them: they add exactly nothing)."""
    ordered = sorted(lights, key=lambda light: LIGHT_ORDER.index(light.kind))
    if key.general:
        return tuple(ordered)
    return tuple(li for li in ordered if li.kind != "ambient" or _lit_ambient(li))


def explain(
    scene: Scene,
    backend: str = "reference",
    specialize: bool = True,
    materials: tuple | None = None,
) -> list[str]:
    """Lines for ``gpu-shading render --explain``: the key, what is on, what is out."""
    key = key_for(scene, specialize, materials)
    lines = [f"features: {key}"]
    lines.append("on:       " + "; ".join(key.switched_on()))
    out = key.left_out()
    if key.general:
        lines.append("left out: nothing (the general path: --no-specialize)")
    else:
        lines.append("left out: " + (", ".join(out) if out else "nothing"))
    if backend == "reference":
        lines.append(
            "(the reference backend evaluates every term in float64; the GPU "
            "backends compile only the terms above)"
        )
    return lines
