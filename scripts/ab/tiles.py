"""The large-triangle tile passes, piece by piece.

    python scripts/wgsl_ab.py large scripts/ab/tiles.py


The base rasterizes each tile that large triangles touch in raster_owned
(compute/tiles.wgsl: one workgroup owns the tile, the nearest triangle per pixel is kept
in registers, no atomics) with the exact depth walked down each tile column
(compute/rule_exact.wgsl floor_div). The first variant sends every (triangle, tile)
item through raster_tiles instead (an atomic write per covered pixel, the path before
raster_owned and still the two-pass scheme's); the others change one piece of
raster_owned."""

R = "compute/raster.wgsl"
C = "compute/tile_column.wgsl"

VARIANTS = {
    # No tile owned: every item through raster_tiles' atomics.
    "atomic tiles": [
        (
            R,
            "    if (OWNED_MAX > 0u) {\n        let tile",
            "    if (OWNED_MAX > 100000u) {\n        let tile",
        )
    ],
    # The depth of each covered pixel computed from its edge functions (six 64-bit
    # products and a float64 quotient) instead of walked down the column.
    "depth per pixel": [
        (
            C,
            "    return walk_depth(c.d, c.depth);",
            "    return pixel_depth(c.d, c.E);",
        ),
        (C, "    n.depth = walk_next(c.d, c.depth);\n", ""),
    ],
    # The depth replaced by a constant (what the depth costs at all).
    "no depth": [
        (
            C,
            "    return walk_depth(c.d, c.depth);",
            "    return 7u + u32(c.E.x & 1li);",
        ),
        (C, "    n.depth = walk_next(c.d, c.depth);\n", ""),
    ],
}
