"""A moving highlight: the 80-face sphere of ``scenes/lowpoly_highlight.toml`` turns
on a turntable in front of a fixed camera and light (``turn_lights``: camera and light
circle it together), flat, Gouraud and Phong side by side (lecture 6.4).

You should see, in ``moving_highlight.gif`` (48 frames, 7.5 degrees apart, looping)
and in the frame strip ``moving_highlight_strip.png`` (frames 4 to 9, left to right;
flat, Gouraud and Phong, top to bottom): at the top the facets, one colour each,
turning; in the middle Gouraud's highlight blinks -- a bright, star-shaped vertex
flare where the mirror direction passes a vertex normal (frames 5 and 9: up to level
240), nothing but a dull glow in between (about 170); at the bottom Phong's highlight
stays put on screen, round and at the same brightness (239-241 in every frame) while
the facets turn beneath it.

Every frame comes from one kept renderer (:func:`gpu_shading.animate.turntable`);
``gpu-shading render demos/scenes/lowpoly_highlight.toml --turntable 48 --compare
flat,gouraud,phong --turn-lights -o spin.gif`` writes the same animation.
"""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import numpy as np

import gpu_shading
from gpu_shading import animate

SCENE = Path(__file__).parent / "scenes" / "lowpoly_highlight.toml"
MODES = ("flat", "gouraud", "phong")
FRAMES = 48
#: The frames of the strip: consecutive, two Gouraud flares among them.
STRIP = range(4, 10)
#: One panel's size: three panels side by side.
SIZE = (160, 120)


def _backend(requested: str) -> str:
    if requested != "auto":
        return requested
    try:
        from gpu_shading.gpu.device import get_gpu

        get_gpu()
        return "compute"
    except gpu_shading.DeviceError:
        return "reference"


def frames(backend: str = "auto", n: int | None = None, size=None) -> np.ndarray:
    """The animation: uint8 [n, H, 3 W, 3] (default :data:`FRAMES`, :data:`SIZE`), the
    modes of :data:`MODES` left to right."""
    n, size = n or FRAMES, size or SIZE
    return animate.turntable(
        SCENE, n, backend=_backend(backend), modes=MODES, size=size, turn_lights=True
    )


def render(out_dir="out", backend: str = "auto") -> list[Path]:
    """Write ``moving_highlight.gif`` and ``moving_highlight_strip.png``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    f = frames(backend)
    gif = animate.write_animation(f, out / "moving_highlight.gif", fps=16)
    strip_path = out / "moving_highlight_strip.png"
    # One column per frame, one row per mode.
    W = f.shape[2] // len(MODES)
    rows = [
        np.concatenate([f[k, :, j * W : (j + 1) * W] for k in STRIP], axis=1)
        for j in range(len(MODES))
    ]
    iio.imwrite(strip_path, np.concatenate(rows, axis=0))
    return [gif, strip_path]


if __name__ == "__main__":
    for p in render():
        print(p)
