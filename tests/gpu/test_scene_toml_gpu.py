"""A scene written back on the GPU backends renders the same image."""

from __future__ import annotations

import imageio.v3 as iio
import numpy as np

from gpu_shading import framing, render
from gpu_shading.cli import main
from gpu_shading.mesh import prepare
from gpu_shading.scene.toml import load_scene

from support import ROOT

VASE = ROOT / "demos" / "scenes" / "meshes" / "vase.obj"


def test_save_scene_on_the_gpu(gpu, tmp_path):
    png, used, again = tmp_path / "a.png", tmp_path / "used.toml", tmp_path / "b.png"
    argv = ["render", str(VASE), "-o", str(png), "--size", "48x48"]
    assert main([*argv, "--backend", "compute", "--save-scene", str(used)]) == 0
    assert main(["render", str(used), "-o", str(again), "--backend", "compute"]) == 0
    assert iio.imread(png).tobytes() == iio.imread(again).tobytes()
    scene = load_scene(used)
    np.testing.assert_array_equal(
        render(scene, backend="compute").image,
        render(framing.default_scene(VASE, size=(48, 48)), backend="compute").image,
    )
    assert prepare(scene).n_faces > 0
