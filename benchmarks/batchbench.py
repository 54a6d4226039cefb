"""Batches: items per second of ``gpu-shading batch`` against a shell loop over
``gpu-shading render`` and a PyVista loop that reuses one off-screen ``Plotter``,
in the same run (``python -m benchmarks --batch``).

The collection fetches nothing: the repository's own mesh files (``demos/models``,
``demos/scenes/meshes``) plus variants written by trimesh's exporters (boxes,
spheres, cylinders, tori, cones and capsules of random proportions, as OBJ, PLY, STL
and GLB), at least ``--items`` files; or a folder the user passes (``--folder``).
256 x 256 thumbnails. Each side renders every item; the shell loop a
``--loop-items`` subset (it costs a process per item), its rate the subset's. The
batch runs with 1 and 2 workers (worker start-up included: a fresh pool each time).
The table opens with the CPU model and the adapter.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .machine import compile_bytecode, describe_here

ROOT = Path(__file__).resolve().parents[1]
PYVISTA = "PyVista loop, one Plotter"
MESH_SUFFIXES = (".obj", ".ply", ".stl", ".glb", ".gltf", ".off")


def collection(folder: Path, items: int = 120, seed: int = 3) -> list[Path]:
    """At least ``items`` mesh files in ``folder``: the repository's, then trimesh
    primitives of random proportions written by trimesh's exporters."""
    import trimesh

    folder.mkdir(parents=True, exist_ok=True)
    files = []
    for src in sorted((ROOT / "demos").rglob("*")):
        if src.suffix.lower() in MESH_SUFFIXES and src.is_file():
            dst = folder / f"repo_{src.parent.name}_{src.name}"
            shutil.copy(src, dst)
            for mtl in src.parent.glob("*.mtl"):
                shutil.copy(mtl, folder / mtl.name)
            files.append(dst)
    rng = np.random.default_rng(seed)
    makers = [
        lambda: trimesh.creation.box(rng.uniform(0.3, 2.0, 3)),
        lambda: trimesh.creation.icosphere(
            int(rng.integers(1, 5)), rng.uniform(0.5, 2)
        ),
        lambda: trimesh.creation.cylinder(rng.uniform(0.2, 1), rng.uniform(0.5, 3),
                                          sections=int(rng.integers(8, 64))),
        lambda: trimesh.creation.torus(1.0, rng.uniform(0.1, 0.5),
                                       int(rng.integers(16, 64)),
                                       int(rng.integers(8, 32))),
        lambda: trimesh.creation.cone(rng.uniform(0.3, 1), rng.uniform(0.5, 2),
                                      sections=int(rng.integers(8, 64))),
        lambda: trimesh.creation.capsule(rng.uniform(0.5, 2), rng.uniform(0.2, 0.8)),
    ]  # fmt: skip
    kinds = ("obj", "ply", "stl", "glb")
    k = 0
    while len(files) < items:
        mesh = makers[k % len(makers)]()
        kind = kinds[(k // len(makers)) % len(kinds)]
        path = folder / f"gen_{k:03d}.{kind}"
        mesh.export(path)
        files.append(path)
        k += 1
    return files


def shell_loop(files: list[Path], out: Path) -> float:
    """Seconds for ``gpu-shading render FILE -o out.png --size 256x256``, one
    process per file."""
    out.mkdir(parents=True, exist_ok=True)
    exe = [sys.executable, "-m", "gpu_shading.cli", "render"]
    t0 = time.perf_counter()
    for f in files:
        subprocess.run([*exe, str(f), "-o", str(out / f"{f.stem}.png"), "--size",
                        "256x256"], capture_output=True)  # fmt: skip
    return time.perf_counter() - t0


def steady_rate(stamps: list[float]) -> float:
    """Items per second after the first quarter of the results (start-up, the
    workers' devices and pipelines, left out): the rate a long batch runs at."""
    k = len(stamps) // 4
    if len(stamps) - k < 2 or stamps[-1] <= stamps[k]:
        return float("nan")
    return (len(stamps) - 1 - k) / (stamps[-1] - stamps[k])


def ours(files: list[Path], out: Path, workers: int) -> tuple[float, int, float]:
    """Seconds for the batch with ``workers`` processes (a fresh pool), the number
    of items it rendered ok, and its steady rate; in a fresh process, as the
    command is run."""
    code = (
        "import json, sys, time, warnings; warnings.simplefilter('ignore');"
        "t = time.perf_counter();"
        "from gpu_shading import batch;"
        f"items = batch.collect({[str(f) for f in files]!r}, size=(256, 256));"
        "stamps, ok = [], 0\n"
        "if __name__ == '__main__':\n"
        f"    for r in batch.iter_results(items, {str(out)!r}, workers={workers}):\n"
        "        stamps.append(time.perf_counter() - t); ok += r.status == 'ok'\n"
        "    print(json.dumps([time.perf_counter() - t, ok, stamps]))"
    )
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode:
        raise RuntimeError(p.stderr[-2000:])
    _, ok, stamps = json.loads(p.stdout.strip().splitlines()[-1])
    return wall, ok, steady_rate(stamps)


_PYVISTA = """
import json, sys, time
t = time.perf_counter()
import pyvista as pv
files = {files!r}
pl = pv.Plotter(off_screen=True, window_size=[256, 256])
pl.disable_anti_aliasing()
ok, stamps = 0, []
for f in files:
    try:
        mesh = pv.read(f)
    except Exception:
        continue
    pl.clear()
    pl.add_mesh(mesh, color=(0.6, 0.6, 0.6), smooth_shading=True,
                split_sharp_edges=True, feature_angle=30.0)
    pl.reset_camera()
    pl.screenshot({out!r} + "/" + str(ok) + ".png")
    ok += 1
    stamps.append(time.perf_counter() - t)
print(json.dumps([time.perf_counter() - t, ok, stamps]))
"""


def pyvista_loop(files: list[Path], out: Path) -> tuple[float, int, float] | None:
    """Seconds for one PyVista Plotter reused over every file (``pv.read``, smooth
    shading split at 30 degrees, no anti-aliasing, a screenshot), the files it
    rendered and its steady rate; None without PyVista."""
    out.mkdir(parents=True, exist_ok=True)
    code = _PYVISTA.format(files=[str(f) for f in files], out=str(out))
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode:
        return None
    _, ok, stamps = json.loads(p.stdout.strip().splitlines()[-1])
    return wall, ok, steady_rate(stamps)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m benchmarks --batch", description=__doc__.split("\n\n")[0]
    )
    p.add_argument("--items", type=int, default=120, help="files in the collection")
    p.add_argument("--loop-items", type=int, default=24, help="the shell loop's subset")
    p.add_argument("--folder", help="a folder of mesh files to use instead")
    p.add_argument("--json", help="also write the figures here")
    args = p.parse_args(argv)
    print(describe_here())
    print(compile_bytecode())
    tmp = Path(tempfile.mkdtemp(prefix="gpu-shading-batchbench-"))
    if args.folder:
        files = sorted(f for f in Path(args.folder).rglob("*")
                       if f.suffix.lower() in MESH_SUFFIXES)  # fmt: skip
    else:
        files = collection(tmp / "in", args.items)
    print(f"{len(files)} mesh files, 256 x 256 thumbnails")
    rows = {}
    sub = files[: args.loop_items]
    t = shell_loop(sub, tmp / "loop")
    rows["shell loop"] = {"items": len(sub), "seconds": t, "rate": len(sub) / t,
                          "steady": len(sub) / t}  # fmt: skip
    for w in (1, 2):
        t, ok, steady = ours(files, tmp / f"batch{w}", w)
        rows[f"batch, {w} worker{'s' * (w > 1)}"] = dict(
            items=ok, seconds=t, rate=len(files) / t, steady=steady
        )
    pv = pyvista_loop(files, tmp / "pyvista")
    if pv is not None:
        rows[PYVISTA] = dict(
            items=pv[1], seconds=pv[0], rate=pv[1] / pv[0], steady=pv[2]
        )
    # items/s: of the whole run, as a user waits for it (interpreter, imports and
    # workers included); steady: after the first quarter of the items.
    print(f"{'':28s} {'items':>6s} {'seconds':>8s} {'items/s':>8s} {'steady':>8s}")
    for name, r in rows.items():
        print(f"{name:28s} {r['items']:6d} {r['seconds']:8.1f} {r['rate']:8.2f} "
              f"{r['steady']:8.2f}")  # fmt: skip
    one, two = rows["batch, 1 worker"], rows["batch, 2 workers"]
    for key, what in (("rate", "whole run"), ("steady", "steady")):
        line = f"{what}: batch (2 workers) / shell loop "
        line += f"{two[key] / rows['shell loop']['rate']:.1f}x"
        if pv is not None:
            line += f", / PyVista loop {two[key] / rows[PYVISTA][key]:.2f}x"
        line += f"; 2 workers / 1 worker {two[key] / one[key]:.2f}x"
        print(line)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
    shutil.rmtree(tmp, ignore_errors=True)
    return 0
