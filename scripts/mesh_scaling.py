"""Compute-backend frame time against mesh size (icospheres), measured.

    GPU_SHADING_ADAPTER=cpu .venv/bin/python scripts/mesh_scaling.py \
        [--subdivisions 7 8 9] [--size 512] [--frames 7] [--warmup 2] [--json OUT]
        [--limits BYTES ...]

The studies' sphere scene (:func:`benchmarks.scenes.sphere_scene`: a unit
icosphere seen from (0, 0, 3.2), ambient + point + directional light), Phong,
``size`` x ``size`` pixels. Per mesh: the renderer is built once (upload, chunk plan,
pipelines), ``warmup`` frames are rendered and dropped, then the median of ``frames``
frames (``ComputeProbe.render(linear=False, gbuffer=False)``: the packed RGBA8
image read back, timings["frame"]). Prints triangles, chunks, the median and min frame
time, the time per million triangles, and the growth exponent
``log(t_b / t_a) / log(n_b / n_a)`` between consecutive sizes (1 = linear).

``--limits``: also render each mesh with the device's storage-binding limit lowered to
each of these byte counts (``Gpu.with_limits``), i.e. split into more chunks -- the
cost of splitting on the same mesh. The renderers of one mesh are built first and
their frames then alternate, so that load from other processes falls on all alike.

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

from benchmarks import machine
from benchmarks.scenes import sphere_scene
from gpu_shading import testing
from gpu_shading.gpu.device import get_gpu
from gpu_shading.mesh import prepare


def measure(
    subdivisions: int, size: int, frames: int, warmup: int, limits=(None,)
) -> list[dict]:
    """One row per limit (None: the device's own) for one mesh; the renderers are
    built first, then their frames alternate (so that load on a shared machine falls
    on all of them alike)."""
    scene = sphere_scene(subdivisions, size)
    t0 = time.perf_counter()
    draw = prepare(scene)
    prepare_s = time.perf_counter() - t0
    renderers, build_s = [], []
    for limit in limits:
        gpu = get_gpu()
        if limit is not None:
            gpu = gpu.with_limits({"max-storage-buffer-binding-size": limit})
        t0 = time.perf_counter()
        r = testing.ComputeProbe(scene, draw, gpu=gpu)
        for _ in range(warmup):
            r.render(linear=False, gbuffer=False)
        build_s.append(time.perf_counter() - t0)
        renderers.append((gpu, r))
    times = [[] for _ in renderers]
    for _ in range(frames):
        for k, (_, r) in enumerate(renderers):
            times[k].append(r.render(linear=False, gbuffer=False).timings["frame"])
    rows = []
    for (gpu, r), t, b in zip(renderers, times, build_s, strict=True):
        image = r.render(linear=False, gbuffer=False).image
        rows.append(
            {
                "subdivisions": subdivisions,
                "triangles": draw.n_faces,
                "vertices": len(draw.positions),
                "chunks": len(getattr(r.stage, "chunks", [r.stage])),
                "limit": int(gpu.limits["max-storage-buffer-binding-size"]),
                "size": size,
                "prepare_s": prepare_s,
                "build_and_warmup_s": b,
                "frame_median_ms": 1e3 * float(np.median(t)),
                "frame_min_ms": 1e3 * float(np.min(t)),
                "frames_ms": [1e3 * x for x in t],
                "image_mean": float(image.mean()),
            }
        )
    return rows


def _line(row: dict, note: str = "") -> str:
    return (
        f"{row['subdivisions']:6d} {row['triangles']:10d} {row['chunks']:6d} "
        f"{row['frame_median_ms']:8.1f}ms {row['frame_min_ms']:8.1f}ms "
        f"{row['frame_median_ms'] / (row['triangles'] / 1e6):10.1f} {note}"
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--subdivisions", type=int, nargs="+", default=[7, 8, 9])
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--frames", type=int, default=7)
    ap.add_argument("--warmup", type=int, default=2)
    ap.add_argument("--json")
    ap.add_argument("--limits", type=int, nargs="*", default=[])
    a = ap.parse_args(argv)
    rows, main_rows = [], []
    print(machine.describe(get_gpu()))
    print(f"{'subdiv':>6} {'triangles':>10} {'chunks':>6} {'median':>10} {'min':>10} "
          f"{'ms / M tri':>10} exponent / limit")  # fmt: skip
    for s in a.subdivisions:
        got = measure(s, a.size, a.frames, a.warmup, [None, *a.limits])
        row = got[0]
        if main_rows:
            p = main_rows[-1]
            row["exponent"] = math.log(
                row["frame_median_ms"] / p["frame_median_ms"]
            ) / math.log(row["triangles"] / p["triangles"])
        main_rows.append(row)
        rows.extend(got)
        print(_line(row, f"{row['exponent']:8.3f}" if "exponent" in row else ""))
        for other in got[1:]:
            print(_line(other, f"  limit {other['limit']}"), flush=True)
    if len(main_rows) >= 2:
        a0, b0 = main_rows[-2], main_rows[-1]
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
