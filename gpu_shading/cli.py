"""The ``gpu-shading`` command.

gpu-shading info [MESH|SCENE.toml]   (the adapter; or what a file gives)
gpu-shading render SCENE.toml|MESH -o out.png [--shading flat|gouraud|phong]
                   [--interpolation perspective|screen] [--size WxH]
                   [--backend auto|reference|pipeline|compute] [--explain]
                   [--save-scene used.toml]
gpu-shading scene MESH|SCENE.toml [-o scene.toml]   (the scene to start from)
gpu-shading render SCENE.toml --turntable N -o spin.gif|spin.mp4 [--fps F]
                   [--compare flat,gouraud,phong] [--turn-lights]
gpu-shading compare A.png B.png [--tolerance LSB] [--diff diff.png]
gpu-shading batch INPUT... -o DIR [--size WxH] [--shading MODE] [--compare MODES]
                  [--views N] [--backend B] [--workers N] [--timeout S] [--resume]
                  [--shard I/N] [--scheduler tcp://HOST:PORT]
gpu-shading view SCENE.toml      (needs the [viewer] extra)

The benchmarks are not part of the package: ``python -m benchmarks --help`` in a
checkout of the repository.
"""

from __future__ import annotations

import argparse
import importlib
import os
import shlex
import sys
import time
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from .api import AUTO, BACKENDS, auto_reason, default_renderer, resolve_backend
from .errors import (
    DeviceError,
    MeshError,
    RenderWarning,
    SceneError,
    one_line,
    short_repr,
)
from .fileinfo import file_lines, spell_out
from .lighting import light_kinds
from .mesh import forget_files
from .options import parse_size
from .png import write_png
from .scene.toml import load_scene_or_mesh, scene_to_toml, write_scene
from .shading import INTERPOLATIONS, SHADING_MODES

LINEAR_SUFFIXES = (".npy", ".exr", ".tif", ".tiff")


def save_result(result, path: Path) -> None:
    """PNG (8-bit, gamma-encoded per the scene) or the linear float image (.npy, .exr,
    .tiff)."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SceneError(
            f"-o {short_repr(str(path), 100)}: cannot create its folder "
            f"({exc.strerror or exc}{': ' + exc.filename if exc.filename else ''})"
        ) from None
    suffix = path.suffix.lower()
    if suffix == ".npy":
        np.save(path, result.linear.astype(np.float32))
    elif suffix in LINEAR_SUFFIXES:
        import imageio.v3 as iio

        try:
            iio.imwrite(path, result.linear.astype(np.float32))
        except Exception as exc:
            raise SceneError(
                f"{path}: cannot write a float image in this format ({exc}); use .npy"
            ) from None
    elif suffix == ".png":
        write_png(path, result.image)
    else:
        raise SceneError(
            f"-o {path}: unknown image type {suffix!r} (use .png for the "
            f"8-bit image or {', '.join(LINEAR_SUFFIXES)} for linear float)"
        )


def cmd_info(args) -> int:
    """The adapter, driver, features and limits; with a file, what it gives (its
    default scene's objects, materials, colours, lights and ignored features)."""
    if args.file is not None:
        scene = load_scene_or_mesh(args.file)
        print(f"scene:    {scene.source}")
        lines = file_lines(scene)
        for line in lines or ["file:     no mesh files (primitives or inline meshes)"]:
            print(line)
        return 0
    from .backends.compute.programs import rule_line
    from .gpu.device import describe, get_gpu
    from .gpu.shaders import wgsl_origin

    print(describe())
    # What the compute backend's raster rule is here (exact needs f64 and int64).
    print(f"raster rule (compute): {rule_line(get_gpu())}")
    print(f"wgsl:     {wgsl_origin()}")
    print(f"backend auto: {resolve_backend(AUTO)} ({auto_reason()})")
    return 0


def _save_scene(scene, path: str, argv_line: str) -> None:
    write_scene(
        scene, path, header=(f"gpu-shading scene, as rendered by: {argv_line}",)
    )


def _effective_scene(scene, args):
    """The scene as rendered: the file's, with --shading, --interpolation, --size."""
    if args.shading:
        scene = scene.with_shading(mode=args.shading)
    if args.interpolation:
        scene = scene.with_shading(interpolation=args.interpolation)
    if args.size:
        scene = scene.with_output(width=args.size[0], height=args.size[1])
    return scene


def _renderer(args):
    """The renderer ``args`` ask for (``--backend``, ``--no-specialize``)."""
    args.backend = resolve_backend(args.requested_backend)
    options = {}
    if args.no_specialize:
        if args.backend == "reference":
            raise SceneError(
                "--no-specialize selects the general shader of a GPU backend: use it "
                "with --backend pipeline or --backend compute"
            )
        options["specialize"] = False
    return default_renderer(args.backend, **options)


def cmd_render(args) -> int:
    # The adapter and device (wgpu's import and set-up) are made on a second thread
    # while this one reads the scene or mesh file; then that thread makes the
    # frame's raster stage (its pipelines and buffers) while this one prepares the
    # draw data (docs/performance.md, "Large meshes").
    with ThreadPoolExecutor(1) as pool:
        making = pool.submit(_renderer, args)
        scene = _effective_scene(load_scene_or_mesh(args.scene, args.size), args)
        renderer = making.result()  # (a scene error above wins: raised first)
        if args.explain:
            explain(scene, args)
        before = len(renderer.compilations()) if args.explain else 0
        warming = pool.submit(renderer.warm, scene)
        try:
            renderer.prepare(scene)
        finally:
            failed = warming.exception()  # (a mesh error above wins)
        if failed is not None:
            raise failed
    if args.turntable is not None or args.compare is not None:
        return render_frames(scene, renderer, args)
    # One render: once its draw data is prepared, the process needs the file no
    # more, and its arrays go before the frame's buffers come (4.4M triangles: 130
    # MB less at the peak on compute, 300 MB on the pipeline backend;
    # docs/performance.md, "Large meshes").
    forget_files()
    # Read back only what the output file needs: the 8-bit image for a PNG.
    linear = Path(args.output).suffix.lower() in LINEAR_SUFFIXES
    t0 = time.perf_counter()
    result = renderer.render(scene, outputs=("linear",) if linear else ("image",))
    dt = time.perf_counter() - t0
    if args.explain and args.backend != "reference":
        new = renderer.compilations()[before:]
        explain_compiled(renderer.compilations(scene), new)
    save_result(result, Path(args.output))
    if args.save_scene:
        _save_scene(scene, args.save_scene, shlex.join(["gpu-shading", *args.argv]))
    h, w = result.image.shape[:2]
    print(f"{args.output}: {w}x{h}, {_backend_words(args)}, {dt * 1000:.1f} ms")
    return 0


def render_frames(scene, renderer, args) -> int:
    """``--turntable N`` (an animation, one kept renderer) and/or ``--compare
    MODES`` (the modes side by side: a still PNG without --turntable)."""
    from . import animate

    modes = animate.parse_modes(args.compare)
    out = Path(args.output)
    if args.turntable is not None:
        animate.check_animation_path(out)
    elif out.suffix.lower() != ".png":
        raise SceneError(f"-o {out}: --compare without --turntable writes a .png")
    n = 1 if args.turntable is None else args.turntable
    t0 = time.perf_counter()
    frames = animate.turntable(scene, n, modes=modes, renderer=renderer, progress=n > 1)
    dt = time.perf_counter() - t0
    if args.turntable is None:
        import imageio.v3 as iio

        out.parent.mkdir(parents=True, exist_ok=True)
        iio.imwrite(out, frames[0])
    else:
        animate.write_animation(frames, out, fps=args.fps)
    h, w = frames.shape[1:3]
    print(
        f"{out}: {n} frame{'s' * (n != 1)} of {w}x{h}, {_backend_words(args)}, "
        f"{dt * 1000 / n:.1f} ms a frame"
    )
    return 0


def _backend_words(args) -> str:
    """``backend compute`` (or ``backend compute (auto)`` when --backend auto chose
    it) for the output line."""
    auto = " (auto)" if args.requested_backend == AUTO else ""
    return f"backend {args.backend}{auto}"


def _frame_count(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(
            f"--turntable {text!r}: a number of frames >= 1"
        )
    return n


def explain(scene, args) -> None:
    """Print what the scene calls for (``--explain``)."""
    print(f"scene:    {scene.source}")
    sh = scene.shading
    print(
        f"shading:  {sh.mode}, interpolation {sh.interpolation}, "
        f"cull_backfaces={sh.cull_backfaces}"
    )
    kinds = light_kinds(scene.lights)
    print("lights:   " + (", ".join(f"{n} {k}" for k, n in kinds.items()) or "none"))
    print(f"objects:  {len(scene.objects)}")
    print(f"gamma:    {scene.output.gamma}")
    if args.requested_backend == AUTO:
        print(f"backend:  {args.backend} (auto: {auto_reason()})")
    for line in file_lines(scene):
        print(line)
    from .features import explain as feature_lines

    for line in feature_lines(
        scene, backend=args.backend, specialize=not args.no_specialize
    ):
        print(line)
    if args.backend == "compute":
        from .backends.compute.programs import rule_line
        from .gpu.device import get_gpu

        print(f"raster:   {rule_line(get_gpu())}")
    for note in scene.explain():
        print(f"note:     {note}")


def explain_compiled(used: list, new: list) -> None:
    """Print the modules and pipelines this render used, with their compile times
    (``new``: those it compiled; the others came from the cache)."""
    from .gpu.cache import describe

    fresh = {id(c) for c in new}
    total = sum(c.seconds for c in new)
    print(
        f"pipelines: {len(used)} modules and pipelines used, {len(new)} compiled now "
        f"in {1e3 * total:.1f} ms (create time; llvmpipe adds its JIT at first use)"
    )
    for c, line in zip(used, describe(used), strict=True):
        print(f"  {line}" + ("" if id(c) in fresh else "  (cached)"))


def cmd_scene(args) -> int:
    """Write the scene for a mesh (or a scene file, resolved) as commented TOML."""
    scene = _effective_scene(load_scene_or_mesh(args.input, args.size), args)
    name = Path(args.output).name if args.output not in (None, "-") else "THIS.toml"
    about = file_lines(scene)
    scene = spell_out(scene)  # every file material written out, to edit
    header = (
        f"gpu-shading scene for {args.input}: edit it, then",
        f"gpu-shading render {name} -o out.png",
        *(["", "What the mesh file gives (gpu-shading info FILE):", *about]
          if about else []),
    )  # fmt: skip
    if args.output in (None, "-"):
        print(scene_to_toml(scene, Path.cwd(), header))
    else:
        write_scene(scene, args.output, header)
        print(f"{args.output}: scene for {args.input}")
    return 0


def cmd_batch(args) -> int:
    """Render a collection (``gpu_shading.batch``): exit 0 when every item is ok,
    1 when some are not (each named in the summary and the log)."""
    from . import batch

    items = batch.collect(
        args.inputs,
        size=args.size,
        shading=args.shading,
        compare=args.compare,
        views=args.views,
    )
    if args.shard:
        items = batch.shard(items, *batch.parse_shard(args.shard))
    client = None
    if args.scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise SceneError(
                "--scheduler needs dask.distributed (pip install 'gpu-shading[batch]')"
            ) from None
        client = Client(args.scheduler)
    try:
        summary = batch.run(
            items,
            args.output,
            backend=args.requested_backend,
            workers=args.workers,
            timeout=args.timeout,
            resume=args.resume,
            client=client,
            progress=not args.quiet,
        )
    finally:
        if client is not None:
            client.close()
    for line in summary.lines():
        print(line)
    return 0 if all(r.status == "ok" for r in summary.results) else 1


def _workers(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = -1
    if n < 0:
        raise argparse.ArgumentTypeError(f"--workers {text!r}: a number >= 0")
    return n


def _seconds(text: str) -> float:
    try:
        s = float(text)
    except ValueError:
        s = -1.0
    if not s > 0:
        raise argparse.ArgumentTypeError(f"--timeout {text!r}: seconds > 0")
    return s


def cmd_compare(args) -> int:
    from .compare import compare_files

    report = compare_files(args.a, args.b)
    print(report.summary())
    if args.diff:
        report.write_diff(args.diff)
    return 0 if report.passes(args.tolerance) else 1


def cmd_forward(module: str, argv: list[str]) -> int:
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as exc:
        raise SceneError(f"{module} is not available ({exc})") from None
    return int(mod.main(argv) or 0)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="gpu-shading", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    i = sub.add_parser(
        "info",
        help="adapter, backend, driver, features and limits; or what a file gives",
    )
    i.add_argument(
        "file",
        nargs="?",
        help="a mesh or scene file: its objects, materials, colours, lights and "
        "what is not simulated",
    )
    r = sub.add_parser("render", help="render a scene file or a mesh file to an image")
    r.add_argument(
        "scene", help="a scene (.toml) or a mesh (.obj .ply .stl .off .glb .gltf)"
    )
    r.add_argument(
        "-o",
        "--output",
        required=True,
        help=".png, or .npy/.exr/.tiff for the linear float image",
    )
    r.add_argument("--shading", choices=SHADING_MODES)
    r.add_argument("--interpolation", choices=INTERPOLATIONS)
    r.add_argument("--size", type=parse_size, help="WxH")
    r.add_argument(
        "--backend",
        dest="requested_backend",
        choices=[AUTO, *BACKENDS],
        default=AUTO,
        help="auto (default): compute where a wgpu adapter is found, else reference "
        "(the float64 oracle)",
    )
    r.add_argument(
        "--explain", action="store_true", help="print what the scene calls for"
    )
    r.add_argument(
        "--no-specialize",
        action="store_true",
        help="GPU backends: use the general shader (every effect compiled in)",
    )
    r.add_argument(
        "--save-scene",
        metavar="TOML",
        help="also write the scene exactly as rendered (overrides applied)",
    )
    r.add_argument(
        "--turntable",
        type=_frame_count,
        metavar="N",
        help="N frames around the target (-o .gif or .mp4, one kept renderer)",
    )
    r.add_argument(
        "--compare",
        metavar="MODES",
        help="shading modes side by side, e.g. flat,gouraud,phong",
    )
    r.add_argument(
        "--fps", type=float, default=12.0, help="animation frame rate (default 12)"
    )
    r.add_argument(
        "--turn-lights",
        action="store_true",
        help="--turntable: the lights turn with the camera (the objects turn instead)",
    )
    sc = sub.add_parser(
        "scene", help="write the default scene for a mesh as a TOML file to edit"
    )
    sc.add_argument("input", help="a mesh file (or a scene file, written resolved)")
    sc.add_argument("-o", "--output", help="the .toml to write (default: stdout)")
    sc.add_argument("--shading", choices=SHADING_MODES)
    sc.add_argument("--interpolation", choices=INTERPOLATIONS)
    sc.add_argument("--size", type=parse_size, help="WxH")
    b = sub.add_parser(
        "batch", help="render many mesh and scene files (folders, globs, manifests)"
    )
    b.add_argument(
        "inputs",
        nargs="+",
        metavar="INPUT",
        help="mesh or scene files, folders, globs, or .jsonl/.csv manifests",
    )
    b.add_argument("-o", "--output", required=True, metavar="DIR")
    b.add_argument("--size", type=parse_size, help="WxH (default 256x256)")
    b.add_argument("--shading", choices=SHADING_MODES)
    b.add_argument("--compare", metavar="MODES", help="e.g. flat,gouraud,phong")
    b.add_argument(
        "--views", type=_frame_count, default=1, help="N turntable views per item"
    )
    b.add_argument(
        "--backend",
        dest="requested_backend",
        choices=[AUTO, *BACKENDS],
        default=AUTO,
    )
    b.add_argument(
        "--workers",
        type=_workers,
        default=None,
        help="worker processes (default: the cores; 0: this process)",
    )
    b.add_argument("--timeout", type=_seconds, help="seconds per item")
    b.add_argument(
        "--resume", action="store_true", help="skip items the log says are done"
    )
    b.add_argument("--shard", metavar="I/N", help="render only shard I of N")
    b.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler")
    b.add_argument("--quiet", action="store_true", help="no progress bar")
    c = sub.add_parser("compare", help="compare two images pixel by pixel")
    c.add_argument("a")
    c.add_argument("b")
    c.add_argument(
        "--tolerance",
        type=int,
        default=1,
        help="max allowed 8-bit difference (default 1)",
    )
    c.add_argument("--diff", help="write a magnified difference image here")
    sub.add_parser("view", help="windowed viewer", add_help=False)
    return p


def _with_warning_lines(runner):
    """``runner`` printing every gpu-shading warning as one line ``warning: ...`` on
    stderr, each time it happens (other warnings as usual)."""

    def run():
        with warnings.catch_warnings():
            warnings.simplefilter("always", RenderWarning)
            show = warnings.showwarning

            def one_line(message, category, filename, lineno, file=None, line=None):
                if issubclass(category, RenderWarning):
                    print(f"warning: {message}", file=sys.stderr)
                else:
                    show(message, category, filename, lineno, file, line)

            warnings.showwarning = one_line
            return runner()

    return run


#: glibc's mallopt parameters (malloc.h).
M_TRIM_THRESHOLD, M_MMAP_MAX = -1, -4


def keep_freed_memory() -> bool:
    """Have glibc keep freed memory for the next array instead of handing it back,
    and serve large arrays from that heap too (no mmap per array). A fresh array's
    every page otherwise costs a fault on first touch, and numpy's temporaries over a
    large mesh are fresh each time: 4.4M triangles, 7.1 s -> 5.9 s to the first image,
    its peak 9 % higher (docs/performance.md, "Large meshes"). For the command line's
    short-lived process only, never on import. False where the C library has no
    mallopt (not glibc)."""
    import ctypes

    mallopt = getattr(ctypes.CDLL(None), "mallopt", None)
    if mallopt is None:
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    return bool(mallopt(M_MMAP_MAX, 0)) and bool(mallopt(M_TRIM_THRESHOLD, 2**31 - 1))


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    keep_freed_memory()
    if argv and argv[0] == "bench":
        print(
            "gpu-shading: error: the benchmarks live in the source repository, outside "
            "the package: run `python -m benchmarks --help` in a checkout (with the "
            "package installed, e.g. `make bench`)",
            file=sys.stderr,
        )
        return 2
    if argv and argv[0] == "view":
        runner = lambda: cmd_forward("gpu_shading.viewer", argv[1:])  # noqa: E731
    else:
        args = build_parser().parse_args(argv)
        args.argv = argv
        handler = {"info": cmd_info, "render": cmd_render, "compare": cmd_compare}
        handler["scene"] = cmd_scene
        handler["batch"] = cmd_batch
        runner = lambda: handler[args.command](args)  # noqa: E731
    runner = _with_warning_lines(runner)
    try:
        return runner()
    except (SceneError, MeshError, DeviceError, FileNotFoundError) as exc:
        print(f"gpu-shading: error: {one_line(exc)}", file=sys.stderr)
        return 2
    except OSError as exc:  # writing the image: disk full, name too long, permissions
        where = f"{short_repr(str(exc.filename), 100)}: " if exc.filename else ""
        print(f"gpu-shading: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except MemoryError:
        print(
            "gpu-shading: error: out of memory (try a smaller --size or mesh)",
            file=sys.stderr,
        )
        return 2
    except Exception as exc:
        # A bug, not bad input: one line, and the traceback on request.
        if os.environ.get("GPU_SHADING_DEBUG"):
            raise
        print(
            f"gpu-shading: internal error: {type(exc).__name__}: "
            f"{one_line(exc, 200)} (GPU_SHADING_DEBUG=1 shows the traceback)",
            file=sys.stderr,
        )
        return 3


if __name__ == "__main__":
    sys.exit(main())
