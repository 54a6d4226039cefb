"""Scene loading and validation: errors name the file, the key path and the value."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from gpu_shading import SceneError, load_scene
from gpu_shading.scene import DirectionalLight, Material, PointLight, SpotLight
from gpu_shading.scene.toml import scene_from_dict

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
    with pytest.raises(SceneError, match=r"camera\.near = 10: must be < far \(5\)"):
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


# ------------------------------------------------ hostile files and number ranges


def test_files_that_are_not_utf8_toml_are_errors(tmp_path):
    p = tmp_path / "bin.toml"
    p.write_bytes(b'[camera]\nname = "caf\xe9"\n')  # Latin-1
    with pytest.raises(SceneError, match=r"not UTF-8 text \(byte 0xe9 at line 2\)"):
        load_scene(p)
    p.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(SceneError, match="not UTF-8"):
        load_scene(p)
    p.write_text("a = " + "[" * 3000 + "]" * 3000)
    with pytest.raises(SceneError, match="nested too deeply"):
        load_scene(p)
    p.write_text("a = 1" + "0" * 5000)  # beyond Python's int-to-str limit
    with pytest.raises(SceneError, match=str(p)):
        load_scene(p)
    with pytest.raises(SceneError, match="/dev/zero: not a regular file"):
        load_scene("/dev/zero")
    with pytest.raises(SceneError, match="cannot read scene file"):
        load_scene(tmp_path / ("x" * 300 + ".toml"))


@pytest.mark.parametrize(
    "patch, key, why",
    [
        # Integers beyond the float64 range: an error, not an OverflowError.
        ("[camera]\nfov_deg = 1" + "0" * 400, "camera.fov_deg", "float64 range"),
        ("[camera]\neye = [0, 0, 1" + "0" * 400 + "]", "camera.eye", "float64 range"),
        (
            '[[objects]]\nmesh = { primitive = "icosphere", radius = 1'
            + "0" * 400
            + " }",
            "objects[1].mesh.radius",
            "float64 range",
        ),
        (
            "[[objects]]\nmesh = { positions = [[0, 0, 1" + "0" * 400 + "]], "
            "indices = [[0, 0, 0]] }",
            "objects[1].mesh.positions",
            "must be a list",
        ),
        # Finite but beyond what float32 GPU backends can compute with.
        (
            '[[lights]]\ntype = "spot"\nintensity = 1e308',
            "lights[2].intensity",
            "float32",
        ),
        (
            '[[objects]]\nmesh = { primitive = "box" }\nmaterial = { kd = 1e39 }',
            "objects[1].material.kd",
            "float32",
        ),
        (
            '[[objects]]\nmesh = { primitive = "box" }\n'
            "material = { shininess = 1e-300 }",
            "objects[1].material.shininess",
            "float32",
        ),
        (
            '[camera]\nprojection = "orthographic"\nheight = 1e-300',
            "camera.height",
            "float32",
        ),
        (
            '[[objects]]\nmesh = { primitive = "icosphere", radius = 1e39 }',
            "objects[1].mesh.radius",
            "float32",
        ),
        (
            '[[objects]]\nmesh = { primitive = "icosphere", radius = 1e-300 }',
            "objects[1].mesh.radius",
            "float32",
        ),
        ("[camera]\nup = [0, 1e300, 0]", "camera.up", "float32"),
        # Work too big to finish: the estimate and the limit.
        (
            '[[objects]]\nmesh = { primitive = "uv_sphere", segments = 4096, '
            "rings = 4096 }",
            "objects[1].mesh",
            "67,141,632 triangles; preparing them needs about 28.1 GiB of memory "
            "(450 bytes per triangle",
        ),
        (
            '[[objects]]\nmesh = { primitive = "torus", major_sections = 8192, '
            "minor_sections = 8192 }",
            "objects[1].mesh",
            "134,217,728 triangles",
        ),
        (
            '[[objects]]\nmesh = { primitive = "plane", subdivisions = 4096 }',
            "objects[1].mesh",
            "33,554,432 triangles",
        ),
        (
            "[[objects]]\nmesh = { primitive = 'box' }\nname = 3",
            "objects[1].name",
            "string",
        ),
    ],
)
def test_out_of_range_numbers_and_budgets_name_key_and_limit(
    tmp_path, patch, key, why, small_host
):
    from gpu_shading import MeshError
    from gpu_shading.mesh import prepare

    p = write(tmp_path, BASE.replace("[camera]\neye = [0, 0, 5]\n", "") + "\n" + patch)
    with pytest.raises((SceneError, MeshError)) as e:
        prepare(load_scene(p))  # inline mesh data is read by prepare
    msg = str(e.value)
    assert msg.startswith(str(p)) and key in msg and why in msg, msg
    assert len(msg) < 400 and "\n" not in msg


@pytest.fixture
def small_host(monkeypatch):
    """A host with 2 GiB available: the memory budget alike on every machine."""
    from gpu_shading import limits

    monkeypatch.setattr(limits, "available_memory", lambda: 2 << 30)


def test_many_primitives_together_exceed_the_budget(small_host):
    objs = [{"mesh": {"primitive": "icosphere", "subdivisions": 8}}] * 4
    with pytest.raises(
        SceneError, match=r"4 objects' primitives together makes 5,242,880"
    ):
        scene_from_dict({"objects": objs}, source="s.toml")


def test_camera_degeneracy_is_relative_to_scale():
    ok = [
        {"up": [0, 1e-11, 0]},  # tiny but perpendicular
        {"eye": [0, 0, 1e-15], "target": [0, 0, 0]},  # tiny scene
        {"eye": [1e15, 0, 1e15 + 1e5], "target": [1e15, 0, 1e15]},  # far away
        {"eye": [0, 0, 4], "up": [0, 1e17, 1]},  # huge up, nearly along y
    ]
    for cam in ok:
        scene_from_dict({"camera": cam})
    bad = [
        ({"eye": [1e15, 0, 1e15 + 1e-3], "target": [1e15, 0, 1e15]}, "camera.target"),
        ({"eye": [0, 0, 1e-15], "target": [0, 0, 1e-15]}, "camera.target"),
        ({"eye": [0, 0, 1e-15], "up": [0, 0, 1e-16]}, "camera.up"),
        ({"up": [0, 0, 0]}, "camera.up"),
    ]
    for cam, key in bad:
        with pytest.raises(SceneError, match=key.replace(".", r"\.")):
            scene_from_dict({"camera": cam}, source="s.toml")


def test_view_matrix_is_finite_for_any_accepted_up():
    import numpy as np

    from gpu_shading.camera import view_from_world
    from gpu_shading.scene import Camera

    for up in [(0, 1e300, 0), (0, 1e-300, 0), (1e-11, 1, 0)]:
        assert np.isfinite(view_from_world(Camera(up=up))).all()


def test_reference_output_size_is_refused_up_front(tmp_path):
    from gpu_shading import render

    s = scene_from_dict({"output": {"size": [8192, 8192]}}, source="big.toml")
    with pytest.raises(
        SceneError, match=r"big\.toml: output\.size = \[8192, 8192\]: 67,108"
    ):
        render(s)
    with pytest.raises(SceneError, match=r"at most 16,777,216 \(4096x4096\)"):
        render(scene_from_dict({}), size=(16384, 16384))


def test_huge_triangles_crossing_near_or_far_are_refused():
    from gpu_shading.mesh import prepare

    def plane(size, **cam):
        return scene_from_dict(
            {
                "camera": {"eye": [0, 1, 4]} | cam,
                "objects": [
                    {
                        "mesh": {"primitive": "plane", "size": size},
                        "rotate_deg": [-90, 0, 0],
                    }
                ],
            },
            source="p.toml",
        )

    prepare(plane(1e4))
    with pytest.raises(SceneError, match=r"objects\[0\]: faces\[0\] reaches .* near"):
        prepare(plane(1e11))
    # Facing the camera it crosses neither plane: no limit (and no float32 clipping).
    prepare(
        scene_from_dict({"objects": [{"mesh": {"primitive": "plane", "size": 1e11}}]})
    )
