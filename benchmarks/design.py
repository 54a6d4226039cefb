"""The study's experiment design: which configurations it measures.

A :class:`Point` is one configuration (object, tessellation level, shading mode,
backend, size, interpolation, reflection model, samples per pixel); a
:class:`StudyConfig` gives the levels of every slice, and :func:`slices` turns it into
points. Slices are one-factor sweeps, not the Cartesian product:

* ``tessellation`` -- sphere, icosphere subdivisions x {flat, Gouraud, Phong} x every
  backend (the oracle on a subset of levels: it takes a second a frame).
* ``torus`` -- torus (major x minor sections) x shading modes x GPU backends.
* ``interpolation`` -- perspective-correct vs screen-space, coarse spheres.
* ``model`` -- Phong (R.V)^n vs Blinn-Phong (N.H)^n reflection, same n.
* ``resolution`` -- output sizes at two tessellations.
* ``supersampling`` -- 1, 4, 16 samples per pixel: the accuracy axis of silhouettes.

The precision, peers, floor and scaling slices take their levels from the same
config (:mod:`.precision`, :mod:`.sweeps`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from gpu_shading.scene import Scene

from . import peers
from .scenes import STANDARD_SIZE, STANDARD_SUBDIVISIONS, sphere_scene, torus_scene
from .scenes import triangles as triangle_count

MODES = ("flat", "gouraud", "phong")
GPU_BACKENDS = ("pipeline", "compute")
ALL_BACKENDS = ("reference",) + GPU_BACKENDS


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
        return triangle_count(self.object, self.level)

    def label(self) -> str:
        lv = self.level if self.object == "sphere" else "x".join(map(str, self.level))
        extra = [] if self.interpolation == "perspective" else ["screen"]
        extra += [] if self.model == "phong" else ["blinn"]
        extra += [] if self.spp == 1 else [f"{self.spp}spp"]
        tail = (" " + " ".join(extra)) if extra else ""
        return f"{self.backend} {self.object} {lv} {self.mode} {self.size}px{tail}"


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
