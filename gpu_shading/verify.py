"""Verification hooks: what the tests and studies use to look inside the backends.

The renderer never imports this module (tests/test_layout.py checks). It holds

* :class:`ComputeRaster` / :func:`rasterize`: the compute raster stage alone, fed given
  snapped triangles (e.g. the oracle's ``setup``) -- coverage and ids compared exactly;
* :class:`ComputeProbe`: one scene on a kept compute backend, with what a frame hides:
  the backend's own screen triangles, covering triangles per pixel (``count_hits``),
  the bound shading inputs and the buffers and bind groups created;
* :func:`created`: what a kept renderer has allocated so far.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .backends.compute import renderer as _renderer
from .backends.compute.bindings import (
    C_CLIP,
    DEPTH_BITS,
    DEPTH_BYTES,
    SCREEN_TRI_DTYPE,
    SLOT_BYTES,
)
from .backends.compute.chunks import Chunk
from .backends.compute.programs import pipeline
from .backends.compute.raster import FAN_BITS, WG, RasterStage, dispatch_2d
from .errors import DeviceError
from .frame import RenderResult, ScreenTriangles
from .gpu.device import Gpu, get_gpu
from .gpu.resources import STORAGE, Resources
from .mesh import DrawData
from .scene import Scene


def created(renderer) -> dict[str, int]:
    """Buffers, bind groups and textures a kept renderer (a
    :class:`gpu_shading.Renderer` or a backend) has created so far."""
    impl = getattr(renderer, "_impl", renderer)
    return dict(impl.res.created)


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


class _GivenTriangles(RasterStage):
    """A raster stage whose chunks hold slots of given screen triangles: the
    ``classify`` pass (compute/raster.wgsl) replaces transform, setup and clip."""

    unit = "triangle"
    clips = False

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._rec = None  # the given triangles, SCREEN_TRI_DTYPE
        self._depth = None  # their fixed-point depths (exact rule), int32 [T, 4]
        prog = self.programs
        if "classify" not in prog.pipelines:  # compiled once per device and key
            hits = {"COUNT_HITS": 1} if self.count_hits else {}
            prog.pipelines["classify"] = pipeline(
                self.device, prog.pipeline_layouts["g0"], prog.module, "classify",
                {"VIS_PASS": 0, **hits}, key=prog.key,
            )  # fmt: skip

    def _slots_chunk(self, start: int, stop: int) -> Chunk:
        res = self.res
        ch = Chunk(start, stop - start, None, 0)
        for name in ("positions", "faces", "screen", "vert_z", "slot0", "clip_list"):
            setattr(ch, name, res.buffer(16, STORAGE, name))
        self._chunk_common(ch)
        self._ensure(ch, 1, None)
        return ch

    def _half_chunk(self, start: int, stop: int) -> Chunk:
        ch = self._slots_chunk(start, stop)
        self._upload_slots(ch)
        return ch

    def _chunk_params(self, h: np.ndarray, ch: Chunk) -> None:
        h["clip_capacity"] = 0
        h["n_slots"] = ch.n_faces
        h["face_base"] = 0
        h["raster_only"] = 1

    def _encode_geometry(self, encoder, ch: Chunk) -> None:
        self._run(encoder, ch, "classify", dispatch_2d(-(-ch.n_faces // WG)))

    def set_screen_triangles(self, tris: ScreenTriangles) -> np.ndarray:
        """Upload given snapped triangles. Slots are ordered by (face, index), the
        oracle's tie order; returns that order (int64 [T])."""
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
        # The exact rule's Z_0, Z_1 - Z_0, Z_2 - Z_0 (reference.raster.fixed_depth).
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
        self.n_faces = T
        per = max(1, self.slot_limit - 1)  # one (unused) clip slot per chunk
        if len(self.chunks) == 1 and T <= per:
            # The same stage rasterizing again: keep its (grown) capacities.
            ch = self.chunks[0]
            ch.n_faces = T
            self._ensure(ch, max(ch.clip_capacity, 1), None)
            self.generation += 1  # the slot count is a parameter
        else:
            n = max(1, -(-T // per))
            bounds = [i * T // n for i in range(n + 1)]
            ranges = zip(bounds[:-1], bounds[1:], strict=True)
            self._set_chunks([self._slots_chunk(a, b) for a, b in ranges])
        for ch in self.chunks:
            self._upload_slots(ch)
        return order

    def _upload_slots(self, ch: Chunk) -> None:
        if ch.n_faces:
            part = self._rec[ch.face_range]
            self.device.queue.write_buffer(ch.tris, 0, part.tobytes())
            if self.rule == "exact":
                depth = self._depth[ch.face_range]
                self.device.queue.write_buffer(ch.tri_depth, 0, depth.tobytes())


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
        self.stage = _GivenTriangles(
            gpu, self.res, width, height, vis, count_hits, False, tile_rows, small,
            wide, rule, owned_max,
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
        order = stage.set_screen_triangles(tris)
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
        self.gpu, self.device, self.res = (
            self.backend.gpu,
            self.backend.device,
            (self.backend.res),
        )
        self.frame._ensure_mesh()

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
        ch = self.stage.chunks[chunk]
        return {
            int(b): v for b, v in (self.inputs | self.frame.chunk_inputs(ch)).items()
        }

    def hits(self) -> np.ndarray | None:
        """Covering triangles per pixel of the last frame rendered with ``gbuffer``
        (uint32 [H, W]; ``count_hits`` probes only)."""
        return self.stage.read_hits()

    def screen_triangles(self) -> ScreenTriangles:
        """The backend's own clipped, snapped and oriented triangles for this scene,
        in (face, fan index) order; w from float32, z the fixed-point depth Z / 2^28
        (exact rule, as the oracle's setup gives it) or float32 z_ndc."""
        st = self.stage
        st.record_all = True  # setup stores the small triangles' records too
        try:
            while True:
                # (Re)writes the parameters after a growth.
                self.frame._bind_groups(False)
                enc = st.encoder()
                st.encode(enc)
                st.encode_readback(enc)
                self.device.queue.submit([enc.finish()])
                if not st.overflowed():
                    break
        finally:
            st.record_all = False
        dev = self.device
        recs, barys, depths = [], [], []
        for ch, c in zip(st.chunks, st.read_counters(), strict=True):
            n_slots = ch.n_faces + min(int(c[C_CLIP]), ch.clip_capacity)
            if n_slots == 0:
                continue
            rec = np.frombuffer(
                dev.queue.read_buffer(ch.tris, 0, SLOT_BYTES * n_slots),
                SCREEN_TRI_DTYPE,
            )
            cls = np.frombuffer(
                dev.queue.read_buffer(ch.cls, 0, 4 * n_slots), np.uint32
            )
            n_clip = n_slots - ch.n_faces
            cb = np.frombuffer(
                dev.queue.read_buffer(ch.clip_bary, 0, max(16, 48 * n_clip)), np.float32
            )[: 12 * n_clip].reshape(n_clip, 3, 4)[..., :3]
            live = np.nonzero(cls != 0)[0]
            if st.rule == "exact":
                dz = np.frombuffer(
                    dev.queue.read_buffer(ch.tri_depth, 0, DEPTH_BYTES * n_slots),
                    np.int32,
                ).reshape(n_slots, 4)[live]
                z0 = dz[:, :1].astype(np.int64)
                Z = np.concatenate([z0, z0 + dz[:, 1:3]], axis=1)
                depths.append(Z / float(1 << DEPTH_BITS))
            bary = np.broadcast_to(np.eye(3), (len(live), 3, 3)).copy()
            flipped = (rec["flags"][live] & 1) != 0
            bary[flipped] = bary[flipped][:, [0, 2, 1]]
            clipped = live >= ch.n_faces
            bary[clipped] = cb[live[clipped] - ch.n_faces]
            recs.append(rec[live])
            barys.append(bary)
        r = np.concatenate(recs) if recs else np.zeros(0, SCREEN_TRI_DTYPE)
        bary = np.concatenate(barys) if barys else np.zeros((0, 3, 3))
        order = np.argsort(r["key"], kind="stable")
        r, bary = r[order], bary[order]
        z = r["z"].astype(np.float64)
        if st.rule == "exact":
            z = np.concatenate(depths)[order] if depths else np.zeros((0, 3))
        return ScreenTriangles(
            X=r["X"].astype(np.int64),
            Y=r["Y"].astype(np.int64),
            z=z,
            w=r["w"].astype(np.float64),
            face=(r["key"] >> FAN_BITS).astype(np.int64),
            bary=bary,
        )


__all__ = [
    "ComputeProbe",
    "ComputeRaster",
    "RasterOutput",
    "created",
    "rasterize",
]
