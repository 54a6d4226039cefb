"""The specialisation key (gpu_shading.features)."""

from __future__ import annotations

import dataclasses

from gpu_shading.features import (
    ANY,
    explain,
    feature_key,
    general_key,
    key_for,
    shader_lights,
)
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
    assert g.general and g.specular and g.attenuation and g.n_spot == ANY
    assert g.shading == "phong" and g.left_out() == [] and g.gamma == "lut"
    assert dataclasses.replace(g, general=False) != feature_key(s)
    assert g.constants()["GENERAL"] == 1 and g.constants()["SPECULAR"] == 1
    # The general key does not depend on the lights or the materials ...
    other = scene([SpotLight(), PointLight(attenuation=(1, 1, 1))], ks=0.7,
                  mode="phong", model="blinn", gamma="srgb")  # fmt: skip
    assert general_key(other) == g
    # ... only on what changes the pipeline's shape.
    assert general_key(s.with_shading(mode="flat")) != g
    assert key_for(s, specialize=False) == g and key_for(s) == feature_key(s)


def test_constants_follow_the_key():
    k = feature_key(scene([AmbientLight(), PointLight(), SpotLight()], ks=0.5))
    c = k.constants()
    assert c["GENERAL"] == 0
    assert (c["N_AMBIENT"], c["N_DIRECTIONAL"], c["N_POINT"], c["N_SPOT"]) == (
        1, 0, 1, 1,
    )  # fmt: skip
    assert (c["SPECULAR"], c["PHONG_MODEL"], c["BLINN_MODEL"]) == (1, 1, 0)
    assert c["ATTENUATION"] == 0 and c["VERTEX_COLORS"] == 0
    plain = feature_key(scene([DirectionalLight()])).constants()
    assert plain["SPECULAR"] == 0 and plain["N_SPOT"] == 0 and plain["N_POINT"] == 0


def test_models_count_only_shiny_materials():
    s = Scene(
        lights=(DirectionalLight(),),
        objects=(
            Object(BOX, Material(ks=0.5, model="phong")),
            Object(BOX, Material(ks=0.0, model="blinn")),
        ),
    )
    k = feature_key(s)
    assert k.specular and k.phong_model and not k.blinn_model


def test_one_material_when_every_object_has_the_same():
    def two(a, b):
        return feature_key(Scene(lights=(DirectionalLight(),),
                                 objects=(Object(BOX, a), Object(BOX, b))))  # fmt: skip

    one = feature_key(scene([DirectionalLight()]))
    assert one.one_material and one.constants()["ONE_MATERIAL"] == 1
    assert "per-face material lookup (one material)" in one.left_out()
    assert two(Material(ks=0.3), Material(ks=0.3)).one_material  # equal values
    for b in (Material(ks=0.4), Material(ks=0.3, vertex_colors=True),
              Material(ks=0.3, model="blinn")):  # fmt: skip
        k = two(Material(ks=0.3), b)
        assert not k.one_material and k.constants()["ONE_MATERIAL"] == 0, b
    g = general_key(scene([DirectionalLight()]))
    assert not g.one_material and g.constants()["ONE_MATERIAL"] == 0


def test_zero_ambient_is_not_counted_and_not_packed():
    lights = [AmbientLight(intensity=0.0), DirectionalLight(), AmbientLight(0.2)]
    s = scene(lights)
    k = feature_key(s)
    assert k.n_ambient == 1 and k.ambient
    assert shader_lights(s.lights, k) == (lights[2], lights[1])
    assert not feature_key(scene([AmbientLight(intensity=0.0)])).ambient


def test_shader_lights_grouped_by_kind_in_scene_order():
    lights = [
        SpotLight(cutoff_deg=10),
        PointLight(intensity=(1, 0, 0)),
        DirectionalLight(),
        AmbientLight(0.1),
        PointLight(intensity=(0, 1, 0)),
        AmbientLight(0.0),
    ]
    s = scene(lights)
    want = (lights[3], lights[2], lights[1], lights[4], lights[0])
    assert shader_lights(s.lights, feature_key(s)) == want
    # The general path keeps the zero ambient light (it adds exactly nothing).
    assert shader_lights(s.lights, general_key(s)) == (lights[3], lights[5]) + want[1:]


def test_explain_lists_what_is_left_out():
    lines = explain(scene([DirectionalLight()]))
    assert any(line.startswith("left out:") and "spot cones" in line for line in lines)
    general = explain(scene([DirectionalLight()]), "pipeline", specialize=False)
    assert any("general=True" in line for line in general)
    assert any(line.startswith("left out: nothing") for line in general)
