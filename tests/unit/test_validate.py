"""One validation for every scene: a scene built in Python gets the checks, defaults
and messages a scene file gets, on every backend."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

import gpu_shading
from gpu_shading import SceneError, render, validate
from gpu_shading.color import Gamma
from gpu_shading.scene import (
    AmbientLight,
    Camera,
    DirectionalLight,
    Material,
    MeshSpec,
    NormalWeight,
    Object,
    Output,
    Projection,
    ReflectionModel,
    Scene,
    Shading,
    SpotLight,
)
from gpu_shading.scene.toml import scene_from_dict
from gpu_shading.shading import FlatSample, Interpolation, ShadingMode


def sphere_scene(**camera) -> Scene:
    return Scene(
        camera=Camera(**camera),
        lights=(DirectionalLight(),),
        objects=(Object(MeshSpec("icosphere", (("subdivisions", 1),))),),
        output=Output(width=32, height=24),
    )


PYTHON_VS_FILE = [
    # (the scene file's text, the same mistake made in Python)
    (
        '[[lights]]\ntype = "spot"\ncutoff_deg = 95',
        Scene(lights=(SpotLight(cutoff_deg=95),)),
    ),
    (
        '[[lights]]\ntype = "directional"\ndirection = [0, 0, 0]',
        Scene(lights=(DirectionalLight(direction=(0, 0, 0)),)),
    ),
    (
        "[[objects]]\nmesh = { primitive = 'box' }\nmaterial = { shininess = -1 }",
        Scene(objects=(Object(MeshSpec("box"), Material(shininess=-1)),)),
    ),
    (
        "[[objects]]\nmesh = { primitive = 'box' }\nmaterial = { kd = 1e39 }",
        Scene(objects=(Object(MeshSpec("box"), Material(kd=1e39)),)),
    ),
    (
        "[[objects]]\nmesh = { primitive = 'box' }\nmaterial = { model = 'toon' }",
        Scene(objects=(Object(MeshSpec("box"), Material(model="toon")),)),
    ),
    (
        "[[objects]]\nmesh = { primitive = 'icosphere', subdivisions = 9 }",
        Scene(objects=(Object(MeshSpec("icosphere", {"subdivisions": 9})),)),
    ),
    (
        "[[objects]]\nmesh = { primitive = 'icosphere', radius = -1 }",
        Scene(objects=(Object(MeshSpec("icosphere", {"radius": -1})),)),
    ),
    (
        "[[objects]]\nmesh = { primitive = 'uv_sphere', segments = 4096, "
        "rings = 4096 }",
        Scene(
            objects=(Object(MeshSpec("uv_sphere", {"segments": 4096, "rings": 4096})),)
        ),
    ),
    (
        "[[objects]]\nmesh = { primitive = 'box' }\ncrease_deg = 200",
        Scene(objects=(Object(MeshSpec("box"), crease_deg=200),)),
    ),
    (
        "[[objects]]\nmesh = { primitive = 'box' }\nnormals = 'smooth'",
        Scene(objects=(Object(MeshSpec("box"), normals="smooth"),)),
    ),
    (
        "[[objects]]\nmesh = { primitive = 'box' }\n"
        "transform = [[1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]",
        Scene(
            objects=(
                Object(
                    MeshSpec("box"),
                    transform=((1, 0, 0, 0), (0, 0, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1)),
                ),
            )
        ),
    ),
    ('[output]\ngamma = "linear"', Scene(output=Output(gamma="linear"))),
    ("[output]\ngamma = 11", Scene(output=Output(gamma=11))),
    ("[output]\nbackground = -1", Scene(output=Output(background=-1))),
    ('[shading]\nmode = "toon"', Scene(shading=Shading(mode="toon"))),
    ('[shading]\nflat_sample = "corner"', Scene(shading=Shading(flat_sample="corner"))),
    ('[shading]\ninterpolation = "x"', Scene(shading=Shading(interpolation="x"))),
    ("[shading]\ncull_backfaces = 1", Scene(shading=Shading(cull_backfaces=1))),
    ("[camera]\nfov_deg = 180\neye = [0, 0, 4]", Scene(camera=Camera(fov_deg=180))),
    (
        "[camera]\nnear = 10\nfar = 5\neye = [0, 0, 4]",
        Scene(camera=Camera(near=10, far=5)),
    ),
]


@pytest.mark.parametrize("text, built", PYTHON_VS_FILE)
def test_python_and_file_scenes_get_the_same_message(tmp_path, text, built):
    path = tmp_path / "s.toml"
    path.write_text(textwrap.dedent(text) + "\n")
    with pytest.raises(SceneError) as from_file:
        gpu_shading.load_scene(path)
    with pytest.raises(SceneError) as from_python:
        validate(built)
    file_msg, python_msg = str(from_file.value), str(from_python.value)
    assert file_msg.startswith(f"{path}: ") and python_msg.startswith("<python>: ")
    assert file_msg.removeprefix(f"{path}: ") == python_msg.removeprefix("<python>: ")


def test_names_become_enums_and_lists_tuples():
    m = Material(model="blinn")
    assert m.model is ReflectionModel.BLINN and m.model == "blinn"
    assert repr(m.model) == "'blinn'"
    assert Camera(projection="orthographic").projection is Projection.ORTHOGRAPHIC
    s = Shading(mode="flat", flat_sample="first_vertex", interpolation="screen")
    assert s.mode is ShadingMode.FLAT and s.flat_sample is FlatSample.FIRST_VERTEX
    assert s.interpolation is Interpolation.SCREEN
    assert Output(gamma="none").gamma is Gamma.NONE and Output(gamma=2.2).gamma == 2.2
    assert Object(MeshSpec("box"), normals="angle").normals is NormalWeight.ANGLE
    scene = Scene(lights=[AmbientLight()], objects=[Object(MeshSpec("box"))])
    assert isinstance(scene.lights, tuple) and isinstance(scene.objects, tuple)
    hash(scene)
    # A transform given as nested lists or an array becomes float tuples.
    t = Object(MeshSpec("box"), transform=np.eye(4)).transform
    assert t == tuple(tuple(row) for row in np.eye(4).tolist()) and hash(t)


def test_a_valid_scene_is_returned_as_it_is():
    scene = validate(sphere_scene())
    assert validate(scene) is scene
    # A scene file is validated when read: validating again changes nothing.
    loaded = scene_from_dict(
        {"lights": "default", "objects": [{"mesh": {"primitive": "box"}}]}
    )
    assert validate(loaded) is loaded


def test_inline_arrays_are_frozen_and_bad_parts_named():
    tri = MeshSpec(
        "triangles",
        {"positions": np.eye(3), "indices": np.array([[0, 1, 2]])},
    )
    v = validate(Scene(objects=(Object(tri),)))
    assert v.objects[0].mesh.get("indices") == ((0, 1, 2),) and hash(v)
    with pytest.raises(SceneError, match=r"objects\[0\]\.mesh\.indices: an inline"):
        validate(Scene(objects=(Object(MeshSpec("triangles", {"positions": ()})),)))
    with pytest.raises(SceneError, match=r"objects\[0\]\.mesh\.file = .*NUL byte"):
        validate(Scene(objects=(Object(MeshSpec("file", {"file": "a\0b.obj"})),)))
    with pytest.raises(SceneError, match=r"objects\[0\]\.mesh\.kind = 'cube'"):
        validate(Scene(objects=(Object(MeshSpec("cube")),)))
    with pytest.raises(SceneError, match=r"mesh\.radios = 1: unknown key"):
        validate(Scene(objects=(Object(MeshSpec("icosphere", {"radios": 1})),)))
    with pytest.raises(SceneError, match=r"lights\[0\]: must be a light"):
        validate(Scene(lights=("sun",)))
    with pytest.raises(SceneError, match=r"scene = 3: must be a gpu_shading\.Scene"):
        render(3)
