"""Compute-backend frame time against mesh size (icospheres), measured.

    GPU_SHADING_ADAPTER=cpu .venv/bin/python scripts/mesh_scaling.py \
        [--subdivisions 7 8 9] [--size 512] [--frames 7] [--warmup 2] [--json OUT]
        [--limits BYTES ...]

One directional light and an ambient one, Phong, a unit icosphere seen from (0, 0, 3),
``size`` x ``size`` pixels. Per mesh: the renderer is built once (upload, chunk plan,
pipelines), ``warmup`` frames are rendered and dropped, then the median of ``frames``
frames (``ComputeRenderer.render(linear=False, gbuffer=False)``: the packed RGBA8
image read back, timings["frame"]). Prints triangles, chunks, the median and min frame
time, the time per million triangles, and the growth exponent
``log(t_b / t_a) / log(n_b / n_a)`` between consecutive sizes (1 = linear).

``--limits``: also render each mesh with the device's storage-binding limit lowered to
each of these byte counts (``Gpu.with_limits``), i.e. split into more chunks -- the
cost of splitting on the same mesh.

Icosphere subdivisions 9 (5,242,880 triangles) needs about 3 GB of host memory and
builds in about a minute on lavapipe.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

from gpu_shading.backends import compute
from gpu_shading.gpu.device import get_gpu
from gpu_shading.mesh import prepare
from gpu_shading.scene import (
    AmbientLight,
    Camera,
    DirectionalLight,
    MeshSpec,
    Object,
    Output,
    Scene,
    Shading,
)


def sphere_scene(subdivisions: int, size: int) -> Scene:
    mesh = MeshSpec("icosphere", (("radius", 1.0), ("subdivisions", subdivisions)))
    return Scene(
        camera=Camera(eye=(0.0, 0.0, 3.0)),
        lights=(AmbientLight(), DirectionalLight()),
        objects=(Object(mesh),),
        shading=Shading(mode="phong"),
        output=Output(width=size, height=size),
    )


def measure(
    subdivisions: int, size: int, frames: int, warmup: int, limit: int | None = None
) -> dict:
    scene = sphere_scene(subdivisions, size)
    t0 = time.perf_counter()
    draw = prepare(scene)
    t1 = time.perf_counter()
    gpu = get_gpu()
    if limit is not None:
        gpu = gpu.with_limits({"max-storage-buffer-binding-size": limit})
    r = compute.ComputeRenderer(scene, draw, gpu=gpu)
    for _ in range(warmup):
        r.render(linear=False, gbuffer=False)
    t2 = time.perf_counter()
    times = [
        r.render(linear=False, gbuffer=False).timings["frame"] for _ in range(frames)
    ]
    image = r.render(linear=False, gbuffer=False).image
    return {
        "subdivisions": subdivisions,
        "triangles": draw.n_faces,
        "vertices": len(draw.positions),
        "chunks": len(getattr(r.stage, "chunks", [r.stage])),
        "limit": int(gpu.limits["max-storage-buffer-binding-size"]),
        "size": size,
        "prepare_s": t1 - t0,
        "build_and_warmup_s": t2 - t1,
        "frame_median_ms": 1e3 * float(np.median(times)),
        "frame_min_ms": 1e3 * float(np.min(times)),
        "frames_ms": [1e3 * t for t in times],
        "image_mean": float(image.mean()),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--subdivisions", type=int, nargs="+", default=[7, 8, 9])
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--frames", type=int, default=7)
    ap.add_argument("--warmup", type=int, default=2)
    ap.add_argument("--json")
    ap.add_argument("--limits", type=int, nargs="*", default=[])
    a = ap.parse_args(argv)
    rows = []
    print(f"{'subdiv':>6} {'triangles':>10} {'chunks':>6} {'median':>10} {'min':>10} "
          f"{'ms / M tri':>10} {'exponent':>8}")  # fmt: skip
    for s in a.subdivisions:
        row = measure(s, a.size, a.frames, a.warmup)
        if rows:
            p = rows[-1]
            row["exponent"] = math.log(
                row["frame_median_ms"] / p["frame_median_ms"]
            ) / math.log(row["triangles"] / p["triangles"])
        rows.append(row)
        exp = f"{row['exponent']:8.3f}" if "exponent" in row else " " * 8
        print(
            f"{s:6d} {row['triangles']:10d} {row['chunks']:6d} "
            f"{row['frame_median_ms']:8.1f}ms {row['frame_min_ms']:8.1f}ms "
            f"{row['frame_median_ms'] / (row['triangles'] / 1e6):10.1f} {exp}",
            flush=True,
        )
    for s in a.subdivisions:
        for limit in a.limits:
            row = measure(s, a.size, a.frames, a.warmup, limit)
            rows.append(row)
            print(
                f"{s:6d} {row['triangles']:10d} {row['chunks']:6d} "
                f"{row['frame_median_ms']:8.1f}ms {row['frame_min_ms']:8.1f}ms "
                f"{row['frame_median_ms'] / (row['triangles'] / 1e6):10.1f} "
                f"  limit {limit}",
                flush=True,
            )
    if len(a.subdivisions) >= 2:
        a0, b0 = rows[len(a.subdivisions) - 2], rows[len(a.subdivisions) - 1]
        e = math.log(b0["frame_median_ms"] / a0["frame_median_ms"]) / math.log(
            b0["triangles"] / a0["triangles"]
        )
        print(f"exponent {a0['triangles']} -> {b0['triangles']}: {e:.3f}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
