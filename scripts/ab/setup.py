"""The compute transform and setup passes, piece by piece.

    python scripts/wgsl_ab.py dense scripts/ab/setup.py


Each variant cuts one piece out of compute/raster.wgsl's transform or setup (or
compute/vis64.wgsl's vis_write, which setup's inline rasterization of small triangles
calls per pixel)."""

R = "compute/raster.wgsl"
V = "compute/vis64.wgsl"
VIS_WRITE = "    atomicMax(&vis[pix], vis_value(depth, key));"

VARIANTS = {
    # Small triangles classified, not rasterized.
    "no inline raster": [
        (
            R,
            "    if (c == CLASS_SMALL) {\n        raster_box(t, d);\n    }",
            "",
        )
    ],
    # Rasterized, nothing written to the visibility buffer (the compiler then also
    # drops the pixel depth).
    "no vis_write": [
        (
            V,
            VIS_WRITE,
            "",
        )
    ],
    # The exact fixed-point pixel depth replaced by a constant (both of raster_box's
    # writes: per set bit of a coverage mask, and in the loop over a larger box).
    "no pixel depth": [
        (
            R,
            "            covered(u32(py) * P.r.width + u32(px), pixel_depth(d, E), "
            "t.key);",
            "            covered(u32(py) * P.r.width + u32(px), 7u + u32(E.x & 1li), "
            "t.key);",
        ),
        (
            R,
            "            covered(u32(y) * P.r.width + u32(x), pixel_depth(d, E), "
            "t.key);\n        }\n        x++;",
            "            covered(u32(y) * P.r.width + u32(x), 7u + u32(E.x & 1li), "
            "t.key);\n        }\n        x++;",
        ),
    ],
    # raster_box without its coverage masks: every box through the loop that writes
    # as it goes (what it was before the seventh round).
    "no coverage mask": [
        (R, "    if (nx <= MASK_W && ny <= 2 * MASK_H) {", "    if (false) {"),
    ],
    # The transform's exact float64 snapping (rules 3-4, once per vertex) replaced by
    # a float32 scale.
    "no exact snap": [
        (
            R,
            "    let s = snap_xy(c, vec2<u32>(P.r.width, P.r.height));",
            "    let s = vec2<i32>((c.xy / c.w + 1.0) * 65536.0);",
        )
    ],
    # emit_face() behind a condition false on every lane: what llvmpipe skips of a block
    # no lane enters (its memory operations and loops, not its arithmetic).
    "emit behind false": [
        (
            R,
            "        emit_face(f, key, i, Z);",
            "        if (P.r.width > 100000u) {\n"
            "            emit_face(f, key, i, Z);\n        }",
        )
    ],
    # The visibility write with a plain load first, which lets most losing writes
    # skip the locked max (what it was before issue 30) ...
    "load first": [
        (
            V,
            VIS_WRITE,
            "    let v = vis_value(depth, key);\n"
            "    if (v > atomicLoad(&vis[pix])) {\n"
            "        atomicMax(&vis[pix], v);\n    }",
        )
    ],
    # ... and the load alone (the max never taken: the image is empty).
    "load, max never": [
        (
            V,
            VIS_WRITE,
            "    let v = vis_value(depth, key);\n"
            "    if (v == atomicLoad(&vis[pix]) + 12345lu) {\n"
            "        atomicMax(&vis[pix], v);\n    }",
        )
    ],
}
