"""The compute backend's geometry and raster passes and their buffers.

Passes per chunk of the mesh (WGSL in ``wgsl/compute/raster.wgsl``)::

    transform      clip-space vertices (float32)
    setup          per face: cull faces outside one plane; snap, orient and classify
                   the faces inside every plane, and rasterize the small ones at once
                   (one invocation, a loop over the pixel box); list the others
    clip           per listed face: Sutherland-Hodgman against near/far/guard band,
                   fan from vertex 0, then as setup
    bin_large      one workgroup per large triangle: the 16 x 16 tiles it touches,
                   listed per tile
    raster_owned   one workgroup per listed tile (one-pass visibility): each pixel's
                   nearest triangle kept in registers, written once, no atomics
                   (``wgsl/compute/tiles.wgsl``)
    raster_tiles   one workgroup per (triangle, tile) item raster_owned left (beyond
                   OWNED_MAX a tile; all of them with the two-pass visibility), an
                   atomic write per covered pixel; TILE_ROWS pixels per invocation

(plus one-invocation passes writing indirect dispatch sizes). The raster rules are
the oracle's (:mod:`gpu_shading.backends.reference`): with ``rule="exact"``
(``wgsl/compute/rule_exact.wgsl``, where the adapter has ``shader-f64`` and
``shader-int64``) to the bit -- float64 transform, exact snapping, the fixed-point
depth D -- else in float32 (``rule_f32.wgsl``, the fallback). Visibility is a 64-bit
``atomicMax`` on ``~depth << 32 | ~key`` (``key = face << 3 | fan index``) where the
adapter has ``shader-int64-atomic-min-max``, else a 32-bit two-pass scheme (nearest
depth, then the lowest key at that depth): either way ties go to the lowest triangle.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
import wgpu

from ...errors import DeviceError
from ...frame import ScreenTriangles, guard, plane_distances
from ...gpu.device import Gpu
from ...gpu.inputs import PassTimer
from ...gpu.readback import map_array
from ...gpu.resources import MAP_READ, STORAGE, Resources, U, padded
from .bindings import (
    ARGS_BINS,
    ARGS_BYTES,
    ARGS_CLIP,
    ARGS_OWNED,
    ARGS_SMALL_ID,
    ARGS_TILES,
    C_CLIP,
    C_ITEMS,
    C_LARGE,
    C_SPILL,
    CLIP_BARY_DTYPE,
    DEPTH_BITS,
    DEPTH_BYTES,
    ITEM_BYTES,
    N_COUNTERS,
    RASTER_PARAMS_DTYPE,
    SCREEN_TRI_DTYPE,
    SLOT_BYTES,
    VERTEX_BYTES,
    Raster,
)
from .chunks import Chunk, binding_limit, plan_chunks
from .programs import check_device, check_output, check_rule, raster_programs
from .texels import TexelTable, host_rows

#: A triangle whose pixel box has at most SMALL_MAX pixels, and no side longer than
#: SMALL_SIDE, is rasterized by one invocation (a loop over its box); larger ones go
#: through 16 x 16 tiles, so no invocation loops over more than 2048 pixels (llvmpipe
#: ends an invocation after 65,535 loop iterations). Measurements: docs/decisions.md.
SMALL_MAX = 2048
SMALL_SIDE = 64
#: The most ``small`` may allow: pixels per box (llvmpipe's loop limit) and pixels a
#: side (a triangle spanning 64 px or more is never small: the exact pixel depths of
#: a small one are computed in plain i64, exact below that span:
#: compute/raster.wgsl classify_tri, compute/rule_exact.wgsl pixel_depth).
SMALL_MAX_LIMIT, SMALL_SIDE_LIMIT = 16384, 64
TILE = 16
#: Pixels per invocation (a column of the tile) in raster_tiles on a CPU adapter
#: (llvmpipe repeats a workgroup's per-item set-up per SIMD group of 8 invocations);
#: hardware adapters use one pixel per invocation.
TILE_ROWS_SOFTWARE = 16
#: At most this many large triangles of a tile are rasterized by raster_owned (16 rows
#: each keep its loops within llvmpipe's 65,535 iterations); the rest of a tile's go
#: through raster_tiles' atomics.
OWNED_MAX = 2048
FAN_BITS = 3
WG = 64
DISPATCH_X = 32768
#: A new chunk of k faces has room for k / RECORD_SHARE clipped fans (at least 256)
#: and as many large triangles (at least 4096); a frame that makes more grows the
#: buffers and renders again. Each such slot costs 132 bytes (a fan's record and
#: barycentrics) or 88 (a large face's record and list entry), touched on every frame:
#: at 4.4M triangles a sixteenth was 13 bytes a triangle of the peak, 1/64 is 3.4; the
#: default views of the large meshes clip and list none.
RECORD_SHARE = 64
#: may_clip's margin, relative to the magnitude of the terms of a plane distance: far
#: above float32's rounding of the positions, the matrix and the transform (a few
#: units of 2^-24 of those terms).
CLIP_MARGIN = 1e-4


class Recorder:
    """A frame's command encoder that records consecutive dispatches into one compute
    pass (WebGPU runs a pass's dispatches in order, each seeing the writes of those
    before it) and ends it at the next copy or clear: on lavapipe each pass costs more
    than a dispatch in an open one (docs/performance.md, "Figures behind the code").
    With timestamp queries each dispatch is a pass of its own, timed
    (``timestamp_writes(name)`` gives the descriptor entry, None when untimed)."""

    def __init__(self, encoder, timestamp_writes):
        self.encoder = encoder
        self._timestamp_writes = timestamp_writes
        self._open = None  # the compute pass of the last dispatch
        self._shared = False  # whether the next untimed dispatch may go into it

    def compute(self, name: str):
        """The compute pass for the next dispatch, named ``name``."""
        writes = self._timestamp_writes(name)
        if writes is None and self._shared:
            return self._open
        self.end()
        desc = {"label": name}
        if writes is not None:
            desc["timestamp_writes"] = writes
        self._open = self.encoder.begin_compute_pass(**desc)
        self._shared = writes is None
        return self._open

    def end(self) -> None:
        """End the open compute pass, if any."""
        if self._open is not None:
            self._open.end()
        self._open, self._shared = None, False

    def clear_buffer(self, *args) -> None:
        self.end()
        self.encoder.clear_buffer(*args)

    def copy_buffer_to_buffer(self, *args) -> None:
        self.end()
        self.encoder.copy_buffer_to_buffer(*args)

    def copy_buffer_to_texture(self, *args) -> None:
        self.end()
        self.encoder.copy_buffer_to_texture(*args)

    def resolve_query_set(self, *args) -> None:
        self.end()
        self.encoder.resolve_query_set(*args)

    def finish(self):
        self.end()
        return self.encoder.finish()


class GeometrySource(Protocol):
    """Where a :class:`RasterStage`'s triangles come from: what makes a chunk of
    them, the chunk's parameters and the geometry passes that fill its slots with
    snapped, oriented triangles before binning and rasterization.

    The stage renders a mesh's faces (:class:`MeshFaces`); the testing module feeds it
    given triangles (:class:`gpu_shading.testing.ComputeRaster`).
    """

    #: What a slot holds, for messages ("face 1234: ...").
    unit: str
    #: Whether the geometry passes clip (make clipped fans that may outgrow a chunk).
    clips: bool
    #: Whether every slot has a record (the host uploads them), not only the large
    #: triangles' and clipped fans' (:meth:`RasterStage.ensure`).
    records_all: bool

    def chunk(self, stage: RasterStage, start: int, stop: int) -> Chunk:
        """A new chunk of slots [start, stop) with its buffers (a split halves)."""
        ...

    def params(self, h: np.ndarray, ch: Chunk) -> None:
        """Set ``h`` (``RASTER_PARAMS_DTYPE [1]``, the stage's fields written) for
        chunk ``ch``."""
        ...

    def encode(
        self, stage: RasterStage, encoder: Recorder, ch: Chunk, record_all: bool
    ) -> None:
        """Record the geometry passes of chunk ``ch``."""
        ...


class MeshFaces:
    """A mesh's faces (:meth:`RasterStage.set_mesh`): transformed, clipped and snapped
    on the GPU by transform, setup and clip (compute/raster.wgsl), small ones
    rasterized at once."""

    unit = "face"
    clips = True
    records_all = False

    def chunk(self, stage: RasterStage, start: int, stop: int) -> Chunk:
        return stage.mesh_chunk(start, stop, True)

    def params(self, h: np.ndarray, ch: Chunk) -> None:
        pass  # the stage's fields are all a mesh chunk has

    def encode(
        self, stage: RasterStage, encoder: Recorder, ch: Chunk, record_all: bool
    ) -> None:
        nv, nf = -(-ch.n_vertices // WG), -(-ch.n_faces // WG)
        stage.run(encoder, ch, "transform", dispatch_2d(nv))
        # What transform wrote, into the textures setup and the shade pass read.
        ch.screen_tex.copy(encoder)
        ch.vert_z_tex.copy(encoder)
        setup = "setup_records" if record_all else "setup"
        stage.run(encoder, ch, setup, dispatch_2d(nf))
        stage.run(encoder, ch, "args_clip", (1, 1, 1))
        stage.run(encoder, ch, "clip", indirect=ARGS_CLIP)


#: Which coordinates of each of a box's 8 corners are the upper bound's.
_CORNERS = (np.arange(8)[:, None] >> np.arange(3) & 1).astype(bool)


def may_clip(lo, hi, clip_from_gpu: np.ndarray, width: int, height: int) -> bool:
    """Whether a face with its vertices in the box [lo, hi] (float64 [3], the
    positions the GPU gets) may cross a plane of raster rule 2 on the GPU, i.e. set
    C_CLIP. False only where every corner of the box is inside every plane by
    CLIP_MARGIN of the magnitude of the distance's terms (``|M| |p|`` per clip
    coordinate, G-weighted as the plane weighs them): the distances are affine, so
    every point of the box is then inside too, and the float32 transform cannot move
    a vertex across. Conservative: True for a box near a plane, or not finite."""
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    p = np.ones((8, 4))
    p[:, :3] = np.where(_CORNERS, hi, lo)
    m = np.asarray(clip_from_gpu, np.float64)
    g = guard(width, height)
    with np.errstate(all="ignore"):
        d = plane_distances(p @ m.T, g)
        # The same sums over the terms' magnitudes bound each distance's error
        # (plane_distances of |terms| with the signs made positive).
        t = np.abs(p) @ np.abs(m).T
        tx, ty, tz, tw = t.T
        gx, gy = g
        scale = np.stack(
            [tz, tw + tz, tx + gx * tw, tx + gx * tw, ty + gy * tw, ty + gy * tw], -1
        )
        return not bool((d > CLIP_MARGIN * scale).all())


#: setup_order: a mesh whose consecutive faces share a vertex less often than this
#: (sampled) is walked in a spatial order instead (a mesh from a scanner or a
#: shuffle; an exporter's or a subdivision's order shares far more often).
COHERENT_SHARE = 0.3


def _spread_bits(q: np.ndarray) -> np.ndarray:
    """The 10 low bits of q (uint) two zero bits apart (a Morton code's axis)."""
    x = q.astype(np.uint64) & np.uint64(0x3FF)
    for shift, mask in ((16, 0x030000FF), (8, 0x0300F00F), (4, 0x030C30C3),
                        (2, 0x09249249)):  # fmt: skip
        x = (x | (x << np.uint64(shift))) & np.uint64(mask)
    return x


def setup_order(positions: np.ndarray, faces: np.ndarray) -> np.ndarray | None:
    """The order setup walks a chunk's faces in: None (their own order) where
    consecutive faces mostly share a vertex, else the Morton order of their centroids
    (int64 [M]). In random order a SIMD group's vertex fetches and visibility atomics
    miss the cache: the scanned mesh's setup took 24-37 % less in Morton order
    (docs/performance.md). Only the order changes: each face keeps its index, which is
    its key (ties go to the lowest face), so the image is the same.
    positions float [N, >= 3], faces int [M, 3]."""
    m = len(faces)
    if m < 2:
        return None
    # Strictly increasing (a step of 1, or above 1 where m > 4097), so distinct
    # without np.unique, which imports numpy.ma (15 ms of every cold render).
    pick = np.linspace(0, m - 2, min(m - 1, 4096)).astype(np.int64)
    a, b = faces[pick], faces[pick + 1]
    shared = (a[:, :, None] == b[:, None, :]).any(axis=(1, 2)).mean()
    if shared >= COHERENT_SHARE:
        return None
    # By component: each plane's corner sums (three times the centroid: the same
    # order) from one gather per corner, the box from contiguous planes. Gathering
    # [M, 3, 3] rows and reducing them took 440 ms at 1.1M shuffled faces, this 170.
    planes = np.ascontiguousarray(positions[:, :3].T)
    code = np.zeros(m, np.uint64)
    for k in range(3):
        c = np.take(planes[k], faces[:, 0])
        c += np.take(planes[k], faces[:, 1])
        c += np.take(planes[k], faces[:, 2])
        lo, hi = c.min(), c.max()
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            q = np.nan_to_num((c - lo) / np.maximum(hi - lo, 1e-30) * 1023.0)
        q = np.clip(q, 0, 1023).astype(np.uint32)
        code |= _spread_bits(q) << np.uint64(k)
    return np.argsort(code, kind="stable")


def dispatch_2d(n: int) -> tuple[int, int, int]:
    """Workgroup counts (x, y, 1) for n workgroups; shaders index ``x + y * nx``."""
    if n <= 0:
        return (0, 1, 1)
    return (min(n, DISPATCH_X), -(-n // DISPATCH_X), 1)


def check_owned(owned_max: int | None, vis: str) -> int:
    """Resolve the owned-tile bound: OWNED_MAX by default with the one-pass
    visibility, 0 (every tile item through raster_tiles' atomics) with the two-pass
    one, which keeps only its nearest depth in the first pass."""
    if owned_max is None:
        return OWNED_MAX if vis == "atomic64" else 0
    if not isinstance(owned_max, int) or not 0 <= owned_max <= OWNED_MAX:
        raise ValueError(
            f"owned_max = {owned_max!r}: must be an int in [0, {OWNED_MAX}]"
        )
    if owned_max and vis != "atomic64":
        raise ValueError(
            f"owned_max = {owned_max}: owned tiles need the one-pass visibility "
            "(vis='atomic64'); the two-pass scheme takes owned_max=0"
        )
    return owned_max


def ceil_pow2(n: int) -> int:
    return 1 << max(0, int(n - 1).bit_length())


class Spare:
    """The buffers, textures and bind groups of a chunk the stage renders no more
    (the previous mesh's), handed to the chunk that replaces it where they fit: a kept
    renderer's next mesh of similar size makes none (each creation and release costs
    the host more than the frame's upload of the data). Each is handed out once; a
    buffer fits where it has the usage and the bytes, at most ``slack`` times those
    asked for (or 1 MiB), so that a large mesh's are not kept for small ones. The
    passes read what the chunk's counts (its parameters) cover, which the new chunk
    writes first, never the rest. ``chunk`` None: everything is made new."""

    def __init__(self, res: Resources, chunk: Chunk | None, slack: int = 4):
        self.res, self.chunk, self.slack = res, chunk, slack
        self._given: set[int] = set()
        # What each of the chunk's bind groups binds (Chunk.bound).
        self._bound = {} if chunk is None else chunk.bound

    @classmethod
    def of(cls, res: Resources, spare: Spare | None) -> Spare:
        """``spare``, or one that makes everything new."""
        return cls(res, None) if spare is None else spare

    def _take(self, attr: str, fits):
        obj = None if self.chunk is None else getattr(self.chunk, attr, None)
        if obj is None or id(obj) in self._given or not fits(obj):
            return None
        self._given.add(id(obj))
        return obj

    def buffer(self, attr: str, size: int, usage) -> wgpu.GPUBuffer:
        """The chunk's buffer ``attr`` if it fits ``size`` bytes of ``usage``, else a
        new one (labelled ``attr``)."""
        need = padded(size)
        cap = max(self.slack * need, 1 << 20)
        buf = self._take(attr, lambda b: b.usage == usage and need <= b.size <= cap)
        return self.res.buffer(size, usage, attr) if buf is None else buf

    def table(
        self, attr: str, n: int, fmt: str, source=None, make: bool = True
    ) -> TexelTable | None:
        """The chunk's texel table ``attr`` refitted to ``n`` entries
        (:meth:`TexelTable.refit`), else a new one (``make`` False: None)."""
        t = self._take(attr, lambda t: t.refit(n, fmt, source, self.slack))
        if t is None and make:
            return TexelTable(self.res, n, fmt, attr, source)
        return t

    def group(self, ch: Chunk, attr: str, layout, resources: dict):
        """The chunk's bind group ``attr`` where it binds these very ``resources``
        ({binding: buffer or table}), else a new one; ``ch`` (the new chunk) records
        what it binds (the resources too: their ids stay unique while it lives)."""
        key = tuple(sorted((int(b), id(r)) for b, r in resources.items()))
        old = self._bound.get(attr)
        group = None
        if old is not None and old[0] == key:
            group = self._take(attr, lambda g: True)
        if group is None:
            group = self.res.bind_group(layout, resources)
        ch.bound[attr] = (key, tuple(resources.values()))
        return group


class RasterStage:
    """The geometry passes (transform, setup, binning, raster) and their buffers for
    one output size. Buffers grow when a frame overflows them (then the frame is
    rendered again) and are otherwise reused frame after frame.

    A mesh whose per-face or per-vertex buffers would exceed the device's
    ``max-storage-buffer-binding-size`` is split into chunks (:func:`plan_chunks`):
    each chunk has its own faces, vertices (re-indexed), screen triangles, lists,
    counters and indirect arguments, and every chunk rasterizes into the one
    visibility buffer with global keys, so ties still go to the lowest face. With the
    two-pass visibility scheme every chunk's depth pass runs before any id pass. A
    chunk whose clipped fans or tile items outgrow the limit is halved (and the frame
    rendered again)."""

    def __init__(
        self,
        gpu: Gpu,
        res: Resources,
        width: int,
        height: int,
        vis: str,
        count_hits: bool,
        timestamps: bool,
        tile_rows: int | None = None,
        small: tuple[int, int] | None = None,
        wide: str = "auto",
        rule: str = "auto",
        owned_max: int | None = None,
        source: GeometrySource | None = None,
    ):
        self.gpu, self.res, self.device = gpu, res, gpu.device
        self.source = MeshFaces() if source is None else source
        self.small = (SMALL_MAX, SMALL_SIDE) if small is None else tuple(small)
        if not (
            len(self.small) == 2
            and all(isinstance(v, int) for v in self.small)
            and 0 <= self.small[0] <= SMALL_MAX_LIMIT
            and 0 <= self.small[1] <= SMALL_SIDE_LIMIT
        ):
            raise ValueError(
                f"small = {small!r}: (max pixels, max side) must be ints in "
                f"[0, {SMALL_MAX_LIMIT}] (llvmpipe ends an invocation after 65,535 "
                f"loop iterations) and [0, {SMALL_SIDE_LIMIT}] (a triangle spanning "
                "more is never small: its pixel depths are 64-bit integers)"
            )
        self.width, self.height = width, height
        self.vis, self.wide = check_device(gpu, vis, wide)
        check_output(gpu, width, height)
        self.rule = check_rule(gpu, rule, self.wide)
        self.count_hits = count_hits
        self.timestamps = timestamps and gpu.has("timestamp-query")
        if tile_rows is None:
            tile_rows = TILE_ROWS_SOFTWARE if gpu.is_software else 1
        if tile_rows not in (1, 2, 4, 8, 16):
            raise ValueError(f"tile_rows = {tile_rows!r}: must be 1, 2, 4, 8 or 16")
        self.tile_rows = tile_rows
        # Owned tiles from the first frame when asked for, else from the frame after
        # one that had large triangles (a scene without them never compiles the owned
        # passes); both paths give the same image.
        self.owned_max = check_owned(owned_max, self.vis)
        self.owned_active = bool(owned_max)
        # A record (ScreenTri, class, depth plane: 84 bytes) per slot where a pass
        # reads every slot's (the two-pass id pass, given triangles,
        # screen_triangles), else only the large triangles' and clipped fans'.
        self.records_all = self.vis == "two-pass" or self.source.records_all
        self.counters = np.zeros((0, N_COUNTERS), np.uint32)  # of the last frame read
        prog = raster_programs(
            self.device, self.vis, self.wide, count_hits, tile_rows, self.rule,
            self.owned_max,
        )  # fmt: skip
        self.programs = prog
        self.bgl0, self.bgl1 = prog.layouts
        self.pipelines = prog.pipelines
        self.limit = binding_limit(gpu)
        self.slot_limit = self.limit // SLOT_BYTES
        self.item_limit = self.limit // ITEM_BYTES
        npx = width * height
        self.vis_buf = res.buffer(8 * npx, STORAGE, "vis")
        # Its copy for gather and the shade pass, which read it per pixel (texels.py).
        self.vis_tex = TexelTable(res, npx, "rg32uint", "vis", self.vis_buf)
        self.hits = res.buffer(4 * npx if count_hits else 4, STORAGE, "hits")
        self.tiles_x = -(-width // TILE)
        n_tiles = self.tiles_x * -(-height // TILE) if self.owned_max else 1
        self.tile_count = res.buffer(4 * n_tiles, STORAGE, "tile_count")
        self.tile_head = res.buffer(4 * n_tiles, STORAGE, "tile_head")
        self.tile_list = res.buffer(4 * n_tiles, STORAGE, "tile_list")
        self.vis_staging = None
        self.hits_staging = None
        self.counters_staging = None
        self.chunks: list[Chunk] = []
        self.generation = 0  # bumped whenever buffers or chunks change
        self._params_generation = -1
        self._params_for = None  # (clip_from_gpu bytes, cull) last written
        self.n_vertices = self.n_faces = 0
        # (positions float32 [>= N, 4], faces uint32 [M, 3]) on the host
        self._mesh = None
        self.mesh_key = None  # what the renderer uploaded (its mesh and origin)
        self.params_host = np.zeros(1, RASTER_PARAMS_DTYPE)
        self.timer = PassTimer(self.device, res, self.timestamps)

    @property
    def clip_capacity(self) -> int:
        """Clipped-fan slots, summed over the chunks."""
        return sum(ch.clip_capacity for ch in self.chunks)

    @property
    def item_capacity(self) -> int:
        """(Triangle, tile) work items, summed over the chunks."""
        return sum(ch.item_capacity for ch in self.chunks)

    # ------------------------------------------------------------------ buffers

    def set_mesh(self, positions: np.ndarray, faces: np.ndarray) -> None:
        """Upload the world-space mesh: positions float [N, 3], faces int [M, 3]
        (kept, not copied: not to be changed while the stage renders them)."""
        n, m = len(positions), len(faces)
        if m >= 1 << (32 - FAN_BITS):
            raise DeviceError(f"{m} triangles: at most {1 << (32 - FAN_BITS)} fit")
        # Rows of four floats, as many as the positions texture has texels, so that an
        # unsplit mesh's are uploaded without another copy (texels.py).
        p4 = host_rows(n, "rgba32float")
        p4[:n, :3] = positions
        # The faces as given (the draw data's int64, kept anyway): each chunk's are
        # cast into its texture rows, a uint32 copy of all would be 12 bytes a face
        # more at the peak.
        f = np.asarray(faces).reshape(m, 3)
        self._mesh = (p4, f)
        self.n_vertices, self.n_faces = n, m
        ranges, own_vertices = plan_chunks(m, n, self.limit)
        # An unsplit mesh after an unsplit one (a batch's next file) takes over the
        # buffers, textures and bind groups there are, where they are large enough.
        old = self.chunks[0] if len(self.chunks) == 1 else None
        spare = Spare(self.res, old if len(ranges) == 1 and not own_vertices else None)
        self.set_chunks([self.mesh_chunk(a, b, own_vertices, spare) for a, b in ranges])

    def move_mesh(self, world: np.ndarray, origin: np.ndarray) -> bool:
        """New positions for the faces uploaded last (a camera that moved: the GPU's
        positions are ``world - origin``, float64 [N, 3] minus [3], rounded to
        float32), written into the chunks' own buffers, so that buffers, chunks and
        bind groups stay. False (nothing done) when the vertex count differs from the
        mesh uploaded."""
        if self._mesh is None or len(world) != self.n_vertices:
            return False
        p4 = self._mesh[0]
        # float64 difference, rounded once into the float32 rows (a viewer's every
        # frame: 1.4x the time of packed rows of three in numpy, 2.2 against 1.6 ms
        # for 163,842 vertices, for a transform pass that reads them as texels).
        np.subtract(world, origin, out=p4[: len(world), :3], casting="same_kind")
        for ch in self.chunks:
            pos = self._chunk_positions(p4, ch.vertex_ids)
            ch.positions.write(self.device.queue, pos)
        return True

    @staticmethod
    def _chunk_positions(p4: np.ndarray, ids: np.ndarray | None) -> np.ndarray:
        """A chunk's positions texture rows: the mesh's (``ids`` None), or those of
        its own vertices gathered into rows of their own."""
        if ids is None:
            return p4
        pos = host_rows(len(ids), "rgba32float")
        np.take(p4, ids, axis=0, out=pos[: len(ids)])
        return pos

    def mesh_chunk(
        self, start: int, stop: int, own_vertices: bool, spare: Spare | None = None
    ) -> Chunk:
        """A chunk of the uploaded mesh's faces [start, stop) with its buffers;
        ``own_vertices``: with only the vertices they use (re-indexed), else all of
        them; ``spare``: a chunk no longer rendered whose buffers it may take."""
        p4, f = self._mesh
        faces = f[start:stop]
        if own_vertices:
            used = np.zeros(len(p4), bool)
            used[faces.ravel()] = True
            ids = np.flatnonzero(used)
            local = np.zeros(len(p4), np.uint32)
            local[ids] = np.arange(len(ids), dtype=np.uint32)
            faces, n = local[faces], len(ids)
        else:
            ids, n = None, self.n_vertices
        pos = self._chunk_positions(p4, ids)
        k = stop - start
        sp = Spare.of(self.res, spare)
        ch = Chunk(start, k, ids, n)
        ch.positions = sp.table("positions", n, "rgba32float")
        ch.positions.write(self.device.queue, pos)
        # (i0, i1, i2, f) per face f; setup reads them in setup_order's order.
        rows = host_rows(k, "rgba32uint")
        rows[:k, :3] = faces
        rows[:k, 3] = np.arange(k, dtype=np.uint32)
        ch.faces = sp.table("faces", k, "rgba32uint")
        ch.faces.write(self.device.queue, rows)
        order = setup_order(pos, faces)
        # A table of its own where the mesh needs another order, or where the spare
        # chunk has one (then the faces' own order written into it: a texture
        # write costs less than the new bind group binding the faces there would).
        own = sp.table("setup_order", k, "rgba32uint", make=order is not None)
        ch.setup_order = ch.faces if own is None else own
        if own is not None:
            if order is not None:
                rows[:k] = np.take(rows[:k], order, axis=0)
            ch.setup_order.write(self.device.queue, rows)
        ch.screen = sp.buffer("screen", VERTEX_BYTES * max(n, 1), STORAGE)
        ch.vert_z = sp.buffer("vert_z", 4 * max(n, 1), STORAGE)
        ch.screen_tex = sp.table("screen_tex", n, "rgba32uint", ch.screen)
        ch.vert_z_tex = sp.table("vert_z_tex", n, "r32sint", ch.vert_z)
        ch.slot0 = sp.buffer("slot0", 4 * max(k, 1), STORAGE)
        ch.clip_list = sp.buffer("clip_list", 4 * max(k, 1), STORAGE)
        self.chunk_buffers(ch, sp)
        self.ensure(ch, min(max(256, k // RECORD_SHARE), self.slot_limit - k), None, sp)
        return ch

    def chunk_buffers(self, ch: Chunk, spare: Spare | None = None) -> None:
        """A new chunk's parameters, counters and indirect arguments (``spare``'s
        where it has them)."""
        sp = Spare.of(self.res, spare)
        ch.params = sp.buffer("params", RASTER_PARAMS_DTYPE.itemsize,
                              U.UNIFORM | U.COPY_DST)  # fmt: skip
        ch.counters = sp.buffer("counters", 4 * N_COUNTERS, STORAGE)
        ch.args = sp.buffer("args", ARGS_BYTES, U.STORAGE | U.INDIRECT)
        ch.bg1 = sp.group(ch, "bg1", self.bgl1, {0: ch.args})

    def set_chunks(self, chunks: list[Chunk]) -> None:
        """Use these chunks from the next frame on (staging and queries sized)."""
        if len(chunks) != len(self.chunks):
            self.counters_staging = None  # made again at its size where it is used
        self.chunks = chunks
        self.generation += 1
        # At most 11 raster and 2 shading passes per chunk and the 3 gather passes.
        self.timer.reserve(max(16, 13 * len(chunks) + 3))

    def _default_items(self) -> int:
        tiles = -(-self.width // TILE) * -(-self.height // TILE)
        return min(max(4096, 2 * tiles), self.item_limit)

    def large_limit(self, ch: Chunk, clip_capacity: int) -> int:
        """The most large-list entries chunk ``ch`` may have with this many clip
        slots: one per slot, within its records' binding."""
        return min(ch.n_faces + clip_capacity, self.slot_limit - clip_capacity)

    def ensure(
        self,
        ch: Chunk,
        clip_capacity: int,
        item_capacity: int | None,
        spare: Spare | None = None,
        large_capacity: int | None = None,
    ) -> None:
        """(Re)allocate a chunk's record, list and item buffers for these capacities
        (None: the chunk's, or the default) and its bind group (``spare``'s where it
        has them: a new chunk). Capacities only grow.

        The records (``tris``, ``cls``, ``tri_depth``: 84 bytes each with the exact
        rule) are the clipped fans' (``clip_capacity``), then the faces': one per
        large-list entry (``large_capacity``; by default 1/:data:`RECORD_SHARE` of
        the faces, at least 4096; grown when a frame lists more), and at least one
        per face with :attr:`records_all` (the large list then has an entry per
        slot). A dense mesh's faces are nearly all small and rasterized at once, and
        the buffers' pages are all touched (wgpu clears a buffer before its first
        use), so one record per face was 88 bytes a face of peak memory
        (compute/raster.wgsl fan_record)."""
        sp = Spare.of(self.res, spare)
        changed = False
        if item_capacity is None:
            item_capacity = ch.item_capacity or self._default_items()
        clip_capacity = max(clip_capacity, ch.clip_capacity)
        if self.records_all:
            # A list entry per slot: it never overflows, so the records (given
            # triangles uploaded once) are never made anew after the upload.
            large_capacity = ch.n_faces + clip_capacity
        elif large_capacity is None:
            large_capacity = ch.large_capacity or max(4096, ch.n_faces // RECORD_SHARE)
        large = min(max(large_capacity, ch.large_capacity),
                    self.large_limit(ch, clip_capacity))  # fmt: skip
        # The fans' records, then one per large-list entry: setup without RECORD_ALL
        # stores a large face's record by its place in the list. With records_all
        # the list has an entry per slot, so every face has its record too.
        records = clip_capacity + large
        # Each buffer made anew only where it grows (the given triangles' records,
        # uploaded once, stay where the large list grows).
        if records > ch.record_capacity:
            ch.record_capacity = records
            ch.tris = sp.buffer("tris", SLOT_BYTES * records, STORAGE)
            ch.cls = sp.buffer("cls", 4 * records, STORAGE)
            exact = self.rule == "exact"
            ch.tri_depth = sp.buffer(
                "tri_depth", DEPTH_BYTES * records if exact else 16, STORAGE
            )
            changed = True
        if clip_capacity > ch.clip_capacity or ch.clip_bary is None:
            ch.clip_capacity = clip_capacity
            ch.clip_bary = sp.buffer(
                "clip_bary", CLIP_BARY_DTYPE.itemsize * max(clip_capacity, 1), STORAGE
            )
            changed = True
        if large > ch.large_capacity or ch.large is None:
            ch.large_capacity = large
            ch.large = sp.buffer("large", 4 * max(large, 1), STORAGE)
            changed = True
        if item_capacity > ch.item_capacity:
            ch.item_capacity = item_capacity
            ch.items = sp.buffer("items", ITEM_BYTES * item_capacity, STORAGE)
            changed = True
        if changed or ch.bg0 is None:
            ch.bg0 = sp.group(
                ch,
                "bg0",
                self.bgl0,
                {
                    Raster.PARAMS: ch.params,
                    Raster.POSITIONS: ch.positions,
                    Raster.FACES: ch.faces,
                    Raster.SETUP_ORDER: ch.setup_order,
                    Raster.SCREEN: ch.screen,
                    Raster.VERT_Z: ch.vert_z,
                    Raster.SCREEN_TEX: ch.screen_tex,
                    Raster.VERT_Z_TEX: ch.vert_z_tex,
                    Raster.TRIS: ch.tris,
                    Raster.CLIP_BARY: ch.clip_bary,
                    Raster.SLOT0: ch.slot0,
                    Raster.CLS: ch.cls,
                    Raster.LARGE: ch.large,
                    Raster.ITEMS: ch.items,
                    Raster.COUNTERS: ch.counters,
                    Raster.CLIP_LIST: ch.clip_list,
                    Raster.VIS: self.vis_buf,
                    Raster.HITS: self.hits,
                    Raster.TRI_DEPTH: ch.tri_depth,
                    Raster.TILE_COUNT: self.tile_count,
                    Raster.TILE_HEAD: self.tile_head,
                    Raster.TILE_LIST: self.tile_list,
                },
            )
            self.generation += 1

    def _split(self, ch: Chunk) -> list[Chunk]:
        """Two chunks in place of one whose clipped fans or items outgrow the limit."""
        if ch.n_faces <= 1:
            raise DeviceError(
                f"{self.source.unit} {ch.face_base}: its clipped triangles or 16 x 16 "
                f"tiles need more than this device's max-storage-buffer-binding-size "
                f"({self.limit} bytes)"
            )
        a, half, b = ch.face_base, ch.n_faces // 2, ch.face_base + ch.n_faces
        return [
            self.source.chunk(self, a, a + half),
            self.source.chunk(self, a + half, b),
        ]

    def write_params(self, clip_from_gpu: np.ndarray, cull_backfaces: bool) -> None:
        """Upload every chunk's parameters; ``clip_from_gpu`` float64 [4, 4] maps the
        uploaded positions to clip space."""
        h = self.params_host
        h["clip_from_gpu"][0] = np.asarray(clip_from_gpu, np.float64).T
        h["width"], h["height"] = self.width, self.height
        h["cull_backfaces"] = int(cull_backfaces)
        h["guard"] = guard(self.width, self.height)
        h["small_max"], h["small_side"] = self.small
        h["tiles_x"] = self.tiles_x
        for ch in self.chunks:
            h["n_faces"], h["n_vertices"] = ch.n_faces, ch.n_vertices
            h["item_capacity"] = ch.item_capacity
            h["large_capacity"] = ch.large_capacity
            h["clip_capacity"] = ch.clip_capacity
            h["face_base"] = ch.face_base
            self.source.params(h, ch)
            self.device.queue.write_buffer(ch.params, 0, h.tobytes())

    # ------------------------------------------------------------------ passes

    def encoder(self) -> Recorder:
        """A new command encoder for a frame, as a :class:`Recorder` (its passes
        timed with timestamp queries where the stage was made with them)."""
        return Recorder(self.device.create_command_encoder(), self.timer.writes)

    @property
    def pass_names(self) -> list[str]:
        """The names of the last frame's timed passes, in order."""
        return self.timer.names

    def run(
        self, encoder: Recorder, ch: Chunk, name: str, n=None, indirect=None,
        pipeline=None,
    ):  # fmt: skip
        """One of the stage's passes over chunk ``ch``: ``n`` workgroups (x, y, z),
        or the chunk's indirect arguments at byte ``indirect``; ``pipeline``: one
        made with the stage's layout (``programs.pipeline_layouts``) by another
        module, in place of the stage's own pipeline ``name``."""
        cp = encoder.compute(name)
        cp.set_pipeline(self.pipelines[name] if pipeline is None else pipeline)
        cp.set_bind_group(0, ch.bg0)
        if name.startswith("args_"):
            cp.set_bind_group(1, ch.bg1)
        if indirect is not None:
            cp.dispatch_workgroups_indirect(ch.args, indirect)
        else:
            cp.dispatch_workgroups(*n)

    def dispatch_with(
        self, encoder, pipeline, groups, n: int, name: str, indirect=None
    ) -> None:
        """A pass of another module (shading), timed like the raster passes: ``n``
        workgroups, or the indirect arguments at ``indirect`` = (buffer, offset)."""
        cp = encoder.compute(name)
        cp.set_pipeline(pipeline)
        for i, g in enumerate(groups):
            cp.set_bind_group(i, g)
        if indirect is not None:
            cp.dispatch_workgroups_indirect(*indirect)
        else:
            cp.dispatch_workgroups(*dispatch_2d(n))

    def encode(self, encoder: Recorder, record_all: bool = False) -> None:
        """Record clear + geometry + raster passes of every chunk into ``encoder``.
        ``record_all``: setup stores every triangle's record, not only the large
        ones' (:meth:`screen_triangles` reads them)."""
        self.timer.start_frame()
        encoder.clear_buffer(self.vis_buf)
        if self.count_hits:
            encoder.clear_buffer(self.hits)
        one = (1, 1, 1)
        for ch in self.chunks:
            encoder.clear_buffer(ch.counters)
            if self.owned_active:
                encoder.clear_buffer(self.tile_count)
                encoder.clear_buffer(self.tile_head)
            self.source.encode(self, encoder, ch, record_all)
            self.run(encoder, ch, "args_bins", one)
            if self.owned_active:
                self.run(encoder, ch, "bin_large_owned", indirect=ARGS_BINS)
            else:
                self.run(encoder, ch, "bin_large", indirect=ARGS_BINS)
            self.run(encoder, ch, "args_tiles", one)
            if self.owned_active:
                self.run(encoder, ch, "raster_owned", indirect=ARGS_OWNED)
            self.run(encoder, ch, "raster_tiles", indirect=ARGS_TILES)
        if self.vis == "two-pass":
            # Every chunk's nearest depth is in before any chunk picks its keys.
            for ch in self.chunks:
                self.run(encoder, ch, "raster_small_id", indirect=ARGS_SMALL_ID)
                self.run(encoder, ch, "raster_tiles_id", indirect=ARGS_TILES)

    def encode_readback(
        self, encoder: Recorder, vis: bool = False, counters=None
    ) -> None:
        """Record the copies of the counters (into the stage's staging buffer, or
        ``counters`` = (staging buffer, byte offset): a frame maps them with its image
        in one read-back, then gives them to :meth:`overflowed`) and, with ``vis``,
        of the visibility buffer."""
        size = 4 * N_COUNTERS
        if counters is None:
            if self.counters_staging is None:
                n = size * len(self.chunks)
                self.counters_staging = self.res.buffer(n, MAP_READ)
            counters = (self.counters_staging, 0)
        dst, base = counters
        for i, ch in enumerate(self.chunks):
            encoder.copy_buffer_to_buffer(ch.counters, 0, dst, base + i * size, size)
        if vis:
            if self.vis_staging is None:
                npx = self.width * self.height
                self.vis_staging = self.res.buffer(8 * npx, MAP_READ)
                if self.count_hits:
                    self.hits_staging = self.res.buffer(4 * npx, MAP_READ)
            encoder.copy_buffer_to_buffer(
                self.vis_buf, 0, self.vis_staging, 0, 8 * self.width * self.height
            )
            if self.count_hits:
                encoder.copy_buffer_to_buffer(
                    self.hits, 0, self.hits_staging, 0, 4 * self.width * self.height
                )
        self.timer.resolve(encoder)

    def sync_params(self, clip_from_gpu: np.ndarray, cull_backfaces: bool) -> bool:
        """Write the parameters if they or the buffers changed since they were last
        written (capacities are parameters); True if the buffers (and so the bind
        groups) changed."""
        want = (np.asarray(clip_from_gpu, np.float64).tobytes(), bool(cull_backfaces))
        changed = self._params_generation != self.generation
        if changed or self._params_for != want:
            self.write_params(clip_from_gpu, cull_backfaces)
            self._params_for = want
        self._params_generation = self.generation
        return changed

    def clipped(self) -> bool:
        """Whether the frame :meth:`overflowed` read made clipped fans (C_CLIP)."""
        return bool(self.counters[:, C_CLIP].any())

    def read_counters(self) -> np.ndarray:
        """The last frame's counters, uint32 [chunks, N_COUNTERS]."""
        n = len(self.chunks)
        c = map_array(self.counters_staging, 4 * N_COUNTERS * n, np.uint32)
        return c.reshape(n, N_COUNTERS)

    def overflowed(self, counters: np.ndarray | None = None) -> bool:
        """Read the counters of the frame just submitted (or take them: ``counters``,
        uint32 [chunks * N_COUNTERS], read back with the frame's image); grow what
        overflowed (or halve a chunk that cannot grow within the binding limit). A
        frame with large triangles turns the owned tiles on for the next ones (its
        result is the same either way)."""
        chunks, changed = [], False
        if counters is None:
            counters = self.read_counters()
        else:
            counters = np.asarray(counters, np.uint32).reshape(-1, N_COUNTERS)
        self.counters = counters
        if self.owned_max and not self.owned_active and counters[:, C_SPILL].any():
            self.owned_active = True  # large triangles: owned tiles from the next frame
        for ch, c in zip(self.chunks, counters, strict=True):
            clips, items = int(c[C_CLIP]), int(c[C_ITEMS]) + int(c[C_SPILL])
            n_large = int(c[C_LARGE])
            grow_clip = self.source.clips and clips > ch.clip_capacity
            grow_items = items > ch.item_capacity
            grow_large = n_large > ch.large_capacity
            if not (grow_clip or grow_items or grow_large):
                chunks.append(ch)
                continue
            changed = True
            clip_cap, item_cap = ch.clip_capacity, ch.item_capacity
            if grow_clip:
                clip_cap = min(ceil_pow2(clips), self.slot_limit - ch.n_faces)
            if grow_items:
                item_cap = min(ceil_pow2(items), self.item_limit)
            # Counted against the clip slots of the frame that listed them: with
            # more fans, more may be large (the next frame counts again).
            large_cap = min(ceil_pow2(n_large), self.large_limit(ch, clip_cap))
            over = clips > clip_cap and grow_clip or items > item_cap
            if over or n_large > large_cap:
                chunks.extend(self._split(ch))
            else:
                self.ensure(ch, clip_cap, item_cap, large_capacity=large_cap)
                chunks.append(ch)
        if len(chunks) != len(self.chunks):
            self.set_chunks(chunks)
        return changed

    def pass_times(self) -> dict[str, float]:
        """Seconds per pass of the last frame (timestamp queries), summed by name."""
        return self.timer.times()

    def read_vis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(covered bool [H, W], key uint32 [H, W], depth [H, W]: z_ndc, float32 for
        the float32 rule, the fixed-point D / 2^28 in float64 for the exact one)."""
        H, W = self.height, self.width
        v = map_array(self.vis_staging, 8 * H * W, np.uint32).reshape(H, W, 2)
        covered = (v[..., 0] != 0) | (v[..., 1] != 0)
        key = ~v[..., 0]
        order = ~v[..., 1]
        if self.rule == "exact":
            return covered, key, order / float(1 << DEPTH_BITS)
        bits = np.where(order & 0x80000000, order & 0x7FFFFFFF, ~order)
        depth = bits.astype(np.uint32).view(np.float32)
        return covered, key, depth

    def read_hits(self) -> np.ndarray | None:
        """Covering triangles per pixel of the last frame read back with ``vis``
        (uint32 [H, W]; None unless the stage counts them, ``count_hits``)."""
        if not self.count_hits:
            return None
        H, W = self.height, self.width
        return map_array(self.hits_staging, 4 * H * W, np.uint32).reshape(H, W).copy()

    def screen_triangles(
        self, clip_from_gpu: np.ndarray, cull_backfaces: bool
    ) -> ScreenTriangles:
        """The stage's own clipped, snapped and oriented triangles of the mesh
        uploaded, as the oracle's ``setup`` gives them: in (face, fan index) order;
        w from float32, z the fixed-point depth Z / 2^28 (exact rule) or float32
        z_ndc. Runs the geometry passes with every record stored (``record_all``)
        until nothing overflows; the next frame writes its parameters again. The
        stage keeps a record per slot from then on (:attr:`records_all`)."""
        if not self.records_all:
            self.records_all = True
            for ch in self.chunks:
                self.ensure(ch, ch.clip_capacity, None)
        while True:
            self.sync_params(clip_from_gpu, cull_backfaces)
            enc = self.encoder()
            self.encode(enc, record_all=True)
            self.encode_readback(enc)
            self.device.queue.submit([enc.finish()])
            if not self.overflowed():
                break
        queue = self.device.queue

        def by_slot(ch: Chunk, n_clip: int, buf, size: int) -> bytes:
            # Records in slot order: the faces' (from record clip_capacity on), then
            # the fans' (from record 0; compute/raster.wgsl fan_record).
            faces = (size * ch.clip_capacity, size * ch.n_faces)
            parts = [faces, (0, size * n_clip)]
            return b"".join(queue.read_buffer(buf, a, n) for a, n in parts if n)

        recs, barys, depths = [], [], []
        for ch, c in zip(self.chunks, self.read_counters(), strict=True):
            n_clip = min(int(c[C_CLIP]), ch.clip_capacity)
            n_slots = ch.n_faces + n_clip
            if n_slots == 0:
                continue
            rec = np.frombuffer(
                by_slot(ch, n_clip, ch.tris, SLOT_BYTES), SCREEN_TRI_DTYPE
            )
            cls = np.frombuffer(by_slot(ch, n_clip, ch.cls, 4), np.uint32)
            cb = np.frombuffer(
                queue.read_buffer(ch.clip_bary, 0, max(16, 48 * n_clip)), np.float32
            )[: 12 * n_clip].reshape(n_clip, 3, 4)[..., :3]
            live = np.nonzero(cls != 0)[0]
            if self.rule == "exact":
                dz = by_slot(ch, n_clip, ch.tri_depth, DEPTH_BYTES)
                dz = np.frombuffer(dz, np.int32).reshape(n_slots, 4)[live]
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
        if self.rule == "exact":
            z = np.concatenate(depths)[order] if depths else np.zeros((0, 3))
        return ScreenTriangles(
            X=r["X"].astype(np.int64),
            Y=r["Y"].astype(np.int64),
            z=z,
            w=r["w"].astype(np.float64),
            face=(r["key"] >> FAN_BITS).astype(np.int64),
            bary=bary,
        )
