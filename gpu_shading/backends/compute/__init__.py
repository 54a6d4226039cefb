"""The compute backend (``backend="compute"``): rasterization entirely in compute
passes, then shading per pixel from a visibility buffer.

=================  ==============================================================
module             what it holds
=================  ==============================================================
``bindings``       the binding tables and buffer layouts (named once)
``programs``       shader modules and pipelines (cached per device and key),
                   adapter checks
``chunks``         splitting meshes larger than one storage binding
``raster``         the geometry and raster passes (:class:`RasterStage`)
``renderer``       the kept :class:`Backend` and its per-scene shading state
=================  ==============================================================

The raster rules are those of the oracle (:mod:`gpu_shading.backends.reference`):
with the exact rule (``rule="exact"``, where the adapter has ``shader-f64`` and
``shader-int64``) its snapped vertices, depths, coverage and triangle ids are the
oracle's to the bit; with the float32 fallback its coverage and ids are identical
given the same snapped vertices.
What cannot be split is refused before any GPU work with a SceneError naming the
limit: an output whose visibility buffer (8 bytes a pixel) or, when requested, linear
colour and barycentrics (16 bytes a pixel each) exceed one storage binding, or more
materials or lights than one binding holds. Measurements behind the constants:
docs/backends.md.
"""

from .bindings import (
    CLIP_BARY_DTYPE,
    ITEM_BYTES,
    RASTER_PARAMS_DTYPE,
    SCREEN_TRI_DTYPE,
    SHADE_PARAMS_DTYPE,
    SLOT_BYTES,
    VERTEX_BYTES,
)
from .chunks import binding_limit, faces_per_chunk, plan_chunks
from .programs import (
    RULE_MODES,
    VIS_MODES,
    WIDE_MODES,
    check_device,
    check_output,
    check_rule,
    check_size,
    raster_entry,
    shade_constants,
    shade_entry,
)
from .raster import SMALL_MAX, SMALL_SIDE, TILE, TILE_ROWS_SOFTWARE, RasterStage
from .renderer import Backend, render

__all__ = [
    "CLIP_BARY_DTYPE",
    "ITEM_BYTES",
    "RASTER_PARAMS_DTYPE",
    "SCREEN_TRI_DTYPE",
    "SHADE_PARAMS_DTYPE",
    "SLOT_BYTES",
    "SMALL_MAX",
    "SMALL_SIDE",
    "TILE",
    "TILE_ROWS_SOFTWARE",
    "VERTEX_BYTES",
    "RULE_MODES",
    "VIS_MODES",
    "WIDE_MODES",
    "Backend",
    "RasterStage",
    "binding_limit",
    "check_device",
    "check_rule",
    "check_output",
    "check_size",
    "faces_per_chunk",
    "plan_chunks",
    "raster_entry",
    "render",
    "shade_constants",
    "shade_entry",
]
