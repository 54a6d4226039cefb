"""The timed sweeps beside the accuracy points: the floor (an empty frame), the peers
(pygfx, PyVista) against every backend on the same scenes, and scaling with triangles
and pixels (frame time, growth exponent, peak memory)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from gpu_shading.mesh import DrawData, prepare
from gpu_shading.scene import Scene

from . import peers, timing
from .runners import Runner, error_text, time_together
from .scenes import STANDARD_SIZE, STANDARD_SUBDIVISIONS, sphere_scene


def floor(gpu, size: int, frames: int, warmup: int) -> dict:
    ef = timing.EmptyFrame(gpu, size, size)
    t = timing.time_frames(ef, frames, warmup)
    passes = []
    for _ in range(frames):
        ef()
        passes.append(ef.pass_seconds.get("clear", float("nan")))
    return {
        "size": size,
        "median_ms": 1e3 * float(np.median(t)),
        "frames_ms": [round(1e3 * float(v), 4) for v in t],
        "clear_pass_gpu_ms": 1e3 * float(np.nanmedian(passes)) if passes else None,
    }


def _time_backends(into: dict, ours, scene, draw, cfg, progress) -> None:
    """Time each (name, runner) of ``ours`` on ``scene`` into ``into[name]``; a
    second call (``progress`` given) merges its frames with the first's."""
    second = progress is not None
    live = {n: r for n, r in ours if not (second and "error" in into.get(n, {}))}
    got = time_together(live, scene, draw, cfg.frames, cfg.warmup)
    for name, t in got.items():
        ok = second and "error" not in t and "error" not in into.get(name, {})
        into[name] = timing.merge_frame_stats(into[name], t) if ok else t
    if second:
        for name, _ in ours:
            progress.step(f"peers: {name} {draw.n_faces} tris")


def peers_slice(cfg, runners, gpu, progress) -> dict:
    """Every backend and every peer on the same scenes: frame times and ratios."""
    out = {"scenes": []}
    tmp = Path(tempfile.mkdtemp(prefix="gpu-shading-peers-"))
    for s in cfg.peer_subdivisions:
        scene = sphere_scene(s, STANDARD_SIZE)
        draw = prepare(scene)
        entry = {
            "subdivisions": s,
            "triangles": draw.n_faces,
            "size": STANDARD_SIZE,
            "mode": "phong",
            "backends": {},
            "peers": {},
        }
        # Each backend is timed before and after the peers (statistics over both
        # runs), and the floor beside them: load from other processes on the
        # machine then weighs on both sides of a ratio alike.
        ours = [
            (name, runner)
            for name, runner in runners.items()
            if name != "reference" or s in cfg.peer_reference
        ]
        _time_backends(entry["backends"], ours, scene, draw, cfg, None)
        if gpu is not None:
            entry["floor"] = floor(gpu, STANDARD_SIZE, cfg.frames, cfg.warmup)
        path = peers.write_scene(tmp / f"sphere{s}.npz", scene, draw)
        for p in cfg.peers:
            rec = peers.run_peer(
                p,
                path,
                cfg.frames,
                cfg.warmup,
                adapter=os.environ.get("GPU_SHADING_ADAPTER"),
            )
            if rec.get("ok"):
                rec["median_ms"] = 1e3 * rec.pop("median_s")
                rec["frames_ms"] = [round(1e3 * v, 4) for v in rec.pop("frames_s")]
                rec["first_frame_ms"] = 1e3 * rec.pop("first_frame_s")
            entry["peers"][p] = rec
            progress.step(f"peers: {p} {draw.n_faces} tris")
        _time_backends(entry["backends"], ours, scene, draw, cfg, progress)
        ratios = {}
        for p, prec in entry["peers"].items():
            if not prec.get("ok"):
                continue
            for b, brec in entry["backends"].items():
                if "median_ms" in brec:
                    ratios[f"{p}/{b}"] = prec["median_ms"] / brec["median_ms"]
        entry["ratios"] = ratios
        out["scenes"].append(entry)
        path.unlink(missing_ok=True)
    try:
        tmp.rmdir()
    except OSError:
        pass
    return out


def _memory(runner: Runner, scene: Scene, draw: DrawData) -> dict:
    """Peak RSS over the first two frames of ``scene`` (where the buffers are
    allocated) and the renderer's GPU bytes. Sampled apart from the timed frames:
    the sampling thread would compete with them for the CPU."""
    with timing.PeakRss() as mem:
        frame = runner.frame(scene, draw)
        frame()
        frame()
    return {
        "peak_rss_bytes": mem.peak,
        "rss_before_bytes": mem.before,
        "rss_method": mem.method,
        "gpu_bytes": runner.gpu_bytes(scene, draw),
        "gpu_bytes_how": runner.gpu_bytes_how,
    }


def _scaling_points(runners, scene, draw, cfg, base: dict) -> list[dict]:
    """One record per backend: memory (first frames), then the frame times of all
    backends interleaved."""
    recs, ok = {}, {}
    for name, runner in runners.items():
        rec = {"backend": name} | base
        try:
            rec.update(_memory(runner, scene, draw))
            ok[name] = runner
        except Exception as exc:
            rec["error"] = error_text(exc)
        recs[name] = rec
    for name, t in time_together(ok, scene, draw, cfg.frames, cfg.warmup).items():
        if "error" in t:
            recs[name]["error"] = t["error"]
        else:
            recs[name]["time"] = t
    return list(recs.values())


def scaling_slice(cfg, runners, gpu, progress) -> dict:
    """Frame time and memory against triangles (at 512^2) and pixels (at 81,920
    triangles); reference excluded (seconds a frame, and its own memory model)."""
    gpu_runners = {k: v for k, v in runners.items() if k != "reference"}
    out = {"triangles": [], "resolution": [], "floor": []}
    for s in cfg.scaling_subdivisions:
        with timing.PeakRss() as mem_prep:
            scene = sphere_scene(s, STANDARD_SIZE)
            draw = prepare(scene)
        base = {
            "subdivisions": s,
            "triangles": draw.n_faces,
            "size": STANDARD_SIZE,
            "prepare_peak_rss_bytes": mem_prep.peak,
        }
        out["triangles"] += _scaling_points(gpu_runners, scene, draw, cfg, base)
        for name in gpu_runners:
            progress.step(f"scaling: {name} {draw.n_faces} tris")
        del draw
    scene = sphere_scene(STANDARD_SUBDIVISIONS, STANDARD_SIZE)
    draw = prepare(scene)
    for size in cfg.scaling_resolutions:
        sc = scene.with_output(width=size, height=size)
        base = {
            "subdivisions": STANDARD_SUBDIVISIONS,
            "triangles": draw.n_faces,
            "size": size,
        }
        out["resolution"] += _scaling_points(gpu_runners, sc, draw, cfg, base)
        for name in gpu_runners:
            progress.step(f"scaling: {name} {size}px")
        if gpu is not None:
            out["floor"].append(floor(gpu, size, cfg.frames, cfg.warmup))
    out["exponents"] = scaling_exponents(out)
    return out


def scaling_exponents(scaling: dict) -> dict:
    """Log-log slopes per backend: over all triangle counts, over the last two
    (e.g. 1.3M -> 5.2M), and over the resolutions (against pixel count)."""
    res: dict = {}
    for axis, key, xkey in (
        ("triangles", "triangles", "triangles"),
        ("resolution", "resolution", "pixels"),
    ):
        by: dict = {}
        for r in scaling.get(key, []):
            if "time" not in r:
                continue
            x = r["triangles"] if xkey == "triangles" else r["size"] ** 2
            by.setdefault(r["backend"], []).append((x, r["time"]["median_ms"]))
        for b, pts in by.items():
            pts.sort()
            x, t = zip(*pts, strict=True)
            e = res.setdefault(b, {})
            if len(set(x)) >= 2:
                e[f"{axis}_all"] = timing.growth_exponent(x, t)
                e[f"{axis}_last_two"] = timing.growth_exponent(x[-2:], t[-2:])
                e[f"{axis}_range"] = [x[-2], x[-1]]
    return res
