"""Override constants vs composed whole WGSL files, measured (lavapipe or any adapter).

    GPU_SHADING_ADAPTER=cpu .venv/bin/python scripts/overrides_vs_composition.py \
        [SIZE] [FRAMES]

The backends specialise with ``override`` constants (gpu_shading/features.py). The
alternative, composing per-term WGSL files, would give each scene a module that holds
only its terms. This script builds that module for the ``one_directional`` bench scene
(one directional light, k_s = 0, no vertex colours) by cutting the unused code out of
``common/lighting.wgsl`` / ``common/lighting_loop.wgsl`` -- ``reflected()`` without
the specular term, ``vertex_colored()`` without its branch, the directional loop
alone -- and compares it with the override-specialised module: same key and constants,
images compared bit for bit, create (compile) time of the compute shading pipelines
and of the render pipeline (fresh each time, median of 5), GPU time of the compute
``shade`` pass and of the render pass (timestamp queries, variants alternating frame by
frame, medians).

An experiment, not part of the package: the text surgery below is what the project's
style forbids in shipped code, and it fails loudly (assert) if the WGSL it cuts changes.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from benchmarks import bench, machine
from gpu_shading import features, testing
from gpu_shading.backends import compute, pipeline
from gpu_shading.gpu import shaders
from gpu_shading.mesh import prepare

VARIANTS = ("override", "composed")
COMPILES = 5

_SPECULAR = """    let diffuse = max(dot(N, L), 0.0);
    if (!SPECULAR) {
        return kd_eff * diffuse;  // the general path adds k_s spec = 0 exactly
    }
    var spec: f32;
    if (BLINN_MODEL && (!PHONG_MODEL || m.model == MODEL_BLINN)) {
        spec = blinn_specular(N, L, V, m.shininess);
    } else {
        spec = phong_specular(N, L, V, m.shininess);
    }
    return kd_eff * diffuse + m.ks * spec;"""
_DIFFUSE = """    let diffuse = max(dot(N, L), 0.0);
    return kd_eff * diffuse;"""
_VERTEX_COLORED = """    if (VERTEX_COLORS && m.vertex_colors != 0u) {
        return k * color;
    }
    return k;"""
_DIRECTIONAL_LOOP = """    var I = vec3<f32>(0.0);
    var l = 0u;
    for (var i = 0u; i < N_DIRECTIONAL; i++) {
        I += directional_contribution(lights[l], N, V, m, kd);
        l++;
    }
"""


def _cut(src: str, old: str, new: str) -> str:
    assert old in src, f"the WGSL changed: {old[:60]!r} not found"
    return src.replace(old, new, 1)


def composed_sources(real) -> dict[str, str]:
    """common/lighting.wgsl and common/lighting_loop.wgsl as per-term composition would
    give them for one directional light, k_s = 0, no vertex colours."""
    lighting = _cut(real("common/lighting.wgsl"), _SPECULAR, _DIFFUSE)
    lighting = _cut(lighting, _VERTEX_COLORED, "    return k;")
    loop = real("common/lighting_loop.wgsl")
    start = loop.index("    var I = vec3<f32>(0.0);\n    if (GENERAL) {")
    end = loop.index("    return shade_clamp(I);\n}\n", start + 100)
    return {
        "common/lighting.wgsl": lighting,
        "common/lighting_loop.wgsl": loop[:start] + _DIRECTIONAL_LOOP + loop[end:],
    }


def main(argv: list[str]) -> int:
    size = int(argv[0]) if argv else 512
    frames = int(argv[1]) if len(argv) > 1 else 30
    real = shaders.wgsl_source
    composed = composed_sources(real)

    def use(variant: str) -> None:
        if variant == "composed":
            shaders.wgsl_source = lambda n: composed.get(n) or real(n)
        else:
            shaders.wgsl_source = real

    scene = bench.specialization_scene("one_directional", size)
    draw = prepare(scene)
    key = features.feature_key(scene)
    gpu = compute.get_gpu()
    create = {(b, v): [] for b in ("compute", "pipeline") for v in VARIANTS}
    try:
        # Compute: fresh shading programs each time (bypassing the cache).
        for i in range(COMPILES):
            for v in VARIANTS:
                use(v)
                t0 = time.perf_counter()
                compute._make_shade_programs(gpu.device, "i64", key, ("x", i, v))
                create[("compute", v)].append(time.perf_counter() - t0)
        renderers = {}
        for v in VARIANTS:
            use(v)
            compute.device_cache(gpu.device)._entries.pop(("shade", "i64", key), None)
            renderers[v] = testing.ComputeProbe(scene, draw, timestamps=True)
            renderers[v].render(linear=False, gbuffer=False)
        # Render pipelines: a fresh renderer (module + pipeline) each time.
        pipelines = {}
        for _ in range(COMPILES):
            for v in VARIANTS:
                use(v)
                r = pipeline.Backend(timestamps=True)
                t0 = time.perf_counter()
                r._pipeline(key)
                create[("pipeline", v)].append(time.perf_counter() - t0)
                pipelines[v] = r
    finally:
        use("override")
    same_c = np.array_equal(*(renderers[v].render().linear for v in VARIANTS))
    # Compute timestamps first: lavapipe reads them as ~0 after a render pass.
    shade = {v: [] for v in VARIANTS}
    for _ in range(frames):
        for v, r in renderers.items():
            shade[v].append(r.render(linear=False, gbuffer=False).timings["shade"])
    for r in pipelines.values():
        r.render(scene, ("image",), draw=draw)
    same_p = np.array_equal(*(r.render(scene, draw).linear for r in pipelines.values()))
    rpass = {v: [] for v in VARIANTS}
    for _ in range(frames):
        for v, r in pipelines.items():
            t = r.render(scene, ("image",), draw=draw).timings
            rpass[v].append(t["render_pass"])

    def ms(values) -> float:
        return 1e3 * float(np.median(values))

    print(machine.describe(gpu))
    print(
        f"one_directional {size}x{size}: medians of "
        f"{frames} frames and {COMPILES} compiles; identical images: compute "
        f"{same_c}, pipeline {same_p}"
    )
    print(f"{'variant':9s} {'compute create':>14s} {'shade pass':>11s} "
          f"{'pipeline create':>15s} {'render pass':>11s}")  # fmt: skip
    for v in VARIANTS:
        print(
            f"{v:9s} {ms(create[('compute', v)]):11.1f} ms {ms(shade[v]):8.2f} ms "
            f"{ms(create[('pipeline', v)]):12.1f} ms {ms(rpass[v]):8.2f} ms"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
