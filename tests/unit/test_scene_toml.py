"""Scenes written back as TOML load to the same scene and the same image."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from gpu_shading import framing
from gpu_shading.backends import reference
from gpu_shading.cli import main
from gpu_shading.scene import (
    AmbientLight,
    Camera,
    DirectionalLight,
    Material,
    MeshSpec,
    Object,
    Output,
    PointLight,
    Scene,
    Shading,
    SpotLight,
    make_transform,
)
from gpu_shading.scene.toml import canonical, load_scene, scene_to_toml, write_scene

ROOT = Path(__file__).resolve().parents[2]
DEMOS = sorted((ROOT / "demos" / "scenes").glob("*.toml"))
KNOT = ROOT / "demos" / "scenes" / "meshes" / "knot.obj"
VASE = ROOT / "demos" / "scenes" / "meshes" / "vase.obj"

#: Every field away from its default, every light kind, all three mesh kinds.
EVERYTHING = Scene(
    camera=Camera(
        eye=(1.5, -2.25, 7.0),
        target=(0.1, 0.2, -0.3),
        up=(0.0, 0.0, 1.0),
        projection="orthographic",
        fov_deg=33.3,
        height=3.7,
        near=0.37,
        far=41.0,
    ),
    lights=(
        AmbientLight((0.1, 0.2, 0.3)),
        DirectionalLight((1.0, -2.0, 0.5), (0.7, 0.6, 0.5)),
        PointLight((3.0, 1.0, 2.0), (1.0, 0.9, 0.8), (1.0, 0.1, 0.01)),
        SpotLight((0.0, 5.0, 0.0), (0.0, -1.0, 0.1), 22.5, 7.0, 0.9, (1.0, 0.0, 0.02)),
    ),
    objects=(
        Object(
            MeshSpec("icosphere", (("radius", 0.8), ("subdivisions", 2))),
            Material((0.1, 0.0, 0.0), (0.6, 0.1, 0.1), 0.3, 12.5, "blinn", False),
            make_transform((1.0, 0.0, 0.0), (10.0, 20.0, 30.0), (1.0, 2.0, 0.5)),
            "angle",
            45.0,
            "ball",
        ),
        Object(
            MeshSpec(
                "triangles",
                (
                    ("colors", ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0, 1))),
                    ("indices", ((0, 1, 2),)),
                    ("positions", ((-1, -1, 0), (1.0, -1, 0), (0, 1.0, 0.1))),
                ),
            ),
            Material(vertex_colors=True),
            normals="uniform",
        ),
        Object(MeshSpec("file", (("file", "meshes/knot.obj"),)), name="knot"),
    ),
    shading=Shading("gouraud", "first_vertex", "screen", True),
    output=Output(width=40, height=30, background=(0.1, 0.05, 0.0), gamma=2.2),
    source="everything",
    base_dir=str(ROOT / "demos" / "scenes"),
)


def round_trip(scene: Scene, folder: Path) -> Scene:
    return load_scene(write_scene(scene, folder / "written.toml"))


@pytest.mark.parametrize("path", DEMOS, ids=[p.stem for p in DEMOS])
def test_every_demo_scene_round_trips(path, tmp_path):
    scene = load_scene(path)
    assert canonical(round_trip(scene, tmp_path)) == canonical(scene)


def test_every_field_round_trips(tmp_path):
    back = round_trip(EVERYTHING, tmp_path)
    assert canonical(back) == canonical(EVERYTHING)
    small = EVERYTHING.with_output(width=24, height=18)
    np.testing.assert_array_equal(
        reference.render(round_trip(small, tmp_path)).image,
        reference.render(small).image,
    )


def test_the_text_is_commented_toml(tmp_path):
    text = scene_to_toml(EVERYTHING, tmp_path, header=("made by a test",))
    assert text.startswith("# made by a test\n")
    doc = tomllib.loads(text)
    assert doc["lights"][3]["type"] == "spot" and doc["output"]["gamma"] == 2.2
    assert "# spot: from" in text and "I = I_a k_a" in text
    # Beside the file a mesh keeps a relative path; elsewhere it becomes absolute.
    here = scene_to_toml(EVERYTHING, ROOT / "demos" / "scenes")
    assert 'mesh = { file = "meshes/knot.obj" }' in here
    assert f'file = "{KNOT.as_posix()}"' in text


def test_no_lights_is_written_as_an_empty_list(tmp_path):
    dark = Scene(objects=(Object(MeshSpec("box", (("extents", (1.0, 1.0, 1.0)),))),))
    text = scene_to_toml(dark, tmp_path)
    assert "lights = []" in text
    with pytest.warns(UserWarning, match="no lights"):
        assert canonical(round_trip(dark, tmp_path)) == canonical(dark)


def test_default_scene_round_trips(tmp_path):
    scene = framing.default_scene(VASE, size=(64, 48))
    back = round_trip(scene, tmp_path)
    assert canonical(back) == canonical(scene)


def test_scene_command_loads_back_to_an_identical_render(tmp_path, capsys):
    toml = tmp_path / "sub" / "vase.toml"
    assert main(["scene", str(VASE), "-o", str(toml), "--size", "64x48"]) == 0
    text = toml.read_text()
    assert "key light" in text and "fill light" in text and "fit = true" in text
    direct = tmp_path / "direct.png"
    from_scene = tmp_path / "from_scene.png"
    assert main(["render", str(VASE), "-o", str(direct), "--size", "64x48"]) == 0
    assert main(["render", str(toml), "-o", str(from_scene)]) == 0
    assert direct.read_bytes() == from_scene.read_bytes()  # byte-identical PNG
    assert "warning" not in capsys.readouterr().err
    # Without -o the scene goes to stdout.
    assert main(["scene", str(VASE)]) == 0
    assert "[[objects]]" in capsys.readouterr().out


def test_save_scene_reproduces_the_render_with_overrides(tmp_path):
    png, used = tmp_path / "a.png", tmp_path / "used.toml"
    args = ["--shading", "gouraud", "--interpolation", "screen", "--size", "50x40"]
    argv = ["render", str(VASE), "-o", str(png), *args, "--save-scene", str(used)]
    assert main(argv) == 0
    scene = load_scene(used)
    assert scene.shading.mode == "gouraud" and scene.shading.interpolation == "screen"
    assert (scene.output.width, scene.output.height) == (50, 40)
    assert "--shading gouraud" in used.read_text().splitlines()[0]
    again = tmp_path / "b.png"
    assert main(["render", str(used), "-o", str(again)]) == 0
    assert png.read_bytes() == again.read_bytes()
    # A scene file with its own overrides, saved and rendered again.
    demo = ROOT / "demos" / "scenes" / "spheres.toml"
    used2, c, d = tmp_path / "u2.toml", tmp_path / "c.png", tmp_path / "d.png"
    argv = ["render", str(demo), "-o", str(c), "--size", "40x30", "--shading", "flat"]
    assert main([*argv, "--save-scene", str(used2)]) == 0
    assert main(["render", str(used2), "-o", str(d)]) == 0
    assert c.read_bytes() == d.read_bytes()
