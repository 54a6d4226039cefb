"""A background-only render warns, naming its cause; a normal render stays quiet."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

from gpu_shading import framing, render
from gpu_shading.cli import main
from gpu_shading.diagnose import (
    BackgroundOnlyWarning,
    InsideOutWarning,
    background_only_cause,
    signed_volume,
    warn_if_background_only,
)
from gpu_shading.frame import RenderResult

from support.diagnose_cases import (
    AWAY,
    CAUSES,
    scene_with,
)


@pytest.mark.parametrize("name", sorted(CAUSES))
def test_each_cause_is_named(name):
    scene, words = CAUSES[name]
    cause = background_only_cause(scene)
    assert cause is not None and words in cause, cause
    with pytest.warns(BackgroundOnlyWarning, match="background only") as record:
        result = render(scene)
    assert not result.gbuffer.coverage.any()
    assert words in str(record[0].message)


def test_a_visible_object_is_quiet():
    scene = scene_with()
    assert background_only_cause(scene) is None
    with warnings.catch_warnings():
        warnings.simplefilter("error", BackgroundOnlyWarning)
        render(scene)
    # Back faces in view without culling are drawn: nothing to say.
    assert background_only_cause(scene_with(AWAY)) is None


def test_without_a_gbuffer_the_image_decides():
    scene, _ = CAUSES["behind"]
    with pytest.warns(BackgroundOnlyWarning):
        blank = render(scene)
    no_gb = RenderResult(blank.linear, blank.image, None, blank.backend)
    with pytest.warns(BackgroundOnlyWarning):
        assert warn_if_background_only(scene, no_gb)
    drawn = render(scene_with())
    assert (
        warn_if_background_only(
            scene_with(), RenderResult(drawn.linear, drawn.image, None, drawn.backend)
        )
        is None
    )
    # An object as dark as the background is still an object: the geometry says so.
    black = RenderResult(None, np.zeros_like(drawn.image), None, drawn.backend)
    dark = dataclasses.replace(scene_with(), lights=())
    assert warn_if_background_only(dark, black) is None


def test_cli_prints_one_warning_line(tmp_path, capsys):
    scene = tmp_path / "away.toml"
    scene.write_text(
        "[output]\nsize = [16, 16]\n[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 10]\n"
        '[[lights]]\ntype = "ambient"\n'
        '[[objects]]\nmesh = { primitive = "box" }\n'
    )
    assert main(["render", str(scene), "-o", str(tmp_path / "a.png")]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("warning: ") and "behind the camera" in err[0]
    assert "fit = true" in err[0]


def test_inside_out_closed_meshes_warn_when_framed(tmp_path, capsys):
    import trimesh

    box = trimesh.creation.box()
    assert signed_volume(box.vertices, box.faces) == pytest.approx(1.0)
    box.invert()
    assert signed_volume(box.vertices, box.faces) == pytest.approx(-1.0)
    # Far from the origin the volume is summed about the mesh, not the origin.
    small = trimesh.creation.icosphere(subdivisions=3)
    small.apply_scale(1e-3)
    small.apply_translation((1e4, -3e3, 5e3))
    v = signed_volume(small.vertices, small.faces)
    assert v == pytest.approx(small.volume, rel=1e-6) and v > 0
    # Open meshes have no inside: no volume, no warning.
    assert signed_volume(box.vertices, box.faces[:-1]) is None
    for fmt in ("obj", "stl"):  # STL repeats the vertices of every face
        path = tmp_path / f"inverted.{fmt}"
        box.export(path)
        with pytest.warns(InsideOutWarning, match=r"inverted\.\w+\): a closed mesh"):
            framing.default_scene(path, size=(16, 16))
    assert (
        main(["render", str(path), "-o", str(tmp_path / "i.png"), "--size", "16x16"])
        == 0
    )
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "wound inside out (signed volume -1 < 0)" in err[0]
