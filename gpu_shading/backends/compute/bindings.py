"""The compute backend's bindings and buffer layouts, named once.

Each table maps a binding name to its number and kind (``uniform``, ``read``,
``rw``, or a texture read with textureLoad: ``tex_u32``, ``tex_i32``, ``tex_f32``,
:mod:`.texels`) as the WGSL declares it: :class:`Raster` for compute/raster.wgsl
(group 0), :class:`Shade` for compute/shade.wgsl. The structured dtypes follow the
WGSL structs (tests/gpu/test_packing.py checks their sizes against the shaders).
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np


class Raster(IntEnum):
    """Group 0 of compute/raster.wgsl."""

    PARAMS = 0
    POSITIONS = 2  # texture: per vertex (x, y, z, 0), camera-relative
    FACES = 3  # texture: per face, its corners (i0, i1, i2, 0)
    SCREEN = 4  # per vertex: ScreenVertex (snapped X, Y, z_ndc, w), transform writes
    TRIS = 5
    CLIP_BARY = 6
    SLOT0 = 7
    CLS = 8
    LARGE = 9
    ITEMS = 10
    COUNTERS = 11
    CLIP_LIST = 12
    VIS = 13
    HITS = 14
    TRI_DEPTH = 15  # compute/rule_exact.wgsl only: fixed-point depths per slot
    TILE_COUNT = 16  # per 16 x 16 tile: items binned to it
    TILE_HEAD = 17  # per tile: the head of raster_owned's item list
    TILE_LIST = 18  # the tiles raster_owned rasterizes
    VERT_Z = 19  # per vertex: fixed-point depth, or ~outcode outside a plane
    SCREEN_TEX = 20  # texture: SCREEN copied after transform, which later passes read
    VERT_Z_TEX = 21  # texture: VERT_Z, likewise
    SETUP_ORDER = 22  # texture: FACES (and each face's index) in the order setup takes


RASTER_KINDS = {b: "rw" for b in Raster} | {
    Raster.PARAMS: "uniform",
    Raster.POSITIONS: "tex_f32",
    Raster.FACES: "tex_u32",
    Raster.SCREEN_TEX: "tex_u32",
    Raster.VERT_Z_TEX: "tex_i32",
    Raster.SETUP_ORDER: "tex_u32",
}
#: Group 1 of the ``args_*`` passes: the indirect dispatch arguments.
ARGS_KINDS = {0: "rw"}


class Shade(IntEnum):
    """Group 0 of compute/shade.wgsl."""

    FRAME = 0
    PARAMS = 1
    VIS = 2  # texture: the raster stage's visibility buffer, copied
    TRIS = 3
    CLIP_BARY = 4
    SLOT0 = 5
    FACES = 6  # texture (Raster.FACES)
    POSITIONS = 7  # texture (Raster.POSITIONS)
    NORMALS = 8  # texture
    COLORS = 9  # texture
    VERTEX_MATERIAL = 10
    FACE_NORMALS = 11  # texture
    FACE_MATERIAL = 12
    MATERIALS = 13  # uniform, TABLE_SIZE entries (TABLES = 0)
    LIGHTS = 14  # uniform, TABLE_SIZE entries (TABLES = 0)
    LIT = 15  # per-vertex (Gouraud) or per-face (flat) colours
    LUT = 16
    IMAGE = 17
    LINEAR = 18
    BARY = 19
    PIXELS = 20  # the covered pixels, listed by gather
    PIX_COUNT = 21  # their number (atomic counter)
    RGB = 22  # the image as packed RGB8 (pack_rgb)
    MATERIALS_BIG = 23  # storage: the materials when a table exceeds TABLE_SIZE
    LIGHTS_BIG = 24  # storage: the lights, likewise
    SCREEN = 25  # texture: the raster stage's snapped vertices (Raster.SCREEN_TEX)
    VERT_Z = 26  # texture: their depth or outcode (Raster.VERT_Z_TEX): which faces
    # were clipped
    LIT_TEX = 27  # texture: LIT, copied after the light pass, for the shade pass


SHADE_KINDS = {b: "read" for b in Shade} | {
    Shade.FRAME: "uniform",
    Shade.PARAMS: "uniform",
    Shade.MATERIALS: "uniform",
    Shade.LIGHTS: "uniform",
    Shade.LUT: "uniform",
    Shade.LIT: "rw",
    Shade.IMAGE: "rw",
    Shade.LINEAR: "rw",
    Shade.BARY: "rw",
    Shade.PIXELS: "rw",
    Shade.PIX_COUNT: "rw",
    Shade.RGB: "rw",
    Shade.VIS: "tex_u32",
    Shade.FACES: "tex_u32",
    Shade.SCREEN: "tex_u32",
    Shade.VERT_Z: "tex_i32",
    Shade.POSITIONS: "tex_f32",
    Shade.NORMALS: "tex_f32",
    Shade.COLORS: "tex_f32",
    Shade.FACE_NORMALS: "tex_f32",
    Shade.LIT_TEX: "tex_f32",
}

#: Entries of the uniform light and material tables of the shade module
#: (compute/shade_bindings.wgsl TABLE_SIZE: 64 KiB of 64-byte entries, WebGPU's least
#: max-uniform-buffer-binding-size); a scene with more lights or materials gets them
#: in storage buffers (TABLES = 1).
TABLE_SIZE = 1024

#: Counter words the host reads (mirror C_LARGE, C_CLIP, C_ITEMS, C_SPILL in
#: compute/common.wgsl): large triangles, clipped-fan slots, and the items raster_owned
#: and raster_tiles take (stored from either end of one buffer).
C_LARGE, C_CLIP, C_ITEMS, C_SPILL = 1, 2, 3, 6
N_COUNTERS = 8
#: Byte offsets of the indirect dispatch arguments in the ``args`` buffer.
ARGS_SMALL_ID, ARGS_BINS, ARGS_TILES, ARGS_CLIP, ARGS_OWNED = 0, 16, 32, 48, 64
ARGS_BYTES = 80

#: ``struct Params`` (compute/raster.wgsl) = clip_from_gpu + ``struct Raster``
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
            "face_base",
            "tiles_x",
        ],
        "formats": ["(4,4)<f4"] + ["<u4"] * 8 + ["2<f4"] + ["<u4"] * 4,
        "offsets": [
            0,
            64,
            68,
            72,
            76,
            80,
            84,
            88,
            92,
            96,
            104,
            108,
            112,
            116,
        ],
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

#: ``struct Shade`` (compute/shade.wgsl), 32 bytes.
SHADE_PARAMS_DTYPE = np.dtype(
    {
        "names": [
            "width",
            "height",
            "n_faces",
            "n_vertices",
            "background",
            "face_base",
            "background_rgba8",
        ],
        "formats": ["<u4", "<u4", "<u4", "<u4", "3<f4", "<u4", "<u4"],
        "offsets": [0, 4, 8, 12, 16, 28, 32],
        "itemsize": 48,
    }
)

#: Bytes per vertex of the largest per-vertex buffers and textures (positions,
#: snapped vertices, normals, colours, Gouraud colours: 16 bytes).
VERTEX_BYTES = 16
#: Bytes per record of the largest per-triangle buffer (``tris``: ScreenTri), which
#: has one per slot where every slot's record is kept (raster.RasterStage.ensure).
SLOT_BYTES = SCREEN_TRI_DTYPE.itemsize
#: Bytes per record of ``tri_depth`` (exact rule: vec4<i32> Z_0, Z_1 - Z_0, Z_2 - Z_0).
DEPTH_BYTES = 16
#: Fractional bits of the exact rule's fixed-point depth (reference DEPTH_BITS).
DEPTH_BITS = 28
#: Bytes per (triangle, tile) work item (vec4<u32>: slot, tile, next, 0).
ITEM_BYTES = 16
