"""The shade pass's light and material tables: uniform buffers (the default) against
storage buffers.

    python scripts/wgsl_ab.py large scripts/ab/tables.py


The variant reads the storage pair of compute/shade_bindings.wgsl's tables, which the
host binds to placeholders when the tables fit the uniform buffers: its image is wrong,
its time is what storage tables cost (a scene with more than TABLE_SIZE lights or
materials gets them)."""

B = "compute/shade_bindings.wgsl"

VARIANTS = {
    "storage tables": [
        (
            B,
            "fn light_at(i: u32) -> Light {\n    if (TABLES == 0u) {",
            "fn light_at(i: u32) -> Light {\n    if (TABLES == 7u) {",
        ),
        (
            B,
            "fn material_at(i: u32) -> Material {\n    if (TABLES == 0u) {",
            "fn material_at(i: u32) -> Material {\n    if (TABLES == 7u) {",
        ),
    ],
}
