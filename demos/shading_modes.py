"""Flat vs Gouraud vs Phong shading on a low-poly sphere (lecture 6.4).

You should see three copies of an 80-face sphere: flat shading shows every facet,
Gouraud is smooth but its highlight is dull and star-shaped, following the vertices,
and Phong shows a round, sharp highlight between the vertices.
"""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import numpy as np

import gpu_shading

SCENE = Path(__file__).parent / "scenes" / "lowpoly_sphere.toml"


def render(out_dir="out", backend: str = "reference") -> Path:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scene = gpu_shading.load_scene(SCENE)
    images = [
        gpu_shading.render(scene, backend=backend, shading=mode).image
        for mode in ("flat", "gouraud", "phong")
    ]
    gap = np.zeros((images[0].shape[0], 4, 3), np.uint8)
    strip = np.concatenate([images[0], gap, images[1], gap, images[2]], axis=1)
    path = out / "shading_modes.png"
    iio.imwrite(path, strip)
    return path


if __name__ == "__main__":
    print(render())
