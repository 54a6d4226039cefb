"""The compute setup pass, piece by piece.

    python scripts/wgsl_ab.py dense scripts/ab/setup.py


Each variant cuts one piece out of compute/raster.wgsl's setup (or compute/vis64.wgsl's
vis_write, which setup's inline rasterization of small triangles calls per pixel)."""

R = "compute/raster.wgsl"
V = "compute/vis64.wgsl"
VIS_WRITE = (
    "    if (v > atomicLoad(&vis[pix])) {\n        atomicMax(&vis[pix], v);\n    }"
)

VARIANTS = {
    # Small triangles classified, not rasterized.
    "no inline raster": [
        (
            R,
            "    if (classify_tri(slot, t) == CLASS_SMALL) {\n"
            "        raster_box(slot, t, d);\n    }",
            "    classify_tri(slot, t);",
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
    # The exact fixed-point pixel depth replaced by a constant.
    "no pixel depth": [
        (
            R,
            "            covered(u32(y) * P.r.width + u32(x), pixel_depth(d, E), "
            "t.key);\n        }\n        x++;",
            "            covered(u32(y) * P.r.width + u32(x), 7u + u32(E.x & 1li), "
            "t.key);\n        }\n        x++;",
        )
    ],
    # The 64-byte screen triangle not stored.
    "no ScreenTri store": [
        (
            R,
            "    t.key = key;\n    tris[slot] = t;",
            "    t.key = key;\n    if (P.r.width > 100000u) {\n"
            "        tris[slot] = t;\n    }",
        )
    ],
    # Exact float64 snapping (rules 3-4) replaced by a float32 scale.
    "no exact snap": [
        (
            R,
            "    let s0 = snap_xy(c0, size);\n    let s1 = snap_xy(c1, size);\n"
            "    let s2 = snap_xy(c2, size);",
            "    let s0 = vec2<i32>((c0.xy / c0.w + 1.0) * 65536.0);\n"
            "    let s1 = vec2<i32>((c1.xy / c1.w + 1.0) * 65536.0);\n"
            "    let s2 = vec2<i32>((c2.xy / c2.w + 1.0) * 65536.0);",
        )
    ],
    # emit() behind a condition false on every lane: what llvmpipe skips of a block
    # no lane enters (its memory operations and loops, not its arithmetic).
    "emit behind false": [
        (
            R,
            "        slot0[f] = f;\n"
            "        emit(f, key, c0, c1, c2, e0, e1, e2, false);",
            "        slot0[f] = f;\n        if (P.r.width > 100000u) {\n"
            "            emit(f, key, c0, c1, c2, e0, e1, e2, false);\n        }",
        )
    ],
    # The visibility write without its plain load first (every covered pixel takes
    # the locked max) ...
    "max without load": [(V, VIS_WRITE, "    atomicMax(&vis[pix], v);")],
    # ... and the load alone (the max never taken: the image is empty).
    "load, max never": [
        (
            V,
            VIS_WRITE,
            "    if (v == atomicLoad(&vis[pix]) + 12345lu) {\n"
            "        atomicMax(&vis[pix], v);\n    }",
        )
    ],
}
