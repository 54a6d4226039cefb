"""The speed targets, measured side by side: ``python -m benchmarks --targets``.

Prints every target of issue 14 (cold start, the public path, compute vs pipeline,
the peers, the machine's limit) and issue 12's "``render()`` within 1.15x of a kept
``Renderer``, all three backends", each with its measured figure, the ratio, the
target and met / missed, under the CPU model and the adapter. Ratios are taken in one
run with the two sides interleaved frame by frame (:func:`.timing.time_interleaved`),
so machine load affects both alike; every figure is a median.

Scenes: the studies' standard sphere (icosphere of 81,920 triangles, 512 x 512, Phong,
ambient + point + directional light), a scanned-style mesh (:func:`scanned_scene`:
71,318 irregular triangles in scan order, same lights and size), the ``--backends``
scenes ``dense`` and ``large`` (:func:`.bench.bench_scene`) and the demo scene
``lowpoly_sphere.toml`` for the cold start.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gpu_shading.errors import BackgroundOnlyWarning
from gpu_shading.scene import Camera, MeshSpec, Object, Output, Scene, Shading

from . import ROOT, machine
from .scenes import STANDARD_SUBDIVISIONS, sphere_scene
from .scenes import lights as study_lights
from .scenes import material as study_material
from .timing import time_interleaved

#: The demo scene of the cold-start rows (80 triangles, 256 x 256).
COLD_SCENE = ROOT / "demos" / "scenes" / "lowpoly_sphere.toml"
BACKENDS = ("reference", "pipeline", "compute")


@dataclass
class Target:
    """One line of the targets table: ``figure`` as printed, ``ratio`` against
    ``want`` (``at_most``: the ratio must not exceed ``want``), ``met`` None when it
    could not be measured, ``note``: why, or where the time goes."""

    name: str
    figure: str
    ratio: float | None
    want: float
    at_most: bool = True
    note: str = ""
    unit: str = "x"
    data: dict = field(default_factory=dict)

    @property
    def met(self) -> bool | None:
        if self.ratio is None:
            return None
        return self.ratio <= self.want if self.at_most else self.ratio >= self.want

    def row(self) -> dict:
        report = self.want == float("inf")  # a figure to report, no target
        return {
            "target": self.name,
            "figure": self.figure,
            "ratio": self.ratio,
            "want": "-"
            if report
            else ("<= " if self.at_most else ">= ") + f"{self.want:g}{self.unit}",
            "met": None if report else self.met,
            "note": self.note,
            **self.data,
        }


# ------------------------------------------------------------------ scenes


def scanned_mesh(
    rows: int = 170, cols: int = 211, seed: int = 14, shuffle: bool = True
) -> tuple:
    """A scanned-style surface: a lumpy blob sampled on a jittered grid (open at two
    pole caps of 1 degree), with scanner noise, the triangles and vertices in random
    order (``shuffle``: not strip by strip; without, in grid order).
    Positions float64 [N, 3], faces int64 [M, 3];
    M = 2 cols (rows - 1) = 71,318 by default."""
    rng = np.random.default_rng(seed)
    u = (np.arange(cols) + 0.5 * rng.random((rows, cols))) / cols * 2 * np.pi
    v = np.linspace(0.02, np.pi - 0.02, rows)[:, None] + 0.004 * rng.standard_normal(
        (rows, cols)
    )
    r = 1.0 + 0.12 * np.sin(3 * u) * np.sin(2 * v) + 0.06 * np.cos(7 * u + 5 * v)
    r += 0.01 * rng.standard_normal((rows, cols))  # scanner noise
    pos = np.stack(
        [r * np.sin(v) * np.cos(u), 0.85 * r * np.cos(v), r * np.sin(v) * np.sin(u)],
        -1,
    ).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(rows - 1), np.arange(cols), indexing="ij")
    a, b = i * cols + j, i * cols + (j + 1) % cols
    c, d = a + cols, b + cols
    # Counter-clockwise seen from outside (the normals point out, as a scan's do).
    faces = np.concatenate([np.stack([a, b, c], -1), np.stack([b, d, c], -1)])
    faces = faces.reshape(-1, 3)
    if not shuffle:
        return pos, faces
    perm = rng.permutation(len(pos))
    faces = np.argsort(perm)[faces]
    return pos[perm], faces[rng.permutation(len(faces))]


def scanned_scene(directory: Path | None = None) -> Scene:
    """:func:`scanned_mesh` written as an OBJ file (in ``directory``, default a
    temporary one) under the standard lights, 512 x 512, Phong."""
    directory = Path(directory or tempfile.mkdtemp(prefix="gpu-shading-scan-"))
    path = directory / "scanned.obj"
    if not path.exists():
        pos, faces = scanned_mesh()
        with open(path, "w") as f:
            f.write("# scanned-style blob, benchmarks.speed.scanned_mesh\n")
            np.savetxt(f, pos, fmt="v %.6f %.6f %.6f")
            np.savetxt(f, faces + 1, fmt="f %d %d %d")
    obj = Object(
        mesh=MeshSpec("file", (("file", str(path)),)), material=study_material()
    )
    return Scene(
        camera=Camera(eye=(0.0, 0.3, 3.4), fov_deg=40.0),
        lights=study_lights(),
        objects=(obj,),
        shading=Shading(mode="phong"),
        output=Output(width=512, height=512),
    )


def empty_scene(scene: Scene) -> Scene:
    """``scene`` without its objects: what a frame costs before any triangle."""
    return Scene(
        camera=scene.camera,
        lights=scene.lights,
        objects=(),
        shading=scene.shading,
        output=scene.output,
    )


# ------------------------------------------------------------------ cold start


#: Run with ``python -c`` in a fresh process (so that nothing is imported yet):
#: seconds to import gpu_shading, import wgpu-native as the package does (cffi's parse
#: of wgpu.h read from the user's cache folder, :func:`gpu_shading.gpu.device.
#: import_wgpu_native`), create
#: the adapter and device, render the first frame (compiles) and a second one (the
#: compute backend compiles its owned-tile passes there when the first frame had large
#: triangles).
_COLD_CHILD = """
import json, sys, time
t0 = time.perf_counter()
import gpu_shading
t1 = time.perf_counter()
backend, path = sys.argv[1], sys.argv[2]
if backend != "reference":
    from gpu_shading.gpu.device import import_wgpu_native
    import_wgpu_native()
t2 = time.perf_counter()
if backend != "reference":
    from gpu_shading.gpu.device import get_gpu
    get_gpu()
t3 = time.perf_counter()
r = gpu_shading.Renderer(backend=backend)
scene = gpu_shading.load_scene(path)
r.render(scene)
t4 = time.perf_counter()
made = r.compilations()  # what the first frame (the CLI's only one) compiled
r.render(scene)
t5 = time.perf_counter()
print(json.dumps({
    "import_s": t1 - t0, "wgpu_import_s": t2 - t1, "device_s": t3 - t2,
    "first_s": t4 - t3, "second_s": t5 - t4,
    "pipelines": sum(1 for c in made if c.kind == "pipeline"),
    "compile_s": sum(c.seconds for c in made),
}))
"""


def _cold_child(backend: str, env: dict | None = None) -> dict:
    cmd = [sys.executable, "-c", _COLD_CHILD, backend, str(COLD_SCENE)]
    return json.loads(_run(cmd, env)[1])


def _run(cmd: list[str], env: dict | None = None) -> tuple[float, str]:
    t0 = time.perf_counter()
    proc = subprocess.run(
        cmd, capture_output=True, text=True, env={**os.environ, **(env or {})}
    )
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: {proc.stderr.strip()[-400:]}")
    return wall, proc.stdout


def cold_start(backends=("compute", "pipeline"), runs: int = 3) -> list[Target]:
    """The CLI's wall time for the demo scene (fresh processes, median of ``runs``),
    and in-process where it goes; device creation against 100 ms."""
    out = []
    if not COLD_SCENE.exists():
        return [Target("cold start", "-", None, 0.8, note=f"{COLD_SCENE} missing")]
    machine.compile_bytecode()  # as an installed package starts (pip compiles it)
    py = sys.executable
    bare = np.median([_run([py, "-c", "pass"])[0] for _ in range(runs)])
    with tempfile.TemporaryDirectory() as tmp:
        for b in backends:
            walls, parts = [], []
            for i in range(runs):
                png = str(Path(tmp) / f"{b}{i}.png")
                cli = [py, "-m", "gpu_shading.cli", "render", str(COLD_SCENE)]
                walls.append(_run(cli + ["-o", png, "--backend", b])[0])
                parts.append(_cold_child(b))
            med = {k: float(np.median([p[k] for p in parts])) for k in parts[0]}
            wall = float(np.median(walls))
            note = (
                f"python start {1e3 * bare:.0f} ms, import gpu_shading "
                f"{1e3 * med['import_s']:.0f} ms, import wgpu-native "
                f"{1e3 * med['wgpu_import_s']:.0f} ms, adapter + device "
                f"{1e3 * med['device_s']:.0f} ms, first frame "
                f"{1e3 * med['first_s']:.0f} ms ({med['pipelines']:.0f} pipelines, "
                f"create {1e3 * med['compile_s']:.0f} ms), second "
                f"{1e3 * med['second_s']:.1f} ms"
            )
            out.append(
                Target(
                    f"cold start: CLI render {COLD_SCENE.name}, {b}",
                    f"{wall:.2f} s wall",
                    wall,
                    0.8,
                    note=note,
                    unit=" s",
                    data={"parts": med, "python_start_s": float(bare)},
                )
            )
            if b != "reference":
                dev = med["device_s"]
                out.append(
                    Target(
                        f"cold start: device creation, {b}",
                        f"{1e3 * dev:.0f} ms",
                        dev,
                        0.1,
                        note="adapter + device; wgpu-native's import before it "
                        f"({1e3 * med['wgpu_import_s']:.0f} ms, wgpu.h's parse read "
                        "from the cache folder) is a row of its own",
                        unit=" s",
                    )
                )
        # The driver's on-disk shader cache (Mesa) is the cross-process cache there
        # is: measure what it saves on the compute backend's first frame.
        b = "compute" if "compute" in backends else backends[0]
        off = _cold_child(b, {"MESA_SHADER_CACHE_DISABLE": "true"})
        on = _cold_child(b)
        out.append(
            Target(
                f"cold start: first frame with the driver's disk cache, {b}",
                f"{1e3 * on['first_s']:.0f} ms "
                f"(without: {1e3 * off['first_s']:.0f} ms)",
                on["first_s"] / off["first_s"],
                1.0,
                note="Mesa's shader cache (~/.cache/mesa_shader_cache) keeps "
                "llvmpipe's machine code across processes; wgpu-native 29 exposes no "
                "pipeline-cache API (docs/performance.md)",
            )
        )
    return out


# ------------------------------------------------------------------ public path


def public_path(scenes: dict, frames: int, warmup: int, backends=BACKENDS) -> list:
    """``gpu_shading.render(scene, backend=b)`` against a kept ``Renderer`` reading
    back the same outputs (the 8-bit image), interleaved."""
    import gpu_shading

    out = []
    for sname, scene in scenes.items():
        for b in backends:
            kept = gpu_shading.Renderer(backend=b)
            fns = {
                "render()": lambda b=b, s=scene: gpu_shading.render(s, backend=b),
                "kept": lambda k=kept, s=scene: k.render(s),
            }
            # The oracle takes ~0.5 s a frame: fewer of them.
            n = frames if b != "reference" else max(5, frames // 2)
            t = time_interleaved(fns, n, warmup)
            a, k = float(np.median(t["render()"])), float(np.median(t["kept"]))
            out.append(
                Target(
                    f"public path: render() / kept Renderer, {b}, {sname}",
                    f"{1e3 * a:.1f} / {1e3 * k:.1f} ms",
                    a / k,
                    1.15,
                    data={"render_ms": 1e3 * a, "kept_ms": 1e3 * k},
                )
            )
    return out


def orbit_path(scene: Scene, frames: int, warmup: int) -> Target:
    """The viewer's path: ``render()`` of a new scene every frame (the camera
    orbits), against a kept renderer drawing one scene again."""
    import gpu_shading
    from gpu_shading.viewstate import ViewState, apply_drag, scene_for

    state = ViewState.initial(scene, backend="compute")
    views = []
    for _ in range(frames + warmup + 1):
        state = apply_drag(state, 4.0, 0.0, scene)  # a drag of 4 px a frame
        views.append(scene_for(state, scene))
    it = iter(views * 2)
    kept = gpu_shading.Renderer(backend="compute")
    fns = {
        "orbit": lambda: gpu_shading.render(next(it), backend="compute"),
        "kept": lambda: kept.render(scene),
    }
    t = time_interleaved(fns, frames, warmup)
    a, k = float(np.median(t["orbit"])), float(np.median(t["kept"]))
    return Target(
        "public path: viewer (new camera each frame) / kept, compute",
        f"{1e3 * a:.1f} / {1e3 * k:.1f} ms",
        a / k,
        1.15,
    )


# ------------------------------------------------------------------ compute vs pipeline


#: ``--backends`` scenes of the compute-vs-pipeline targets and the ratio wanted.
BACKEND_TARGETS = (("dense", 4.0), ("large", 2.0))


def pass_times(frames: int) -> dict:
    """The compute backend's GPU pass times (timestamp queries, medians) of every
    scene the targets break down, measured before anything in this process runs a
    render pass (lavapipe's timestamp fault, docs/measurements.md)."""
    from gpu_shading.mesh import prepare

    from . import runners
    from .bench import bench_scene

    out = {}
    for name, _ in BACKEND_TARGETS:
        scene = bench_scene(name)
        out[name] = runners.compute_pass_times(scene, prepare(scene), frames)
    sphere = sphere_scene(STANDARD_SUBDIVISIONS)
    draw = prepare(sphere)
    for mode in ("phong", "gouraud", "flat"):
        s = sphere.with_shading(mode=mode)
        out["sphere " + mode] = runners.compute_pass_times(s, draw, frames)
    out["sphere empty"] = runners.compute_pass_times(empty_scene(sphere), None, frames)
    flat_empty = empty_scene(sphere).with_shading(mode="flat")
    out["sphere empty flat"] = runners.compute_pass_times(flat_empty, None, frames)
    return out


def compute_vs_pipeline(frames: int, warmup: int, passes: dict) -> list[Target]:
    """``--backends``' dense and large scenes, kept renderers, image only."""
    from gpu_shading.mesh import prepare

    from .bench import bench_scene, time_backends

    out = []
    for name, want in BACKEND_TARGETS:
        scene = bench_scene(name)
        draw = prepare(scene)
        t = time_backends(scene, draw, frames, warmup, passes.get(name))
        passes_ms = passes.get(name) or {}
        if "pipeline" not in t:
            out.append(Target(f"compute vs pipeline, {name}", "-", None, want))
            continue
        c, p = t["compute"].median, t["pipeline"].median
        top = sorted(passes_ms.items(), key=lambda kv: -kv[1])
        note = "compute GPU passes: " + ", ".join(
            f"{k} {1e3 * v:.1f}" for k, v in top if v >= 5e-4
        )
        out.append(
            Target(
                f"compute vs pipeline, {name} ({draw.n_faces:,} triangles, "
                f"{scene.output.width}^2)",
                f"pipeline {1e3 * p:.1f} / compute {1e3 * c:.1f} ms",
                p / c,
                want,
                at_most=False,
                note=note + " ms",
                data={"passes_ms": {k: 1e3 * v for k, v in passes_ms.items()}},
            )
        )
    return out


# ------------------------------------------------------------------ peers


#: Issue 30's bar for PyVista with equal work (one sample per pixel), beside issue
#: 14's 5x.
PYVISTA_EQUAL_WORK = 1.5


def peer_targets(scenes: dict, frames: int, warmup: int) -> list[Target]:
    """Compute through ``gpu_shading.render`` against pygfx (>= 10x) and PyVista
    (>= 5x), same triangles and size, each peer timed in its own process between two
    timings of ours (before and after it), against whose geometric mean it is taken:
    a machine whose load changes during the run then moves both sides alike."""
    import gpu_shading
    from gpu_shading.mesh import prepare

    from . import peers
    from .timing import time_frames

    def time_ours(scene) -> float:
        fn = lambda s=scene: gpu_shading.render(s, backend="compute")  # noqa: E731
        return float(np.median(time_frames(fn, frames, warmup)))

    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for sname, scene in scenes.items():
            draw = prepare(scene)
            path = peers.write_scene(Path(tmp) / f"{sname}.npz", scene, draw)
            after = time_ours(scene)
            for peer, want in (("pygfx", 10.0), ("pyvista", 5.0)):
                before = after
                rec = peers.run_peer(peer, path, frames, warmup)
                after = time_ours(scene)
                ours = float(np.sqrt(before * after))
                if not rec.get("ok"):
                    out.append(
                        Target(
                            f"peers: {peer} / compute render(), {sname}",
                            "-",
                            None,
                            want,
                            at_most=False,
                            note=rec.get("reason", "failed"),
                        )
                    )
                    continue
                theirs = rec["median_s"]
                note = (
                    f"{peer} {rec.get('version')}; compute before / after it "
                    f"{1e3 * before:.1f} / {1e3 * after:.1f} ms"
                )
                if peer == "pyvista":
                    # Equal work: benchmarks.peers turns VTK's anti-aliasing off.
                    r = theirs / ours
                    note += (
                        ", one sample per pixel as ours (anti-aliasing off; VTK's "
                        f"default is 8x MSAA); issue 30's bar >= {PYVISTA_EQUAL_WORK:g}"
                        f"x: {'met' if r >= PYVISTA_EQUAL_WORK else 'missed'}"
                    )
                out.append(
                    Target(
                        f"peers: {peer} / compute render(), {sname}",
                        f"{peer} {1e3 * theirs:.1f} / compute {1e3 * ours:.1f} ms",
                        theirs / ours,
                        want,
                        at_most=False,
                        note=note,
                    )
                )
    return out


# ------------------------------------------------------------------ the limit


def limits(scene: Scene, frames: int, warmup: int, passes: dict) -> list[Target]:
    """Each GPU backend's frame against its floor -- the same frame with no
    triangles (clears, the background, readback), each on a renderer of its own --
    and the compute frame pass by pass: the shading pass of Phong, Gouraud and flat
    (flat lights once per face, so its shade pass only reads and writes a pixel) and
    the lighting's share per covered pixel (Phong minus flat)."""
    import gpu_shading

    out = []
    # Flat: the least shading code (the compute shade pass runs over the covered
    # pixels only, none here; the pipeline's fragment stage runs none either).
    empty = empty_scene(scene).with_shading(mode="flat")
    fns = {}
    for b in ("pipeline", "compute"):
        r, f = gpu_shading.Renderer(backend=b), gpu_shading.Renderer(backend=b)
        fns[b] = lambda r=r: r.render(scene)
        fns[b + " floor"] = lambda f=f: f.render(empty)
    with warnings.catch_warnings():  # the floor's empty image is deliberate
        warnings.simplefilter("ignore", BackgroundOnlyWarning)
        times = time_interleaved(fns, frames, warmup)
    t = {k: float(np.median(v)) for k, v in times.items()}
    covered = int(
        np.count_nonzero(
            gpu_shading.render(
                scene, backend="compute", outputs="gbuffer"
            ).gbuffer.coverage
        )
    )
    ms = {k: {n: 1e3 * v for n, v in p.items()} for k, p in passes.items()}
    for b in ("pipeline", "compute"):
        note = ""
        phong, flat = ms.get("sphere phong"), ms.get("sphere flat")
        if b == "compute" and phong and flat:
            gouraud, floor = ms.get("sphere gouraud", {}), ms.get("sphere empty", {})
            per_px = (phong.get("shade", 0) - flat.get("shade", 0)) / max(covered, 1)
            note = (
                "Phong GPU passes (ms): "
                + ", ".join(f"{k} {v:.2f}" for k, v in phong.items() if v >= 0.05)
                + f"; shade pass: Phong {phong.get('shade', 0):.2f}, Gouraud "
                f"{gouraud.get('shade', 0):.2f}, flat {flat.get('shade', 0):.2f}, "
                f"no triangles {floor.get('shade', 0):.2f} (Phong, an empty list) / "
                f"{ms.get('sphere empty flat', {}).get('shade', 0):.2f} (flat) ms, "
                f"gather {floor.get('gather', 0):.2f} ms; "
                "barycentrics, "
                f"interpolation and lighting {1e6 * per_px:.0f} ns per covered pixel "
                f"({covered:,} covered)"
            )
        out.append(
            Target(
                f"limit: {b} frame / its floor (no triangles), sphere 81,920",
                f"{1e3 * t[b]:.1f} / {1e3 * t[b + ' floor']:.1f} ms",
                t[b] / t[b + " floor"],
                float("inf"),
                note=note,
                data={"frame_ms": 1e3 * t[b], "floor_ms": 1e3 * t[b + " floor"]},
            )
        )
    return out


# ------------------------------------------------------------------ the table


SECTIONS = ("cold", "public", "backends", "peers", "limit")


def run(
    sections=SECTIONS, frames: int = 10, warmup: int = 3, repeat: int = 1, out=None
) -> list:
    """Measure the sections asked for ``repeat`` times (the cold start once), print
    the table -- each target from the run with its median ratio, the range over the
    runs in its note -- and return its rows."""
    from gpu_shading.gpu.device import get_gpu

    out = out or sys.stdout
    print(machine.describe(get_gpu()), file=out)
    print(
        f"medians of {frames} frames after {warmup} warm-up, the two sides of each "
        f"ratio interleaved, {repeat} run(s); cold start: fresh processes",
        file=out,
    )
    scenes = {
        "sphere 81,920": sphere_scene(STANDARD_SUBDIVISIONS),
        "scanned 71,318": scanned_scene(),
    }
    passes = {}
    if "backends" in sections or "limit" in sections:
        passes = pass_times(frames)  # first: before any render pass
    targets: list[Target] = cold_start() if "cold" in sections else []
    runs: list[list[Target]] = []
    for _ in range(repeat):
        got: list[Target] = []
        if "public" in sections:
            got += public_path(scenes, frames, warmup)
            got.append(orbit_path(scenes["sphere 81,920"], frames, warmup))
        if "backends" in sections:
            got += compute_vs_pipeline(frames, warmup, passes)
        if "peers" in sections:
            got += peer_targets(scenes, frames, warmup)
        if "limit" in sections:
            got += limits(scenes["sphere 81,920"], frames, warmup, passes)
        runs.append(got)
    targets += merge_runs(runs)
    print_table(targets, out)
    return [t.row() for t in targets]


def merge_runs(runs: list[list[Target]]) -> list[Target]:
    """One target per name: the run with the median ratio (of an even number of
    runs, the worse of the middle two for the target: the higher where it bounds the
    ratio from above), the range over the runs added to its note (one run: as
    measured)."""
    if len(runs) <= 1:
        return runs[0] if runs else []
    out = []
    for same in zip(*runs, strict=True):
        measured = [t for t in same if t.ratio is not None]
        if not measured:
            out.append(same[0])
            continue
        measured.sort(key=lambda t: t.ratio)
        n = len(measured)
        mid = measured[n // 2 if measured[0].at_most else (n - 1) // 2]
        lo, hi = measured[0].ratio, measured[-1].ratio
        spread = f"ratio over {len(measured)} runs: {lo:.2f}-{hi:.2f}{mid.unit}"
        mid.note = f"{spread}; {mid.note}" if mid.note else spread
        out.append(mid)
    return out


def print_table(targets: list[Target], out) -> None:
    def verdict(t: Target) -> str:
        if t.want == float("inf"):
            return "(report)"
        return {True: "met", False: "MISSED", None: "not measured"}[t.met]

    def want(t: Target) -> str:
        if t.want == float("inf"):
            return "-"
        return ("<= " if t.at_most else ">= ") + f"{t.want:g}{t.unit}"

    print("| target | measured | ratio | want | |\n|---|---|---|---|---|", file=out)
    for t in targets:
        ratio = "-" if t.ratio is None else f"{t.ratio:.2f}{t.unit}"
        print(
            f"| {t.name} | {t.figure} | {ratio} | {want(t)} | {verdict(t)} |", file=out
        )
    for t in targets:
        if t.note:
            print(f"- {t.name}: {t.note}", file=out)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    import argparse

    ap = argparse.ArgumentParser(prog="python -m benchmarks --targets")
    ap.add_argument("--sections", default=",".join(SECTIONS))
    ap.add_argument("--frames", type=int, default=10)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument(
        "--repeat", type=int, default=1, help="runs of every ratio (median reported)"
    )
    ap.add_argument("--json", help="also write this run's rows to this file")
    ap.add_argument(
        "--write",
        metavar="FILE",
        help="merge this run's table into FILE (docs/targets.json: one table per "
        "CPU, vector ISA and llvmpipe width; the other CPUs' tables kept)",
    )
    args = ap.parse_args(argv)
    sections = [s for s in args.sections.split(",") if s]
    bad = [s for s in sections if s not in SECTIONS]
    if bad:
        ap.error(f"unknown section {bad[0]!r}: choose from {', '.join(SECTIONS)}")
    repeat = max(1, args.repeat)
    rows = run(sections, args.frames, args.warmup, repeat)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
    if args.write:
        from gpu_shading.gpu.device import get_gpu

        gpu = get_gpu()
        how = (
            f"python -m benchmarks --targets --sections {','.join(sections)} "
            f"--frames {args.frames} --warmup {args.warmup} --repeat {repeat}"
        )
        write_table(Path(args.write), machine.cpu_label(gpu), table(gpu, how, rows))
    return 0


#: What a targets file says of itself (docs/targets.json).
TARGETS_ABOUT = (
    "The speed targets (python -m benchmarks --targets), one table per CPU they were "
    "measured on: its model, vector ISA and llvmpipe's vector width "
    "(benchmarks.machine.cpu_label). --write merges a run's table in and keeps the "
    "other CPUs'."
)


def table(gpu, how: str, rows: list[dict]) -> dict:
    """One CPU's entry of a targets file: what it ran on, how, and its rows."""
    commit = None
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            cwd=ROOT,
        ).stdout.strip()
    except OSError:
        pass
    return {
        "machine": {
            "cpu": machine.cpu_model(),
            "vector_isa": machine.vector_isa(),
            "llvmpipe_vector_bits": machine.vector_bits(gpu),
            "cores": machine.cores(),
            "adapter": machine.adapter(gpu),
            # Other work competes for the same cores: recorded, not hidden.
            "load_average": [round(x, 2) for x in os.getloadavg()],
        },
        "measured": time.strftime("%Y-%m-%d"),
        "commit": commit or None,
        "command": how,
        "rows": rows,
    }


def read_tables(path: Path) -> dict:
    """The per-CPU tables of a targets file ({label: table}); a file in the format
    before issue 30 (one list of rows, measured on the 2-core Intel Xeon of the
    README) becomes that CPU's table."""
    if not path.exists():
        return {}
    data = json.loads(path.read_text())
    if isinstance(data, list):
        return {
            "Intel Xeon, ISA not recorded, llvmpipe 256 bits": {
                "machine": {"cpu": "Intel Xeon", "cores": 2, "vector_isa": None,
                            "llvmpipe_vector_bits": 256},
                "measured": "2026-12-15",
                "commit": "8986a5a",
                "command": "gpu-shading bench --targets --repeat 3",
                "rows": data,
            }
        }  # fmt: skip
    return dict(data.get("tables", {}))


def write_table(path: Path, label: str, entry: dict) -> None:
    """Put ``entry`` in the targets file at ``path`` under ``label`` (the CPU's),
    keeping the other CPUs' tables."""
    tables = read_tables(path)
    tables[label] = entry
    out = {"about": TARGETS_ABOUT, "tables": dict(sorted(tables.items()))}
    path.write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    raise SystemExit(main())
