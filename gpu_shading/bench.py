"""Benchmarks: what each backend costs per frame (``python -m gpu_shading.bench``).

``--backends``: the compute backend against the render-pipeline backend (when
``gpu_shading.backends.pipeline`` is importable) on scenes that stress different parts
of a rasterizer, frame times as the median of ``--frames`` frames after ``--warmup``
frames, readback of the 8-bit image included, and the ratio pipeline / compute in the
same run (so machine load affects both alike). With ``timestamp-query`` the compute
backend's per-pass GPU times are listed too (median over the timed frames).

Scenes:

* ``dense``  -- icosphere, 7 subdivisions (327,680 triangles, ~1 px each), 512 x 512,
  Phong: vertex and triangle throughput.
* ``large``  -- icosphere, 3 subdivisions (1,280 triangles) filling most of a
  1024 x 1024 frame, Phong: large triangles, where one invocation per triangle would
  serialise thousands of pixels.
* ``quad``   -- two triangles covering the whole 1024 x 1024 frame behind an
  icosphere of 2 subdivisions (322 triangles), Phong: the largest triangles there are.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
import time
from dataclasses import dataclass

import numpy as np

from .mesh import prepare
from .scene import (
    AmbientLight,
    Camera,
    DirectionalLight,
    Material,
    MeshSpec,
    Object,
    Output,
    PointLight,
    Scene,
    Shading,
    make_transform,
)

SCENES = ("dense", "large", "quad")


def _lights():
    return (
        AmbientLight((0.05, 0.05, 0.05)),
        PointLight((3.0, 3.0, 4.0), (1.0, 0.95, 0.9), (1.0, 0.0, 0.01)),
        DirectionalLight((-1.0, 0.5, 0.5), (0.3, 0.3, 0.3)),
    )


def _sphere(subdivisions: int, material: Material | None = None, **tf) -> Object:
    return Object(
        mesh=MeshSpec("icosphere", (("radius", 1.0), ("subdivisions", subdivisions))),
        material=material or Material(),
        transform=make_transform(**tf),
    )


def bench_scene(name: str, mode: str = "phong") -> Scene:
    """One of :data:`SCENES` as a :class:`~gpu_shading.scene.Scene`."""
    if name == "dense":
        objects, size, eye = (_sphere(7),), 512, (0.0, 0.0, 3.2)
    elif name == "large":
        objects, size, eye = (_sphere(3),), 1024, (0.0, 0.0, 2.6)
    elif name == "quad":
        plane = Object(
            mesh=MeshSpec("plane", (("size", (8.0, 8.0)), ("subdivisions", 1))),
            material=Material(kd=(0.2, 0.5, 0.3)),
            transform=make_transform(translate=(0.0, 0.0, -1.5)),
        )
        objects, size, eye = (plane, _sphere(2)), 1024, (0.0, 0.0, 3.5)
    else:
        raise ValueError(f"scene {name!r}: must be one of {', '.join(SCENES)}")
    return Scene(
        camera=Camera(eye=eye, fov_deg=60.0 if name == "quad" else 40.0),
        lights=_lights(),
        objects=objects,
        shading=Shading(mode=mode),
        output=Output(width=size, height=size),
    )


@dataclass(frozen=True)
class Timing:
    """Frame times in seconds (``frames``: every timed frame) and, for the compute
    backend with timestamp queries, the median GPU seconds per pass."""

    frames: np.ndarray
    passes: dict

    @property
    def median(self) -> float:
        return float(np.median(self.frames))


def _interleaved(fns: dict, frames: int, warmup: int) -> dict[str, np.ndarray]:
    """Frame times of each function, run in turn frame by frame (A B A B ...), so
    that a change of machine load during the run affects every backend alike."""
    for _ in range(warmup):
        for fn in fns.values():
            fn()
    out: dict[str, list] = {k: [] for k in fns}
    for _ in range(frames):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            out[k].append(time.perf_counter() - t0)
    return {k: np.array(v) for k, v in out.items()}


def compute_pass_times(scene: Scene, draw, frames: int, **options) -> dict:
    """Median GPU seconds per compute pass (timestamp queries; {} without them)."""
    from .backends.compute import ComputeRenderer

    r = ComputeRenderer(scene, draw, timestamps=True, **options)
    if not r.stage.timestamps:
        return {}
    r.render(linear=False, gbuffer=False)
    samples = [r.render(linear=False, gbuffer=False).timings for _ in range(frames)]
    names = [k for k in samples[-1] if k not in ("frame", "frames")]
    return {k: float(np.median([s.get(k, 0.0) for s in samples])) for k in names}


def time_backends(
    scene: Scene, draw, frames: int, warmup: int, passes: dict | None = None
) -> dict[str, Timing]:
    """Frame times (readback of the 8-bit image included) of the compute backend and,
    when importable, the pipeline backend, interleaved; ``passes``: the compute
    backend's pass times to attach (see :func:`compute_pass_times`)."""
    from .backends.compute import ComputeRenderer

    c = ComputeRenderer(scene, draw)
    fns = {"compute": lambda: c.render(linear=False, gbuffer=False)}
    if importlib.util.find_spec("gpu_shading.backends.pipeline") is not None:
        from .backends.pipeline import PipelineRenderer

        p = PipelineRenderer()
        fns["pipeline"] = lambda: p.render(scene, draw, gbuffer=False)
    times = _interleaved(fns, frames, warmup)
    out = {k: Timing(v, {}) for k, v in times.items()}
    out["compute"] = Timing(times["compute"], passes or {})
    return out


def backends_study(
    scenes=SCENES, frames: int = 10, warmup: int = 3, out=sys.stdout
) -> list[dict]:
    """Time every scene with both backends; print a table; return its rows."""
    from .gpu.device import get_gpu

    gpu = get_gpu()
    print(
        f"adapter: {gpu.info.get('device', '?')} ({gpu.info.get('adapter_type', '?')})"
        f"; median of {frames} frames (backends interleaved) after {warmup} "
        "warm-up, readback included",
        file=out,
    )
    prepared = {name: (bench_scene(name),) for name in scenes}
    prepared = {k: (v[0], prepare(v[0])) for k, v in prepared.items()}
    # Pass timestamps first, for every scene: on lavapipe (Mesa 22.3) compute-pass
    # timestamps read nearly zero once a render pass has run in the process
    # (observed, not understood), and the pipeline backend runs render passes.
    passes = {k: compute_pass_times(s, d, frames) for k, (s, d) in prepared.items()}
    rows = []
    for name in scenes:
        scene, draw = prepared[name]
        t = time_backends(scene, draw, frames, warmup, passes[name])
        c, p = t["compute"], t.get("pipeline")
        row = {
            "scene": name,
            "triangles": draw.n_faces,
            "size": f"{scene.output.width}x{scene.output.height}",
            "compute_ms": 1e3 * c.median,
            "pipeline_ms": 1e3 * p.median if p else None,
            "pipeline_over_compute": p.median / c.median if p else None,
            "compute_passes_ms": {k: 1e3 * v for k, v in c.passes.items()},
        }
        rows.append(row)
    _print_table(rows, out)
    return rows


def _print_table(rows: list[dict], out) -> None:
    head = f"{'scene':8s} {'triangles':>9s} {'size':>9s} {'compute':>9s} "
    head += f"{'pipeline':>9s} {'pipeline/compute':>17s}"
    print(head, file=out)
    print("-" * len(head), file=out)
    for r in rows:
        p = "-" if r["pipeline_ms"] is None else f"{r['pipeline_ms']:.1f} ms"
        ratio = (
            "-"
            if r["pipeline_over_compute"] is None
            else (f"{r['pipeline_over_compute']:.2f}x")
        )
        print(
            f"{r['scene']:8s} {r['triangles']:9d} {r['size']:>9s} "
            f"{r['compute_ms']:6.1f} ms {p:>9s} {ratio:>17s}",
            file=out,
        )
    for r in rows:
        if r["compute_passes_ms"]:
            parts = ", ".join(
                f"{k} {v:.2f}" for k, v in r["compute_passes_ms"].items() if v >= 0.005
            )
            print(f"  {r['scene']} compute passes (GPU ms): {parts}", file=out)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--study" in argv:  # accuracy vs time: gpu_shading.study parses the rest
        from . import study

        return study.main([a for a in argv if a != "--study"])
    ap = argparse.ArgumentParser(
        prog="gpu-shading bench", description=__doc__.split("\n\n")[0]
    )
    ap.add_argument(
        "--backends",
        action="store_true",
        help="compute vs pipeline backend per frame (the only study so far)",
    )
    ap.add_argument(
        "--study",
        action="store_true",
        help="accuracy vs time against the analytic surface (gpu_shading.study; "
        "see gpu-shading bench --study --help)",
    )
    ap.add_argument("--scenes", default=",".join(SCENES), help="comma-separated")
    ap.add_argument("--frames", type=int, default=10, help="timed frames (>= 10)")
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--json", help="also write the rows to this file")
    args = ap.parse_args(argv)
    if not args.backends:
        ap.error("choose a study: --backends")
    if args.frames < 1 or args.warmup < 0:
        ap.error("--frames must be >= 1 and --warmup >= 0")
    scenes = [s for s in args.scenes.split(",") if s]
    bad = [s for s in scenes if s not in SCENES]
    if bad:
        ap.error(f"unknown scene {bad[0]!r}: choose from {', '.join(SCENES)}")
    rows = backends_study(scenes, args.frames, args.warmup)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
