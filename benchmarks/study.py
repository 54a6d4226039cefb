"""What accuracy costs in time: tessellated renders against the exact surface.

``python -m benchmarks --study [--quick] [--out DIR]`` (or ``python -m
benchmarks.study``) renders a sphere and a torus at many tessellation levels
with every backend and shading mode, measures the error against the analytic ray-cast
surface (:mod:`.analytic`, :mod:`.metrics`) and the time per frame
(:mod:`.runners`), and writes ``study.json`` (every measurement and the machine),
``study.md`` (tables, targets) and the plots (:mod:`.report`).

The points come from :mod:`.design`; the precision kernel (:mod:`.precision`) and
the floor, peers and scaling sweeps (:mod:`.sweeps`) run beside them; the targets and
answers are computed afterwards from the results alone (:mod:`.targets`), so
``--report study.json`` rebuilds the report without measuring again.

Time: the median of ``frames`` (>= 10) calls after ``warmup`` calls, each a whole frame
as an application gets it: the 8-bit image read back to the CPU, the backends'
renderers kept across frames. Frames for the error are rendered separately (with the
linear image and the G-buffer). Points that differ only in the backend are timed
together, frames interleaved.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import os
import sys
import time
from pathlib import Path

from gpu_shading.mesh import DrawData, prepare

from .design import (
    ALL_BACKENDS,
    FULL,
    QUICK,
    Point,
    StudyConfig,
    pass_time_scenes,
    slices,
)
from .machine import machine
from .metrics import Truth, evaluate
from .precision import precision_study
from .report import write_outputs
from .runners import Runner, error_text, make_runners, time_together
from .scenes import STANDARD_SIZE
from .sweeps import floor, peers_slice, scaling_slice
from .targets import summarise


class Progress:
    """tqdm when installed, else a plain ``[k/n] label`` counter on stderr."""

    def __init__(self, total: int, enabled: bool = True):
        self.total, self.done, self.enabled = total, 0, enabled
        self._bar = None
        if enabled:
            try:
                from tqdm import tqdm

                self._bar = tqdm(total=total, file=sys.stderr, unit="step")
            except ImportError:
                pass

    def step(self, label: str) -> None:
        self.done += 1
        if not self.enabled:
            return
        if self._bar is not None:
            self._bar.set_description_str(label[:48])
            self._bar.update(1)
        else:
            print(f"[{self.done}/{self.total}] {label}", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


class _Draws:
    """Prepared meshes, keyed by (object, level, model); holds the last few only."""

    def __init__(self, keep: int = 3):
        self.keep = keep
        self._d: dict = {}

    def get(self, point: Point) -> DrawData:
        key = (point.object, point.level, point.model)
        if key not in self._d:
            while len(self._d) >= self.keep:
                self._d.pop(next(iter(self._d)))
            self._d[key] = prepare(point.scene(size=16))
        return self._d[key]

    def clear(self):
        self._d.clear()


def measure_point(
    point: Point, runner: Runner, draws: _Draws, truth: Truth, cfg: StudyConfig
) -> dict:
    """Errors and frame time of one point."""
    rec = measure_accuracy(point, runner, draws, truth, cfg)
    if "error" not in rec:
        t = time_together(
            {point.backend: runner},
            point.scene(),
            draws.get(point),
            cfg.frames,
            cfg.warmup,
            point.s,
        )[point.backend]
        if "error" in t:
            rec["error"] = t["error"]
        else:
            rec["time"] = t
    return rec


def measure_accuracy(
    point: Point, runner: Runner, draws: _Draws, truth: Truth, cfg: StudyConfig
) -> dict:
    """The point's record with its errors against the truth (no time yet)."""
    rec = {
        "object": point.object,
        "level": point.level if point.object == "sphere" else list(point.level),
        "triangles": point.triangles,
        "mode": point.mode,
        "backend": point.backend,
        "precision": runner.precision,
        "size": point.size,
        "interpolation": point.interpolation,
        "model": point.model,
        "spp": point.spp,
    }
    try:
        draw = draws.get(point)
        big = point.scene(size=point.s * point.size)
        lin, cov = runner.accuracy(big, draw)
        rec.update(evaluate(point, lin, cov, truth, cfg.truth_samples))
    except Exception as exc:  # one failed point is a record, not a failed study
        rec["error"] = error_text(exc)
    return rec


def run_study(
    cfg: StudyConfig,
    out_dir: Path | None = None,
    progress: bool = True,
    plots: bool = True,
) -> dict:
    """Run every slice of ``cfg``; write ``study.json``, ``study.md`` and the plots
    into ``out_dir`` (when given). Returns the results dict."""
    t_start = time.perf_counter()
    started = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    runners, absent = make_runners(cfg.backends)
    gpu = None
    if any(b != "reference" for b in runners):
        from gpu_shading.gpu.device import get_gpu

        gpu = get_gpu()
    host = machine(gpu, absent)
    sl = slices(cfg, tuple(runners))
    unique: dict[Point, list[str]] = {}
    for name, pts in sl.items():
        for p in pts:
            unique.setdefault(p, []).append(name)
    prime = runners["compute"].prime if "compute" in runners else None
    to_prime = pass_time_scenes(cfg, unique) if prime else []
    n_peer_scenes = len(cfg.peer_subdivisions)
    gpu_n = sum(1 for b in runners if b != "reference")
    total = (
        len(unique)
        + len(to_prime)
        + (len(cfg.precision_offsets) if gpu is not None else 0)
        + n_peer_scenes * (len(runners) + len(cfg.peers))
        + gpu_n * (len(cfg.scaling_subdivisions) + len(cfg.scaling_resolutions))
        + 1
    )
    bar = Progress(total, progress)
    # Timestamp phase first, before any render pass (see PLAUSIBLE_PASS_SHARE).
    precision = []
    if gpu is not None:
        precision = precision_study(
            gpu, cfg.precision_size, cfg.precision_offsets, progress=bar
        )
    last = None
    for scene in to_prime:
        if last is None or last[0] != scene.objects:
            last = (scene.objects, prepare(scene))
        try:
            prime(scene, last[1], cfg.frames)
        except Exception:  # the point itself will record the failure
            pass
        bar.step(f"pass times: compute {last[1].n_faces} tris {scene.output.width}px")
    last = None
    truth = Truth()
    draws = _Draws()
    records = []
    # Points that differ only in the backend form a group: errors for each, then
    # their frames timed interleaved. Ordered by object/level so prepared meshes are
    # reused while they are cached.
    groups: dict[Point, list[Point]] = {}
    for p in unique:
        groups.setdefault(dataclasses.replace(p, backend=""), []).append(p)
    order = sorted(
        groups,
        key=lambda p: (p.object, str(p.level), p.model, p.size, p.spp, p.mode),
    )
    for key in order:
        pts = sorted(groups[key], key=lambda p: ALL_BACKENDS.index(p.backend))
        recs = {p: measure_accuracy(p, runners[p.backend], draws, truth, cfg)
                for p in pts}  # fmt: skip
        ok = {p.backend: runners[p.backend] for p in pts if "error" not in recs[p]}
        if ok:
            times = time_together(
                ok, key.scene(), draws.get(key), cfg.frames, cfg.warmup, key.s
            )
            for p in pts:
                t = times.get(p.backend)
                if t is None:
                    continue
                if "error" in t:
                    recs[p]["error"] = t["error"]
                else:
                    recs[p]["time"] = t
        for p in pts:
            recs[p]["slices"] = unique[p]
            records.append(recs[p])
            bar.step(p.label())
    draws.clear()
    results: dict = {
        "study": cfg.name,
        "config": dataclasses.asdict(cfg),
        "started": started,
        "machine": host,
        "points": records,
        "truth_seconds": truth.seconds,
        "precision": precision,
    }
    del truth
    results["floor"] = (
        floor(gpu, STANDARD_SIZE, cfg.frames, cfg.warmup) if gpu is not None else None
    )
    bar.step("floor")
    results["peers"] = peers_slice(cfg, runners, gpu, bar)
    results["scaling"] = scaling_slice(cfg, runners, gpu, bar)
    bar.close()
    summarise(results)
    results["wall_seconds"] = time.perf_counter() - t_start
    if hasattr(os, "getloadavg"):
        results["machine"]["load_average_end"] = list(os.getloadavg())
    if out_dir is not None:
        write_outputs(results, Path(out_dir), plots=plots)
    return results


DEFAULT_OUT = "out/study"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m benchmarks --study",
        description="accuracy vs time: tessellated renders against the analytic "
        "surface, peers, floor and scaling",
    )
    p.add_argument("--quick", action="store_true", help="the < 2 minute configuration")
    p.add_argument("--out", default=DEFAULT_OUT, help="output folder")
    p.add_argument(
        "--backends",
        default=",".join(ALL_BACKENDS),
        help="comma-separated subset of reference,pipeline,compute",
    )
    p.add_argument("--no-peers", action="store_true", help="skip pygfx and PyVista")
    p.add_argument("--frames", type=int, help="timed frames per point (>= 10)")
    p.add_argument(
        "--report",
        metavar="STUDY_JSON",
        help="no new measurements: rebuild targets, study.md and the plots from a "
        "study.json (into --out, default: beside it)",
    )
    p.add_argument("--no-progress", action="store_true")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.report:
        src = Path(args.report)
        out = Path(args.out) if args.out != DEFAULT_OUT else src.parent
        paths = write_outputs(summarise(json.loads(src.read_text())), out)
        print(", ".join(str(p) for p in paths.values()))
        return 0
    cfg = QUICK if args.quick else FULL
    wanted = tuple(b.strip() for b in args.backends.split(",") if b.strip())
    bad = [b for b in wanted if b not in ALL_BACKENDS]
    if bad:
        print(f"--backends: unknown {', '.join(bad)}", file=sys.stderr)
        return 2
    changes: dict = {"backends": wanted}
    if args.no_peers:
        changes["peers"] = ()
    if args.frames is not None:
        if args.frames < 10:
            print(f"--frames {args.frames}: must be >= 10", file=sys.stderr)
            return 2
        changes["frames"] = args.frames
    cfg = cfg.replace(**changes)
    results = run_study(cfg, Path(args.out), progress=not args.no_progress)
    n, wall = len(results["points"]), results["wall_seconds"]
    print(f"{args.out}: study.json, study.md ({n} points, {wall:.0f} s)")
    for t in results["targets"]:
        met = {True: "met", False: "MISSED", None: "not measured"}[t["met"]]
        ratio = "-" if t["ratio"] is None else f"{t['ratio']:.2f}"
        print(f"  {t['id']:22s} {ratio:>7s}  {met}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
