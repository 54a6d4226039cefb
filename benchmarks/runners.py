"""Every call the studies make into the backends, in one place.

:class:`Runner` is one backend as the accuracy study drives it; :func:`time_together`
times several of them on one scene, frames interleaved. The benchmarks' helpers
(:func:`backend_frames`, :func:`specialization_frames` and the pass-time functions)
build their frames here too, so that a change of the backends' API is adapted in this
module alone.

A frame, as everywhere in the studies, is what an application gets: the 8-bit image
read back to the CPU, the backend's renderer kept across frames so that pipelines and
buffers are cached.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from gpu_shading.backends import reference
from gpu_shading.errors import DeviceError
from gpu_shading.mesh import DrawData
from gpu_shading.scene import Scene
from gpu_shading.shading import ShadingMode

from . import timing
from .metrics import box_filter

#: Pass times summing to less than this share of the frame's wall time are dropped
#: as lavapipe's timestamp read-out fault (docs/measurements.md), not reported. For
#: the same reason compute pass times are measured before any render pass runs.
PLAUSIBLE_PASS_SHARE = 0.2

#: The keys of a backend's ``timings`` that are not GPU passes.
_NOT_PASSES = ("frame", "frames")


def pipeline_available() -> bool:
    """Whether ``gpu_shading.backends.pipeline`` is in this installation."""
    return importlib.util.find_spec("gpu_shading.backends.pipeline") is not None


# ----------------------------------------------------------------------- the study


@dataclass
class Runner:
    """One backend as the study drives it.

    ``accuracy(scene, draw)`` -> (linear float64 [H, W, 3], coverage float64 [H, W]);
    ``frame(scene, draw)`` -> a zero-argument function rendering one frame to the
    8-bit image (what is timed); ``passes(scene, draw, frames)`` -> median GPU seconds
    per pass or None; ``gpu_bytes(scene, draw)`` -> bytes of GPU buffers and textures
    or None; ``precision``: the arithmetic of its shading; ``stage_log``: per-frame
    CPU stage timings of the frames since it was last cleared, where the backend
    reports them; ``prime(scene, draw, frames)``: measure pass times up front."""

    name: str
    precision: str
    accuracy: Callable
    frame: Callable
    passes: Callable = lambda scene, draw, frames: None
    gpu_bytes: Callable = lambda scene, draw: None
    gpu_bytes_how: str = "not reported"
    stage_log: list | None = None
    prime: Callable | None = None


def _reference_runner() -> Runner:
    def accuracy(scene, draw):
        r = reference.render(scene, draw)
        return r.linear, r.gbuffer.coverage.astype(np.float64)

    def frame(scene, draw):
        return lambda: reference.render(scene, draw)

    return Runner("reference", "f64", accuracy, frame)


def pipeline_gpu_bytes(draw: DrawData, width: int, height: int, mode: str) -> int:
    """Bytes of the GPU buffers and textures a
    :class:`~gpu_shading.backends.pipeline.Backend` frame without G-buffer
    readback uses, from the sizes its docstring describes: vertex (and index) buffers
    from the packing dtypes, the rgba32float colour + r32uint triangle id +
    depth32float targets and the colour staging buffer (uniforms and the light and
    material tables, < 1 kB, left out)."""
    from gpu_shading.gpu import packing, readback

    if ShadingMode(mode).per_face:
        geometry = 3 * draw.n_faces * packing.FLAT_VERTEX_DTYPE.itemsize
    else:
        geometry = len(draw.positions) * packing.VERTEX_DTYPE.itemsize
        geometry += 12 * draw.n_faces
    targets = width * height * (16 + 4 + 4)
    staging = readback.texture_rows(width, 16) * height
    return int(geometry + targets + staging)


def _pipeline_runner() -> Runner:
    from gpu_shading.backends.pipeline import Backend as PipelineBackend

    renderer = PipelineBackend()
    stage_log: list[dict] = []

    def accuracy(scene, draw):
        r = renderer.render(scene, draw=draw)
        return r.linear.astype(np.float64), r.gbuffer.coverage.astype(np.float64)

    def frame(scene, draw):
        def run():
            r = renderer.render(scene, ("image",), draw=draw)
            stage_log.append(dict(r.timings))
            return r.image

        return run

    def gpu_bytes(scene, draw):
        W, H = scene.output.width, scene.output.height
        return pipeline_gpu_bytes(draw, W, H, scene.shading.mode)

    return Runner(
        "pipeline",
        "f32",
        accuracy,
        frame,
        gpu_bytes=gpu_bytes,
        gpu_bytes_how="estimated from the packing dtypes and target formats "
        "(pipeline Backend reports no byte count)",
        stage_log=stage_log,
    )


def _compute_runner() -> Runner:
    from gpu_shading.testing import ComputeProbe

    cache: dict = {}

    def renderer(scene, draw, **options):
        key = (scene, id(draw), tuple(sorted(options.items())))
        if key not in cache:
            cache.clear()  # one renderer (and its buffers) at a time
            cache[key] = ComputeProbe(scene, draw, **options)
        return cache[key]

    def accuracy(scene, draw):
        r = renderer(scene, draw).render(linear=True, gbuffer=True)
        return r.linear.astype(np.float64), r.gbuffer.coverage.astype(np.float64)

    def frame(scene, draw):
        rr = renderer(scene, draw)
        return lambda: rr.render(linear=False, gbuffer=False).image

    primed: dict = {}

    def prime(scene, draw, frames):
        """Measure the pass times of ``scene`` now (before any render pass: see
        :data:`PLAUSIBLE_PASS_SHARE`); :meth:`Runner.passes` returns them later."""
        rr = renderer(scene, draw, timestamps=True)
        runs, walls = [], []
        for _ in range(frames + 1):
            t = rr.render(linear=False, gbuffer=False).timings
            runs.append({k: v for k, v in t.items() if k not in _NOT_PASSES})
            walls.append(t["frame"])
        runs, walls = runs[1:], walls[1:]
        cache.clear()
        if not runs or not runs[0]:
            primed[scene] = None
            return
        med = {k: float(np.median([r.get(k, 0.0) for r in runs])) for k in runs[0]}
        # A GPU cannot spend much less time in its passes than the frame takes end
        # to end on a software adapter, where nothing else runs.
        wall = float(np.median(walls))
        plausible = sum(med.values()) >= PLAUSIBLE_PASS_SHARE * wall
        primed[scene] = med if plausible else {"implausible": True}

    def passes(scene, draw, frames):
        return primed.get(scene)

    return Runner("compute", "f32", accuracy, frame, passes, prime=prime)


def make_runners(wanted: tuple[str, ...]) -> tuple[dict[str, Runner], dict[str, str]]:
    """Runners for the ``wanted`` backends that work here, and why the others do
    not (backend -> sentence)."""
    runners: dict[str, Runner] = {}
    absent: dict[str, str] = {}
    for name in wanted:
        if name == "reference":
            runners[name] = _reference_runner()
            continue
        module = f"gpu_shading.backends.{name}"
        if importlib.util.find_spec(module) is None:
            absent[name] = f"{module} is not in this installation"
            continue
        try:
            runners[name] = (
                _pipeline_runner() if name == "pipeline" else _compute_runner()
            )
        except DeviceError as exc:
            absent[name] = f"no wgpu adapter: {exc}"
    return runners, absent


def error_text(exc: BaseException) -> str:
    """``exc`` as one line of at most 500 characters (for records and tables)."""
    text = " ".join(f"{type(exc).__name__}: {exc}".split())
    return text[:500]


def supersampled(scene: Scene, s: int) -> Scene:
    """``scene`` at ``s`` x its width and height."""
    if s == 1:
        return scene
    return scene.with_output(
        width=s * scene.output.width, height=s * scene.output.height
    )


def time_together(
    runners: dict[str, Runner],
    scene: Scene,
    draw: DrawData,
    frames: int,
    warmup: int,
    s: int = 1,
) -> dict[str, dict]:
    """Frame times of several backends on one scene (rendered at ``s`` x its size and
    box-filtered when s > 1), their frames interleaved
    (:func:`timing.time_interleaved`): the basis of ratios between them. Per backend:
    :func:`timing.frame_stats`, the stage timings (median ms) and GPU pass times
    (median ms) where it has them; a backend whose frame fails gets ``{"error": ...}``.
    """
    out: dict[str, dict] = {}
    fns = {}
    big = supersampled(scene, s)
    for name, runner in runners.items():
        try:
            render = runner.frame(big, draw)
            fn = render if s == 1 else (lambda r=render: box_filter(r(), s))
            fn()  # fails here rather than inside the interleaved loop
            fns[name] = fn
        except Exception as exc:  # one failed frame is a record, not a failed study
            out[name] = {"error": error_text(exc)}
    if not fns:
        return out
    for name in fns:
        if runners[name].stage_log is not None:
            runners[name].stage_log.clear()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    times = timing.time_interleaved(fns, frames, warmup)
    for name, t in times.items():
        rec = timing.frame_stats(t) | {"warmup": warmup, "load_1min": load}
        rec["interleaved_with"] = sorted(n for n in fns if n != name)
        log = runners[name].stage_log
        if log is not None:
            rec["stages_ms"] = timing.stage_medians(log[warmup:])
        passes = runners[name].passes(big, draw, frames)
        if passes and passes.get("implausible"):
            rec["gpu_passes_note"] = (
                f"pass times summed to < {PLAUSIBLE_PASS_SHARE:.0%} of the frame: "
                "dropped"
            )
        elif passes:
            rec["gpu_passes_ms"] = {k: 1e3 * v for k, v in passes.items()}
        out[name] = rec
    return out


# ----------------------------------------------------------------------- the benches


def backend_frames(scene: Scene, draw: DrawData) -> dict[str, Callable]:
    """One frame function per GPU backend here (compute, and pipeline when
    installed), each keeping its renderer."""
    from gpu_shading.testing import ComputeProbe

    c = ComputeProbe(scene, draw)
    fns = {"compute": lambda: c.render(linear=False, gbuffer=False)}
    if pipeline_available():
        from gpu_shading.backends.pipeline import Backend as PipelineBackend

        p = PipelineBackend()
        fns["pipeline"] = lambda: p.render(scene, ("image",), draw=draw)
    return fns


def specialization_frames(scene: Scene, draw: DrawData) -> dict[tuple, Callable]:
    """Frame functions per (backend, specialise) for both GPU backends: the shaders
    built from the scene's feature key (True) or the general path (False)."""
    from gpu_shading.backends.pipeline import Backend as PipelineBackend
    from gpu_shading.testing import ComputeProbe

    fns = {}
    p = PipelineBackend()
    for spec in (True, False):
        c = ComputeProbe(scene, draw, specialize=spec)
        fns[("compute", spec)] = lambda c=c: c.render(linear=False, gbuffer=False)
        fns[("pipeline", spec)] = lambda spec=spec: p.render(
            scene, ("image",), draw=draw, specialize=spec
        )
    return fns


def compute_pass_times(scene: Scene, draw: DrawData, frames: int, **options) -> dict:
    """Median GPU seconds per compute pass (timestamp queries; {} without them)."""
    from gpu_shading.testing import ComputeProbe

    r = ComputeProbe(scene, draw, timestamps=True, **options)
    if not r.stage.timestamps:
        return {}
    r.render(linear=False, gbuffer=False)
    samples = [r.render(linear=False, gbuffer=False).timings for _ in range(frames)]
    names = [k for k in samples[-1] if k not in _NOT_PASSES]
    return {k: float(np.median([s.get(k, 0.0) for s in samples])) for k in names}


def compute_shading_times(scene: Scene, draw: DrawData, frames: int, warmup: int):
    """Per specialise (True, False): the compute backend's GPU seconds per frame of
    its shading passes (``shade`` plus ``light_vertices`` where Gouraud has it) and of
    all its passes, float64 [frames] each, specialised and general interleaved frame
    by frame; {} without timestamp queries."""
    from gpu_shading.testing import ComputeProbe

    rs = {
        spec: ComputeProbe(scene, draw, timestamps=True, specialize=spec)
        for spec in (True, False)
    }
    if not rs[True].stage.timestamps:
        return {}
    samples: dict = {True: [], False: []}
    for i in range(warmup + frames):
        for spec, r in rs.items():
            t = r.render(linear=False, gbuffer=False).timings
            if i >= warmup:
                samples[spec].append(t)
    out = {}
    for spec, ts in samples.items():
        shading = [t.get("shade", 0.0) + t.get("light_vertices", 0.0) for t in ts]
        total = [sum(v for k, v in t.items() if k not in _NOT_PASSES) for t in ts]
        out[spec] = (np.array(shading), np.array(total))
    return out


def pipeline_pass_times(scene: Scene, draw: DrawData, frames: int, warmup: int):
    """Per specialise (True, False): the pipeline backend's GPU seconds per frame of
    its render pass (rasterization and shading together), float64 [frames],
    specialised and general interleaved; {} without timestamp queries."""
    from gpu_shading.backends.pipeline import Backend as PipelineBackend

    r = PipelineBackend(timestamps=True)
    if not r.timestamps:
        return {}
    samples: dict = {True: [], False: []}
    for i in range(warmup + frames):
        for spec in (True, False):
            t = r.render(scene, ("image",), draw=draw, specialize=spec).timings
            if i >= warmup:
                samples[spec].append(t["render_pass"])
    return {spec: np.array(v) for spec, v in samples.items()}
