"""What accuracy costs in time: tessellated renders against the exact surface.

``python -m gpu_shading.study [--quick] [--out DIR]`` renders a sphere and a torus at
many tessellation levels with every backend and shading mode, measures the error
against the analytic ray-cast surface (:mod:`gpu_shading.analytic`) and the time per
frame, and writes ``study.json`` (every measurement and the machine),
``study.md`` (tables, targets) and ``pareto.png`` / ``scaling.png`` (with matplotlib).

Error (against analytic truth; the tessellated sphere is *inscribed* in the true one,
so coverage error is the geometric error of the silhouette):

* **coverage** -- per-pixel covered area. Truth: ``analytic.render(samples=8)``
  (8 x 8 stratified rays a pixel). Render: the coverage mask, box-filtered when
  supersampling (``spp`` = s x s: the scene rendered at s W x s H and averaged over
  s x s blocks, which puts the sub-samples at the truth's own stratified offsets).
  Reported over the *silhouette band*, the pixels where truth or render is partial or
  where they disagree: ``area_error_px`` = sum |c - c_true|, ``mean_abs``, ``rmse``,
  ``max``.
* **shading** -- on pixels fully covered in both and away from the silhouette (every
  pixel of their 3 x 3 neighbourhood fully covered in the truth), against
  ``analytic.render(samples=s)``: the same sub-samples as the render, so sampling is
  not counted as shading error. ``rmse`` / ``max`` / ``p99`` in *linear 8-bit levels*
  (|linear - linear_true| x 255, per channel; p99 of the per-pixel largest channel),
  and CIEDE2000 (``color.delta_e_2000`` on L*a*b* of the linear images:
  ``delta_e_mean`` / ``delta_e_p99`` / ``delta_e_max``); 1 Delta E_00 is about one
  just-noticeable difference.

Time: the median of ``frames`` (>= 10) calls after ``warmup`` calls, each a whole frame
as an application gets it: the 8-bit image read back to the CPU (the pipeline reads
``rgba32float`` and maps it through the LUT on the CPU, the compute backend applies the
LUT on the GPU and reads RGBA8), the backends' renderer objects kept across frames so
pipelines and buffers are cached. Frames for the error are rendered separately (with
the linear image and the G-buffer). Per-stage CPU timings of the backends and, where
the backend times its passes with ``timestamp-query`` (compute), GPU time per pass
(median of a separate timed run, so the queries do not perturb the frame time).

Slices (not the Cartesian product; :data:`FULL` and :data:`QUICK` give the levels):

* ``tessellation`` -- sphere, icosphere subdivisions x {flat, Gouraud, Phong} x every
  backend (the oracle on a subset of levels: it takes a second a frame).
* ``torus`` -- torus (major x minor sections) x shading modes x GPU backends.
* ``interpolation`` -- perspective-correct vs screen-space, coarse spheres, Gouraud
  and Phong shading.
* ``model`` -- Phong (R.V)^n vs Blinn-Phong (N.H)^n reflection, same n.
* ``resolution`` -- output sizes at two tessellations.
* ``supersampling`` -- 1, 4, 16 samples per pixel: the accuracy axis of silhouettes.
* ``precision`` -- one WGSL kernel (``wgsl/studies/precision.wgsl``) evaluating the
  same per-pixel Phong lighting in f32 and f64 (``shader-f64``) on the same inputs,
  with the whole scene moved 10^k away from the origin, against float64 numpy:
  where f64 stops paying off relative to the 8-bit output.
* ``peers`` -- pygfx and PyVista/VTK (:mod:`gpu_shading.peers`) on the same mesh and
  size, and every backend on the same scene: frame-time ratios.
* ``floor`` -- clear + readback of an empty frame (:class:`timing.EmptyFrame`).
* ``scaling`` -- frame time, growth exponent (log-log slope) and peak memory from 1k
  to 5.2M triangles and from 256^2 to 2048^2 pixels.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import importlib.metadata
import importlib.util
import json
import math
import os
import platform
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import analytic, camera, color, lighting, peers, reference, timing
from .errors import DeviceError
from .mesh import DrawData, prepare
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
)

MODES = ("flat", "gouraud", "phong")
GPU_BACKENDS = ("pipeline", "compute")
ALL_BACKENDS = ("reference",) + GPU_BACKENDS

#: Per-pass GPU times are measured in a first phase, before any render pass: on
#: lavapipe (Mesa 22.3) compute-pass timestamps read nearly zero once a render pass
#: has run in the process (seen by the compute backend's bench too, and confirmed
#: here). Pass times summing to less than this share of the frame's wall time are
#: dropped as that fault (recorded as implausible), not reported.
PLAUSIBLE_PASS_SHARE = 0.2

#: The standard scene of the targets: icosphere of 6 subdivisions, 512 x 512, Phong.
STANDARD_SUBDIVISIONS = 6
STANDARD_SIZE = 512


# ----------------------------------------------------------------------- scenes


def _lights():
    return (
        AmbientLight((0.05, 0.05, 0.05)),
        PointLight((3.0, 3.0, 4.0), (1.0, 0.95, 0.9), (1.0, 0.0, 0.01)),
        DirectionalLight((-1.0, 0.5, 0.5), (0.3, 0.3, 0.3)),
    )


def _material(model: str) -> Material:
    # ka + kd + ks <= 1 (the lecture's constraint); an integer shininess so that the
    # f64 precision kernel can use repeated squaring (Vulkan has no 64-bit pow).
    return Material(
        ka=(0.1, 0.05, 0.05), kd=(0.6, 0.25, 0.2), ks=0.3, shininess=40.0, model=model
    )


def sphere_scene(
    subdivisions: int,
    size: int = STANDARD_SIZE,
    mode: str = "phong",
    interpolation: str = "perspective",
    model: str = "phong",
) -> Scene:
    """A unit icosphere at the origin seen from 3.2 units (it fills ~90 % of the
    frame height), an ambient, a point and a directional light."""
    mesh = MeshSpec("icosphere", (("radius", 1.0), ("subdivisions", subdivisions)))
    return Scene(
        camera=Camera(eye=(0.0, 0.0, 3.2), fov_deg=40.0),
        lights=_lights(),
        objects=(Object(mesh=mesh, material=_material(model)),),
        shading=Shading(mode=mode, interpolation=interpolation),
        output=Output(width=size, height=size),
        source="<study sphere>",
    )


def torus_scene(
    sections: tuple[int, int],
    size: int = STANDARD_SIZE,
    mode: str = "phong",
    interpolation: str = "perspective",
    model: str = "phong",
) -> Scene:
    """A torus (R = 1, r = 0.4; ``sections`` = (major, minor)) seen obliquely from
    above, so the silhouette includes the inner hole."""
    major, minor = sections
    params = {
        "major_radius": 1.0,
        "minor_radius": 0.4,
        "major_sections": int(major),
        "minor_sections": int(minor),
    }
    mesh = MeshSpec("torus", tuple(sorted(params.items())))
    return Scene(
        camera=Camera(eye=(0.0, -2.6, 2.6), fov_deg=40.0, up=(0.0, 0.0, 1.0)),
        lights=_lights(),
        objects=(Object(mesh=mesh, material=_material(model)),),
        shading=Shading(mode=mode, interpolation=interpolation),
        output=Output(width=size, height=size),
        source="<study torus>",
    )


def triangles(obj: str, level) -> int:
    """Triangle count of the study's mesh: icosphere 20 * 4^s, torus 2 * major *
    minor."""
    if obj == "sphere":
        return 20 * 4 ** int(level)
    major, minor = level
    return 2 * int(major) * int(minor)


# ----------------------------------------------------------------------- points


@dataclass(frozen=True)
class Point:
    """One measured configuration (hashable: points shared by slices run once).

    ``level``: icosphere subdivisions (``object="sphere"``) or (major, minor) torus
    sections; ``spp``: samples per pixel, a square (1, 4, 16)."""

    object: str
    level: int | tuple[int, int]
    mode: str
    backend: str
    size: int = STANDARD_SIZE
    interpolation: str = "perspective"
    model: str = "phong"
    spp: int = 1

    @property
    def s(self) -> int:
        return math.isqrt(self.spp)

    def scene(self, size: int | None = None) -> Scene:
        make = sphere_scene if self.object == "sphere" else torus_scene
        level = self.level if self.object == "sphere" else tuple(self.level)
        return make(
            level,
            size or self.size,
            mode=self.mode,
            interpolation=self.interpolation,
            model=self.model,
        )

    @property
    def triangles(self) -> int:
        return triangles(self.object, self.level)

    def label(self) -> str:
        lv = self.level if self.object == "sphere" else "x".join(map(str, self.level))
        extra = [] if self.interpolation == "perspective" else ["screen"]
        extra += [] if self.model == "phong" else ["blinn"]
        extra += [] if self.spp == 1 else [f"{self.spp}spp"]
        tail = (" " + " ".join(extra)) if extra else ""
        return f"{self.backend} {self.object} {lv} {self.mode} {self.size}px{tail}"


# ----------------------------------------------------------------------- config


@dataclass(frozen=True)
class StudyConfig:
    """The levels of every slice (see the module docstring)."""

    name: str
    size: int
    subdivisions: tuple[int, ...]
    reference_subdivisions: tuple[int, ...]
    reference_modes: tuple[str, ...]
    torus_size: int
    torus_sections: tuple[tuple[int, int], ...]
    torus_modes: tuple[str, ...]
    interpolation_subdivisions: tuple[int, ...]
    interpolation_reference: tuple[int, ...]
    model_subdivisions: tuple[int, ...]
    resolutions: tuple[int, ...]
    resolution_subdivisions: tuple[int, ...]
    spp: tuple[int, ...]
    spp_size: int
    spp_subdivisions: tuple[int, ...]
    precision_size: int
    precision_offsets: tuple[float, ...]
    peer_subdivisions: tuple[int, ...]
    peer_reference: tuple[int, ...]
    scaling_subdivisions: tuple[int, ...]
    scaling_resolutions: tuple[int, ...]
    frames: int = 10
    warmup: int = 2
    truth_samples: int = 8
    peers: tuple[str, ...] = tuple(peers.PEERS)
    backends: tuple[str, ...] = ALL_BACKENDS

    def replace(self, **changes) -> StudyConfig:
        return dataclasses.replace(self, **changes)


FULL = StudyConfig(
    name="full",
    size=512,
    subdivisions=(0, 1, 2, 3, 4, 5, 6, 7),
    reference_subdivisions=(1, 3, 5, 7),
    reference_modes=MODES,
    torus_size=256,
    torus_sections=((8, 4), (16, 8), (32, 16), (64, 32), (128, 64), (256, 128)),
    torus_modes=MODES,
    interpolation_subdivisions=(0, 1, 2, 3, 4),
    interpolation_reference=(1, 3),
    model_subdivisions=(1, 3, 5, 7),
    resolutions=(128, 256, 512, 1024),
    resolution_subdivisions=(4, 6),
    spp=(1, 4, 16),
    spp_size=512,
    spp_subdivisions=(2, 4, 6),
    precision_size=256,
    precision_offsets=(0.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6),
    peer_subdivisions=(6, 7),
    peer_reference=(6,),
    scaling_subdivisions=(3, 4, 5, 6, 7, 8, 9),
    scaling_resolutions=(256, 512, 1024, 2048),
)

#: Under two minutes on 2 cores: smaller images, fewer levels, scaling to 327,680
#: triangles and 1024^2 (the 1.3M -> 5.2M linearity target needs the full run).
QUICK = StudyConfig(
    name="quick",
    size=192,
    subdivisions=(0, 1, 2, 3, 4, 5),
    reference_subdivisions=(1, 3, 5),
    reference_modes=("phong",),
    torus_size=96,
    torus_sections=((8, 4), (32, 16), (128, 64)),
    torus_modes=("gouraud", "phong"),
    interpolation_subdivisions=(1,),
    interpolation_reference=(),
    model_subdivisions=(2, 4),
    resolutions=(64, 128, 192),
    resolution_subdivisions=(4,),
    spp=(1, 4, 16),
    spp_size=96,
    spp_subdivisions=(2, 4),
    precision_size=128,
    precision_offsets=(0.0, 1e2, 1e4, 1e6),
    peer_subdivisions=(6,),
    peer_reference=(),
    scaling_subdivisions=(3, 5, 7),
    scaling_resolutions=(256, 512, 1024),
)


def slices(cfg: StudyConfig, backends: tuple[str, ...]) -> dict[str, list[Point]]:
    """The accuracy slices of ``cfg`` for the ``backends`` that run here."""
    gpu = [b for b in GPU_BACKENDS if b in backends]
    ref = "reference" in backends
    out: dict[str, list[Point]] = {}
    pts = []
    for s in cfg.subdivisions:
        for mode in MODES:
            if ref and s in cfg.reference_subdivisions and mode in cfg.reference_modes:
                pts.append(Point("sphere", s, mode, "reference", cfg.size))
            pts += [Point("sphere", s, mode, b, cfg.size) for b in gpu]
    out["tessellation"] = pts
    out["torus"] = [
        Point("torus", sec, mode, b, cfg.torus_size)
        for sec in cfg.torus_sections
        for mode in cfg.torus_modes
        for b in gpu
    ]
    pts = []
    for s in cfg.interpolation_subdivisions:
        for mode in ("gouraud", "phong"):
            for interp in ("perspective", "screen"):
                bs = list(gpu) + (
                    ["reference"] if ref and s in cfg.interpolation_reference else []
                )
                pts += [Point("sphere", s, mode, b, cfg.size, interp) for b in bs]
    out["interpolation"] = pts
    out["model"] = [
        Point("sphere", s, mode, b, cfg.size, model=model)
        for s in cfg.model_subdivisions
        for mode in ("gouraud", "phong")
        for model in ("phong", "blinn")
        for b in gpu
    ]
    out["resolution"] = [
        Point("sphere", s, "phong", b, size)
        for s in cfg.resolution_subdivisions
        for size in cfg.resolutions
        for b in gpu
    ]
    out["supersampling"] = [
        Point("sphere", s, "phong", b, cfg.spp_size, spp=n)
        for s in cfg.spp_subdivisions
        for n in cfg.spp
        for b in gpu
    ]
    return out


# ----------------------------------------------------------------------- backends


@dataclass
class Runner:
    """One backend as the study drives it.

    ``accuracy(scene, draw)`` -> (linear float64 [H, W, 3], coverage float64 [H, W]);
    ``frame(scene, draw)`` -> a zero-argument function rendering one frame to the
    8-bit image (what is timed); ``passes(scene, draw, frames)`` -> median GPU seconds
    per pass or None; ``gpu_bytes(scene, draw)`` -> bytes of GPU buffers and textures
    or None; ``precision``: the arithmetic of its shading."""

    name: str
    precision: str
    accuracy: Callable
    frame: Callable
    passes: Callable = lambda scene, draw, frames: None
    gpu_bytes: Callable = lambda scene, draw: None
    gpu_bytes_how: str = "not reported"


def _reference_runner() -> Runner:
    def accuracy(scene, draw):
        r = reference.render(scene, draw)
        return r.linear, r.gbuffer.coverage.astype(np.float64)

    def frame(scene, draw):
        return lambda: reference.render(scene, draw)

    return Runner("reference", "f64", accuracy, frame)


def pipeline_gpu_bytes(draw: DrawData, width: int, height: int, mode: str) -> int:
    """Bytes of the GPU buffers and textures a
    :class:`~gpu_shading.backends.pipeline.PipelineRenderer` frame without G-buffer
    readback uses, from the sizes its docstring describes: vertex (and index) buffers
    from the packing dtypes, the rgba32float colour + r32uint triangle id +
    depth32float targets and the colour staging buffer (uniforms and the light and
    material tables, < 1 kB, left out)."""
    from .gpu import packing, readback

    if mode == "flat":
        geometry = 3 * draw.n_faces * packing.FLAT_VERTEX_DTYPE.itemsize
    else:
        geometry = len(draw.positions) * packing.VERTEX_DTYPE.itemsize
        geometry += 12 * draw.n_faces
    targets = width * height * (16 + 4 + 4)
    staging = readback.texture_rows(width, 16) * height
    return int(geometry + targets + staging)


def _pipeline_runner() -> Runner:
    from .backends.pipeline import PipelineRenderer

    renderer = PipelineRenderer()
    stage_log: list[dict] = []

    def accuracy(scene, draw):
        r = renderer.render(scene, draw, gbuffer=True)
        return r.linear.astype(np.float64), r.gbuffer.coverage.astype(np.float64)

    def frame(scene, draw):
        def run():
            r = renderer.render(scene, draw, gbuffer=False)
            stage_log.append(dict(r.timings))
            return r.image

        return run

    def gpu_bytes(scene, draw):
        reported = getattr(renderer, "gpu_bytes", None)
        if reported is not None:
            return int(reported() if callable(reported) else reported)
        W, H = scene.output.width, scene.output.height
        return pipeline_gpu_bytes(draw, W, H, scene.shading.mode)

    runner = Runner(
        "pipeline",
        "f32",
        accuracy,
        frame,
        gpu_bytes=gpu_bytes,
        gpu_bytes_how="estimated from the packing dtypes and target formats "
        "(PipelineRenderer reports no byte count)",
    )
    runner.stage_log = stage_log  # type: ignore[attr-defined]
    return runner


def _compute_runner() -> Runner:
    from .backends.compute import ComputeRenderer

    cache: dict = {}

    def renderer(scene, draw, **options):
        key = (scene, id(draw), tuple(sorted(options.items())))
        if key not in cache:
            cache.clear()  # one renderer (and its buffers) at a time
            cache[key] = ComputeRenderer(scene, draw, **options)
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
        :data:`PLAUSIBLE_PASS_SHARE`); :func:`time_point` picks them up later."""
        rr = renderer(scene, draw, timestamps=True)
        runs, walls = [], []
        for _ in range(frames + 1):
            t = rr.render(linear=False, gbuffer=False).timings
            runs.append({k: v for k, v in t.items() if k not in ("frame", "frames")})
            walls.append(t["frame"])
        runs, walls = runs[1:], walls[1:]
        cache.clear()
        if not runs or not runs[0]:
            primed[scene] = None
            return
        med = {k: float(np.median([r.get(k, 0.0) for r in runs])) for k in runs[0]}
        # A GPU cannot spend much less time in its passes than the frame takes end
        # to end on a software adapter, where nothing else runs: pass times summing
        # to under a fifth of the frame are the lavapipe read-out fault, not data.
        wall = float(np.median(walls))
        plausible = sum(med.values()) >= PLAUSIBLE_PASS_SHARE * wall
        primed[scene] = med if plausible else {"implausible": True}

    def passes(scene, draw, frames):
        return primed.get(scene)

    def gpu_bytes(scene, draw):
        rr = renderer(scene, draw)
        reported = getattr(rr, "gpu_bytes", None)
        if reported is None:
            return None
        return int(reported() if callable(reported) else reported)

    runner = Runner("compute", "f32", accuracy, frame, passes, gpu_bytes)
    runner.prime = prime  # type: ignore[attr-defined]
    return runner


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


# ----------------------------------------------------------------------- truth


class Truth:
    """Analytic renders, cached by (object, model, size, samples): the truth does not
    depend on tessellation or shading mode."""

    def __init__(self):
        self._cache: dict = {}
        self.seconds: dict[str, float] = {}

    def get(self, point: Point, samples: int) -> analytic.AnalyticResult:
        key = (point.object, point.model, point.size, samples)
        if key not in self._cache:
            t0 = time.perf_counter()
            # The truth's level is irrelevant (exact surface); any valid one will do.
            probe = dataclasses.replace(
                point, level=0 if point.object == "sphere" else (8, 4)
            )
            self._cache[key] = analytic.render(probe.scene(), samples)
            self.seconds["/".join(map(str, key))] = time.perf_counter() - t0
        return self._cache[key]


# ----------------------------------------------------------------------- errors


def box_filter(a: np.ndarray, s: int) -> np.ndarray:
    """Average ``s x s`` blocks: ``[s H, s W, ...]`` -> ``[H, W, ...]`` (float64)."""
    if s == 1:
        return np.asarray(a, np.float64)
    H, W = a.shape[0] // s, a.shape[1] // s
    b = np.asarray(a, np.float64).reshape((H, s, W, s) + a.shape[2:])
    return b.mean(axis=(1, 3))


def interior_mask(truth_coverage: np.ndarray) -> np.ndarray:
    """Pixels whose 3 x 3 neighbourhood is fully covered in the truth: bool [H, W]."""
    full = truth_coverage >= 1.0
    out = np.zeros_like(full)
    if full.shape[0] < 3 or full.shape[1] < 3:
        return out
    inner = np.ones((full.shape[0] - 2, full.shape[1] - 2), bool)
    for dy in range(3):
        for dx in range(3):
            inner &= full[dy : dy + full.shape[0] - 2, dx : dx + full.shape[1] - 2]
    out[1:-1, 1:-1] = inner
    return out


def coverage_errors(coverage: np.ndarray, truth: np.ndarray) -> dict:
    """Silhouette error of a coverage image (float [H, W] in [0, 1]) against the
    analytic area coverage ``truth`` (float [H, W])."""
    d = np.abs(np.asarray(coverage, np.float64) - truth)
    partial = lambda c: (c > 0.0) & (c < 1.0)  # noqa: E731
    band = partial(truth) | partial(coverage) | (d > 0)
    n = int(band.sum())
    db = d[band]
    return {
        "band_pixels": n,
        "area_error_px": float(d.sum()),
        "mean_abs": float(db.mean()) if n else 0.0,
        "rmse": float(np.sqrt(np.mean(db * db))) if n else 0.0,
        "max": float(db.max()) if n else 0.0,
    }


def _lab(linear: np.ndarray) -> np.ndarray:
    return color.xyz_to_lab(color.rgb_to_xyz(np.clip(linear, 0.0, 1.0)))


def shading_errors(
    linear: np.ndarray, truth_linear: np.ndarray, mask: np.ndarray
) -> dict:
    """Errors of ``linear`` (float [H, W, 3]) against ``truth_linear`` on ``mask``
    (bool [H, W]): linear 8-bit levels and CIEDE2000."""
    n = int(mask.sum())
    if n == 0:
        return {"pixels": 0}
    a = np.asarray(linear, np.float64)[mask]
    b = np.asarray(truth_linear, np.float64)[mask]
    d = np.abs(a - b) * 255.0
    de = color.delta_e_2000(_lab(a), _lab(b))
    per_pixel = d.max(axis=-1)
    return {
        "pixels": n,
        "rmse": float(np.sqrt(np.mean(d * d))),
        "max": float(d.max()),
        "p99": float(np.percentile(per_pixel, 99)),
        "delta_e_mean": float(de.mean()),
        "delta_e_p99": float(np.percentile(de, 99)),
        "delta_e_max": float(de.max()),
    }


def evaluate(
    point: Point, linear: np.ndarray, coverage: np.ndarray, truth: Truth, samples: int
) -> dict:
    """Coverage and shading errors of a render at ``point.s`` x the point's size,
    box-filtered to the point's size (``samples``: the truth's rays a pixel per
    axis for coverage)."""
    s = point.s
    lin = box_filter(linear, s)
    cov = box_filter(coverage, s)
    t_cov = truth.get(point, samples)
    t_shade = truth.get(point, s) if s != samples else t_cov
    mask = interior_mask(t_cov.coverage) & (cov >= 1.0)
    return {
        "coverage": coverage_errors(cov, t_cov.coverage)
        | {"truth_samples": samples * samples},
        "shading": shading_errors(lin, t_shade.linear, mask) | {"truth_samples": s * s},
    }


# ----------------------------------------------------------------------- timing


def _stage_medians(log: list[dict]) -> dict:
    if not log:
        return {}
    keys = [k for k in log[0] if isinstance(log[0][k], (int, float))]
    return {k: 1e3 * float(np.median([r.get(k, 0.0) for r in log])) for k in keys}


def _frame_stats(t_s) -> dict:
    """Median (the reported time), min and quartiles of frame times, in ms."""
    t = 1e3 * np.asarray(t_s, np.float64)
    return {
        "median_ms": float(np.median(t)),
        "min_ms": float(t.min()),
        "p25_ms": float(np.percentile(t, 25)),
        "p75_ms": float(np.percentile(t, 75)),
        "frames_ms": [round(float(v), 4) for v in t],
    }


def _merge_times(a: dict, b: dict) -> dict:
    """One timing record from two runs of the same frame (before and after the
    peers ran): statistics over both runs' frames, stage medians averaged."""
    out = a | _frame_stats(1e-3 * np.array(a["frames_ms"] + b["frames_ms"]))
    out["runs"] = 2
    for key in ("stages_ms", "gpu_passes_ms"):
        if key in a and key in b:
            out[key] = {k: 0.5 * (v + b[key].get(k, v)) for k, v in a[key].items()}
    return out


def time_point(
    runner: Runner, scene: Scene, draw: DrawData, s: int, frames: int, warmup: int
) -> dict:
    """Frame time of ``scene`` (rendered at ``s`` x its size and box-filtered when
    s > 1): median and every frame in ms, the backend's stage timings (median ms) and
    GPU pass times (median ms) where it has them."""
    big = _supersampled(scene, s)
    render = runner.frame(big, draw)
    if s == 1:
        fn = render
    else:

        def fn():
            return box_filter(render(), s)

    log = getattr(runner, "stage_log", None)
    if log is not None:
        log.clear()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    t = timing.time_frames(fn, frames, warmup)
    out = _frame_stats(t) | {"warmup": warmup, "load_1min": load}
    if log is not None:
        out["stages_ms"] = _stage_medians(log[warmup:])
    passes = runner.passes(big, draw, frames)
    if passes and passes.get("implausible"):
        out["gpu_passes_note"] = (
            f"pass times summed to < {PLAUSIBLE_PASS_SHARE:.0%} of the frame: dropped"
        )
    elif passes:
        out["gpu_passes_ms"] = {k: 1e3 * v for k, v in passes.items()}
    return out


def _supersampled(scene: Scene, s: int) -> Scene:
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
    """:func:`time_point` for several backends on one scene, their frames
    interleaved (:func:`timing.time_interleaved`): the basis of ratios between them.
    A backend whose frame fails gets ``{"error": ...}``."""
    out: dict[str, dict] = {}
    fns = {}
    big = _supersampled(scene, s)
    for name, runner in runners.items():
        try:
            render = runner.frame(big, draw)
            fn = render if s == 1 else (lambda r=render: box_filter(r(), s))
            fn()  # fails here rather than inside the interleaved loop
            fns[name] = fn
        except Exception as exc:
            out[name] = {"error": _error_text(exc)}
    if not fns:
        return out
    for name in fns:
        log = getattr(runners[name], "stage_log", None)
        if log is not None:
            log.clear()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    times = timing.time_interleaved(fns, frames, warmup)
    for name, t in times.items():
        rec = _frame_stats(t) | {"warmup": warmup, "load_1min": load}
        rec["interleaved_with"] = sorted(n for n in fns if n != name)
        log = getattr(runners[name], "stage_log", None)
        if log is not None:
            rec["stages_ms"] = _stage_medians(log[warmup:])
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


# ----------------------------------------------------------------------- precision


def _sphere_hits(scene: Scene, size: int):
    """Points and unit normals where pixel-centre rays hit the scene's unit sphere at
    the origin: (P float64 [n, 3], N float64 [n, 3])."""
    inv = np.linalg.inv(camera.clip_from_world(scene.camera, size, size))
    y, x = np.mgrid[0:size, 0:size] + 0.5
    ndc = np.stack([x / size * 2 - 1, 1 - y / size * 2], -1).reshape(-1, 2)

    def unproject(z):
        p = np.concatenate([ndc, np.full((len(ndc), 1), z), np.ones((len(ndc), 1))], 1)
        q = p @ inv.T
        return q[:, :3] / q[:, 3:]

    o = unproject(0.0)
    d = unproject(1.0) - o
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    b = np.sum(o * d, 1)
    disc = b * b - (np.sum(o * o, 1) - 1.0)
    hit = disc >= 0
    t = -b[hit] - np.sqrt(disc[hit])
    P = o[hit] + t[:, None] * d[hit]
    return P, P / np.linalg.norm(P, axis=1, keepdims=True)


def _precision_params(scene: Scene, shift: np.ndarray, n_pixels: int) -> np.ndarray:
    amb = next(x for x in scene.lights if isinstance(x, AmbientLight))
    pt = next(x for x in scene.lights if isinstance(x, PointLight))
    dl = next(x for x in scene.lights if isinstance(x, DirectionalLight))
    m = scene.objects[0].material
    p = np.concatenate(
        [
            np.asarray(scene.camera.eye) + shift,
            np.asarray(pt.position) + shift,
            pt.intensity,
            pt.attenuation,
            lighting.safe_normalize(np.asarray(dl.direction)),
            dl.intensity,
            amb.intensity,
            m.ka,
            m.kd,
            m.ks,
            [m.shininess, n_pixels],
        ]
    )
    return p.astype(np.float64)


class PrecisionKernel:
    """``wgsl/studies/precision.wgsl`` with the f32 or f64 scalar file (the entry
    ``studies/precision_f32.wgsl`` or ``precision_f64.wgsl``), dispatched over n
    pixels (inputs and outputs in that precision)."""

    def __init__(self, gpu, precision: str):
        import wgpu

        from .gpu.shaders import load

        self.gpu, self.device = gpu, gpu.device
        self.dtype = np.float64 if precision == "f64" else np.float32
        src = load(f"studies/precision_{precision}.wgsl")
        module = self.device.create_shader_module(code=src)
        self.pipeline = self.device.create_compute_pipeline(
            layout="auto", compute={"module": module, "entry_point": "shade_pixels"}
        )
        self.timer = timing.PassTimer(gpu, 1) if gpu.has("timestamp-query") else None
        self._wgpu = wgpu

    def __call__(self, P, N, params, repeats: int = 1):
        """Shade ``repeats`` times; returns (colours float64 [n, 3], median GPU
        seconds of the pass (timestamps) or None, median wall seconds from submit to
        done)."""
        wgpu = self._wgpu
        d = self.device
        S = wgpu.BufferUsage.STORAGE
        bufs = [
            d.create_buffer_with_data(
                data=np.ascontiguousarray(a, self.dtype).tobytes(), usage=S
            )
            for a in (P, N, params)
        ]
        n = len(P)
        nbytes = 3 * n * np.dtype(self.dtype).itemsize
        out = d.create_buffer(size=nbytes, usage=S | wgpu.BufferUsage.COPY_SRC)
        bg = d.create_bind_group(
            layout=self.pipeline.get_bind_group_layout(0),
            entries=[
                {"binding": i, "resource": {"buffer": b, "offset": 0, "size": b.size}}
                for i, b in enumerate(bufs + [out])
            ],
        )
        times, walls = [], []
        for _ in range(repeats):
            t0 = time.perf_counter()
            enc = d.create_command_encoder()
            desc = {}
            if self.timer is not None:
                desc["timestamp_writes"] = self.timer.writes("shade")
            cp = enc.begin_compute_pass(**desc)
            cp.set_pipeline(self.pipeline)
            cp.set_bind_group(0, bg)
            cp.dispatch_workgroups(-(-n // 64))
            cp.end()
            if self.timer is not None:
                self.timer.resolve(enc)
            d.queue.submit([enc.finish()])
            # Wait for the dispatch by reading 16 bytes of its output (wgpu 0.32's
            # on_submitted_work_done_sync fails with a cffi callback type error).
            d.queue.read_buffer(out, 0, 16)
            walls.append(time.perf_counter() - t0)
            if self.timer is not None:
                times.append(self.timer.seconds()["shade"])
        res = np.frombuffer(d.queue.read_buffer(out), self.dtype).reshape(n, 3)
        for b in bufs + [out]:
            b.destroy()
        gpu_s = float(np.median(times)) if times else None
        return res.astype(np.float64), gpu_s, float(np.median(walls))


def precision_study(gpu, size: int, offsets, repeats: int = 10, progress=None):
    """Per-pixel Phong lighting of the standard sphere in f32 and f64 against float64
    numpy, with the scene moved ``offset`` along (1, 1, 1)/sqrt(3).

    Variants: ``f32-world`` (world coordinates rounded to f32, as a float32 vertex
    buffer holds them), ``f32-camera`` (camera-relative: the eye subtracted in float64
    before the rounding, as the pipeline backend packs its buffers), ``f64-world``.
    Returns a list of records (levels are linear 8-bit levels)."""
    scene = sphere_scene(STANDARD_SUBDIVISIONS, size)
    P, N = _sphere_hits(scene, size)
    mats = lighting.MaterialArrays.table((scene.objects[0].material,))
    truth = lighting.shade(
        P, N, reference.view_vectors(scene, P), mats.take(np.zeros(len(P), int)),
        scene.lights,
    )  # fmt: skip
    truth_levels = color.quantize(truth)
    kernels = {"f32": PrecisionKernel(gpu, "f32")}
    if gpu.has("shader-f64"):
        kernels["f64"] = PrecisionKernel(gpu, "f64")
    axis = np.ones(3) / np.sqrt(3.0)
    out = []
    for offset in offsets:
        shift = offset * axis
        variants = {"f32-world": ("f32", P + shift, shift)}
        # Camera-relative: world minus the (shifted) eye, in float64, then rounded.
        eye = np.asarray(scene.camera.eye) + shift
        variants["f32-camera"] = ("f32", P + shift - eye, shift - eye)
        if "f64" in kernels:
            variants["f64-world"] = ("f64", P + shift, shift)
        for name, (prec, pts, sh) in variants.items():
            params = _precision_params(scene, sh, len(P))
            col, gpu_s, wall_s = kernels[prec](pts, N, params, repeats)
            d = np.abs(col - truth) * 255.0
            flips = np.any(color.quantize(col) != truth_levels, axis=-1)
            out.append(
                {
                    "offset": float(offset),
                    "variant": name,
                    "precision": prec,
                    "pixels": int(len(P)),
                    "max_levels": float(d.max()),
                    "rmse_levels": float(np.sqrt(np.mean(d * d))),
                    "p99_levels": float(np.percentile(d.max(-1), 99)),
                    "level_flip_fraction": float(flips.mean()),
                    "gpu_ms": None if gpu_s is None else 1e3 * gpu_s,
                    "wall_ms": 1e3 * wall_s,
                }
            )
        if progress is not None:
            progress.step(f"precision offset {offset:g}")
    return out


def precision_summary(records: list[dict]) -> list[str]:
    """Sentences on where f64 stops paying off, from :func:`precision_study`."""
    by = {}
    for r in records:
        by.setdefault(r["variant"], {})[r["offset"]] = r
    lines = []
    f32 = by.get("f32-world", {})
    f64 = by.get("f64-world", {})
    cam = by.get("f32-camera", {})
    if not f32:
        return lines
    offs = sorted(f32)
    ok = [o for o in offs if f32[o]["max_levels"] <= 1.0]
    bad = [o for o in offs if f32[o]["max_levels"] > 1.0]
    first_bad = bad[0] if bad else None
    if first_bad is None:
        lines.append(
            f"f32 in world coordinates stays within 1 linear 8-bit level of float64 "
            f"at every offset measured (up to {offs[-1]:g}): f64 does not pay off here."
        )
    else:
        last_ok = max([o for o in ok if o < first_bad], default=None)
        lines.append(
            f"f32 in world coordinates: max error {f32[first_bad]['max_levels']:.2f} "
            f"levels once the scene lies {first_bad:g} units from the origin"
            + (
                f" (within 1 level up to {last_ok:g}: "
                f"{f32[last_ok]['max_levels']:.3f} levels there)"
                if last_ok is not None
                else ""
            )
            + "."
        )
    if f64:
        worst = max(f64.values(), key=lambda r: r["max_levels"])
        flip32 = f32[offs[0]]["level_flip_fraction"]
        flip64 = f64[offs[0]]["level_flip_fraction"]
        lines.append(
            f"f64 stays within {worst['max_levels']:.2g} levels at every offset; "
            f"against the 8-bit output it pays off only where f32 exceeds a level, "
            f"and changes 8-bit levels on {100 * flip32:.3f} % (f32) vs "
            f"{100 * flip64:.3f} % (f64) of the pixels at offset {offs[0]:g} (values "
            "on a quantiser boundary)."
        )
        t32 = [r["gpu_ms"] for r in f32.values() if r["gpu_ms"] is not None]
        t64 = [r["gpu_ms"] for r in f64.values() if r["gpu_ms"] is not None]
        w32 = [r["wall_ms"] for r in f32.values()]
        w64 = [r["wall_ms"] for r in f64.values()]
        timed = (
            f"GPU pass f64 {np.median(t64):.3f} ms vs f32 {np.median(t32):.3f} ms "
            f"({np.median(t64) / np.median(t32):.2f}x); "
            if t32 and t64
            else ""
        )
        lines.append(
            f"Kernel time (median over offsets), {f32[offs[0]]['pixels']} pixels: "
            f"{timed}submit to done f64 {np.median(w64):.3f} ms vs f32 "
            f"{np.median(w32):.3f} ms."
        )
    if cam:
        worst = max(cam.values(), key=lambda r: r["max_levels"])
        lines.append(
            f"Camera-relative f32 (how the pipeline backend packs its buffers) stays "
            f"within {worst['max_levels']:.3f} levels at every offset: it removes the "
            f"need for f64 in the lighting."
        )
    return lines


# ----------------------------------------------------------------------- machine


def machine(gpu=None, absent: dict | None = None) -> dict:
    """What the study ran on: OS, CPU, memory, Python and package versions, adapter."""
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = None
    try:
        import psutil

        mem = int(psutil.virtual_memory().total)
    except ImportError:
        try:
            mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
        except (ValueError, OSError):
            pass
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:
        cores = os.cpu_count()
    versions = {}
    for pkg in ("numpy", "wgpu", "trimesh", "matplotlib", "tqdm", "psutil"):
        try:
            versions[pkg] = importlib.metadata.version(pkg)
        except importlib.metadata.PackageNotFoundError:
            versions[pkg] = None
    for p in peers.PEERS:
        versions[p] = peers.version(p)
    out = {
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpu": cpu,
        "cores": cores,
        "memory_bytes": mem,
        "versions": versions,
        "adapter_choice": os.environ.get("GPU_SHADING_ADAPTER", "auto"),
        # Other work on the machine competes for the same cores: recorded, not hidden.
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "backends_absent": absent or {},
    }
    if gpu is not None:
        out["adapter"] = {
            k: gpu.info.get(k)
            for k in ("device", "adapter_type", "backend_type", "description", "vendor")
        }
        out["features"] = sorted(gpu.features)
        out["limits"] = {
            k: gpu.limits[k]
            for k in (
                "max-texture-dimension-2d",
                "max-storage-buffer-binding-size",
                "max-buffer-size",
            )
            if k in gpu.limits
        }
    return out


# ----------------------------------------------------------------------- progress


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


# ----------------------------------------------------------------------- the run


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


def _error_text(exc: BaseException) -> str:
    text = " ".join(f"{type(exc).__name__}: {exc}".split())  # one line (tables)
    return text[:500]


def measure_point(
    point: Point, runner: Runner, draws: _Draws, truth: Truth, cfg: StudyConfig
) -> dict:
    """Errors and frame time of one point."""
    rec = measure_accuracy(point, runner, draws, truth, cfg)
    if "error" not in rec:
        try:
            rec["time"] = time_point(
                runner, point.scene(), draws.get(point), point.s, cfg.frames, cfg.warmup
            )
        except Exception as exc:  # one failed point is a record, not a failed study
            rec["error"] = _error_text(exc)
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
        rec["error"] = _error_text(exc)
    return rec


def _floor(gpu, size: int, frames: int, warmup: int) -> dict:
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
        into[name] = _merge_times(into[name], t) if ok else t
    if second:
        for name, _ in ours:
            progress.step(f"peers: {name} {draw.n_faces} tris")


def _peers_slice(cfg, runners, gpu, progress) -> dict:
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
            entry["floor"] = _floor(gpu, STANDARD_SIZE, cfg.frames, cfg.warmup)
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
            rec["error"] = _error_text(exc)
        recs[name] = rec
    for name, t in time_together(ok, scene, draw, cfg.frames, cfg.warmup).items():
        if "error" in t:
            recs[name]["error"] = t["error"]
        else:
            recs[name]["time"] = t
    return list(recs.values())


def _scaling_slice(cfg, runners, gpu, progress) -> dict:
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
            out["floor"].append(_floor(gpu, size, cfg.frames, cfg.warmup))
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
                e[f"{axis}_all"] = growth_exponent(x, t)
                e[f"{axis}_last_two"] = growth_exponent(x[-2:], t[-2:])
                e[f"{axis}_range"] = [x[-2], x[-1]]
    return res


growth_exponent = timing.growth_exponent


def pass_time_scenes(cfg: StudyConfig, points) -> list[Scene]:
    """The scenes whose compute pass times the study measures up front: the
    tessellation slice's, the peers' and the scaling slice's (in that order, each
    once)."""
    out: dict[Scene, None] = {}
    for p in points:
        if p.backend == "compute" and p.spp == 1 and p.object == "sphere":
            if p.size == cfg.size and p.interpolation == "perspective":
                if p.model == "phong":
                    out.setdefault(p.scene(), None)
    for s in cfg.peer_subdivisions:
        out.setdefault(sphere_scene(s, STANDARD_SIZE), None)
    for s in cfg.scaling_subdivisions:
        out.setdefault(sphere_scene(s, STANDARD_SIZE), None)
    for size in cfg.scaling_resolutions:
        out.setdefault(sphere_scene(STANDARD_SUBDIVISIONS, size), None)
    return list(out)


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
        from .gpu.device import get_gpu

        gpu = get_gpu()
    host = machine(gpu, absent)
    sl = slices(cfg, tuple(runners))
    unique: dict[Point, list[str]] = {}
    for name, pts in sl.items():
        for p in pts:
            unique.setdefault(p, []).append(name)
    prime = getattr(runners.get("compute"), "prime", None)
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
        _floor(gpu, STANDARD_SIZE, cfg.frames, cfg.warmup) if gpu is not None else None
    )
    bar.step("floor")
    results["peers"] = _peers_slice(cfg, runners, gpu, bar)
    results["scaling"] = _scaling_slice(cfg, runners, gpu, bar)
    bar.close()
    summarise(results)
    results["wall_seconds"] = time.perf_counter() - t_start
    if hasattr(os, "getloadavg"):
        results["machine"]["load_average_end"] = list(os.getloadavg())
    if out_dir is not None:
        write_outputs(results, Path(out_dir), plots=plots)
    return results


# ----------------------------------------------------------------------- targets


def summarise(results: dict) -> dict:
    """(Re)compute the targets, answers and precision sentences of ``results`` from
    its measurements (in place; returned)."""
    results["targets"] = targets(results)
    results["answers"] = answers(results)
    results["precision_summary"] = precision_summary(results["precision"])
    return results


def _median(rec) -> float | None:
    t = rec.get("time") if isinstance(rec, dict) else None
    if t is None and isinstance(rec, dict):
        t = rec if "median_ms" in rec else None
    return None if t is None else t.get("median_ms")


def _where_time_goes(rec: dict) -> str:
    t = rec.get("time", rec)
    parts = []
    if t.get("stages_ms"):
        parts.append(
            "stages "
            + ", ".join(
                f"{k} {v:.1f} ms" for k, v in t["stages_ms"].items() if v >= 0.05
            )
        )
    if t.get("gpu_passes_ms"):
        top = sorted(t["gpu_passes_ms"].items(), key=lambda kv: -kv[1])[:4]
        parts.append("GPU passes " + ", ".join(f"{k} {v:.1f} ms" for k, v in top))
    return "; ".join(parts) or "no stage timings"


def targets(results: dict) -> list[dict]:
    """The issue's targets as measured ratios: ``ratio`` (the worst case over the
    measured scenes), ``want``, ``met`` (None: not measured) and a ``note``."""
    out = []
    tri = [r for r in results["scaling"]["triangles"] if "time" in r]
    failed = [r for r in results["scaling"]["triangles"] if "error" in r]
    absent = results["machine"].get("backends_absent", {})

    def with_failures(note: str, lo: int, hi: int = 1 << 62) -> str:
        f = [
            f"{r['backend']} failed at {r['triangles']:,} triangles: {r['error']}"
            for r in failed
            if lo <= r["triangles"] <= hi
        ]
        return "; ".join([note] * bool(note) + f)

    def t_of(backend, n):
        for r in tri:
            if r["backend"] == backend and r["triangles"] == n:
                return r
        return None

    # 1. compute >= 3x faster than pipeline on >= 300k triangles at 512^2.
    big = sorted({r["triangles"] for r in tri if r["triangles"] >= 300_000})
    ratios = {}
    for n in big:
        c, p = t_of("compute", n), t_of("pipeline", n)
        if c and p:
            ratios[n] = _median(p) / _median(c)
    t1 = {
        "id": "compute_vs_pipeline",
        "target": "compute >= 3x faster than pipeline, >= 300k triangles, 512x512",
        "want": 3.0,
        "per_scene": {str(k): v for k, v in ratios.items()},
    }
    if ratios:
        worst = min(ratios, key=ratios.get)
        t1.update(ratio=ratios[worst], met=ratios[worst] >= 3.0)
        if not t1["met"]:
            t1["note"] = (
                f"missed by {3.0 / ratios[worst]:.2f}x at {worst:,} triangles; "
                f"compute: {_where_time_goes(t_of('compute', worst))}; "
                f"pipeline: {_where_time_goes(t_of('pipeline', worst))}"
            )
    else:
        t1.update(ratio=None, met=None)
        t1["note"] = "not measured: " + (
            absent.get("compute") or "no compute/pipeline frame on >= 300k triangles"
        )
    t1["note"] = with_failures(t1.get("note", ""), 300_000)
    out.append(t1)

    # 2. every backend >= 8x faster than pygfx; 3. compute >= 4x faster than PyVista.
    scenes = results["peers"]["scenes"]
    for peer, backends, want, tid in (
        ("pygfx", None, 8.0, "vs_pygfx"),
        ("pyvista", ("compute",), 4.0, "compute_vs_pyvista"),
    ):
        per = {}
        reasons = []
        for sc in scenes:
            prec = sc["peers"].get(peer)
            if not prec or not prec.get("ok"):
                reasons.append(prec.get("reason") if prec else f"{peer} not run")
                continue
            for b, brec in sc["backends"].items():
                if backends is not None and b not in backends:
                    continue
                if "median_ms" in brec:
                    key = f"{b}@{sc['triangles']}"
                    per[key] = prec["median_ms"] / brec["median_ms"]
        who = "every backend" if backends is None else " and ".join(backends)
        rec = {
            "id": tid,
            "target": f"{who} >= {want:g}x faster than {peer}, same scene",
            "want": want,
            "per_scene": per,
        }
        if per:
            worst = min(per, key=per.get)
            rec.update(ratio=per[worst], met=all(v >= want for v in per.values()))
            misses = {k: v for k, v in per.items() if v < want}
            parts = []
            for b in dict.fromkeys(k.split("@")[0] for k in misses):
                k = min((k for k in misses if k.startswith(b + "@")), key=per.get)
                n = k.split("@")[1]
                sc = next(x for x in scenes if str(x["triangles"]) == n)
                part = (
                    f"{b} at {int(n):,} triangles: {per[k]:.2f}x "
                    f"({sc['backends'][b]['median_ms']:.1f} vs {peer} "
                    f"{sc['peers'][peer]['median_ms']:.1f} ms; "
                    f"{want / per[k]:.1f}x short"
                )
                if b == "reference":
                    part += ", the float64 numpy oracle)"
                else:
                    part += f"; {_where_time_goes(sc['backends'][b])})"
                parts.append(part)
            if parts:
                rec["note"] = "missed: " + "; ".join(parts)
        else:
            rec.update(ratio=None, met=None)
            why = reasons[0] if reasons else None
            if backends is not None and "compute" in absent:
                why = absent["compute"]
            rec["note"] = f"not measured: {why or 'no scene'}"
        out.append(rec)

    # 4. the standard scene within 10x of the floor.
    std = next((s for s in scenes if s["subdivisions"] == STANDARD_SUBDIVISIONS), None)
    # The floor measured beside the standard scene, else the run's own.
    floor = (std or {}).get("floor") or results.get("floor")
    per = {}
    if floor and std:
        for b, brec in std["backends"].items():
            if "median_ms" in brec:
                per[b] = brec["median_ms"] / floor["median_ms"]
    rec = {
        "id": "standard_vs_floor",
        "target": "standard scene (81,920 triangles, 512x512, Phong) within 10x of "
        "the empty frame (clear + readback)",
        "want": 10.0,
        "per_scene": per,
        "lower_is_better": True,
    }
    gpu_per = {b: v for b, v in per.items() if b != "reference"}
    if gpu_per:
        worst = max(gpu_per, key=gpu_per.get)
        rec.update(ratio=gpu_per[worst], met=all(v <= 10.0 for v in gpu_per.values()))
        parts = []
        for b, v in gpu_per.items():
            if v <= 10.0:
                continue
            part = (
                f"{b}: {v:.1f}x ({std['backends'][b]['median_ms']:.1f} vs "
                f"{floor['median_ms']:.2f} ms, {v / 10.0:.1f}x over; "
                f"{_where_time_goes(std['backends'][b])}"
            )
            few = [r for r in tri if r["backend"] == b]
            if few:
                r0 = min(few, key=lambda r: r["triangles"])
                part += (
                    f"; the same pixels with {r0['triangles']:,} triangles: "
                    f"{_median(r0):.1f} ms"
                )
            parts.append(part + ")")
        if "reference" in per:
            parts.append(f"reference (the oracle): {per['reference']:.0f}x")
        if parts:
            rec["note"] = "; ".join(parts)
    else:
        rec.update(ratio=None, met=None, note="not measured: no GPU backend ran")
    out.append(rec)

    # 5. cost within 1.1x of linear from 1.3M to 5.2M triangles.
    per = {}
    for b in {r["backend"] for r in tri}:
        a, z = t_of(b, 1_310_720), t_of(b, 5_242_880)
        if a and z:
            per[b] = (_median(z) / _median(a)) / (5_242_880 / 1_310_720)
    rec = {
        "id": "linear_1m3_5m2",
        "target": "frame time within 1.1x of linear from 1.3M to 5.2M triangles "
        "(t(5.2M) / t(1.3M) / 4)",
        "want": 1.1,
        "per_scene": per,
        "lower_is_better": True,
    }
    if per:
        worst = max(per, key=per.get)
        rec.update(ratio=per[worst], met=all(v <= 1.1 for v in per.values()))
        if not rec["met"]:
            rec["note"] = (
                f"{worst}: {per[worst]:.2f}x of linear; at 5.2M: "
                f"{_where_time_goes(t_of(worst, 5_242_880))}"
            )
    else:
        rec.update(
            ratio=None,
            met=None,
            note="not measured: needs the 1.3M and 5.2M triangle frames (full run)",
        )
    rec["note"] = with_failures(rec.get("note", ""), 1_310_720, 5_242_880)
    out.append(rec)
    return out


def repeatability(results: dict) -> dict[str, list[tuple[str, float]]]:
    """Every frame time of the standard scene (sphere, 81,920 triangles, 512 x 512,
    Phong) measured in this run, per backend: (where, median ms). Their spread shows
    how much the machine's load moved the numbers during the run."""
    out: dict[str, list] = {}
    for r in results["points"]:
        if (
            r["object"] == "sphere"
            and r["level"] == STANDARD_SUBDIVISIONS
            and r["mode"] == "phong"
            and r["size"] == STANDARD_SIZE
            and r["spp"] == 1
            and r["interpolation"] == "perspective"
            and r["model"] == "phong"
            and "time" in r
        ):
            where = "+".join(r["slices"])
            out.setdefault(r["backend"], []).append((where, r["time"]["median_ms"]))
    for sc in results["peers"]["scenes"]:
        if sc["subdivisions"] == STANDARD_SUBDIVISIONS:
            for b, t in sc["backends"].items():
                if "median_ms" in t:
                    out.setdefault(b, []).append(("peers", t["median_ms"]))
    sc = results["scaling"]
    for key in ("triangles", "resolution"):
        for r in sc.get(key, []):
            if (
                r["subdivisions"] == STANDARD_SUBDIVISIONS
                and r["size"] == STANDARD_SIZE
                and "time" in r
            ):
                where = f"scaling ({key})"
                out.setdefault(r["backend"], []).append((where, r["time"]["median_ms"]))
    return out


def answers(results: dict) -> list[str]:
    """Plain answers computed from the tessellation slice, e.g. Phong on 1,280
    triangles against Gouraud on 20,480."""
    pts = [
        r
        for r in results["points"]
        if "tessellation" in r.get("slices", ()) and "time" in r and "shading" in r
    ]

    def get(backend, mode, level):
        for r in pts:
            if r["backend"] == backend and r["mode"] == mode and r["level"] == level:
                return r
        return None

    lines = []
    backends = sorted({r["backend"] for r in pts}, key=ALL_BACKENDS.index)
    for b in backends:
        for lp, lg in ((3, 5), (3, 6), (4, 6)):
            p, g = get(b, "phong", lp), get(b, "gouraud", lg)
            if not (p and g) or "delta_e_mean" not in p["shading"]:
                continue
            ps, gs = p["shading"], g["shading"]
            ep, eg = ps["delta_e_mean"], gs["delta_e_mean"]
            tp, tg = p["time"]["median_ms"], g["time"]["median_ms"]
            verdict = "more" if ep < eg else "less"
            lines.append(
                f"{b}: Phong on {p['triangles']:,} triangles is {verdict} accurate "
                f"than Gouraud on {g['triangles']:,} on average (mean dE00 {ep:.3f} "
                f"vs {eg:.3f}; p99 dE00 {ps['delta_e_p99']:.2f} vs "
                f"{gs['delta_e_p99']:.2f}; max {ps['max']:.1f} vs {gs['max']:.1f} "
                f"levels; silhouette error {p['coverage']['area_error_px']:.0f} vs "
                f"{g['coverage']['area_error_px']:.0f} px) at "
                f"{100 * tp / tg:.0f} % of its time ({tp:.1f} vs {tg:.1f} ms)."
            )
        for thr in (1.0, 0.5):
            best = {}
            for mode in MODES:
                ok = [
                    r
                    for r in pts
                    if r["backend"] == b
                    and r["mode"] == mode
                    and r["shading"].get("delta_e_mean", 1e9) < thr
                ]
                if ok:
                    best[mode] = min(ok, key=lambda r: r["time"]["median_ms"])
            if best:
                lines.append(
                    f"{b}: cheapest frame with mean dE00 < {thr:g}: "
                    + "; ".join(
                        f"{m} {r['triangles']:,} triangles, "
                        f"{r['time']['median_ms']:.1f} ms "
                        f"(dE00 {r['shading']['delta_e_mean']:.3f})"
                        for m, r in best.items()
                    )
                    + "".join(
                        f"; {m}: none below {thr:g}" for m in MODES if m not in best
                    )
                    + "."
                )
    return lines


# ----------------------------------------------------------------------- outputs


def _fmt(v, nd=2) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        if v != 0 and (abs(v) < 10 ** (-nd) or abs(v) >= 1e5):
            return f"{v:.2e}"
        return f"{v:.{nd}f}"
    return str(v)


def _table(header: list[str], rows: list[list]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(_fmt(c) for c in row) + " |" for row in rows]
    return out


def _point_rows(recs: list[dict], extra: Callable | None = None) -> list[list]:
    rows = []
    for r in recs:
        lv = r["level"] if r["object"] == "sphere" else "x".join(map(str, r["level"]))
        head = [r["backend"], lv, f"{r['triangles']:,}", r["mode"]]
        head += extra(r) if extra else []
        if "error" in r:
            rows.append(head + ["error: " + r["error"][:80]] + [""] * 6)
            continue
        sh, cv = r["shading"], r["coverage"]
        rows.append(
            head
            + [
                r["time"]["median_ms"],
                sh.get("delta_e_mean"),
                sh.get("rmse"),
                sh.get("p99"),
                sh.get("max"),
                cv["area_error_px"],
                cv["mean_abs"],
            ]
        )
    return rows


_POINT_HEADER = [
    "ms",
    "dE00 mean",
    "RMSE lv",
    "p99 lv",
    "max lv",
    "cov err px",
    "cov mean",
]


def _sorted(recs):
    return sorted(
        recs,
        key=lambda r: (
            ALL_BACKENDS.index(r["backend"]),
            MODES.index(r["mode"]),
            r["triangles"],
            r["size"],
            r["spp"],
            r["interpolation"],
            r["model"],
        ),
    )


def _mb(v) -> str:
    return "-" if v is None else f"{v / 2**20:.0f}"


def _load_text(m: dict) -> str:
    a, z = m.get("load_average"), m.get("load_average_end")
    if not a:
        return ""
    end = f", {z[0]:.2f} at the end" if z else ""
    return (
        f"; load average {a[0]:.2f} at the start{end} (other processes on the "
        "machine share its cores)"
    )


def markdown(results: dict) -> str:
    """The study's Markdown report."""
    m = results["machine"]
    cfg = results["config"]
    L = [f"# Accuracy vs time ({results['study']} run)", ""]
    adapter = m.get("adapter") or {}
    L += [
        f"Machine: {m['cpu']}, {m['cores']} cores, "
        f"{_mb(m['memory_bytes'])} MiB; {m['platform']}; Python {m['python']}; "
        f"adapter {adapter.get('device', 'none')} ({adapter.get('adapter_type', '-')}, "
        f"{adapter.get('backend_type', '-')}, {adapter.get('description', '-')}); "
        f"wgpu {m['versions'].get('wgpu')}, numpy {m['versions'].get('numpy')}, "
        f"pygfx {m['versions'].get('pygfx') or 'absent'}, "
        f"pyvista {m['versions'].get('pyvista') or 'absent'}. "
        f"Started {results['started']}, {results['wall_seconds']:.0f} s wall"
        + _load_text(m)
        + ".",
        "",
    ]
    for b, why in m.get("backends_absent", {}).items():
        L.append(f"- backend `{b}` not measured: {why}.")
    L += [
        "",
        f"Frame time: median of {cfg['frames']} frames after {cfg['warmup']} warm-up "
        "frames, 8-bit image read back. Errors against the analytic surface: shading "
        "on interior pixels in linear 8-bit levels (lv) and CIEDE2000; coverage over "
        "the silhouette band (`cov err px`: summed |coverage - true area coverage|, "
        f"truth {cfg['truth_samples']}x{cfg['truth_samples']} rays a pixel).",
        "",
        "## Targets",
        "",
    ]
    rows = []
    for t in results["targets"]:
        met = {True: "met", False: "**missed**", None: "not measured"}[t["met"]]
        want = ("<= " if t.get("lower_is_better") else ">= ") + f"{t['want']:g}x"
        per = ", ".join(f"{k}: {v:.2f}" for k, v in t["per_scene"].items())
        rows.append([t["target"], want, t["ratio"], met, per, t.get("note", "")])
    L += _table(["target", "want", "measured", "", "per scene", "note"], rows)
    L += ["", "## Answers", ""]
    L += [f"- {a}" for a in results["answers"]] or ["- (no tessellation data)"]
    L += ["", "![Pareto plot](pareto.png)", ""]
    slices_text = {
        "tessellation": "Sphere, icosphere subdivisions, every shading mode and "
        f"backend, {cfg['size']}x{cfg['size']}.",
        "torus": f"Torus (major x minor sections), {cfg['torus_size']}x"
        f"{cfg['torus_size']}.",
        "interpolation": "Perspective-correct vs screen-space interpolation.",
        "model": "Phong (R.V)^n vs Blinn-Phong (N.H)^n, the same n = 40 (the truth "
        "uses the same model).",
        "resolution": "Output size (Phong).",
        "supersampling": "Samples per pixel (s x s sub-samples, box filter), Phong, "
        f"{cfg['spp_size']}x{cfg['spp_size']}.",
    }
    extras = {
        "interpolation": ("interp", lambda r: [r["interpolation"]]),
        "model": ("model", lambda r: [r["model"]]),
        "resolution": ("size", lambda r: [r["size"]]),
        "supersampling": ("spp", lambda r: [r["spp"]]),
    }
    for name, text in slices_text.items():
        recs = [r for r in results["points"] if name in r.get("slices", ())]
        if not recs:
            continue
        L += [f"## {name}", "", text, ""]
        col, fn = extras.get(name, (None, None))
        header = ["backend", "level", "triangles", "mode"] + ([col] if col else [])
        L += _table(header + _POINT_HEADER, _point_rows(_sorted(recs), fn))
        L.append("")
    L += ["## precision (f32 vs f64 lighting kernel)", ""]
    if results["precision"]:
        L += [
            "Per-pixel Phong lighting of the standard sphere in "
            "`wgsl/studies/precision.wgsl`, the scene moved `offset` units from the "
            "origin; errors against float64 numpy in linear 8-bit levels; `flips`: "
            "pixels whose 8-bit level differs from float64's.",
            "",
        ]
        L += _table(
            [
                "offset",
                "variant",
                "max lv",
                "RMSE lv",
                "p99 lv",
                "flips %",
                "GPU ms",
                "wall ms",
            ],
            [
                [
                    f"{r['offset']:g}",
                    r["variant"],
                    r["max_levels"],
                    r["rmse_levels"],
                    r["p99_levels"],
                    100 * r["level_flip_fraction"],
                    r["gpu_ms"],
                    r["wall_ms"],
                ]
                for r in results["precision"]
            ],
        )
        L += [""] + [f"- {s}" for s in results["precision_summary"]]
    else:
        L.append("Not measured: no wgpu adapter.")
    L += ["", "## peers and floor", ""]
    fl = results.get("floor")
    if fl:
        L.append(
            f"Floor (clear + readback of an empty rgba32float {fl['size']}x{fl['size']}"
            f" frame): {fl['median_ms']:.2f} ms (clear pass on the GPU "
            f"{_fmt(fl['clear_pass_gpu_ms'], 3)} ms)."
        )
        L.append("")
    for sc in results["peers"]["scenes"]:
        L.append(
            f"Sphere, {sc['triangles']:,} triangles, {sc['size']}x{sc['size']}, Phong:"
        )
        L.append("")
        rows = []
        for b, brec in sc["backends"].items():
            rows.append([b, brec.get("median_ms"), "", brec.get("error", "")])
        for p, prec in sc["peers"].items():
            if prec.get("ok"):
                rows.append([f"{p} {prec.get('version')}", prec["median_ms"], "", ""])
            else:
                rows.append([p, None, "", prec.get("reason", "")])
        for k, v in sc["ratios"].items():
            rows.append([f"ratio {k}", None, v, ""])
        L += _table(["renderer", "ms", "ratio", "note"], rows)
        L.append("")
    rep = repeatability(results)
    if any(len(v) > 1 for v in rep.values()):
        L += [
            "Repeatability: the standard scene (81,920 triangles, 512x512, Phong) "
            "timed in several slices of this run (median ms each):",
            "",
        ]
        for b, v in rep.items():
            ms = [t for _, t in v]
            L.append(
                f"- {b}: "
                + ", ".join(f"{t:.1f} ({w})" for w, t in v)
                + (f"; max/min {max(ms) / min(ms):.2f}" if len(ms) > 1 else "")
            )
        L.append("")
    sc = results["scaling"]
    L += ["## scaling", ""]
    rows = []
    for r in sc["triangles"] + sc["resolution"]:
        t = r.get("time", {})
        peak, before = r.get("peak_rss_bytes"), r.get("rss_before_bytes")
        rows.append(
            [
                r["backend"],
                f"{r['triangles']:,}",
                r["size"],
                t.get("median_ms"),
                _mb(peak),
                _mb(peak - before) if peak is not None and before else "-",
                _mb(r.get("gpu_bytes")),
                r.get("error", ""),
            ]
        )
    for f in sc["floor"]:
        rows.append(["floor", "0", f["size"], f["median_ms"], "-", "-", "-", ""])
    L += _table(
        ["backend", "triangles", "size", "ms", "peak RSS MiB", "+ first frames MiB",
         "GPU MiB", "note"],
        rows,
    )  # fmt: skip
    L.append("")
    for b, e in sc.get("exponents", {}).items():
        parts = []
        if "triangles_all" in e:
            a, z = e["triangles_range"]
            parts.append(
                f"time ~ triangles^{e['triangles_all']:.2f} overall, "
                f"^{e['triangles_last_two']:.2f} from {a:,} to {z:,}"
            )
        if "resolution_all" in e:
            parts.append(f"time ~ pixels^{e['resolution_all']:.2f}")
        L.append(f"- {b}: " + "; ".join(parts))
    hows = {r.get("gpu_bytes_how") for r in sc["triangles"] if r.get("gpu_bytes_how")}
    for h in sorted(hows):
        L.append(f"- GPU bytes: {h}.")
    L.append(
        "- Peak RSS: the process's largest resident set sampled over the point's "
        "first two frames (where buffers are allocated), everything resident "
        "included; `+ first frames`: its growth over those frames (a lower bound: "
        "memory freed by earlier points is reused before the RSS grows). On a "
        "software adapter GPU memory is host memory and is included."
    )
    L.append("")
    return "\n".join(L)


def _pareto(xs, ys) -> list[int]:
    order = np.argsort(xs)
    best = math.inf
    keep = []
    for i in order:
        if ys[i] < best:
            keep.append(int(i))
            best = ys[i]
    return keep


def plot(results: dict, out_dir: Path) -> list[Path]:
    """``pareto.png`` (shading and silhouette error against frame time) and
    ``scaling.png``; returns the paths written (none without matplotlib)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return []
    written = []
    pts = [r for r in results["points"] if "time" in r]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(13, 5.2))
    styles = {"reference": ":", "pipeline": "-", "compute": "--"}
    colours = {"flat": "tab:blue", "gouraud": "tab:orange", "phong": "tab:green"}
    tess = [
        r
        for r in pts
        if "tessellation" in r["slices"] and r["shading"].get("delta_e_mean")
    ]
    allx, ally = [], []
    for b in ALL_BACKENDS:
        for mode in MODES:
            rs = sorted(
                (r for r in tess if r["backend"] == b and r["mode"] == mode),
                key=lambda r: r["triangles"],
            )
            if not rs:
                continue
            x = [r["time"]["median_ms"] for r in rs]
            y = [r["shading"]["delta_e_mean"] for r in rs]
            allx += x
            ally += y
            ax1.plot(x, y, styles[b], marker="o", ms=3, color=colours[mode],
                     label=f"{mode}, {b}")  # fmt: skip
            for r, xi, yi in zip(rs, x, y, strict=True):
                if b != "reference":
                    ax1.annotate(str(r["level"]), (xi, yi), fontsize=6,
                                 xytext=(2, 2), textcoords="offset points")  # fmt: skip
    if allx:
        keep = _pareto(allx, ally)
        ax1.plot([allx[i] for i in keep], [ally[i] for i in keep], color="k",
                 ds="steps-post", lw=0.8, alpha=0.5, label="Pareto front")  # fmt: skip
    ax1.set(xscale="log", yscale="log", xlabel="frame time (ms)",
            ylabel="mean CIEDE2000 vs analytic (interior pixels)",
            title=f"shading error vs time (sphere, {results['config']['size']} px;"
            " labels: subdivisions)")  # fmt: skip
    ax1.legend(fontsize=7, ncol=2)
    ax1.grid(True, which="both", alpha=0.3)
    ss = [r for r in pts if "supersampling" in r["slices"]]
    levels = sorted({r["level"] for r in ss})
    level_colour = {lv: f"C{i}" for i, lv in enumerate(levels)}
    for b in GPU_BACKENDS:
        for lv in sorted({r["level"] for r in ss if r["backend"] == b}):
            rs = sorted(
                (r for r in ss if r["backend"] == b and r["level"] == lv),
                key=lambda r: r["spp"],
            )
            x = [r["time"]["median_ms"] for r in rs]
            y = [max(r["coverage"]["area_error_px"], 1e-3) for r in rs]
            ax2.plot(x, y, styles[b], marker="s", ms=3, color=level_colour[lv],
                     label=f"{b}, subdivisions {lv}")  # fmt: skip
            for r, xi, yi in zip(rs, x, y, strict=True):
                ax2.annotate(f"{r['spp']}", (xi, yi), fontsize=6, xytext=(2, 2),
                             textcoords="offset points")  # fmt: skip
    ax2.set(xscale="log", yscale="log", xlabel="frame time (ms)",
            ylabel="silhouette error: sum |coverage - true coverage| (px)",
            title="coverage error vs time (labels: samples per pixel)")  # fmt: skip
    if ss:
        ax2.legend(fontsize=7)
    ax2.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    path = out_dir / "pareto.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)

    sc = results["scaling"]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    for b in GPU_BACKENDS:
        rs = [r for r in sc["triangles"] if r["backend"] == b and "time" in r]
        if rs:
            ax1.plot([r["triangles"] for r in rs],
                     [r["time"]["median_ms"] for r in rs], styles[b], marker="o",
                     label=b)  # fmt: skip
        rs = [r for r in sc["resolution"] if r["backend"] == b and "time" in r]
        if rs:
            ax2.plot([r["size"] ** 2 for r in rs],
                     [r["time"]["median_ms"] for r in rs], styles[b], marker="o",
                     label=b)  # fmt: skip
    if sc["floor"]:
        ax2.plot([f["size"] ** 2 for f in sc["floor"]],
                 [f["median_ms"] for f in sc["floor"]], "k:", marker="x",
                 label="floor (clear + readback)")  # fmt: skip
    ax1.set(xscale="log", yscale="log", xlabel="triangles", ylabel="frame time (ms)",
            title="512x512, Phong")  # fmt: skip
    ax2.set(xscale="log", yscale="log", xlabel="pixels", ylabel="frame time (ms)",
            title="81,920 triangles, Phong")  # fmt: skip
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    path = out_dir / "scaling.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)
    return written


def _json_default(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, tuple):
        return list(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def write_outputs(results: dict, out_dir: Path, plots: bool = True) -> dict[str, Path]:
    """Write study.json, study.md and (with matplotlib) the plots into ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {"json": out_dir / "study.json", "markdown": out_dir / "study.md"}
    paths["json"].write_text(
        json.dumps(results, indent=1, default=_json_default) + "\n", encoding="utf-8"
    )
    paths["markdown"].write_text(markdown(results), encoding="utf-8")
    if plots:
        for p in plot(results, out_dir):
            paths[p.stem] = p
    return paths


# ----------------------------------------------------------------------- CLI


DEFAULT_OUT = "out/study"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="gpu-shading bench --study",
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
