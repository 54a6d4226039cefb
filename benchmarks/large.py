"""Large meshes: time to first image from the file, warm frame and peak memory, per
size and backend, with PyVista's same figures in the same run
(``python -m benchmarks --large``).

The meshes: a scanned-style blob of 69,120 triangles (:func:`benchmarks.speed.
scanned_mesh`; the Stanford bunny's 69,451 are not reachable from a machine without
internet, and ``--base FILE`` takes it, or any mesh, where it is) subdivided by
trimesh's midpoint subdivision, each level four times the last: 69k, 276k, 1.1M,
4.4M, 17.7M triangles, written as binary PLY by trimesh's exporter, in the order
the grid and the subdivision leave them (a reconstruction's marching order is as
coherent; a random order slows every pass over the faces: PyVista's first image of
the 1.1M mesh took 8.6 s shuffled and 3.1 s in this order, in one run).

Per size, each in a fresh process:

* **first image** -- ``gpu-shading render MESH.ply -o out.png --backend B --size S``
  (the mesh file given alone: its default scene), process start to PNG, and the
  process's peak resident memory in bytes per triangle; PyVista: a script that reads
  the file (``pyvista.read``), adds it with smooth shading (VTK's normals, split at
  30 degrees as ours), renders off screen without anti-aliasing and saves the PNG.
* **warm frame** -- the median of ``--frames`` frames after 2 warm-up ones of the
  same scene on a kept renderer, readback included; PyVista: ``plotter.render()``
  plus the colour buffer's readback, one sample per pixel.

The table opens with the CPU model and the adapter. Run ``--sizes 69k,276k,1.1M``
for a quick look; 17.7M needs ~10 GB and minutes per row.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .machine import compile_bytecode, describe_here
from .speed import scanned_mesh

#: Size label -> subdivision levels over the base mesh.
SIZES = {"69k": 0, "276k": 1, "1.1M": 2, "4.4M": 3, "17.7M": 4}
BASE_GRID = (193, 180)  # rows, cols of scanned_mesh: 2 * 180 * 192 = 69,120 faces


def base_mesh(path: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The level-0 mesh: ``path`` read by trimesh, or the scanned-style blob."""
    if path:
        import trimesh

        m = trimesh.load(path, force="mesh", process=False)
        return np.asarray(m.vertices, np.float64), np.asarray(m.faces, np.int64)
    return scanned_mesh(*BASE_GRID, shuffle=False)


def mesh_file(folder: Path, label: str, base: str | None = None) -> Path:
    """The mesh of size ``label`` as a binary PLY in ``folder`` (made once)."""
    import trimesh

    stem = Path(base).stem if base else "scan"
    path = folder / f"{stem}_{label}.ply"
    if path.exists():
        return path
    pos, faces = base_mesh(base)
    for _ in range(SIZES[label]):
        pos, faces = trimesh.remesh.subdivide(pos, faces)
    m = trimesh.Trimesh(pos.astype(np.float32), faces, process=False)
    path.write_bytes(trimesh.exchange.ply.export_ply(m, encoding="binary"))
    return path


def _child(code: str, timeout: float) -> dict:
    """Run ``code`` in a fresh interpreter; it prints one JSON line last. Adds the
    wall time from process start and the peak resident memory (bytes)."""
    t0 = time.perf_counter()
    env = {**os.environ}
    p = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        tail = (p.stderr or p.stdout).strip().splitlines()[-1:] or ["?"]
        return {"error": tail[0][:300], "wall_s": wall}
    out = json.loads(p.stdout.strip().splitlines()[-1])
    out["wall_s"] = wall
    return out


_PEAK = (
    "import resource, json, sys;"
    "peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024;"
)


def first_image_ours(mesh: Path, backend: str, size: int, png: Path, timeout: float):
    code = (
        "import sys, warnings; warnings.simplefilter('ignore');"
        "from gpu_shading.cli import main;"
        f"rc = main(['render', {str(mesh)!r}, '-o', {str(png)!r}, '--backend', "
        f"{backend!r}, '--size', '{size}x{size}']);"
        + _PEAK
        + "print(json.dumps({'rc': rc, 'peak': peak}))"
    )
    return _child(code, timeout)


_WARM_OURS = """
import json, statistics, time, warnings
warnings.simplefilter("ignore")
import gpu_shading
r = gpu_shading.Renderer({backend!r})
scene = gpu_shading.api.effective_scene({mesh!r}, size=({size}, {size}))
r.render(scene)
r.render(scene)
ts = []
for _ in range({frames}):
    t = time.perf_counter()
    r.render(scene)
    ts.append(time.perf_counter() - t)
print(json.dumps({{"frame_s": statistics.median(ts)}}))
"""


def warm_frame_ours(mesh: Path, backend: str, size: int, frames: int, timeout: float):
    code = _WARM_OURS.format(backend=backend, mesh=str(mesh), size=size, frames=frames)
    return _child(code, timeout)


_PYVISTA_SETUP = """
import json, resource, statistics, time
import pyvista as pv
mesh = pv.read({mesh!r})
pl = pv.Plotter(off_screen=True, window_size=[{size}, {size}])
pl.disable_anti_aliasing()
pl.set_background((0.02, 0.02, 0.025))
pl.add_mesh(mesh, color=(0.6, 0.6, 0.6), smooth_shading=True, split_sharp_edges=True,
            feature_angle=30.0, specular=0.4, specular_power=32)
pl.camera_position = "iso"
"""


def first_image_pyvista(mesh: Path, size: int, png: Path, timeout: float):
    code = (
        _PYVISTA_SETUP.format(mesh=str(mesh), size=size)
        + f"pl.screenshot({str(png)!r})\n"
        + _PEAK.replace(";", "\n")
        + "print(json.dumps({'rc': 0, 'peak': peak}))\n"
    )
    return _child(code, timeout)


def warm_frame_pyvista(mesh: Path, size: int, frames: int, timeout: float):
    code = (
        _PYVISTA_SETUP.format(mesh=str(mesh), size=size)
        + "pl.show(auto_close=False)\n"
        + "for _ in range(2):\n    pl.render(); pl.image\n"
        + "ts = []\n"
        + f"for _ in range({frames}):\n"
        + "    t = time.perf_counter(); pl.render(); pl.image\n"
        + "    ts.append(time.perf_counter() - t)\n"
        + "print(json.dumps({'frame_s': statistics.median(ts)}))\n"
    )
    return _child(code, timeout)


def triangles(path: Path) -> int:
    """The face count in a PLY header."""
    with open(path, "rb") as f:
        for raw in f:
            line = raw.decode("ascii", "replace").strip()
            if line.startswith("element face"):
                return int(line.split()[2])
            if line == "end_header":
                break
    return 0


def run(args) -> list[dict]:
    print(compile_bytecode())
    folder = Path(args.meshes or tempfile.mkdtemp(prefix="gpu-shading-large-"))
    folder.mkdir(parents=True, exist_ok=True)
    backends = [b for b in args.large_backends.split(",") if b]
    rows = []
    for label in [s for s in args.sizes.split(",") if s]:
        if label not in SIZES:
            raise SystemExit(f"--sizes: {label!r} is not one of {', '.join(SIZES)}")
        t0 = time.perf_counter()
        mesh = mesh_file(folder, label, args.base)
        made = time.perf_counter() - t0
        n = triangles(mesh)
        print(f"{mesh.name}: {n:,} triangles ({made:.1f} s to make)", flush=True)
        for who in [*backends, *(["pyvista"] if not args.no_peer else [])]:
            png = folder / f"{mesh.stem}_{who}.png"
            if who == "pyvista":
                first = first_image_pyvista(mesh, args.size, png, args.timeout)
                warm = warm_frame_pyvista(mesh, args.size, args.frames, args.timeout)
            else:
                first = first_image_ours(mesh, who, args.size, png, args.timeout)
                warm = warm_frame_ours(mesh, who, args.size, args.frames, args.timeout)
            row = {
                "size": label,
                "triangles": n,
                "who": who,
                "first_image_s": None if "error" in first else first["wall_s"],
                "peak_bytes_per_triangle": (
                    None if "error" in first else first["peak"] / n
                ),
                "warm_frame_ms": None if "error" in warm else 1e3 * warm["frame_s"],
                "error": first.get("error") or warm.get("error"),
            }
            rows.append(row)
            _print_row(row)
    return rows


def _print_row(r: dict) -> None:
    def f(v, fmt):
        return "-" if v is None else format(v, fmt)

    print(
        f"  {r['who']:8s} first image {f(r['first_image_s'], '7.2f')} s   "
        f"peak {f(r['peak_bytes_per_triangle'], '6.0f')} B/triangle   "
        f"warm frame {f(r['warm_frame_ms'], '8.1f')} ms"
        + (f"   error: {r['error']}" if r["error"] else ""),
        flush=True,
    )


def _ratios(rows: list[dict]) -> None:
    """Ours against PyVista per size: first image, memory, warm frame."""
    by = {(r["size"], r["who"]): r for r in rows}
    for size in dict.fromkeys(r["size"] for r in rows):
        pv = by.get((size, "pyvista"))
        if pv is None or pv["error"]:
            continue
        for (s, who), r in by.items():
            if s != size or who == "pyvista" or r["error"]:
                continue
            print(
                f"{size:6s} {who:8s} vs PyVista: first image "
                f"{r['first_image_s'] / pv['first_image_s']:.2f}x, memory "
                f"{r['peak_bytes_per_triangle'] / pv['peak_bytes_per_triangle']:.2f}x, "
                f"warm frame {pv['warm_frame_ms'] / r['warm_frame_ms']:.2f}x faster"
            )


def main(argv=None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m benchmarks --large", description=__doc__.split("\n\n")[0]
    )
    p.add_argument("--sizes", default="69k,276k,1.1M,4.4M", help=", ".join(SIZES))
    p.add_argument("--large-backends", default="compute,pipeline")
    p.add_argument("--size", type=int, default=1024, help="image side (px)")
    p.add_argument("--frames", type=int, default=5, help="warm frames timed")
    p.add_argument("--base", help="a mesh file to subdivide instead of the blob")
    p.add_argument("--meshes", help="folder for the generated meshes (kept)")
    p.add_argument("--no-peer", action="store_true", help="skip PyVista")
    p.add_argument("--timeout", type=float, default=900.0, help="per process (s)")
    p.add_argument("--json", help="also write the rows here")
    args = p.parse_args(argv)
    print(describe_here())
    print(f"peak memory: ru_maxrss of each process; {resource.getpagesize()} B pages")
    rows = run(args)
    _ratios(rows)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
    return 0
