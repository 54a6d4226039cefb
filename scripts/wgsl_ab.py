"""What a piece of a compute shader costs: its passes timed against WGSL variants.

    python scripts/wgsl_ab.py dense scripts/ab/setup.py
    python scripts/wgsl_ab.py large scripts/ab/shade.py --frames 15

A variant file defines ``VARIANTS = {name: [(wgsl_file, old, new), ...]}``: each
variant replaces ``old`` by ``new`` in the named files under ``wgsl/`` (every ``old``
must occur). Each variant gets its own pipelines (one process, one device) and the
frames of all variants are interleaved, so machine load moves all of them alike; the
figures are medians of the GPU pass times (timestamp queries). A variant usually cuts
a piece out (its result is wrong on purpose): the difference to ``base`` is what that
piece costs. On llvmpipe a branch cannot show it: a block's arithmetic runs for the
whole SIMD group whatever its condition (docs/performance.md). A variant some of whose
replacements never applied (a file this adapter's modules do not load, such as
vis64.wgsl under the two-pass visibility) is refused, unless the variant file names
that file in ``OPTIONAL_FILES`` (scripts/ab/revision.py: another revision's shaders).

Scenes: ``dense``, ``large``, ``quad`` (``python -m benchmarks --backends``),
``sphere`` (the 81,920-triangle standard scene) and ``scanned`` (the targets'
71,318 irregular triangles in random order, ``benchmarks.speed.scanned_scene``).
"""

from __future__ import annotations

import argparse
import runpy

import numpy as np
import wgpu

import gpu_shading.gpu.shaders as shaders
from benchmarks import machine
from benchmarks.bench import SCENES, bench_scene
from benchmarks.scenes import sphere_scene
from benchmarks.speed import STANDARD_SUBDIVISIONS, scanned_scene
from gpu_shading.gpu.cache import device_cache
from gpu_shading.gpu.device import get_gpu
from gpu_shading.mesh import prepare
from gpu_shading.testing import ComputeProbe


def patched(original, patch: list[tuple[str, str, str]], name: str, applied: set):
    """``original`` (``wgsl_source``) with ``patch`` applied (each ``old`` must be
    there); the index of every replacement made is added to ``applied``."""

    def source(file: str, root: str | None = None) -> str:
        text = original(file, root)
        for i, (f, old, new) in enumerate(patch):
            if f == file:
                if old not in text:
                    raise SystemExit(f"variant {name!r}: {f} has no {old[:60]!r}")
                text = text.replace(old, new)
                applied.add(i)
        return text

    return source


def probes(scene, variants: dict, optional=frozenset()) -> dict:
    """One compute probe per variant, each with pipelines built from its WGSL
    (``optional``: files a variant may replace that this adapter's modules need not
    load)."""
    draw = prepare(scene)
    device = get_gpu().device
    original = shaders.wgsl_source
    out = {}
    try:
        for name, patch in variants.items():
            applied: set[int] = set()
            shaders.wgsl_source = patched(original, patch, name, applied)
            device_cache(device)._entries.clear()  # compile this variant's pipelines
            try:
                p = ComputeProbe(scene, draw, timestamps=True)
                if not p.stage.timestamps:
                    raise SystemExit("this adapter has no timestamp queries")
                p.render(linear=False, gbuffer=False)
            except wgpu.GPUError as e:
                first = str(e).strip().splitlines()[-1].strip()
                print(f"variant {name!r} skipped: its WGSL does not compile: {first}")
                continue
            missed = sorted(
                {patch[i][0] for i in range(len(patch))}
                - {patch[i][0] for i in applied}
                - set(optional)
            )
            if missed:
                raise SystemExit(
                    f"variant {name!r}: {', '.join(missed)} not in this adapter's "
                    "modules: the variant would measure the base"
                )
            out[name] = p
    finally:
        shaders.wgsl_source = original
        device_cache(device)._entries.clear()
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene", choices=(*SCENES, "sphere", "scanned"))
    ap.add_argument("variants", help="a Python file defining VARIANTS")
    ap.add_argument("--frames", type=int, default=9)
    ap.add_argument("--top", type=int, default=5, help="passes shown per variant")
    args = ap.parse_args(argv)
    defs = runpy.run_path(args.variants)
    variants = {"base": [], **defs["VARIANTS"]}
    if args.scene == "sphere":
        scene = sphere_scene(STANDARD_SUBDIVISIONS)
    elif args.scene == "scanned":
        scene = scanned_scene()
    else:
        scene = bench_scene(args.scene)
    ps = probes(scene, variants, defs.get("OPTIONAL_FILES", frozenset()))
    samples: dict[str, list[dict]] = {v: [] for v in ps}
    for _ in range(args.frames):
        for v, p in ps.items():
            samples[v].append(p.render(linear=False, gbuffer=False).timings)
    print(machine.describe(get_gpu()))
    print(f"{args.scene}, medians of {args.frames} interleaved frames, GPU ms per pass")
    for v, s in samples.items():
        passes = [k for k in s[0] if k not in ("frame", "frames")]
        med = {k: 1e3 * float(np.median([x.get(k, 0.0) for x in s])) for k in passes}
        top = sorted(med.items(), key=lambda kv: -kv[1])[: args.top]
        total = sum(med.values())
        print(
            f"{v:16s} all passes {total:6.2f} | "
            + " ".join(f"{k} {t:.2f}" for k, t in top)
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
