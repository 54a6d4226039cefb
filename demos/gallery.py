"""Render the demo gallery into ``out/`` (what ``make demo`` runs).

Every scene in ``demos/scenes`` and ``demos/models`` (files from other tools: the
Cornell box from its OBJ + MTL, a glTF still life) is rendered with the chosen
backend, then every demo module listed in :data:`DEMOS` writes its own figures. At the
end ``out/gallery.png`` tiles a selection of them. You should see spheres, cylinders,
a knot, light types, the Cornell box's red and green walls, and the shading modes side
by side.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys
import time
from pathlib import Path

import imageio.v3 as iio
import numpy as np

import gpu_shading
from gpu_shading.api import resolve_backend
from gpu_shading.cli import save_result

SCENES = Path(__file__).parent / "scenes"
#: Scenes of files nobody here wrote (demos/models/README.md: sources, licences).
MODELS = Path(__file__).parent / "models"
#: demo modules with a ``render(out_dir)`` function, in gallery order
DEMOS = [
    "demos.shading_modes",
    "demos.gouraud_vs_phong",
    "demos.color_demos",
    "demos.color_solids",
    "demos.mach_bands",
    "demos.brdf_lobes",
    "demos.moving_highlight",
]
TILES = [
    "material_grid.png",
    "light_types.png",
    "shading_modes.png",
    "crease_cylinder.png",
    "knot_file.png",
    "cornell_box.png",
    "still_life.png",
]


def tile(paths: list[Path], height: int = 256) -> np.ndarray:
    row = []
    for p in paths:
        img = iio.imread(p)[..., :3]
        # nearest-neighbour resize to a common height
        h, w = img.shape[:2]
        ys = (np.arange(height) * h / height).astype(int)
        xs = (np.arange(int(w * height / h)) * h / height).astype(int)
        row.append(img[ys][:, xs])
        row.append(np.zeros((height, 6, 3), np.uint8))
    return np.concatenate(row[:-1], axis=1)


def render(out_dir="out", backend: str = "auto") -> list[Path]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    backend = resolve_backend(backend)
    written = []
    for scene_path in [*sorted(SCENES.glob("*.toml")), *sorted(MODELS.glob("*.toml"))]:
        t0 = time.perf_counter()
        result = gpu_shading.render(scene_path, backend=backend)
        path = out / f"{scene_path.stem}.png"
        save_result(result, path)
        written.append(path)
        print(f"{path}  ({backend}, {(time.perf_counter() - t0) * 1000:.0f} ms)")
    for name in DEMOS:
        if importlib.util.find_spec(name) is None:
            continue
        mod = importlib.import_module(name)
        t0 = time.perf_counter()
        res = mod.render(out)
        paths = res if isinstance(res, list) else [res]
        written.extend(Path(p) for p in paths)
        for p in paths:
            print(f"{p}  ({name}, {(time.perf_counter() - t0) * 1000:.0f} ms)")
    tiles = [out / t for t in TILES if (out / t).exists()]
    if tiles:
        iio.imwrite(out / "gallery.png", tile(tiles))
        written.append(out / "gallery.png")
        print(out / "gallery.png")
    return written


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", default="out")
    p.add_argument(
        "--backend",
        default="auto",
        choices=["auto", "reference", "pipeline", "compute"],
    )
    args = p.parse_args(argv)
    render(args.out, args.backend)
    return 0


if __name__ == "__main__":
    sys.exit(main())
