"""The compute backend: rasterization entirely in compute passes (`--backend compute`).

Passes per frame (WGSL in ``wgsl/compute/``)::

    transform      clip-space vertices (float32)
    setup          per face: cull faces outside one plane; snap, orient and classify
                   the faces inside every plane, and rasterize the small ones at once
                   (one invocation, a loop over the pixel box); list the others
    clip           per listed face: Sutherland-Hodgman against near/far/guard band,
                   fan from vertex 0, then as setup
    bin_large      one workgroup per large triangle: the 16 x 16 tiles it touches
    raster_tiles   one workgroup per (triangle, tile), TILE_ROWS pixels per invocation
    light_vertices Gouraud only: the illumination model at every vertex
    shade          per pixel from the visibility buffer: barycentrics recomputed from
                   the snapped vertices, flat / Gouraud / Phong, quantize + gamma LUT
                   into a packed RGBA8 buffer (read back without row padding)

(plus three one-invocation passes writing indirect dispatch sizes). llvmpipe runs
both sides of every branch for a whole SIMD group, taken or not, so rare work (the
clipping) has its own pass over a compact list, and the shading passes are built from
the scene's :class:`~gpu_shading.features.FeatureKey` (override constants: light kinds
and counts, specular term and model, attenuation, vertex colours, shading mode,
interpolation, gamma LUT), cached per device and key; inputs the key's shader never
reads are not created (a 16-byte placeholder is bound), ``light_vertices`` runs for
Gouraud only and the LUT only when gamma is not ``none``. ``specialize=False`` takes
the general path (every effect compiled in, uniforms decide), bit-identical in output.

The raster rules are those of :mod:`gpu_shading.reference` (its module docstring), the
float64 oracle; given the same snapped vertices the coverage and triangle ids are
identical to :func:`gpu_shading.reference.rasterize`.

Visibility: a 64-bit ``atomicMax`` on ``~depth << 32 | ~key`` (``key = face << 3 |
fan index``) per covered pixel where the adapter has ``shader-int64-atomic-min-max``,
otherwise a 32-bit two-pass scheme (nearest depth, then the lowest key at that depth);
either way ties go to the lowest triangle, so every run gives the same image.

Meshes larger than one storage binding: every per-face and per-vertex buffer must fit
the device's ``max-storage-buffer-binding-size`` (128 MiB on lavapipe; the screen
triangles take 64 bytes a face, so about 2 million faces). A mesh that does not fit is
split into chunks of consecutive faces (:func:`plan_chunks`), each with its own copy of
the vertices it uses (re-indexed; an icosphere's consecutive faces are neighbours, so
few are duplicated: 0.4 % at 5.2M triangles in 3 chunks) and its own screen triangles,
lists, counters and indirect arguments. The geometry passes run chunk by chunk into the
one visibility buffer, with global keys (``face_base + f``), so ties still go to the
lowest face; the two-pass scheme finishes every chunk's depth pass before any id pass.
Then each chunk shades the pixels its faces won (the first chunk also the background),
so every pixel is written once, from the same data an unsplit render reads: the image
and G-buffer are bit-identical (tests/test_compute_chunks.py). A chunk whose clipped
fans or tile items outgrow the limit is halved and the frame rendered again. What cannot
be split is refused before any GPU work with a SceneError naming the limit: an output
whose visibility buffer (8 bytes a pixel) or, when requested, linear colour and
barycentrics (16 bytes a pixel each) exceed it, or more materials or lights than one
binding holds.

llvmpipe (lavapipe) silently ends an invocation after 65,535 loop iterations in total;
no pass here loops that long (see compute/raster.wgsl), so even a full-screen triangle
at 16384 x 16384 is rasterized completely.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import wgpu

from .. import camera, color
from ..errors import DeviceError, SceneError
from ..features import FeatureKey, key_for, shader_lights
from ..gpu import packing
from ..gpu.cache import Compilation, device_cache
from ..gpu.device import Gpu, get_gpu
from ..gpu.shaders import load
from ..mesh import DrawData, prepare
from ..reference import GUARD_PX, GBuffer, RenderResult, ScreenTriangles
from ..scene import Scene

#: Visibility-buffer schemes: ``auto`` picks ``atomic64`` where the adapter offers
#: ``shader-int64-atomic-min-max``, else ``two-pass``.
VIS_MODES = ("auto", "atomic64", "two-pass")
#: A triangle whose pixel box has at most SMALL_MAX pixels, and no side longer than
#: SMALL_SIDE, is rasterized by one invocation (a loop over its box, stepping the edge
#: functions); larger ones go through 16 x 16 tiles. Measured on lavapipe (icospheres
#: of 3-7 subdivisions at 512-1024 px, frame time): per triangle, the tile path costs
#: a workgroup in bin_large plus one per tile, so one invocation wins up to thousands
#: of pixels -- 64 px / 16 side: 134 ms, 1024 / 32: 44 ms, 2048 / 64: 43 ms at 6
#: subdivisions, 1024 px; 2048 / 64 was best or level everywhere. Tiles still take
#: every triangle longer than 64 px in x or y, so no invocation loops over more than
#: 2048 pixels (llvmpipe's limit is 65,535 loop iterations).
SMALL_MAX = 2048
SMALL_SIDE = 64
TILE = 16
#: Pixels per invocation (a column of the tile) in raster_tiles on a CPU adapter: 16
#: gave the lowest CPU time per frame on lavapipe (4: +40 %, 8: +15 %, measured on the
#: bench's quad scene), because llvmpipe repeats a workgroup's per-item set-up for
#: each SIMD group of 8 invocations. Hardware adapters use one pixel per invocation.
TILE_ROWS_SOFTWARE = 16
FAN_BITS = 3
WG = 64
DISPATCH_X = 32768
# Counter words (mirror C_* in compute/common.wgsl).
C_LARGE, C_CLIP, C_ITEMS = 1, 2, 3
N_COUNTERS = 8

#: ``struct Params`` (compute/raster_bindings.wgsl) = clip_from_gpu + ``struct Raster``
#: (compute/common.wgsl); 128 bytes.
RASTER_PARAMS_DTYPE = np.dtype(
    {
        "names": [
            "clip_from_gpu",
            "width",
            "height",
            "n_faces",
            "n_vertices",
            "clip_capacity",
            "item_capacity",
            "large_capacity",
            "cull_backfaces",
            "guard",
            "small_max",
            "small_side",
            "n_slots",
            "raster_only",
            "face_base",
        ],
        "formats": ["(4,4)<f4"] + ["<u4"] * 8 + ["2<f4"] + ["<u4"] * 5,
        "offsets": [0, 64, 68, 72, 76, 80, 84, 88, 92, 96, 104, 108, 112, 116, 120],
        "itemsize": 128,
    }
)

#: ``struct ScreenTri`` (compute/common.wgsl), 64 bytes.
SCREEN_TRI_DTYPE = np.dtype(
    {
        "names": ["X", "flags", "Y", "key", "z", "inv_area", "w"],
        "formats": ["3<i4", "<u4", "3<i4", "<u4", "3<f4", "<f4", "3<f4"],
        "offsets": [0, 12, 16, 28, 32, 44, 48],
        "itemsize": 64,
    }
)

#: ``struct ClipBary`` (compute/common.wgsl), 48 bytes.
CLIP_BARY_DTYPE = np.dtype({"names": ["b"], "formats": ["(3,4)<f4"], "itemsize": 48})

#: Visibility-buffer variant per ``vis`` mode (``compute/vis64.wgsl``, ...).
_VIS_FILE = {"atomic64": "vis64", "two-pass": "vis32"}
#: Exact wide integers for the edge functions: ``auto`` picks ``i64`` where the
#: adapter has ``shader-int64``, else ``i32`` (pairs of i32; identical results).
WIDE_MODES = ("auto", "i64", "i32")
_WIDE_FILE = {"i64": "wide64", "i32": "wide32"}


def raster_entry(wide: str, vis: str) -> str:
    """The raster module's WGSL entry file (``compute/raster_wide64_vis64.wgsl``...)."""
    return f"compute/raster_{_WIDE_FILE[wide]}_{_VIS_FILE[vis]}.wgsl"


def shade_entry(wide: str) -> str:
    """The shading module's WGSL entry file, e.g. ``compute/shade_wide64.wgsl``."""
    return f"compute/shade_{_WIDE_FILE[wide]}.wgsl"


_U = wgpu.BufferUsage
_STORAGE = _U.STORAGE | _U.COPY_DST | _U.COPY_SRC


def _dispatch_2d(n: int) -> tuple[int, int, int]:
    """Workgroup counts (x, y, 1) for n workgroups; shaders index ``x + y * nx``."""
    if n <= 0:
        return (0, 1, 1)
    return (min(n, DISPATCH_X), -(-n // DISPATCH_X), 1)


def _ceil_pow2(n: int) -> int:
    return 1 << max(0, int(n - 1).bit_length())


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


class _Resources:
    """Creates and counts a renderer's buffers and bind groups, so tests can check that
    a second frame of the same scene allocates nothing."""

    def __init__(self, device):
        self.device = device
        self.created = {"buffers": 0, "bind_groups": 0}

    def buffer(self, size: int, usage, label: str = "") -> wgpu.GPUBuffer:
        self.created["buffers"] += 1
        # Storage bindings must be non-empty and a multiple of 4 bytes.
        size = max(16, -(-int(size) // 16) * 16)
        return self.device.create_buffer(label=label, size=size, usage=usage)

    def buffer_with(self, data: np.ndarray, usage, label: str = "") -> wgpu.GPUBuffer:
        raw = np.ascontiguousarray(data).tobytes()
        buf = self.buffer(len(raw), usage | _U.COPY_DST, label)
        if raw:
            self.device.queue.write_buffer(buf, 0, raw)
        return buf

    def bind_group(self, layout, buffers: dict) -> wgpu.GPUBindGroup:
        self.created["bind_groups"] += 1
        return self.device.create_bind_group(
            layout=layout,
            entries=[
                {"binding": b, "resource": {"buffer": buf}}
                for b, buf in sorted(buffers.items())
            ],
        )


def _layout(device, kinds: dict[int, str]):
    """A bind group layout from {binding: 'uniform' | 'read' | 'rw'} (compute only)."""
    t = {
        "uniform": wgpu.BufferBindingType.uniform,
        "read": wgpu.BufferBindingType.read_only_storage,
        "rw": wgpu.BufferBindingType.storage,
    }
    return device.create_bind_group_layout(
        entries=[
            {
                "binding": b,
                "visibility": wgpu.ShaderStage.COMPUTE,
                "buffer": {"type": t[k]},
            }
            for b, k in sorted(kinds.items())
        ]
    )


#: Bindings of compute/raster_bindings.wgsl, group 0.
_RASTER_BINDINGS = {
    0: "uniform",
    2: "read",
    3: "read",
    4: "rw",
    5: "rw",
    6: "rw",
    7: "rw",
    8: "rw",
    9: "rw",
    10: "rw",
    11: "rw",
    12: "rw",
    13: "rw",
    14: "rw",
}


def check_size(gpu: Gpu, scene: Scene) -> None:
    """Raise SceneError naming ``output.size`` when the device cannot hold it (like
    the pipeline backend: its max-texture-dimension-2d, and here the visibility
    buffer's storage binding)."""
    W, H = scene.output.width, scene.output.height
    limit = int(gpu.limits.get("max-texture-dimension-2d", 8192))
    if W > limit or H > limit:
        raise SceneError(
            f"{scene.source}: output.size = [{W}, {H}]: exceeds this device's "
            f"max-texture-dimension-2d ({limit})"
        )
    binding = int(gpu.limits.get("max-storage-buffer-binding-size", 1 << 27))
    if 8 * W * H > binding:
        raise SceneError(
            f"{scene.source}: output.size = [{W}, {H}]: the visibility buffer needs "
            f"{8 * W * H} bytes, more than this device's "
            f"max-storage-buffer-binding-size ({binding})"
        )


def _check_device(
    gpu: Gpu, vis: str, width: int, height: int, wide: str = "auto"
) -> tuple[str, str]:
    """Resolve the visibility scheme and the wide-integer kind (``"i64"`` or
    ``"i32"``) for this adapter; refuse clearly what it cannot do."""
    if vis not in VIS_MODES:
        raise ValueError(f"vis = {vis!r}: must be one of {', '.join(VIS_MODES)}")
    if wide not in WIDE_MODES:
        raise ValueError(f"wide = {wide!r}: must be one of {', '.join(WIDE_MODES)}")
    name = gpu.info.get("device", "?")
    has_i64 = gpu.has("shader-int64")
    if wide == "auto":
        wide = "i64" if has_i64 else "i32"
    if wide == "i64" and not has_i64:
        raise DeviceError(
            f"wide = 'i64' needs the adapter feature 'shader-int64'; adapter {name!r} "
            "lacks it (use wide='i32' or 'auto': exact edge functions in i32 pairs)"
        )
    has64 = gpu.has("shader-int64-atomic-min-max") and wide == "i64"
    if vis == "auto":
        vis = "atomic64" if has64 else "two-pass"
    if vis == "atomic64" and not has64:
        raise DeviceError(
            f"vis = 'atomic64' needs 'shader-int64' and 'shader-int64-atomic-min-max' "
            f"(and wide='i64'); adapter {name!r} lacks them (use vis='two-pass' or "
            "'auto')"
        )
    limit = int(gpu.limits.get("max-storage-buffer-binding-size", 1 << 27))
    if width * height * 8 > limit:
        raise DeviceError(
            f"output {width}x{height} needs a {width * height * 8} byte visibility "
            f"buffer; the device allows storage bindings up to {limit} bytes"
        )
    return vis, wide


@dataclass(frozen=True)
class _Programs:
    """Compiled pipelines and the bind group layouts they were made with."""

    layouts: tuple
    pipelines: dict

    @property
    def bgl0(self):
        return self.layouts[0]

    @property
    def bgl1(self):
        return self.layouts[1]


def _pipeline(device, layout, module, entry: str, constants=None, *, key=None,
              label: str | None = None):  # fmt: skip
    """A compute pipeline, its creation timed into the device's PipelineCache."""
    stage = {"module": module, "entry_point": entry}
    if constants:
        stage["constants"] = constants
    return device_cache(device).timed(
        "compute",
        "pipeline",
        label or entry,
        key,
        lambda: device.create_compute_pipeline(
            label=label or entry, layout=layout, compute=stage
        ),
        constants,
    )


def _module(device, label: str, code: str, key):
    return device_cache(device).timed(
        "compute",
        "module",
        label,
        key,
        lambda: device.create_shader_module(label=label, code=code),
    )


# Compiling is the slow part of making a renderer (llvmpipe JIT-compiles every
# pipeline), so pipelines are cached per device and specialisation, like the device
# itself (gpu.device.get_gpu), in gpu.cache.device_cache, which also records the
# compile times; buffers and bind groups belong to each renderer.
def _raster_programs(
    device, vis: str, wide: str, count_hits: bool, tile_rows: int
) -> _Programs:
    key = ("raster", vis, wide, count_hits, tile_rows)
    build = _make_raster_programs
    return device_cache(device).get(
        key, lambda: build(device, key, vis, wide, count_hits, tile_rows)
    )


def _make_raster_programs(device, key, vis, wide, count_hits, tile_rows) -> _Programs:
    code = load(raster_entry(wide, vis))
    module = _module(device, "compute_raster", code, key)
    bgl0 = _layout(device, _RASTER_BINDINGS)
    bgl1 = _layout(device, {0: "rw"})
    pl0 = device.create_pipeline_layout(bind_group_layouts=[bgl0])
    pl01 = device.create_pipeline_layout(bind_group_layouts=[bgl0, bgl1])
    hits = {"COUNT_HITS": 1} if count_hits else {}
    rows = {"TILE_ROWS": tile_rows}

    def pipe(layout, entry, constants=None, label=None):
        return _pipeline(device, layout, module, entry, constants, key=key, label=label)

    p = {"transform": pipe(pl0, "transform")}
    for name in ("args_clip", "args_bins", "args_tiles"):
        p[name] = pipe(pl01, name)
    # These rasterize (small triangles inline, or tiles): depth / one-pass key.
    for name in ("setup", "clip", "classify", "bin_large"):
        p[name] = pipe(pl0, name, {"VIS_PASS": 0, **hits})
    p["raster_tiles"] = pipe(pl0, "raster_tiles", {"VIS_PASS": 0, **hits, **rows})
    if vis == "two-pass":
        p["raster_small_id"] = pipe(
            pl0, "raster_small", {"VIS_PASS": 1}, "raster_small_id"
        )
        p["raster_tiles_id"] = pipe(
            pl0, "raster_tiles", {"VIS_PASS": 1, **rows}, "raster_tiles_id"
        )
    return _Programs((bgl0, bgl1), p)


def shade_constants(key: FeatureKey, extras: bool) -> dict[str, int]:
    """Every override constant of the shading module for ``key``: the lighting ones
    (:meth:`FeatureKey.constants`) and compute/shade.wgsl's own."""
    return {
        **key.constants(),
        "MODE": _MODE[key.shading],
        "PERSPECTIVE": int(key.interpolation == "perspective"),
        "FLAT_CENTROID": int(key.flat_sample != "first_vertex"),
        "GAMMA_LUT": int(key.needs_gamma_pass),
        "EXTRAS": int(extras),
    }


def _shade_programs(device, wide: str, key: FeatureKey) -> _Programs:
    """Shading pipelines for one feature key (cached per device)."""
    ckey = ("shade", wide, key)
    return device_cache(device).get(
        ckey, lambda: _make_shade_programs(device, wide, key, ckey)
    )


def _make_shade_programs(device, wide: str, key: FeatureKey, ckey) -> _Programs:
    code = load(shade_entry(wide))
    module = _module(device, "compute_shade", code, ckey)
    bgl = _layout(device, _SHADE_BINDINGS)
    layout = device.create_pipeline_layout(bind_group_layouts=[bgl])

    def pipe(entry, extras, label):
        c = shade_constants(key, extras)
        return _pipeline(device, layout, module, entry, c, key=ckey, label=label)

    p = {
        "shade": pipe("shade", False, "shade"),
        "shade_extras": pipe("shade", True, "shade_extras"),
    }
    if key.needs_vertex_lighting:
        p["light_vertices"] = pipe("light_vertices", False, "light_vertices")
    return _Programs((bgl,), p)


#: Bytes per vertex of the largest per-vertex buffers (positions, clip-space positions,
#: normals, colours, Gouraud colours: vec4<f32>).
VERTEX_BYTES = 16
#: Bytes per slot of the largest per-triangle buffer (``tris``: ScreenTri).
SLOT_BYTES = SCREEN_TRI_DTYPE.itemsize
#: Bytes per (triangle, tile) work item.
ITEM_BYTES = 8


def binding_limit(gpu: Gpu) -> int:
    """The device's ``max-storage-buffer-binding-size`` in bytes (as ``gpu.limits``
    reports it; :meth:`~gpu_shading.gpu.device.Gpu.with_limits` lowers it for tests)."""
    return int(gpu.limits.get("max-storage-buffer-binding-size", 1 << 27))


def faces_per_chunk(limit: int) -> int:
    """The most faces one chunk takes: its screen triangles (SLOT_BYTES each) with a
    sixteenth of the slots left for clipped fans fit one storage binding of ``limit``
    bytes; its vertices (at most three per face) then fit too."""
    return max(1, (limit // SLOT_BYTES) * 15 // 16)


def plan_chunks(
    n_faces: int, n_vertices: int, limit: int
) -> tuple[list[tuple[int, int]], bool]:
    """How the compute backend splits a mesh for a storage-binding limit of ``limit``
    bytes: face ranges ``[start, stop)`` of near-equal size, and whether each chunk
    gets its own vertices (re-indexed, so that its per-vertex buffers fit too). A
    mesh that fits is one chunk with all its vertices: ``([(0, n_faces)], False)``."""
    k = faces_per_chunk(limit)
    if n_faces <= k and VERTEX_BYTES * max(n_vertices, 1) <= limit:
        return [(0, n_faces)], False
    n = max(1, -(-n_faces // k))
    bounds = [i * n_faces // n for i in range(n + 1)]
    return list(zip(bounds[:-1], bounds[1:], strict=True)), True


class _Chunk:
    """Faces ``[face_base, face_base + n_faces)`` of the mesh -- or, in raster-only
    mode, slots ``[face_base, ...)`` of the given triangles -- with the buffers the
    geometry passes bind for them, each within the storage-binding limit.

    ``vertex_ids``: the global index of each of the chunk's vertices, which its faces
    index locally (None: all vertices in order, an unsplit mesh). ``owner``: what the
    renderer keeps per chunk (shading inputs and bind groups)."""

    def __init__(self, face_base: int, n_faces: int, vertex_ids, n_vertices: int):
        self.face_base, self.n_faces = face_base, n_faces
        self.vertex_ids, self.n_vertices = vertex_ids, n_vertices
        self.clip_capacity = self.item_capacity = self.slot_capacity = 0
        self.bg0 = None
        self.owner: dict = {}

    @property
    def face_range(self) -> slice:
        return slice(self.face_base, self.face_base + self.n_faces)


class _RasterStage:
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
        res: _Resources,
        width: int,
        height: int,
        vis: str,
        count_hits: bool,
        timestamps: bool,
        tile_rows: int | None = None,
        small: tuple[int, int] | None = None,
        wide: str = "auto",
    ):
        self.gpu, self.res, self.device = gpu, res, gpu.device
        self.small = (SMALL_MAX, SMALL_SIDE) if small is None else tuple(small)
        if not (0 <= self.small[0] <= 16384 and 0 <= self.small[1] <= 16384):
            raise ValueError(
                f"small = {small!r}: (max pixels, max side) must be in [0, 16384] "
                "(llvmpipe ends an invocation after 65,535 loop iterations)"
            )
        self.width, self.height = width, height
        self.vis, self.wide = _check_device(gpu, vis, width, height, wide)
        self.count_hits = count_hits
        self.timestamps = timestamps and gpu.has("timestamp-query")
        if tile_rows is None:
            tile_rows = TILE_ROWS_SOFTWARE if gpu.is_software else 1
        if tile_rows not in (1, 2, 4, 8, 16):
            raise ValueError(f"tile_rows = {tile_rows!r}: must be 1, 2, 4, 8 or 16")
        self.tile_rows = tile_rows
        prog = _raster_programs(self.device, self.vis, self.wide, count_hits, tile_rows)
        self.bgl0, self.bgl1 = prog.bgl0, prog.bgl1
        self.pipelines = prog.pipelines
        self.limit = binding_limit(gpu)
        self.slot_limit = self.limit // SLOT_BYTES
        self.item_limit = self.limit // ITEM_BYTES
        npx = width * height
        self.vis_buf = res.buffer(8 * npx, _STORAGE, "vis")
        self.hits = res.buffer(4 * npx if count_hits else 4, _STORAGE, "hits")
        self.vis_staging = None
        self.hits_staging = None
        self.counters_staging = None
        self.chunks: list[_Chunk] = []
        self.generation = 0  # bumped whenever buffers or chunks change
        self._params_generation = -1
        self.n_vertices = self.n_faces = 0
        self._mesh = None  # (positions float32 [N, 4], faces uint32 [M, 3]) on the host
        self._rec = None  # raster-only: the given triangles, SCREEN_TRI_DTYPE
        self.raster_only = False
        self.params_host = np.zeros(1, RASTER_PARAMS_DTYPE)
        self.n_queries = 0
        self.pass_names: list[str] = []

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
        """Upload the world-space mesh: positions float [N, 3], faces int [M, 3]."""
        n, m = len(positions), len(faces)
        if m >= 1 << (32 - FAN_BITS):
            raise DeviceError(f"{m} triangles: at most {1 << (32 - FAN_BITS)} fit")
        p4 = np.zeros((max(n, 1), 4), np.float32)
        p4[:n, :3] = positions
        p4[:n, 3] = 1.0
        f = np.ascontiguousarray(faces, np.uint32).reshape(m, 3)
        self._mesh = (p4, f)
        self.n_vertices, self.n_faces = n, m
        self.raster_only = False
        ranges, own_vertices = plan_chunks(m, n, self.limit)
        self._set_chunks([self._mesh_chunk(a, b, own_vertices) for a, b in ranges])

    def _mesh_chunk(self, start: int, stop: int, own_vertices: bool) -> _Chunk:
        """A chunk of faces [start, stop) with its buffers; ``own_vertices``: with
        only the vertices they use (re-indexed), else all of them."""
        p4, f = self._mesh
        faces = f[start:stop]
        if own_vertices:
            used = np.zeros(len(p4), bool)
            used[faces.ravel()] = True
            ids = np.flatnonzero(used)
            local = np.zeros(len(p4), np.uint32)
            local[ids] = np.arange(len(ids), dtype=np.uint32)
            faces, pos, n = local[faces], p4[ids], len(ids)
        else:
            ids, pos, n = None, p4, self.n_vertices
        k, res = stop - start, self.res
        ch = _Chunk(start, k, ids, n)
        ch.positions = res.buffer_with(pos, _STORAGE, "positions")
        ch.faces = res.buffer_with(faces.ravel(), _STORAGE, "faces")
        ch.clip_pos = res.buffer(VERTEX_BYTES * max(n, 1), _STORAGE, "clip_pos")
        ch.slot0 = res.buffer(4 * max(k, 1), _STORAGE, "slot0")
        ch.clip_list = res.buffer(4 * max(k, 1), _STORAGE, "clip_list")
        self._chunk_common(ch)
        self._ensure(ch, min(max(256, k // 16), self.slot_limit - k), None)
        return ch

    def _slots_chunk(self, start: int, stop: int) -> _Chunk:
        """Raster-only: a chunk of the given triangles' slots [start, stop)."""
        res = self.res
        ch = _Chunk(start, stop - start, None, 0)
        for name in ("positions", "faces", "clip_pos", "slot0", "clip_list"):
            setattr(ch, name, res.buffer(16, _STORAGE, name))
        self._chunk_common(ch)
        self._ensure(ch, 1, None)
        return ch

    def _chunk_common(self, ch: _Chunk) -> None:
        res = self.res
        ch.params = res.buffer(RASTER_PARAMS_DTYPE.itemsize, _U.UNIFORM | _U.COPY_DST)
        ch.counters = res.buffer(4 * N_COUNTERS, _STORAGE, "counters")
        ch.args = res.buffer(4 * 16, _U.STORAGE | _U.INDIRECT, "args")
        ch.bg1 = res.bind_group(self.bgl1, {0: ch.args})

    def _set_chunks(self, chunks: list[_Chunk]) -> None:
        """Use these chunks from the next frame on (staging and queries sized)."""
        res = self.res
        if len(chunks) != len(self.chunks) or self.counters_staging is None:
            self.counters_staging = res.buffer(
                4 * N_COUNTERS * len(chunks), _U.MAP_READ | _U.COPY_DST
            )
        self.chunks = chunks
        self.generation += 1
        if self.timestamps:
            # At most 10 raster and 2 shading passes per chunk; 4096 queries per set.
            need = min(4096, max(32, 2 * 12 * len(chunks)))
            if need > self.n_queries:
                self.n_queries = need
                self.query_set = self.device.create_query_set(
                    type="timestamp", count=need
                )
                self.query_buf = res.buffer(8 * need, _U.QUERY_RESOLVE | _U.COPY_SRC)
                self.query_staging = res.buffer(8 * need, _U.MAP_READ | _U.COPY_DST)

    def _default_items(self) -> int:
        tiles = -(-self.width // TILE) * -(-self.height // TILE)
        return min(max(4096, 2 * tiles), self.item_limit)

    def _ensure(
        self, ch: _Chunk, clip_capacity: int, item_capacity: int | None
    ) -> None:
        """(Re)allocate a chunk's slot-sized and item buffers for these capacities
        (``item_capacity`` None: the default) and its bind group."""
        res = self.res
        changed = False
        if item_capacity is None:
            item_capacity = ch.item_capacity or self._default_items()
        slots = ch.n_faces + clip_capacity
        if clip_capacity > ch.clip_capacity or slots > ch.slot_capacity:
            ch.clip_capacity = clip_capacity
            ch.slot_capacity = slots
            ch.tris = res.buffer(SLOT_BYTES * slots, _STORAGE, "tris")
            ch.clip_bary = res.buffer(
                CLIP_BARY_DTYPE.itemsize * max(clip_capacity, 1), _STORAGE, "clip_bary"
            )
            ch.cls = res.buffer(4 * slots, _STORAGE, "cls")
            ch.large = res.buffer(4 * slots, _STORAGE, "large")
            changed = True
        if item_capacity > ch.item_capacity:
            ch.item_capacity = item_capacity
            ch.items = res.buffer(ITEM_BYTES * item_capacity, _STORAGE, "items")
            changed = True
        if changed or ch.bg0 is None:
            ch.bg0 = res.bind_group(
                self.bgl0,
                {
                    0: ch.params,
                    2: ch.positions,
                    3: ch.faces,
                    4: ch.clip_pos,
                    5: ch.tris,
                    6: ch.clip_bary,
                    7: ch.slot0,
                    8: ch.cls,
                    9: ch.large,
                    10: ch.items,
                    11: ch.counters,
                    12: ch.clip_list,
                    13: self.vis_buf,
                    14: self.hits,
                },
            )
            self.generation += 1

    def _split(self, ch: _Chunk) -> list[_Chunk]:
        """Two chunks in place of one whose clipped fans or items outgrow the limit."""
        if ch.n_faces <= 1:
            what = "triangle" if self.raster_only else "face"
            raise DeviceError(
                f"{what} {ch.face_base}: its clipped triangles or 16 x 16 tiles need "
                f"more than this device's max-storage-buffer-binding-size "
                f"({self.limit} bytes)"
            )
        a, half, b = ch.face_base, ch.n_faces // 2, ch.face_base + ch.n_faces
        if self.raster_only:
            parts = [self._slots_chunk(a, a + half), self._slots_chunk(a + half, b)]
            for part in parts:
                self._upload_slots(part)
            return parts
        return [
            self._mesh_chunk(a, a + half, True),
            self._mesh_chunk(a + half, b, True),
        ]

    def write_params(self, clip_from_gpu: np.ndarray, cull_backfaces: bool) -> None:
        """Upload every chunk's parameters; ``clip_from_gpu`` float64 [4, 4] maps the
        uploaded positions to clip space."""
        h = self.params_host
        h["clip_from_gpu"][0] = np.asarray(clip_from_gpu, np.float64).T
        h["width"], h["height"] = self.width, self.height
        h["cull_backfaces"] = int(cull_backfaces)
        # reference._planes: G = 1 + 2 GUARD_PX / size (float64, then cast).
        h["guard"] = (
            1.0 + 2.0 * GUARD_PX / self.width,
            1.0 + 2.0 * GUARD_PX / self.height,
        )
        h["small_max"], h["small_side"] = self.small
        h["raster_only"] = int(self.raster_only)
        for ch in self.chunks:
            h["n_faces"], h["n_vertices"] = ch.n_faces, ch.n_vertices
            h["clip_capacity"] = 0 if self.raster_only else ch.clip_capacity
            h["item_capacity"] = ch.item_capacity
            h["large_capacity"] = ch.slot_capacity
            h["n_slots"] = ch.n_faces if self.raster_only else 0
            h["face_base"] = 0 if self.raster_only else ch.face_base
            self.device.queue.write_buffer(ch.params, 0, h.tobytes())

    # ------------------------------------------------------------------ passes

    def _pass(self, encoder, name: str):
        desc = {"label": name}
        if self.timestamps and len(self.pass_names) < self.n_queries // 2:
            i = len(self.pass_names)
            desc["timestamp_writes"] = {
                "query_set": self.query_set,
                "beginning_of_pass_write_index": 2 * i,
                "end_of_pass_write_index": 2 * i + 1,
            }
            self.pass_names.append(name)
        return encoder.begin_compute_pass(**desc)

    def _run(self, encoder, ch: _Chunk, name: str, n=None, indirect=None):
        cp = self._pass(encoder, name)
        cp.set_pipeline(self.pipelines[name])
        cp.set_bind_group(0, ch.bg0)
        if name.startswith("args_"):
            cp.set_bind_group(1, ch.bg1)
        if indirect is not None:
            cp.dispatch_workgroups_indirect(ch.args, indirect)
        else:
            cp.dispatch_workgroups(*n)
        cp.end()

    def _dispatch_with(self, encoder, pipeline, groups, n: int, name: str) -> None:
        """A pass of another module (shading), timed like the raster passes."""
        cp = self._pass(encoder, name)
        cp.set_pipeline(pipeline)
        for i, g in enumerate(groups):
            cp.set_bind_group(i, g)
        cp.dispatch_workgroups(*_dispatch_2d(n))
        cp.end()

    def encode(self, encoder) -> None:
        """Record clear + geometry + raster passes of every chunk into ``encoder``."""
        self.pass_names = []
        encoder.clear_buffer(self.vis_buf)
        if self.count_hits:
            encoder.clear_buffer(self.hits)
        one = (1, 1, 1)
        for ch in self.chunks:
            encoder.clear_buffer(ch.counters)
            if self.raster_only:
                self._run(encoder, ch, "classify", _dispatch_2d(-(-ch.n_faces // WG)))
            else:
                nv, nf = -(-ch.n_vertices // WG), -(-ch.n_faces // WG)
                self._run(encoder, ch, "transform", _dispatch_2d(nv))
                self._run(encoder, ch, "setup", _dispatch_2d(nf))
                self._run(encoder, ch, "args_clip", one)
                self._run(encoder, ch, "clip", indirect=48)
            self._run(encoder, ch, "args_bins", one)
            self._run(encoder, ch, "bin_large", indirect=16)
            self._run(encoder, ch, "args_tiles", one)
            self._run(encoder, ch, "raster_tiles", indirect=32)
        if self.vis == "two-pass":
            # Every chunk's nearest depth is in before any chunk picks its keys.
            for ch in self.chunks:
                self._run(encoder, ch, "raster_small_id", indirect=0)
                self._run(encoder, ch, "raster_tiles_id", indirect=32)

    def encode_readback(self, encoder, vis: bool = False) -> None:
        for i, ch in enumerate(self.chunks):
            size = 4 * N_COUNTERS
            encoder.copy_buffer_to_buffer(
                ch.counters, 0, self.counters_staging, i * size, size
            )
        if vis:
            if self.vis_staging is None:
                npx = self.width * self.height
                self.vis_staging = self.res.buffer(8 * npx, _U.MAP_READ | _U.COPY_DST)
                if self.count_hits:
                    self.hits_staging = self.res.buffer(
                        4 * npx, _U.MAP_READ | _U.COPY_DST
                    )
            encoder.copy_buffer_to_buffer(
                self.vis_buf, 0, self.vis_staging, 0, 8 * self.width * self.height
            )
            if self.count_hits:
                encoder.copy_buffer_to_buffer(
                    self.hits, 0, self.hits_staging, 0, 4 * self.width * self.height
                )
        if self.timestamps and self.pass_names:
            n = 2 * len(self.pass_names)
            encoder.resolve_query_set(self.query_set, 0, n, self.query_buf, 0)
            encoder.copy_buffer_to_buffer(
                self.query_buf, 0, self.query_staging, 0, 8 * n
            )

    def sync_params(self, clip_from_gpu: np.ndarray, cull_backfaces: bool) -> bool:
        """Write the parameters if the buffers changed since they were last written
        (capacities are parameters); True if the bind groups changed too."""
        if self._params_generation == self.generation:
            return False
        self.write_params(clip_from_gpu, cull_backfaces)
        self._params_generation = self.generation
        return True

    def read_counters(self) -> np.ndarray:
        """The last frame's counters, uint32 [chunks, N_COUNTERS]."""
        n = len(self.chunks)
        c = _map(self.counters_staging, 4 * N_COUNTERS * n, np.uint32)
        return c.reshape(n, N_COUNTERS)

    def overflowed(self) -> bool:
        """Read the counters of the frame just submitted; grow what overflowed (or
        halve a chunk that cannot grow within the binding limit)."""
        chunks, changed = [], False
        for ch, c in zip(self.chunks, self.read_counters(), strict=True):
            clips, items = int(c[C_CLIP]), int(c[C_ITEMS])
            grow_clip = not self.raster_only and clips > ch.clip_capacity
            grow_items = items > ch.item_capacity
            if not (grow_clip or grow_items):
                chunks.append(ch)
                continue
            changed = True
            clip_cap, item_cap = ch.clip_capacity, ch.item_capacity
            if grow_clip:
                clip_cap = min(_ceil_pow2(clips), self.slot_limit - ch.n_faces)
            if grow_items:
                item_cap = min(_ceil_pow2(items), self.item_limit)
            if clips > clip_cap and grow_clip or items > item_cap:
                chunks.extend(self._split(ch))
            else:
                self._ensure(ch, clip_cap, item_cap)
                chunks.append(ch)
        if len(chunks) != len(self.chunks):
            self._set_chunks(chunks)
        return changed

    def pass_times(self) -> dict[str, float]:
        """Seconds per pass of the last frame (timestamp queries), summed by name."""
        if not (self.timestamps and self.pass_names):
            return {}
        n = 2 * len(self.pass_names)
        t = _map(self.query_staging, 8 * n, np.uint64).astype(np.int64)
        out: dict[str, float] = {}
        for i, name in enumerate(self.pass_names):
            out[name] = out.get(name, 0.0) + max(0, t[2 * i + 1] - t[2 * i]) * 1e-9
        return out

    def read_vis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(covered bool [H, W], key uint32 [H, W], depth float32 [H, W])."""
        H, W = self.height, self.width
        v = _map(self.vis_staging, 8 * H * W, np.uint32).reshape(H, W, 2)
        covered = (v[..., 0] != 0) | (v[..., 1] != 0)
        key = ~v[..., 0]
        order = ~v[..., 1]
        bits = np.where(order & 0x80000000, order & 0x7FFFFFFF, ~order)
        depth = bits.astype(np.uint32).view(np.float32)
        return covered, key, depth

    def read_hits(self) -> np.ndarray | None:
        if not self.count_hits:
            return None
        H, W = self.height, self.width
        return _map(self.hits_staging, 4 * H * W, np.uint32).reshape(H, W).copy()

    # ------------------------------------------------------------------ raster only

    def set_screen_triangles(self, tris: ScreenTriangles) -> np.ndarray:
        """Upload given snapped triangles for a raster-only run. Slots are ordered by
        (face, index), the oracle's tie order; returns that order (int64 [T])."""
        T = len(tris.X)
        if T >= 1 << (32 - FAN_BITS):
            raise DeviceError(f"{T} triangles: at most {1 << (32 - FAN_BITS)} fit")
        for name in ("X", "Y"):
            a = np.asarray(getattr(tris, name))
            if T and np.abs(a).max() >= 1 << 23:
                raise ValueError(
                    f"tris.{name}: |coordinate| = {int(np.abs(a).max())} >= 2^23 "
                    "(the edge functions are exact below that, reference.py rule 5)"
                )
        order = np.lexsort((np.arange(T), np.asarray(tris.face)))
        rec = np.zeros(max(T, 1), SCREEN_TRI_DTYPE)
        rec["X"][:T] = np.asarray(tris.X)[order]
        rec["Y"][:T] = np.asarray(tris.Y)[order]
        rec["z"][:T] = np.asarray(tris.z)[order]
        rec["w"][:T] = np.asarray(tris.w)[order]
        rec["key"][:T] = np.arange(T, dtype=np.uint32) << FAN_BITS
        self._rec = rec
        self.n_faces = T
        per = max(1, self.slot_limit - 1)  # one (unused) clip slot per chunk
        if self.raster_only and len(self.chunks) == 1 and T <= per:
            # The same stage rasterizing again: keep its (grown) capacities.
            ch = self.chunks[0]
            ch.n_faces = T
            self._ensure(ch, max(ch.clip_capacity, 1), None)
            self.generation += 1  # the slot count is a parameter
        else:
            self.raster_only = True
            n = max(1, -(-T // per))
            bounds = [i * T // n for i in range(n + 1)]
            ranges = zip(bounds[:-1], bounds[1:], strict=True)
            self._set_chunks([self._slots_chunk(a, b) for a, b in ranges])
        for ch in self.chunks:
            self._upload_slots(ch)
        return order

    def _upload_slots(self, ch: _Chunk) -> None:
        if ch.n_faces:
            part = self._rec[ch.face_range]
            self.device.queue.write_buffer(ch.tris, 0, part.tobytes())


def _map(staging: wgpu.GPUBuffer, size: int, dtype) -> np.ndarray:
    staging.map_sync(wgpu.MapMode.READ, 0, size)
    try:
        return np.frombuffer(staging.read_mapped(0, size, copy=True), dtype=dtype)
    finally:
        staging.unmap()


class ComputeRaster:
    """The GPU raster stage alone, for one output size, reusable across calls: feed it
    snapped triangles (e.g. ``reference.setup``'s) with :meth:`rasterize`. Options as
    for :class:`ComputeRenderer`."""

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
    ):
        gpu = gpu or get_gpu()
        self.res = _Resources(gpu.device)
        self.stage = _RasterStage(
            gpu, self.res, width, height, vis, count_hits, False, tile_rows, small, wide
        )

    @property
    def vis(self) -> str:
        """The visibility scheme in use: ``"atomic64"`` or ``"two-pass"``."""
        return self.stage.vis

    def rasterize(self, tris: ScreenTriangles) -> RasterOutput:
        """Exact integer rasterization of ``tris`` (positive area, as
        :func:`gpu_shading.reference.orient` leaves them) with the top-left rule and
        a screen-space depth test, ties by (face, index). Mirrors
        :func:`gpu_shading.reference.rasterize`."""
        stage = self.stage
        order = stage.set_screen_triangles(tris)
        while True:
            stage.write_params(np.eye(4), False)
            enc = stage.device.create_command_encoder()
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
    """One-off :meth:`ComputeRaster.rasterize` (compiles the passes each call; keep a
    :class:`ComputeRaster` to rasterize repeatedly)."""
    return ComputeRaster(width, height, **options).rasterize(tris)


#: ``struct Shade`` (compute/shade_bindings.wgsl), 32 bytes.
SHADE_PARAMS_DTYPE = np.dtype(
    {
        "names": [
            "width",
            "height",
            "n_faces",
            "n_vertices",
            "background",
            "face_base",
        ],
        "formats": ["<u4", "<u4", "<u4", "<u4", "3<f4", "<u4"],
        "offsets": [0, 4, 8, 12, 16, 28],
        "itemsize": 32,
    }
)
_SHADE_BINDINGS = {0: "uniform", 1: "uniform"} | {b: "read" for b in range(2, 17)}
_SHADE_BINDINGS |= {15: "rw", 17: "rw", 18: "rw", 19: "rw"}
_MODE = {"flat": 0, "gouraud": 1, "phong": 2}


def _vec4(a: np.ndarray, n: int) -> np.ndarray:
    out = np.zeros((max(n, 1), 4), np.float32)
    out[:n, :3] = a
    return out


class ComputeRenderer:
    """Renders one scene at its output size with the compute passes. Buffers and
    pipelines are created here (and grown only when a frame overflows them), so
    rendering the same scene again allocates nothing new: see :attr:`created`.

    ``vis``: ``"auto"``, ``"atomic64"`` or ``"two-pass"`` (forces the 32-bit fallback);
    ``count_hits``: also count covering triangles per pixel (test mode);
    ``tile_rows``: pixels per invocation in the tile pass (default: 16 on a CPU
    adapter, 1 on a GPU; see TILE_ROWS_SOFTWARE); ``small``: (max pixels, max side)
    of a triangle rasterized by one invocation (default (SMALL_MAX, SMALL_SIDE);
    (0, 0) sends every triangle through the tiles); ``wide``: ``"auto"``, ``"i64"``
    or ``"i32"`` (exact edge functions in pairs of i32, for adapters without
    ``shader-int64``; forces vis ``two-pass``);
    ``timestamps``: per-pass GPU times (``timestamp-query``) in the result's timings
    (summed over the chunks of a split mesh; at most 4096 queries a frame);
    ``gpu``: the adapter and device (default :func:`~gpu_shading.gpu.device.get_gpu`;
    ``get_gpu().with_limits(...)`` lowers the binding limit the mesh is split for);
    ``specialize``: build the shading passes from the scene's
    :func:`~gpu_shading.features.feature_key` (default) or, False, the general path
    (:func:`~gpu_shading.features.general_key`: every effect compiled in).
    """

    def __init__(
        self,
        scene: Scene,
        draw: DrawData | None = None,
        *,
        vis: str = "auto",
        count_hits: bool = False,
        timestamps: bool = False,
        tile_rows: int | None = None,
        small: tuple[int, int] | None = None,
        wide: str = "auto",
        gpu: Gpu | None = None,
        specialize: bool = True,
    ):
        self.gpu = gpu or get_gpu()
        self.device = d = self.gpu.device
        self.scene = scene
        check_size(self.gpu, scene)
        self.draw = draw = draw if draw is not None else prepare(scene)
        # The shaders are built from the feature key (features.py); the general key
        # compiles every effect in and lets the uniforms decide.
        self.key = key = key_for(scene, specialize)
        origin = np.asarray(scene.camera.eye, np.float64)
        lights = shader_lights(scene.lights, key)
        materials = packing.pack_materials(draw.materials)
        lights_packed = packing.pack_lights(lights, origin)
        limit = binding_limit(self.gpu)
        for what, data in (("materials", materials), ("lights", lights_packed)):
            if data.nbytes > limit:
                raise SceneError(
                    f"{scene.source}: {len(data)} {what} need {data.nbytes} bytes, "
                    "more than this device's max-storage-buffer-binding-size "
                    f"({limit})"
                )
        self.res = res = _Resources(d)
        W, H = self.width, self.height = scene.output.width, scene.output.height
        self.stage = _RasterStage(
            self.gpu, res, W, H, vis, count_hits, timestamps, tile_rows, small, wide
        )
        # Camera-relative coordinates on the GPU (gpu_from_world = translate(-eye), in
        # float64 before the cast, as packing does for both backends): float32 stays
        # precise near the viewer however far from the world origin the scene lies.
        self.stage.set_mesh(draw.positions - origin, draw.faces)
        world_from_gpu = np.eye(4)
        world_from_gpu[:3, 3] = origin
        self.clip_from_gpu = camera.clip_from_world(scene.camera, W, H) @ world_from_gpu
        S = _STORAGE
        self.frame = res.buffer_with(
            packing.pack_frame(scene, origin, n_lights=len(lights)), _U.UNIFORM
        )
        # Only the inputs the key's shader reads are made; a binding it never reads
        # (a branch on an override that folded to false) gets one shared 16-byte
        # placeholder, as WGSL counts a binding used wherever it is named.
        self._placeholder = placeholder = res.buffer(16, S, "unused")
        self.inputs = {
            13: res.buffer_with(materials, S),
            14: res.buffer_with(lights_packed, S),
            16: res.buffer_with(
                color.gamma_lut(scene.output.gamma).astype(np.uint32), S, "lut"
            )
            if key.needs_gamma_pass
            else placeholder,
        }
        npx = W * H
        self.image = res.buffer(4 * npx, S, "image")
        self.image_staging = res.buffer(4 * npx, _U.MAP_READ | _U.COPY_DST)
        self.linear = self.bary = None  # allocated on the first render that needs them
        prog = _shade_programs(d, self.stage.wide, key)
        self.bgl, self.pipelines = prog.layouts[0], prog.pipelines
        # Read-write bindings may not share a buffer: each gets its own.
        self._dummies = [res.buffer(16, S, "unused") for _ in range(3)]
        for ch in self.stage.chunks:
            self._chunk_inputs(ch)
        self._shade_groups: dict = {}  # (chunk, extras) -> bind group

    def bound_inputs(self, chunk: int = 0) -> dict:
        """The shading inputs bound for one chunk of the mesh ({binding: buffer}): the
        shared ones (materials, lights, LUT: :attr:`inputs`) and the chunk's own."""
        return self.inputs | self._chunk_inputs(self.stage.chunks[chunk])

    def _chunk_inputs(self, ch: _Chunk) -> dict:
        """The shading inputs of one chunk of the mesh (made once per chunk): its
        per-vertex and per-face data, indexed as its faces index them, and its
        ``Shade`` parameters."""
        if "inputs" in ch.owner:
            return ch.owner["inputs"]
        draw, res, S, mode = self.draw, self.res, _STORAGE, self.key.shading
        ids, faces = ch.vertex_ids, ch.face_range
        n, m = ch.n_vertices, ch.n_faces

        def per_vertex(a):
            return a if ids is None else a[ids]

        need = {
            8: mode != "flat",  # normals
            9: self.key.vertex_colors,  # colors
            10: mode == "gouraud",  # vertex_material (light_vertices)
            11: mode == "flat",  # face_normals
            12: mode != "gouraud",  # face_material
        }
        make = {
            8: lambda: res.buffer_with(
                _vec4(per_vertex(draw.normals), n), S, "normals"
            ),
            9: lambda: res.buffer_with(_vec4(per_vertex(draw.colors), n), S, "colors"),
            10: lambda: res.buffer_with(
                np.asarray(per_vertex(draw.vertex_material), np.uint32),
                S,
                "vertex_material",
            ),
            11: lambda: res.buffer_with(
                _vec4(draw.face_normals[faces], m), S, "face_normals"
            ),
            12: lambda: res.buffer_with(
                np.asarray(draw.face_material[faces], np.uint32), S, "face_material"
            ),
        }
        inputs = {b: make[b]() if need[b] else self._placeholder for b in make}
        inputs[15] = (
            res.buffer(VERTEX_BYTES * max(n, 1), S, "vertex_color")
            if mode == "gouraud"
            else self._dummies[2]
        )
        sp = np.zeros(1, SHADE_PARAMS_DTYPE)
        sp["width"], sp["height"] = self.width, self.height
        sp["n_faces"], sp["n_vertices"], sp["face_base"] = m, n, ch.face_base
        sp["background"] = np.clip(self.scene.output.background, 0.0, 1.0)
        inputs[1] = res.buffer_with(sp, _U.UNIFORM)
        ch.owner["inputs"] = inputs
        return inputs

    def compilations(self) -> list[Compilation]:
        """The pipelines (and modules) compiled for this renderer's shading key and
        raster stage on this device -- now or by an earlier renderer (cached)."""
        st = self.stage
        raster = ("raster", st.vis, st.wide, st.count_hits, st.tile_rows)
        keys = {raster, ("shade", st.wide, self.key)}
        return [c for c in device_cache(self.device).compilations if c.key in keys]

    @property
    def created(self) -> dict[str, int]:
        """How many buffers and bind groups this renderer has created so far
        (pipelines come from a per-device cache, made once per specialisation)."""
        return dict(self.res.created)

    def _bind_groups(self, extras: bool) -> list[tuple[_Chunk, wgpu.GPUBindGroup]]:
        """Each chunk's shading bind group (with or without the extra outputs), made
        once per buffer generation of the raster stage."""
        st = self.stage
        if st.sync_params(self.clip_from_gpu, self.scene.shading.cull_backfaces):
            self._shade_groups = {}
        out = []
        for ch in st.chunks:
            if (ch, extras) not in self._shade_groups:
                buffers = {
                    0: self.frame,
                    2: st.vis_buf,
                    3: ch.tris,
                    4: ch.clip_bary,
                    5: ch.slot0,
                    6: ch.faces,
                    7: ch.positions,
                    17: self.image,
                    # Without extras the shader never writes these; two small buffers
                    # stand in (a buffer may not be bound twice as read_write).
                    18: self.linear if extras else self._dummies[0],
                    19: self.bary if extras else self._dummies[1],
                }
                buffers |= self.inputs | self._chunk_inputs(ch)
                self._shade_groups[ch, extras] = self.res.bind_group(self.bgl, buffers)
            out.append((ch, self._shade_groups[ch, extras]))
        return out

    def _check_extras(self) -> None:
        """Refuse (SceneError naming ``output.size``) linear colour and barycentrics
        that cannot be bound: 16 bytes per pixel each."""
        W, H = self.width, self.height
        if 16 * W * H > self.stage.limit:
            raise SceneError(
                f"{self.scene.source}: output.size = [{W}, {H}]: the linear colour "
                f"and barycentric outputs need {16 * W * H} bytes each, more than "
                "this device's max-storage-buffer-binding-size "
                f"({self.stage.limit}); render(linear=False, gbuffer=False) gives "
                "the 8-bit image alone"
            )

    def _ensure_extras(self):
        if self.linear is None:
            npx = self.width * self.height
            res = self.res
            self.linear = res.buffer(16 * npx, _STORAGE, "linear")
            self.bary = res.buffer(16 * npx, _STORAGE, "bary")
            self.linear_staging = res.buffer(16 * npx, _U.MAP_READ | _U.COPY_DST)
            self.bary_staging = res.buffer(16 * npx, _U.MAP_READ | _U.COPY_DST)

    def _encode_frame(self, extras: bool, gbuffer: bool):
        st = self.stage
        chunk_groups = self._bind_groups(extras)
        enc = self.device.create_command_encoder()
        st.encode(enc)
        npx = self.width * self.height
        shade = self.pipelines["shade_extras" if extras else "shade"]
        # Each chunk shades the pixels its faces won (the first also the background).
        for ch, bg in chunk_groups:
            if "light_vertices" in self.pipelines:
                st._dispatch_with(
                    enc, self.pipelines["light_vertices"], [bg],
                    -(-ch.n_vertices // WG), "light_vertices",
                )  # fmt: skip
            st._dispatch_with(enc, shade, [bg], -(-npx // WG), "shade")
        enc.copy_buffer_to_buffer(self.image, 0, self.image_staging, 0, 4 * npx)
        if extras:
            enc.copy_buffer_to_buffer(self.linear, 0, self.linear_staging, 0, 16 * npx)
            enc.copy_buffer_to_buffer(self.bary, 0, self.bary_staging, 0, 16 * npx)
        st.encode_readback(enc, vis=gbuffer)
        return enc.finish()

    def render(self, *, linear: bool = True, gbuffer: bool = True) -> RenderResult:
        """One frame. ``linear``: also read back the linear float colour (float32
        [H, W, 3]); ``gbuffer``: also coverage, depth, triangle id and barycentrics.
        With both off only the packed RGBA8 image is read back (``linear`` is then
        None in the result)."""
        t0 = time.perf_counter()
        extras = linear or gbuffer
        if extras:
            self._check_extras()
            self._ensure_extras()
        frames = 0
        while True:
            frames += 1
            self.device.queue.submit([self._encode_frame(extras, gbuffer)])
            if not self.stage.overflowed():
                break
        H, W = self.height, self.width
        rgba = _map(self.image_staging, 4 * H * W, np.uint8).reshape(H, W, 4)
        t1 = time.perf_counter()
        image = np.ascontiguousarray(rgba[..., :3])
        lin = gb = None
        if extras:
            lin4 = _map(self.linear_staging, 16 * H * W, np.float32).reshape(H, W, 4)
            lin = np.ascontiguousarray(lin4[..., :3])
        if gbuffer:
            covered, key, depth = self.stage.read_vis()
            b4 = _map(self.bary_staging, 16 * H * W, np.float32).reshape(H, W, 4)
            tri = np.where(covered, (key >> FAN_BITS).astype(np.int64), -1)
            gb = GBuffer(
                coverage=covered,
                depth=np.where(covered, depth.astype(np.float64), np.inf),
                triangle_id=tri,
                bary=np.where(covered[..., None], b4[..., :3], 0.0).astype(np.float64),
            )
        timings = {"frame": t1 - t0, "frames": frames}
        timings.update(self.stage.pass_times())
        return RenderResult(
            linear=lin, image=image, gbuffer=gb, backend="compute", timings=timings
        )

    def hits(self) -> np.ndarray | None:
        """Covering triangles per pixel of the last frame rendered with ``gbuffer``
        (uint32 [H, W]; ``count_hits`` renderers only)."""
        return self.stage.read_hits()

    def screen_triangles(self) -> ScreenTriangles:
        """The backend's own clipped, snapped and oriented triangles for this scene
        (float32 transform), in (face, fan index) order, as a
        :class:`~gpu_shading.reference.ScreenTriangles` (z, w from float32)."""
        st = self.stage
        while True:
            self._bind_groups(False)  # (re)writes the parameters after a growth
            enc = self.device.create_command_encoder()
            st.encode(enc)
            st.encode_readback(enc)
            self.device.queue.submit([enc.finish()])
            if not st.overflowed():
                break
        dev = self.device
        recs, barys = [], []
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
        return ScreenTriangles(
            X=r["X"].astype(np.int64),
            Y=r["Y"].astype(np.int64),
            z=r["z"].astype(np.float64),
            w=r["w"].astype(np.float64),
            face=(r["key"] >> FAN_BITS).astype(np.int64),
            bary=bary,
        )


def render(
    scene: Scene, draw: DrawData | None = None, *, specialize: bool = True, **options
) -> RenderResult:
    """Render a scene with the compute backend (``backend="compute"``).

    ``specialize``: shaders built from the scene's feature key (default) or the
    general path (False). Options: ``vis``, ``count_hits``, ``timestamps`` (see
    :class:`ComputeRenderer`), ``linear`` and ``gbuffer`` (see
    :meth:`ComputeRenderer.render`). Creates a renderer for this one frame (the
    pipelines are cached per device); keep a :class:`ComputeRenderer` to render
    again."""
    frame_opts = {k: options.pop(k) for k in ("linear", "gbuffer") if k in options}
    r = ComputeRenderer(scene, draw, specialize=specialize, **options)
    return r.render(**frame_opts)


def compilations() -> list[Compilation]:
    """Every pipeline and module the compute backend compiled on the default device
    in this process, in order (:class:`~gpu_shading.gpu.cache.Compilation`)."""
    return [
        c for c in device_cache(get_gpu().device).compilations if c.backend == "compute"
    ]


def compilations_for(scene: Scene, specialize: bool = True) -> list[Compilation]:
    """The compilations :func:`render` uses for ``scene`` on the default device: the
    raster stage's (every configuration made in this process) and the shading
    passes' for the scene's key."""
    key = key_for(scene, specialize)
    return [
        c
        for c in compilations()
        if c.key[0] == "raster" or (c.key[0] == "shade" and c.key[2] == key)
    ]
