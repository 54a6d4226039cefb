"""Which effects a scene calls for: the shader specialisation key.

A scene with one directional light, no specular term and flat shading should not pay
for spot cones, attenuation, eight light slots, normal interpolation or a gamma pass it
does not use. :func:`feature_key` reads a :class:`~gpu_shading.scene.Scene` and returns
a frozen, hashable :class:`FeatureKey`; the GPU backends build their shaders from it and
use it as the key of their pipeline cache, so changing a light's colour reuses the
compiled pipelines while changing the kinds of light recompiles them.

:func:`general_key` is the key of the general path (every effect compiled in, driven by
uniforms) that ``--no-specialize`` selects.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from .scene import Scene

#: Light slots of the general (unspecialised) shader, per kind.
GENERAL_LIGHT_SLOTS = 8

NO_ATTENUATION = (1.0, 0.0, 0.0)


@dataclass(frozen=True)
class FeatureKey:
    """The effects a scene calls for (hashable; the pipeline-cache key)."""

    shading: str  # flat | gouraud | phong
    flat_sample: str  # centroid | first_vertex (flat only)
    interpolation: str  # perspective | screen
    n_directional: int
    n_point: int
    n_spot: int
    ambient: bool  # any ambient light with non-zero intensity
    specular: bool  # some material has k_s > 0 (and a non-ambient light exists)
    attenuation: bool  # some point/spot light attenuates with distance
    phong_model: bool  # some material uses (R.V)^n
    blinn_model: bool  # some material uses (N.H)^n
    vertex_colors: bool  # some material multiplies k_a, k_d by vertex colours
    gamma: str  # srgb | power | none (| lut: the general path's data-driven pass)
    cull_backfaces: bool
    precision: str = "f32"
    general: bool = False  # True: every effect compiled in, uniforms decide

    @property
    def n_lights(self) -> int:
        return self.n_directional + self.n_point + self.n_spot

    @property
    def needs_normals(self) -> bool:
        """Per-vertex normals are needed by Gouraud and Phong, not by flat shading."""
        return self.shading != "flat"

    @property
    def needs_vertex_lighting(self) -> bool:
        return self.shading == "gouraud"

    @property
    def needs_gamma_pass(self) -> bool:
        return self.gamma != "none"

    def enabled(self) -> dict[str, object]:
        """Effect name -> value, in a stable order (for ``--explain``)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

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
        if not self.vertex_colors:
            out.append("vertex colours")
        if not self.needs_normals:
            out.append("normal interpolation")
        if not self.needs_vertex_lighting:
            out.append("per-vertex lighting pass")
        if not self.needs_gamma_pass:
            out.append("gamma pass")
        return out


def _gamma_kind(gamma) -> str:
    if gamma in ("srgb", "none"):
        return gamma
    return "power"


def feature_key(scene: Scene) -> FeatureKey:
    """The effects ``scene`` calls for."""
    kinds = {"ambient": 0, "directional": 0, "point": 0, "spot": 0}
    ambient = False
    attenuation = False
    for light in scene.lights:
        kinds[light.kind] += 1
        if light.kind == "ambient" and any(v > 0 for v in light.intensity):
            ambient = True
        if (
            light.kind in ("point", "spot")
            and tuple(light.attenuation) != NO_ATTENUATION
        ):
            attenuation = True
    mats = [o.material for o in scene.objects]
    direct = kinds["directional"] + kinds["point"] + kinds["spot"] > 0
    specular = direct and any(any(v > 0 for v in m.ks) for m in mats)
    return FeatureKey(
        shading=scene.shading.mode,
        flat_sample=scene.shading.flat_sample if scene.shading.mode == "flat" else "",
        interpolation=scene.shading.interpolation,
        n_directional=kinds["directional"],
        n_point=kinds["point"],
        n_spot=kinds["spot"],
        ambient=ambient,
        specular=specular,
        attenuation=attenuation,
        phong_model=specular and any(m.model == "phong" for m in mats),
        blinn_model=specular and any(m.model == "blinn" for m in mats),
        vertex_colors=any(m.vertex_colors for m in mats),
        gamma=_gamma_kind(scene.output.gamma),
        cull_backfaces=scene.shading.cull_backfaces,
    )


def general_key(scene: Scene) -> FeatureKey:
    """The general path's key: every effect compiled in, light counts from uniforms.

    Only what changes the pipeline's shape stays from the scene (shading mode, flat
    sample point, interpolation, culling).
    """
    k = feature_key(scene)
    return dataclasses.replace(
        k,
        n_directional=GENERAL_LIGHT_SLOTS,
        n_point=GENERAL_LIGHT_SLOTS,
        n_spot=GENERAL_LIGHT_SLOTS,
        ambient=True,
        specular=True,
        attenuation=True,
        phong_model=True,
        blinn_model=True,
        vertex_colors=True,
        gamma="lut",  # the LUT pass always runs, with the scene's table as data
        general=True,
    )


def explain(scene: Scene, backend: str = "reference") -> list[str]:
    """Lines for ``gpu-shading render --explain``: the key, what is on, what is out."""
    key = feature_key(scene)
    on = [name for name, v in key.enabled().items() if v not in (False, 0, "")]
    lines = [f"features: {key}"]
    lines.append("on:       " + ", ".join(on))
    out = key.left_out()
    lines.append("left out: " + (", ".join(out) if out else "nothing"))
    if backend == "reference":
        lines.append(
            "(the reference backend evaluates every term in float64; the GPU "
            "backends compile only the terms above)"
        )
    return lines
