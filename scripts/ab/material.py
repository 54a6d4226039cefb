"""One material read once for the SIMD group (ONE_MATERIAL) against a per-face index.

    python scripts/wgsl_ab.py large scripts/ab/material.py --frames 41

The bench scenes have one object, so their feature key sets ONE_MATERIAL: the base
reads material table entry 0 (the same for every lane). The variant reads each face's
index and then its entry, as a scene of several materials does. (The host binds a
16-byte placeholder for the index buffer the base does not read, so the variant's
index loads all hit one cache line, out-of-range reads clamped: it understates what
the index costs. docs/performance.md's figures are from before the host dropped it.)"""

L = "common/lighting_loop.wgsl"
S = "compute/shade.wgsl"

VARIANTS = {
    "per-face material": [
        (L, "material_at(select(material, 0u, ONE_MATERIAL))", "material_at(material)"),
        (
            S,
            "    if (ONE_MATERIAL) {\n        return 0u;\n    }\n"
            "    return face_material[f];",
            "    return face_material[f];",
        ),
    ],
}
