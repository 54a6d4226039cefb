"""Gouraud vs Phong shading of a low-poly sphere whose highlight falls between vertices.

You should see three panels side by side, rendered by the GPU render pipeline (the
oracle when no adapter exists): the 80-face sphere of ``scenes/lowpoly_highlight.toml``
under Gouraud shading -- smooth but without any highlight, because the highlight's
normal is 20.9 degrees from every vertex normal and lighting is computed only at the
vertices -- then under Phong shading, with a small, sharp, round highlight right of
centre, and the difference image (|Phong - Gouraud| in linear RGB, times 2): a bright
spot where the highlight was lost, a crescent along the left limb, where Gouraud
smears the vertex colours across the terminator that Phong keeps sharp, and a faint
web of the mesh's edges, where interpolated colour and per-pixel lighting part ways.

``render(out_dir)`` writes ``gouraud_vs_phong.png`` and returns its path.
"""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import numpy as np

import gpu_shading
from gpu_shading import color

SCENE = Path(__file__).parent / "scenes" / "lowpoly_highlight.toml"
#: Gain of the difference panel (linear difference x GAIN, then the scene's gamma).
GAIN = 2.0


def _backend(requested: str) -> str:
    if requested != "auto":
        return requested
    try:
        from gpu_shading.gpu.device import get_gpu

        get_gpu()
        return "pipeline"
    except gpu_shading.DeviceError:
        return "reference"


def render(out_dir="out", backend: str = "auto") -> Path:
    """Render the three panels into ``out_dir/gouraud_vs_phong.png``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    backend = _backend(backend)
    scene = gpu_shading.load_scene(SCENE)
    gouraud = gpu_shading.render(scene, backend=backend, shading="gouraud")
    phong = gpu_shading.render(scene, backend=backend, shading="phong")
    diff = np.clip(np.abs(phong.linear - gouraud.linear) * GAIN, 0.0, 1.0)
    diff_img = color.apply_lut(diff, color.gamma_lut(scene.output.gamma))
    gap = np.full((gouraud.image.shape[0], 4, 3), 255, np.uint8)
    strip = np.concatenate([gouraud.image, gap, phong.image, gap, diff_img], axis=1)
    path = out / "gouraud_vs_phong.png"
    iio.imwrite(path, strip)
    cov = phong.gbuffer.coverage if phong.gbuffer is not None else slice(None)
    print(
        f"{backend}: peak linear intensity Gouraud "
        f"{gouraud.linear[..., 0][cov].max():.3f}, Phong "
        f"{phong.linear[..., 0][cov].max():.3f}"
    )
    return path


if __name__ == "__main__":
    print(render())
