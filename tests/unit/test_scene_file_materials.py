"""Scene files and a mesh file's own materials: ``material = "file"``, overrides by
the file's material name, ``default_material``; ``gpu-shading scene FILE`` writes
every file material out; colours from the file by default; unlit materials."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

from gpu_shading import framing
from gpu_shading.errors import NoLightsWarning, SceneError
from gpu_shading.fileinfo import file_lines, spell_out
from gpu_shading.mesh import forget_files, prepare
from gpu_shading.scene import FileMaterials, Material
from gpu_shading.scene.toml import canonical, load_scene, scene_to_toml

from support.filecases import CORNELL, CUBE_VERTEX_COLOURS


@pytest.fixture(autouse=True)
def _fresh_files():
    forget_files()
    yield
    forget_files()


def _scene(tmp_path, body: str, name="s.toml"):
    p = tmp_path / name
    p.write_text(
        f'lights = "default"\n[[objects]]\nmesh = {{ file = "{CORNELL.as_posix()}" }}\n'
        + body
    )
    return p


def test_material_file_with_overrides_by_name_and_a_default(tmp_path):
    """An override by name as a table of its own (red) or as a [materials] name
    (green); faces the file gives no material get default_material."""
    p = tmp_path / "s.toml"
    p.write_text(
        "[materials.grey]\nkd = 0.3\n"
        + f'[[objects]]\nmesh = {{ file = "{CORNELL.as_posix()}" }}\n'
        + 'material = "file"\ndefault_material = "grey"\n'
        + '[objects.materials]\ngreen = "grey"\n'
        + '[objects.materials.red]\nkd = [0.5, 0.0, 0.0]\nmodel = "unlit"\n'
    )
    s = load_scene(p)
    fm = s.objects[0].material
    assert isinstance(fm, FileMaterials)
    assert fm.for_name("red") == Material(kd=(0.5, 0.0, 0.0), model="unlit")
    assert fm.for_name("green") == Material(kd=0.3) == fm.default
    draw = prepare(s)
    kds = {m.kd for m in draw.materials}
    assert (0.5, 0.0, 0.0) in kds and (1.0, 0.0, 0.0) not in kds  # red overridden
    assert (0.0, 1.0, 0.0) not in kds and (0.3, 0.3, 0.3) in kds  # green -> grey


@pytest.mark.parametrize(
    "body, message",
    [
        (
            'material = "file"\n[objects.materials.red]\nkd = [2, 0]\n',
            "objects[0].materials.red.kd",
        ),
        (
            'material = "file"\n[objects.materials]\nred = "nope"\n',
            "objects[0].materials.red = 'nope': no such material",
        ),
        (
            'material = "file"\ndefault_material = { model = "toon" }\n',
            "objects[0].default_material.model",
        ),
        (
            "[objects.materials.red]\nkd = 1\n",
            "objects[0].materials = {'red': {'kd': 1}}: only with material = \"file\"",
        ),
        (
            'material = { vertex_colors = "sometimes" }\n',
            "objects[0].material.vertex_colors = 'sometimes': must be true, false or",
        ),
    ],
)
def test_file_material_errors_name_the_key(tmp_path, body, message):
    with pytest.raises(SceneError) as e:
        load_scene(_scene(tmp_path, body))
    assert message in str(e.value)


def test_the_name_file_is_reserved(tmp_path):
    p = tmp_path / "r.toml"
    p.write_text("[materials.file]\nkd = 1\n")
    with pytest.raises(SceneError, match="materials.file = .*reserved"):
        load_scene(p)


def test_scene_for_a_file_spells_out_its_materials_and_loads_back(tmp_path):
    """The default scene of the Cornell box, with every file material written out as
    an override (each value editable), reads back to the same scene; editing one
    value changes that material only."""
    alone = framing.default_scene(CORNELL, size=(64, 48))
    spelled = spell_out(alone)
    names = dict(spelled.objects[0].material.by_name)
    assert sorted(names) == ["blue", "green", "light", "red", "white"]
    text = scene_to_toml(spelled, tmp_path, header=tuple(file_lines(alone)))
    assert "[objects.materials.red]" in text and 'material = "file"' in text
    assert "# material: red (cornell_box.mtl line 7, 2 faces)" in text
    p = tmp_path / "cornell.toml"
    p.write_text(text)
    back = load_scene(p)
    assert canonical(back) == canonical(spelled)
    # Same picture data as the file alone: the written overrides are what it became.
    a, b = prepare(alone), prepare(back)
    assert a.materials == b.materials
    np.testing.assert_array_equal(a.face_material, b.face_material)
    p.write_text(text.replace("kd = [1.0, 0.0, 0.0]", "kd = [0.0, 0.0, 1.0]", 1))
    edited = prepare(load_scene(p))
    assert (1.0, 0.0, 0.0) not in {m.kd for m in edited.materials}


def test_a_mesh_file_alone_uses_its_colours_and_a_feature_angle():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = framing.default_scene(CUBE_VERTEX_COLOURS)
    obj = s.objects[0]
    assert isinstance(obj.material, FileMaterials)
    assert obj.material.default == framing.NEUTRAL
    assert (obj.normals, obj.crease_deg) == ("area", framing.FEATURE_ANGLE_DEG)
    draw = prepare(s)
    assert draw.materials[0].vertex_colors is True
    # A cube split at 30 degrees: flat faces, 4 vertices (at least) per face.
    assert len(draw.positions) == 24
    # vertex_colors = false ignores them.
    off = FileMaterials(default=Material(vertex_colors=False))
    s2 = dataclasses.replace(s, objects=(dataclasses.replace(obj, material=off),))
    assert prepare(s2).materials[0].vertex_colors is False


def test_unlit_materials_need_no_lights(tmp_path):
    p = tmp_path / "u.toml"
    p.write_text(
        '[[objects]]\nmesh = { primitive = "icosphere" }\n'
        'material = { kd = [0, 0.8, 0], model = "unlit" }\n'
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error", NoLightsWarning)
        s = load_scene(p)
    assert s.objects[0].material.model == "unlit"
    assert s.objects[0].material.energy_excess() == []
    p.write_text(p.read_text().replace(', model = "unlit"', ""))
    with pytest.warns(NoLightsWarning):
        load_scene(p)
