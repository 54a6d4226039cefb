"""Exact vs float32 visibility (``python -m benchmarks --visibility``, or
``python -m benchmarks.visibility``): what the exact raster rule buys in
agreement with the oracle and what it costs in time.

For each scene the compute backend renders with ``rule="exact"`` (float64 transform,
exact snapping, the fixed-point depth of raster rule 7) and ``rule="float32"`` (the
fallback: float32 transform, snapping and depth); each is compared with the oracle:
pixels whose triangle id differs, and the distribution of colour differences in
framebuffer levels (the 8-bit value before the gamma LUT). Then frame times, exact
and float32 interleaved (median of ``--frames`` after ``--warmup``, 8-bit readback
included), on the benchmark's ``dense`` and ``large`` scenes
(:func:`.bench.bench_scene`) and a coplanar stack.

Scenes: every demo scene, and generated ones written the way the issue measured them:
``coplanar2`` (two overlapping tilted planes), ``coplanar12`` (a stack of twelve),
``soup`` (200 random triangles), ``far`` (the soup 10^6 units from the origin),
``sphere5`` (an icosphere of 20,480 triangles at 256 x 256).
Cheap: about a minute on lavapipe with 2 cores.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from gpu_shading import color
from gpu_shading.backends import reference
from gpu_shading.mesh import prepare
from gpu_shading.scene import (
    AmbientLight,
    Camera,
    DirectionalLight,
    Material,
    MeshSpec,
    Object,
    Output,
    Scene,
    Shading,
)
from gpu_shading.scene.toml import load_scene

from . import ROOT, machine
from .timing import time_interleaved

RULES = ("exact", "float32")
DEMO_DIR = ROOT / "demos" / "scenes"


def triangle_mesh(p, faces) -> MeshSpec:
    """Inline triangles: positions float [N, 3], faces int [M, 3]."""
    return MeshSpec(
        "triangles",
        (
            ("indices", tuple(map(tuple, np.asarray(faces).tolist()))),
            ("positions", tuple(map(tuple, np.asarray(p, float).tolist()))),
        ),
    )


def id_scene(
    meshes,
    origin=(0.0, 0.0, 0.0),
    size=(320, 240),
    mode="flat",
    *,
    eye_offset=(0.3, 0.4, 4.0),
    ambient: float = 0.5,
    gamma="srgb",
) -> Scene:
    """Objects in distinct flat colours (an id difference shows as a colour
    difference), seen from ``origin + eye_offset`` looking at ``origin``."""
    o = np.asarray(origin, float)
    objs = tuple(
        Object(
            mesh=m,
            material=Material(
                ka=(0.1 + 0.8 * ((i * 37) % 11) / 11,) * 3, kd=(0.5,) * 3, ks=(0.0,) * 3
            ),
        )
        for i, m in enumerate(meshes)
    )
    return Scene(
        camera=Camera(eye=tuple(o + eye_offset), target=tuple(o), fov_deg=50),
        lights=(
            AmbientLight((ambient,) * 3),
            DirectionalLight((0.3, 0.5, 1.0), (0.5,) * 3),
        ),
        objects=objs,
        shading=Shading(mode=mode),
        output=Output(width=size[0], height=size[1], gamma=gamma),
    )


def coplanar_stack(n: int, seed: int = 0) -> Scene:
    """n quads of 2 x 8 triangles in one tilted plane, shifted and rotated in it."""
    rng = np.random.default_rng(seed)
    normal = np.array([0.35, -0.25, 1.0])
    normal /= np.linalg.norm(normal)
    u = np.cross(normal, [0.3, 1.0, 0.1])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    g = np.linspace(-1.2, 1.2, 5)
    gx, gy = np.meshgrid(g, g, indexing="ij")
    i, j = np.meshgrid(np.arange(4), np.arange(4), indexing="ij")
    a = (i * 5 + j).ravel()
    faces = np.concatenate(
        [np.stack([a, a + 5, a + 6], 1), np.stack([a, a + 6, a + 1], 1)]
    )
    meshes = []
    for _ in range(n):
        c, s = np.cos(rng.uniform(0, np.pi)), np.sin(rng.uniform(0, np.pi))
        ox, oy = rng.uniform(-0.6, 0.6, 2)
        x, y = c * gx - s * gy + ox, s * gx + c * gy + oy
        p = x.ravel()[:, None] * u + y.ravel()[:, None] * v
        meshes.append(triangle_mesh(p, faces))
    return id_scene(meshes)


def soup(n: int, origin=(0.0, 0.0, 0.0), seed: int = 1) -> Scene:
    """n random triangles in front of the camera (some crossing the near plane)."""
    rng = np.random.default_rng(seed)
    p = rng.uniform([-2, -2, -3], [2, 2, 4.5], (n, 3, 3)) + np.asarray(origin)
    return id_scene([triangle_mesh(t, [[0, 1, 2]]) for t in p], origin)


def sphere(subdivisions: int, size: int = 256) -> Scene:
    """A lit icosphere (20 4^s triangles), Phong, seen from off-axis."""
    return Scene(
        camera=Camera(eye=(0.2, 0.3, 3.0), fov_deg=40),
        lights=(AmbientLight((0.1,) * 3), DirectionalLight((1, 1, 1), (0.8,) * 3)),
        objects=(
            Object(
                mesh=MeshSpec(
                    "icosphere", (("radius", 1.0), ("subdivisions", subdivisions))
                )
            ),
        ),
        shading=Shading(mode="phong"),
        output=Output(width=size, height=size),
    )


def scenes() -> dict[str, Scene]:
    out = {p.stem: load_scene(p) for p in sorted(DEMO_DIR.glob("*.toml"))}
    out["coplanar2"] = coplanar_stack(2)
    out["coplanar12"] = coplanar_stack(12)
    out["soup"] = soup(200)
    out["far"] = soup(200, origin=(1e6, -2e6, 5e5))
    out["sphere5"] = sphere(5)
    return out


def agreement(scene: Scene, gpu=None) -> list[dict]:
    """One row per rule: pixels whose triangle id differs from the oracle's and the
    colour differences (framebuffer levels, largest channel) as {level: pixels}."""
    from gpu_shading.testing import ComputeProbe

    draw = prepare(scene)
    ref = reference.render(scene, draw)
    ref_levels = color.quantize(ref.linear).astype(np.int64)
    rows = []
    for rule in RULES:
        out = ComputeProbe(scene, draw, gpu=gpu, rule=rule).render()
        ids = int((out.gbuffer.triangle_id != ref.gbuffer.triangle_id).sum())
        d = np.abs(color.quantize(out.linear).astype(np.int64) - ref_levels).max(-1)
        hist = {int(k): int((d == k).sum()) for k in np.unique(d)}
        rows.append({"rule": rule, "id_pixels": ids, "levels": hist})
    return rows


def timings(frames: int, warmup: int, gpu=None) -> list[dict]:
    """Median frame times (ms) of the exact and float32 rules, interleaved."""
    from gpu_shading.backends.compute import Backend

    from .bench import bench_scene

    rows = []
    named = {
        "dense": bench_scene("dense"),
        "large": bench_scene("large"),
        "coplanar12": coplanar_stack(12),
    }
    for name, scene in named.items():
        draw = prepare(scene)
        fns = {}
        for rule in RULES:
            b = Backend(gpu, rule=rule)
            fns[rule] = lambda b=b, s=scene, d=draw: b.render(s, ("image",), draw=d)
        t = time_interleaved(fns, frames, warmup)
        med = {r: float(np.median(t[r]) * 1e3) for r in RULES}
        rows.append({"scene": name, "triangles": len(draw.faces), **med})
    return rows


def _fmt_levels(hist: dict) -> str:
    return ", ".join(f"{n:,} at {k}" for k, n in sorted(hist.items()))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m benchmarks --visibility", description=__doc__.split("\n\n")[0]
    )
    ap.add_argument("--frames", type=int, default=10)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--no-timing", action="store_true", help="agreement table only")
    ap.add_argument("--json", help="also write the rows to this file")
    args = ap.parse_args(argv)
    from gpu_shading.gpu.device import get_gpu

    gpu = get_gpu()
    print(machine.describe(gpu))
    head = "| scene | rule | pixels with another triangle | colour differences |"
    print("\n" + head + "\n|---|---|---|---|")
    result = {"agreement": {}, "timing": []}
    for name, scene in scenes().items():
        rows = agreement(scene, gpu)
        result["agreement"][name] = rows
        for r in rows:
            levels = _fmt_levels(r["levels"])
            print(f"| {name} | {r['rule']} | {r['id_pixels']:,} | {levels} |")
    if not args.no_timing:
        print("\n| scene | triangles | exact | float32 | exact / float32 |")
        print("|---|---|---|---|---|")
        for r in timings(args.frames, args.warmup, gpu):
            result["timing"].append(r)
            e, f = r["exact"], r["float32"]
            n = f"{r['triangles']:,}"
            print(f"| {r['scene']} | {n} | {e:.1f} ms | {f:.1f} ms | {e / f:.2f}x |")
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
