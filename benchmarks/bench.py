"""Benchmarks: what each backend costs per frame (``python -m benchmarks``, from the
repository's root with the package installed).

``--backends``: the compute backend against the render-pipeline backend (when
``gpu_shading.backends.pipeline`` is importable) on scenes that stress different parts
of a rasterizer, frame times as the median of ``--frames`` frames after ``--warmup``
frames, readback of the 8-bit image included, and the ratio pipeline / compute in the
same run (so machine load affects both alike). With ``timestamp-query`` the compute
backend's per-pass GPU times are listed too (median over the timed frames).

``--specialization``: the shaders built from each scene's feature key
(:mod:`gpu_shading.features`) against the general path (every effect compiled in,
uniforms decide), in both backends: frame time and the GPU time of the shading pass,
medians after warm-up, specialised and general interleaved (see
:func:`specialization_study`).

``--study``: the accuracy-vs-time study (:mod:`.study` parses the rest).

``--visibility``: the exact raster rule against the float32 one, agreement with the
oracle and frame time (:mod:`.visibility` parses the rest).
``--large``: meshes of 69k to 17.7M triangles from their files -- first image, warm
frame, peak memory -- against PyVista in the same run (:mod:`.large` parses the rest).
``--batch``: items per second of ``gpu-shading batch`` against a shell loop and a
PyVista loop (:mod:`.batchbench` parses the rest).
``--targets``: every speed target (cold start, the public path, compute vs pipeline,
the peers, the machine's limit) with its measured ratio and met / missed
(:mod:`.speed` parses the rest: ``--sections``, ``--frames``, ``--json``).

Every table opens with the CPU model and the adapter (:func:`.machine.describe`).

Scenes of ``--backends``:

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
import json
import sys
from dataclasses import dataclass

import numpy as np

from gpu_shading.mesh import prepare
from gpu_shading.scene import (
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
    SpotLight,
    make_transform,
)

from . import machine, runners
from .scenes import lights as study_lights
from .scenes import sphere_object
from .timing import time_interleaved

SCENES = ("dense", "large", "quad")


def bench_scene(name: str, mode: str = "phong") -> Scene:
    """One of :data:`SCENES` as a :class:`~gpu_shading.scene.Scene`."""
    if name == "dense":
        objects, size, eye = (sphere_object(7),), 512, (0.0, 0.0, 3.2)
    elif name == "large":
        objects, size, eye = (sphere_object(3),), 1024, (0.0, 0.0, 2.6)
    elif name == "quad":
        plane = Object(
            mesh=MeshSpec("plane", (("size", (8.0, 8.0)), ("subdivisions", 1))),
            material=Material(kd=(0.2, 0.5, 0.3)),
            transform=make_transform(translate=(0.0, 0.0, -1.5)),
        )
        objects, size, eye = (plane, sphere_object(2)), 1024, (0.0, 0.0, 3.5)
    else:
        raise ValueError(f"scene {name!r}: must be one of {', '.join(SCENES)}")
    return Scene(
        camera=Camera(eye=eye, fov_deg=60.0 if name == "quad" else 40.0),
        lights=study_lights(),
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


def time_backends(
    scene: Scene, draw, frames: int, warmup: int, passes: dict | None = None
) -> dict[str, Timing]:
    """Frame times (readback of the 8-bit image included) of the compute backend and,
    when installed, the pipeline backend, interleaved; ``passes``: the compute
    backend's pass times to attach (see :func:`.runners.compute_pass_times`)."""
    times = time_interleaved(runners.backend_frames(scene, draw), frames, warmup)
    out = {k: Timing(v, {}) for k, v in times.items()}
    out["compute"] = Timing(times["compute"], passes or {})
    return out


def _print_header(out, conditions: str) -> None:
    """The head of a table: the machine (CPU model, adapter), then ``conditions``."""
    from gpu_shading.gpu.device import get_gpu

    print(machine.describe(get_gpu()), file=out)
    print(conditions, file=out)


def backends_study(
    scenes=SCENES, frames: int = 10, warmup: int = 3, out=None
) -> list[dict]:
    """Time every scene with both backends; print a table (to ``out``, default
    sys.stdout at call time); return its rows."""
    out = out or sys.stdout
    _print_header(
        out,
        f"median of {frames} frames (backends interleaved) after {warmup} warm-up, "
        "readback included",
    )
    prepared = {name: (bench_scene(name),) for name in scenes}
    prepared = {k: (v[0], prepare(v[0])) for k, v in prepared.items()}
    # Pass timestamps first, for every scene, before any render pass (lavapipe's
    # timestamp fault, docs/measurements.md).
    passes = {
        k: runners.compute_pass_times(s, d, frames) for k, (s, d) in prepared.items()
    }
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


# ------------------------------------------------------------ --specialization

#: Scenes of ``--specialization``: name -> what it shows.
SPEC_SCENES = {
    "one_directional": "one directional light, k_s = 0, Phong shading",
    "eight_points": "eight point lights with attenuation, specular, Phong",
    "spots": "ambient + three spot lights, specular, Phong",
    "flat": "ambient + point + directional, specular, flat shading",
    "gouraud": "ambient + point + directional, specular, Gouraud shading",
    "phong": "ambient + point + directional, specular, Phong shading",
}


def specialization_scene(name: str, size: int = 512) -> Scene:
    """One of :data:`SPEC_SCENES`: an icosphere (5 subdivisions, 20,480 triangles)
    in front of a floor-to-ceiling plane, so every pixel is shaded."""
    if name not in SPEC_SCENES:
        raise ValueError(f"scene {name!r}: must be one of {', '.join(SPEC_SCENES)}")
    shiny = name != "one_directional"
    ks = (0.3, 0.3, 0.3) if shiny else (0.0, 0.0, 0.0)
    plane = Object(
        mesh=MeshSpec("plane", (("size", (9.0, 9.0)), ("subdivisions", 8))),
        material=Material(ka=(0.1,) * 3, kd=(0.3, 0.5, 0.4), ks=ks, shininess=20.0),
        transform=make_transform(translate=(0.0, 0.0, -1.5)),
    )
    ball = sphere_object(5, Material(ka=(0.1,) * 3, kd=(0.6, 0.3, 0.2), ks=ks))
    mode = name if name in ("flat", "gouraud") else "phong"
    if name == "one_directional":
        lights = (DirectionalLight((-1.0, 0.5, 0.8), (1.0, 1.0, 1.0)),)
    elif name == "eight_points":
        angles = np.linspace(0.0, 2.0 * np.pi, 8, endpoint=False)
        lights = tuple(
            PointLight(
                (2.5 * np.cos(a), 2.5 * np.sin(a), 2.0),
                (0.25, 0.22, 0.2),
                (1.0, 0.1, 0.05),
            )
            for a in angles
        )
    elif name == "spots":
        lights = (AmbientLight((0.05,) * 3),) + tuple(
            SpotLight((x, 2.5, 3.0), (-0.3 * x, -0.6, -1.0), 25.0, 4.0, (0.6, 0.6, 0.6))
            for x in (-2.0, 0.0, 2.0)
        )
    else:
        lights = study_lights()
    return Scene(
        camera=Camera(eye=(0.0, 0.0, 3.5), fov_deg=60.0),
        lights=lights,
        objects=(plane, ball),
        shading=Shading(mode=mode),
        output=Output(width=size, height=size),
    )


def _median_ms(values) -> float:
    return 1e3 * float(np.median(values))


def _ms_pairs(times: dict) -> dict:
    """specialise -> (median ms of the shading pass, median ms of all passes) from
    :func:`.runners.compute_shading_times` or :func:`.runners.pipeline_pass_times`
    (whose render pass is both)."""
    out = {}
    for spec, t in times.items():
        shading, total = t if isinstance(t, tuple) else (t, t)
        out[spec] = (_median_ms(shading), _median_ms(total))
    return out


def _frame_times(scene, draw, frames: int, warmup: int) -> dict:
    """Median frame ms (8-bit readback included) per (backend, specialise),
    everything interleaved frame by frame."""
    fns = runners.specialization_frames(scene, draw)
    times = time_interleaved(fns, frames, warmup)
    return {k: _median_ms(v) for k, v in times.items()}


def specialization_study(
    scenes=tuple(SPEC_SCENES),
    frames: int = 10,
    warmup: int = 3,
    size: int = 512,
    out=None,
) -> list[dict]:
    """Specialised vs general shaders, both backends, every scene; prints a table and
    returns its rows.

    Per row: the frame time (8-bit readback included) and the GPU time of the shading
    pass (timestamp queries) -- the compute backend's ``shade`` (+ ``light_vertices``)
    pass, the pipeline backend's whole render pass (rasterization and shading are one
    pass there) -- as medians of ``frames`` frames after ``warmup``, specialised and
    general interleaved frame by frame so that machine load affects both alike.
    Compute timestamps are taken first for every scene, before any render pass runs
    (lavapipe's timestamp fault, docs/measurements.md). ``out``: where the table goes
    (default sys.stdout at call time).
    """
    out = out or sys.stdout
    _print_header(
        out,
        f"{size} x {size}; median of {frames} frames after {warmup} warm-up, "
        "specialised and general interleaved",
    )
    prepared = {}
    for name in scenes:
        scene = specialization_scene(name, size)
        prepared[name] = (scene, prepare(scene))
    compute_gpu = {
        name: _ms_pairs(runners.compute_shading_times(s, d, frames, warmup))
        for name, (s, d) in prepared.items()
    }
    rows = []
    for name in scenes:
        scene, draw = prepared[name]
        frame = _frame_times(scene, draw, frames, warmup)
        passes = {
            "compute": compute_gpu[name],
            "pipeline": _ms_pairs(
                runners.pipeline_pass_times(scene, draw, frames, warmup)
            ),
        }
        for backend in ("compute", "pipeline"):
            g = passes[backend]
            row = {
                "scene": name,
                "backend": backend,
                "triangles": draw.n_faces,
                "frame_ms": frame[(backend, True)],
                "frame_general_ms": frame[(backend, False)],
                "shading_ms": g[True][0] if g else None,
                "shading_general_ms": g[False][0] if g else None,
                "gpu_total_ms": g[True][1] if g else None,
                "gpu_total_general_ms": g[False][1] if g else None,
            }
            rows.append(row)
    _print_specialization(rows, out)
    return rows


def _ratio(a, b) -> str:
    return "-" if not a or b is None else f"{b / a:.2f}x"


def _print_specialization(rows: list[dict], out) -> None:
    head = (
        f"{'scene':16s} {'backend':8s} {'frame spec':>11s} {'general':>9s} "
        f"{'speed-up':>8s} {'shading pass spec':>18s} {'general':>9s} {'speed-up':>8s}"
    )
    print(head, file=out)
    print("-" * len(head), file=out)
    for r in rows:

        def ms(v):
            return "-" if v is None else f"{v:.2f} ms"

        print(
            f"{r['scene']:16s} {r['backend']:8s} {ms(r['frame_ms']):>11s} "
            f"{ms(r['frame_general_ms']):>9s} "
            f"{_ratio(r['frame_ms'], r['frame_general_ms']):>8s} "
            f"{ms(r['shading_ms']):>18s} {ms(r['shading_general_ms']):>9s} "
            f"{_ratio(r['shading_ms'], r['shading_general_ms']):>8s}",
            file=out,
        )
    print(
        "shading pass: compute = shade (+ light_vertices) pass; pipeline = the render "
        "pass (rasterization + shading)",
        file=out,
    )


def _run_specialization(args, ap) -> int:
    names = [s for s in args.specialization.split(",") if s]
    if names == ["all"]:
        names = list(SPEC_SCENES)
    bad = [s for s in names if s not in SPEC_SCENES]
    if bad:
        ap.error(f"unknown scene {bad[0]!r}: choose from {', '.join(SPEC_SCENES)}")
    rows = specialization_study(names, args.frames, args.warmup, args.size)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=2)
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--study" in argv:  # accuracy vs time: .study parses the rest
        from . import study

        return study.main([a for a in argv if a != "--study"])
    if "--visibility" in argv:  # exact vs float32 raster rule: .visibility parses
        from . import visibility

        return visibility.main([a for a in argv if a != "--visibility"])
    if "--batch" in argv:  # collections against loops: .batchbench parses the rest
        from . import batchbench

        return batchbench.main([a for a in argv if a != "--batch"])
    if "--large" in argv:  # large meshes against PyVista: .large parses the rest
        from . import large

        return large.main([a for a in argv if a != "--large"])
    if "--targets" in argv:  # the speed targets: .speed parses the rest
        from . import speed

        return speed.main([a for a in argv if a != "--targets"])
    ap = argparse.ArgumentParser(
        prog="python -m benchmarks", description=__doc__.split("\n\n")[0]
    )
    ap.add_argument(
        "--backends",
        action="store_true",
        help="compute vs pipeline backend per frame",
    )
    ap.add_argument(
        "--study",
        action="store_true",
        help="accuracy vs time against the analytic surface "
        "(see python -m benchmarks --study --help)",
    )
    ap.add_argument(
        "--specialization",
        nargs="?",
        const="all",
        metavar="SCENES",
        help="specialised vs general shaders in both backends (comma-separated "
        f"scenes from {', '.join(SPEC_SCENES)}; default all)",
    )
    ap.add_argument(
        "--size", type=int, default=512, help="--specialization: image side (px)"
    )
    ap.add_argument("--scenes", default=",".join(SCENES), help="comma-separated")
    ap.add_argument("--frames", type=int, default=10, help="timed frames (>= 10)")
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--json", help="also write the rows to this file")
    args = ap.parse_args(argv)
    if args.specialization:
        return _run_specialization(args, ap)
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
