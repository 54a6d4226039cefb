"""The specialisation key (gpu_shading.features)."""

from __future__ import annotations

import dataclasses

from gpu_shading.features import explain, feature_key, general_key
from gpu_shading.scene import (
    AmbientLight,
    DirectionalLight,
    Material,
    MeshSpec,
    Object,
    Output,
    PointLight,
    Scene,
    Shading,
    SpotLight,
)

BOX = MeshSpec("box", (("extents", (1.0, 1.0, 1.0)),))


def scene(lights, ks=0.0, mode="flat", model="phong", gamma="none"):
    return Scene(
        lights=tuple(lights),
        objects=(Object(BOX, Material(ks=ks, model=model)),),
        shading=Shading(mode=mode),
        output=Output(gamma=gamma),
    )


def test_one_directional_light_without_specular():
    k = feature_key(scene([DirectionalLight()]))
    assert (k.n_directional, k.n_point, k.n_spot) == (1, 0, 0)
    assert not k.specular and not k.ambient and not k.attenuation
    assert not k.phong_model and not k.blinn_model
    out = k.left_out()
    for term in (
        "spot cones",
        "specular term",
        "distance attenuation",
        "normal interpolation",
        "gamma pass",
        "per-vertex lighting pass",
    ):
        assert term in out


def test_light_colour_does_not_change_the_key_but_kinds_do():
    a = feature_key(scene([PointLight(intensity=(1, 0, 0))], ks=0.5))
    b = feature_key(scene([PointLight(intensity=(0, 0, 1))], ks=0.5))
    assert a == b and hash(a) == hash(b)
    c = feature_key(scene([SpotLight()], ks=0.5))
    assert c != a and c.n_spot == 1
    d = feature_key(scene([PointLight(attenuation=(1, 0, 0.1))], ks=0.5))
    assert d != a and d.attenuation


def test_specular_needs_a_direct_light_and_ks():
    assert not feature_key(scene([AmbientLight()], ks=0.5)).specular
    k = feature_key(scene([AmbientLight(), DirectionalLight()], ks=0.5, model="blinn"))
    assert k.specular and k.blinn_model and not k.phong_model and k.ambient


def test_general_key_has_everything_on():
    s = scene([DirectionalLight()], mode="phong")
    g = general_key(s)
    assert g.general and g.specular and g.attenuation and g.n_spot == 8
    assert g.shading == "phong" and g.left_out() == []
    assert dataclasses.replace(g, general=False) != feature_key(s)


def test_explain_lists_what_is_left_out():
    lines = explain(scene([DirectionalLight()]))
    assert any(line.startswith("left out:") and "spot cones" in line for line in lines)
