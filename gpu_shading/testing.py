"""Verification hooks: what tests and studies use to look inside the backends.

The renderer never imports this module (tests/unit/test_layout.py checks); it uses only
what the backends publish. It holds

* :class:`ComputeRaster` / :func:`rasterize`: the compute raster stage alone, fed given
  snapped triangles (e.g. the oracle's ``setup``) through a geometry source of its own
  (:class:`GivenTriangles`, with its WGSL entry point ``classify`` in
  ``wgsl/compute/given.wgsl``) -- coverage and ids compared exactly;
* :class:`ComputeProbe`: one scene on a kept compute backend, with what a frame hides:
  the backend's own screen triangles, covering triangles per pixel (``count_hits``),
  the bound shading inputs and the buffers and bind groups created;
* :func:`created`: what a kept renderer has allocated so far.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .api import Renderer
from .backends.compute import renderer as _renderer
from .backends.compute.bindings import DEPTH_BITS, SCREEN_TRI_DTYPE
from .backends.compute.chunks import Chunk
from .backends.compute.programs import pipeline, raster_entry
from .backends.compute.raster import (
    FAN_BITS,
    WG,
    RasterStage,
    Recorder,
    dispatch_2d,
)
from .backends.compute.texels import TexelTable
from .errors import DeviceError
from .frame import RenderResult, ScreenTriangles
from .gpu.cache import device_cache
from .gpu.device import Gpu, get_gpu
from .gpu.resources import STORAGE, Resources
from .gpu.shaders import load
from .mesh import DrawData
from .scene import Scene


def created(renderer) -> dict[str, int]:
    """Buffers, bind groups and textures a kept renderer (a
    :class:`gpu_shading.Renderer` or a backend) has created so far."""
    if isinstance(renderer, Renderer):
        return renderer.created()
    return dict(renderer.res.created)


# --------------------------------------------------------------------------- raster


@dataclass(frozen=True)
class RasterOutput:
    """What the raster stage alone produces for given snapped triangles.

    tri_index: int64 [H, W] index into the given :class:`ScreenTriangles` (-1 empty);
    depth: float64 [H, W] z_ndc as the GPU interpolated it (float32 values; inf empty);
    hits: uint32 [H, W] covering triangles per pixel (only with ``count_hits``).
    """

    tri_index: np.ndarray
    depth: np.ndarray
    hits: np.ndarray | None


class GivenTriangles:
    """A raster stage's geometry source of given screen triangles
    (:class:`~gpu_shading.backends.compute.raster.GeometrySource`): each chunk holds
    slots of them, and ``classify`` (``wgsl/compute/given.wgsl``, composed with the
    stage's own raster module) replaces transform, setup and clip."""

    unit = "triangle"
    clips = False
    records_all = True  # the given triangles are uploaded into their records

    def __init__(self):
        self._rec = None  # the given triangles, SCREEN_TRI_DTYPE
        self._depth = None  # their fixed-point depths (exact rule), int32 [T, 4]
        self._pipeline = None

    def classify(self, stage: RasterStage):
        """The ``classify`` pipeline for ``stage``'s raster module (compiled once
        per device and raster configuration)."""
        if self._pipeline is None:
            prog = stage.programs
            key = ("given", *prog.key)
            hits = {"COUNT_HITS": 1} if stage.count_hits else {}

            def make():
                code = load(
                    raster_entry(stage.wide, stage.vis, stage.rule),
                    "compute/given.wgsl",
                )
                module = stage.device.create_shader_module(label="given", code=code)
                return pipeline(
                    stage.device, prog.pipeline_layouts["g0"], module, "classify",
                    {"VIS_PASS": 0, **hits}, key=key,
                )  # fmt: skip

            self._pipeline = device_cache(stage.device).get(key, make)
        return self._pipeline

    def chunk(self, stage: RasterStage, start: int, stop: int) -> Chunk:
        ch = self._slots_chunk(stage, start, stop)
        self._upload_slots(stage, ch)
        return ch

    def _slots_chunk(self, stage: RasterStage, start: int, stop: int) -> Chunk:
        ch = Chunk(start, stop - start, None, 0)
        for name in ("screen", "vert_z", "slot0", "clip_list"):
            setattr(ch, name, stage.res.buffer(16, STORAGE, name))
        # Textures the geometry passes of a mesh read (classify reads none).
        ch.positions = TexelTable(stage.res, 0, "rgba32float", "positions")
        ch.faces = TexelTable(stage.res, 0, "rgba32uint", "faces")
        ch.setup_order = ch.faces
        ch.screen_tex = TexelTable(stage.res, 0, "rgba32uint", "screen")
        ch.vert_z_tex = TexelTable(stage.res, 0, "r32sint", "vert_z")
        stage.chunk_buffers(ch)
        stage.ensure(ch, 1, None)
        return ch

    def params(self, h: np.ndarray, ch: Chunk) -> None:
        # Slots [0, n_faces) hold the given triangles; nothing is clipped, and the
        # keys (slot << FAN_BITS, uploaded) are already global.
        h["clip_capacity"] = 0
        h["face_base"] = 0

    def encode(
        self, stage: RasterStage, encoder: Recorder, ch: Chunk, record_all: bool
    ) -> None:
        n = dispatch_2d(-(-ch.n_faces // WG))
        stage.run(encoder, ch, "classify", n, pipeline=self.classify(stage))

    def upload(self, stage: RasterStage, tris: ScreenTriangles) -> np.ndarray:
        """Upload given snapped triangles into ``stage``. Slots are ordered by
        (face, index), the oracle's tie order; returns that order (int64 [T])."""
        T = len(tris.X)
        if T >= 1 << (32 - FAN_BITS):
            raise DeviceError(f"{T} triangles: at most {1 << (32 - FAN_BITS)} fit")
        for name in ("X", "Y"):
            a = np.asarray(getattr(tris, name))
            if T and np.abs(a).max() >= 1 << 23:
                raise ValueError(
                    f"tris.{name}: |coordinate| = {int(np.abs(a).max())} >= 2^23 "
                    "(the edge functions are exact below that, raster rule 5)"
                )
        order = np.lexsort((np.arange(T), np.asarray(tris.face)))
        rec = np.zeros(max(T, 1), SCREEN_TRI_DTYPE)
        rec["X"][:T] = np.asarray(tris.X)[order]
        rec["Y"][:T] = np.asarray(tris.Y)[order]
        rec["z"][:T] = np.asarray(tris.z)[order]
        rec["w"][:T] = np.asarray(tris.w)[order]
        rec["key"][:T] = np.arange(T, dtype=np.uint32) << FAN_BITS
        self._rec = rec
        # The exact rule's Z_0, Z_1 - Z_0, Z_2 - Z_0 (gpu_shading.raster.fixed_depth).
        one = 1 << DEPTH_BITS
        Z = np.clip(np.floor(np.asarray(tris.z)[order] * one), 0, one).astype(np.int64)
        dz = np.zeros((max(T, 1), 4), np.int32)
        if T:
            dz[:T, 0], dz[:T, 1], dz[:T, 2] = (
                Z[:, 0],
                Z[:, 1] - Z[:, 0],
                Z[:, 2] - Z[:, 0],
            )
        self._depth = dz
        stage.n_faces = T
        per = max(1, stage.slot_limit - 1)  # one (unused) clip slot per chunk
        if len(stage.chunks) == 1 and T <= per:
            # The same stage rasterizing again: keep its (grown) capacities.
            ch = stage.chunks[0]
            ch.n_faces = T
            stage.ensure(ch, max(ch.clip_capacity, 1), None)
            stage.generation += 1  # the slot count is a parameter
        else:
            n = max(1, -(-T // per))
            bounds = [i * T // n for i in range(n + 1)]
            ranges = zip(bounds[:-1], bounds[1:], strict=True)
            stage.set_chunks([self._slots_chunk(stage, a, b) for a, b in ranges])
        for ch in stage.chunks:
            self._upload_slots(stage, ch)
        return order

    def _upload_slots(self, stage: RasterStage, ch: Chunk) -> None:
        if ch.n_faces:
            part = self._rec[ch.face_range]
            stage.device.queue.write_buffer(ch.tris, 0, part.tobytes())
            if stage.rule == "exact":
                depth = self._depth[ch.face_range]
                stage.device.queue.write_buffer(ch.tri_depth, 0, depth.tobytes())


class ComputeRaster:
    """The compute raster stage alone, for one output size, reusable across calls:
    feed it snapped triangles (e.g. the oracle's ``setup``) with :meth:`rasterize`.
    Options as for :class:`gpu_shading.backends.compute.Backend`, plus
    ``count_hits`` (covering triangles per pixel)."""

    def __init__(
        self,
        width: int,
        height: int,
        *,
        vis: str = "auto",
        count_hits: bool = False,
        tile_rows: int | None = None,
        small: tuple[int, int] | None = None,
        wide: str = "auto",
        gpu: Gpu | None = None,
        rule: str = "auto",
        owned_max: int | None = None,
    ):
        gpu = gpu or get_gpu()
        self.res = Resources(gpu.device)
        self.source = GivenTriangles()
        self.stage = RasterStage(
            gpu, self.res, width, height, vis, count_hits, False, tile_rows, small,
            wide, rule, owned_max, source=self.source,
        )  # fmt: skip

    @property
    def vis(self) -> str:
        """The visibility scheme in use: ``"atomic64"`` or ``"two-pass"``."""
        return self.stage.vis

    @property
    def rule(self) -> str:
        """The raster rule in use: ``"exact"`` or ``"float32"``."""
        return self.stage.rule

    @property
    def created(self) -> dict[str, int]:
        return dict(self.res.created)

    def rasterize(self, tris: ScreenTriangles) -> RasterOutput:
        """Exact integer rasterization of ``tris`` (positive area, as the oracle's
        ``orient`` leaves them) with the top-left rule and a screen-space depth test
        (exact rule: the fixed-point depth of ``floor(2^28 z)``, as the oracle's;
        float32 rule: z interpolated in float32), ties by (face, index). Mirrors the
        oracle's ``rasterize``."""
        stage = self.stage
        order = self.source.upload(stage, tris)
        while True:
            stage.write_params(np.eye(4), False)
            enc = stage.encoder()
            stage.encode(enc)
            stage.encode_readback(enc, vis=True)
            stage.device.queue.submit([enc.finish()])
            if not stage.overflowed():
                break
        covered, key, depth = stage.read_vis()
        idx = np.full(covered.shape, -1, np.int64)
        idx[covered] = order[(key[covered] >> FAN_BITS).astype(np.int64)]
        d = np.where(covered, depth.astype(np.float64), np.inf)
        return RasterOutput(tri_index=idx, depth=d, hits=stage.read_hits())


def rasterize(
    tris: ScreenTriangles, width: int, height: int, **options
) -> RasterOutput:
    """One-off :meth:`ComputeRaster.rasterize`."""
    return ComputeRaster(width, height, **options).rasterize(tris)


# --------------------------------------------------------------------------- frames


class ComputeProbe:
    """One scene on a compute backend of its own, with what a frame hides.

    Options as for :class:`gpu_shading.backends.compute.Backend`, plus
    ``count_hits``: also count covering triangles per pixel (:meth:`hits`).
    """

    def __init__(
        self,
        scene: Scene,
        draw: DrawData | None = None,
        *,
        count_hits: bool = False,
        **options,
    ):
        self.backend = _renderer.Backend(count_hits=count_hits, **options)
        self.frame = self.backend.frame(scene, draw)
        self.scene, self.draw, self.key = scene, self.frame.draw, self.frame.key
        self.gpu, self.device = self.backend.gpu, self.backend.device
        self.res = self.backend.res
        self.frame.upload_mesh()

    @property
    def stage(self) -> RasterStage:
        return self.frame.stage

    @property
    def pipelines(self) -> dict:
        return self.frame.pipelines

    @property
    def inputs(self) -> dict:
        return self.frame.inputs

    @property
    def created(self) -> dict[str, int]:
        """Buffers and bind groups created so far (pipelines come from a per-device
        cache, made once per specialisation)."""
        return dict(self.res.created)

    def render(self, *, linear: bool = True, gbuffer: bool = True) -> RenderResult:
        return self.frame.render(linear=linear, gbuffer=gbuffer)

    def compilations(self) -> list:
        return self.frame.compilations()

    def bound_inputs(self, chunk: int = 0) -> dict:
        """The shading inputs bound for one chunk of the mesh ({binding: buffer}): the
        shared ones (materials, lights, LUT) and the chunk's own."""
        return self.frame.bound_inputs(chunk)

    def hits(self) -> np.ndarray | None:
        """Covering triangles per pixel of the last frame rendered with ``gbuffer``
        (uint32 [H, W]; ``count_hits`` probes only)."""
        return self.stage.read_hits()

    def screen_triangles(self) -> ScreenTriangles:
        """The backend's own clipped, snapped and oriented triangles for this scene,
        in (face, fan index) order; w from float32, z the fixed-point depth Z / 2^28
        (exact rule, as the oracle's setup gives it) or float32 z_ndc."""
        return self.frame.screen_triangles()


__all__ = [
    "ComputeProbe",
    "ComputeRaster",
    "GivenTriangles",
    "RasterOutput",
    "created",
    "rasterize",
]
