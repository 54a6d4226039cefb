"""Scene loading and validation: errors name the file, the key path and the value."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from gpu_shading import SceneError, load_scene
from gpu_shading.scene import (
    DirectionalLight,
    Material,
    PointLight,
    SpotLight,
    scene_from_dict,
)

BASE = """
[camera]
eye = [0, 0, 5]

[[lights]]
type = "point"
position = [1, 2, 3]
attenuation = [1, 0.1, 0.01]

[[lights]]
type = "spot"
position = [0, 0, 5]
direction = [0, 0, -1]
cutoff_deg = 25
exponent = 4

[[objects]]
mesh = { primitive = "icosphere", subdivisions = 1 }
material = { kd = [0.5, 0.2, 0.1], ks = 0.3, shininess = 12, model = "blinn" }
"""


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "scene.toml"
    p.write_text(textwrap.dedent(text))
    return p


def test_loads_lights_materials_and_defaults(tmp_path):
    s = load_scene(write(tmp_path, BASE))
    assert isinstance(s.lights[0], PointLight)
    assert s.lights[0].attenuation == (1.0, 0.1, 0.01)
    assert isinstance(s.lights[1], SpotLight) and s.lights[1].cutoff_deg == 25
    m = s.objects[0].material
    assert m.kd == (0.5, 0.2, 0.1) and m.ks == (0.3, 0.3, 0.3) and m.model == "blinn"
    assert s.output.width == 512 and s.output.gamma == "srgb"
    assert s.shading.mode == "phong"


@pytest.mark.parametrize(
    "patch, key, value",
    [
        ('[[lights]]\ntype = "spot"\ncutoff_deg = 95\n', "lights[2].cutoff_deg", "95"),
        ('[[lights]]\ntype = "spot"\ncutoff_deg = 0\n', "lights[2].cutoff_deg", "0"),
        (
            '[[lights]]\ntype = "directional"\ndirection = [0, 0, 0]\n',
            "lights[2].direction",
            "[0, 0, 0]",
        ),
        ('[[lights]]\ntype = "laser"\n', "lights[2].type", "laser"),
        (
            '[[lights]]\ntype = "point"\ncolour = [1, 1, 1]\n',
            "lights[2].colour",
            "[1, 1, 1]",
        ),
        (
            '[[objects]]\nmesh = { primitive = "box" }\n'
            "material = { shininess = -1 }\n",
            "objects[1].material.shininess",
            "-1",
        ),
        (
            '[[objects]]\nmesh = { primitive = "cube" }\n',
            "objects[1].mesh.primitive",
            "cube",
        ),
        ("[output]\nsize = [100000, 10]\n", "output.size", "100000"),
        ('[output]\ngamma = "linear"\n', "output.gamma", "linear"),
        ('[shading]\nmode = "toon"\n', "shading.mode", "toon"),
    ],
)
def test_bad_values_name_the_key_and_value(tmp_path, patch, key, value):
    p = write(tmp_path, BASE + "\n" + patch)
    with pytest.raises(SceneError) as e:
        load_scene(p)
    msg = str(e.value)
    assert str(p) in msg and key in msg and value in msg


def test_near_must_be_below_far(tmp_path):
    p = write(
        tmp_path, BASE.replace("eye = [0, 0, 5]", "eye = [0, 0, 5]\nnear = 10\nfar = 5")
    )
    with pytest.raises(SceneError, match=r"camera\.near = 10\.0: must be < far"):
        load_scene(p)


def test_wrong_types(tmp_path):
    with pytest.raises(SceneError, match=r"camera\.eye = 'here': must be a list of 3"):
        load_scene(write(tmp_path, BASE.replace("eye = [0, 0, 5]", 'eye = "here"')))


def test_wrong_type_for_fov(tmp_path):
    p = write(
        tmp_path, BASE.replace("eye = [0, 0, 5]", "eye = [0, 0, 5]\nfov_deg = true")
    )
    with pytest.raises(SceneError, match=r"camera\.fov_deg = True: must be a number"):
        load_scene(p)


def test_invalid_toml_and_missing_file(tmp_path):
    with pytest.raises(SceneError, match="not valid TOML"):
        load_scene(write(tmp_path, "[camera\n"))
    with pytest.raises(SceneError, match="cannot read scene file"):
        load_scene(tmp_path / "nope.toml")


def test_named_material_must_exist(tmp_path):
    p = write(
        tmp_path,
        BASE + '\n[[objects]]\nmesh = { primitive = "box" }\nmaterial = "gold"\n',
    )
    with pytest.raises(SceneError, match=r"objects\[1\]\.material = 'gold': no such"):
        load_scene(p)


def test_energy_excess_is_reported_not_rescaled():
    s = scene_from_dict(
        {
            "objects": [
                {
                    "mesh": {"primitive": "box"},
                    "material": {"ka": 0.3, "kd": [0.6, 0.2, 0.2], "ks": 0.3},
                }
            ]
        }
    )
    assert s.objects[0].material.kd == (0.6, 0.2, 0.2)
    notes = s.explain()
    assert len(notes) == 1 and "channel(s) R" in notes[0]


def test_python_built_scene_accepts_scalars():
    m = Material(ka=0.1, kd=0.5, ks=0.2)
    assert m.kd == (0.5, 0.5, 0.5)
    assert DirectionalLight(intensity=2).intensity == (2.0, 2.0, 2.0)
