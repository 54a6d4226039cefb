"""The ``gpu-shading`` command.

gpu-shading info
gpu-shading render SCENE.toml -o out.png [--shading flat|gouraud|phong]
                   [--interpolation perspective|screen] [--size WxH]
                   [--backend reference|pipeline|compute] [--explain]
gpu-shading compare A.png B.png [--tolerance LSB] [--diff diff.png]
gpu-shading bench ...            (see ``gpu-shading bench --help``)
gpu-shading view SCENE.toml      (needs the [viewer] extra)
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
from pathlib import Path

import numpy as np

from .api import BACKENDS, render
from .errors import DeviceError, MeshError, SceneError
from .scene import INTERPOLATIONS, SHADING_MODES, load_scene

LINEAR_SUFFIXES = (".npy", ".exr", ".tif", ".tiff")


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--size {text!r}: expected WxH, e.g. 640x480"
        ) from None
    if w < 1 or h < 1:
        raise argparse.ArgumentTypeError(
            f"--size {text!r}: width and height must be >= 1"
        )
    return w, h


def save_result(result, path: Path) -> None:
    """PNG (8-bit, gamma-encoded per the scene) or the linear float image (.npy, .exr,
    .tiff)."""
    import imageio.v3 as iio

    path.parent.mkdir(parents=True, exist_ok=True)
    suffix = path.suffix.lower()
    if suffix == ".npy":
        np.save(path, result.linear.astype(np.float32))
    elif suffix in LINEAR_SUFFIXES:
        try:
            iio.imwrite(path, result.linear.astype(np.float32))
        except Exception as exc:
            raise SceneError(
                f"{path}: cannot write a float image in this format ({exc}); use .npy"
            ) from None
    elif suffix == ".png":
        iio.imwrite(path, result.image)
    else:
        raise SceneError(
            f"-o {path}: unknown image type {suffix!r} (use .png for the "
            f"8-bit image or {', '.join(LINEAR_SUFFIXES)} for linear float)"
        )


def cmd_info(args) -> int:
    from .gpu.device import describe
    from .gpu.shaders import wgsl_origin

    print(describe())
    print(f"wgsl:     {wgsl_origin()}")
    return 0


def cmd_render(args) -> int:
    scene = load_scene(args.scene)
    if args.explain:
        explain(scene, args)
    t0 = time.perf_counter()
    options = {}
    if args.no_specialize:
        options["specialize"] = False
    result = render(
        scene,
        backend=args.backend,
        shading=args.shading,
        size=args.size,
        interpolation=args.interpolation,
        **options,
    )
    dt = time.perf_counter() - t0
    save_result(result, Path(args.output))
    h, w = result.image.shape[:2]
    print(f"{args.output}: {w}x{h}, backend {result.backend}, {dt * 1000:.1f} ms")
    return 0


def explain(scene, args) -> None:
    """Print what the scene calls for (``--explain``)."""
    mode = args.shading or scene.shading.mode
    interp = args.interpolation or scene.shading.interpolation
    print(f"scene:    {scene.source}")
    print(
        f"shading:  {mode}, interpolation {interp}, "
        f"cull_backfaces={scene.shading.cull_backfaces}"
    )
    kinds: dict[str, int] = {}
    for light in scene.lights:
        kinds[light.kind] = kinds.get(light.kind, 0) + 1
    print("lights:   " + (", ".join(f"{n} {k}" for k, n in kinds.items()) or "none"))
    print(f"objects:  {len(scene.objects)}")
    print(f"gamma:    {scene.output.gamma}")
    try:
        features = importlib.import_module("gpu_shading.features")
        for line in features.explain(scene, backend=args.backend):
            print(line)
    except ModuleNotFoundError:
        pass
    for note in scene.explain():
        print(f"note:     {note}")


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
    sub.add_parser("info", help="adapter, backend, driver, features and limits")
    r = sub.add_parser("render", help="render a scene file to an image")
    r.add_argument("scene")
    r.add_argument(
        "-o",
        "--output",
        required=True,
        help=".png, or .npy/.exr/.tiff for the linear float image",
    )
    r.add_argument("--shading", choices=SHADING_MODES)
    r.add_argument("--interpolation", choices=INTERPOLATIONS)
    r.add_argument("--size", type=_size, help="WxH")
    r.add_argument("--backend", choices=list(BACKENDS), default="reference")
    r.add_argument(
        "--explain", action="store_true", help="print what the scene calls for"
    )
    r.add_argument(
        "--no-specialize",
        action="store_true",
        help="GPU backends: use the general shader (every effect compiled in)",
    )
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
    sub.add_parser(
        "bench", help="benchmarks (see gpu-shading bench --help)", add_help=False
    )
    sub.add_parser("view", help="windowed viewer", add_help=False)
    return p


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in ("bench", "view"):
        module = {"bench": "gpu_shading.bench", "view": "gpu_shading.viewer"}[argv[0]]
        runner = lambda: cmd_forward(module, argv[1:])  # noqa: E731
    else:
        args = build_parser().parse_args(argv)
        handler = {"info": cmd_info, "render": cmd_render, "compare": cmd_compare}
        runner = lambda: handler[args.command](args)  # noqa: E731
    try:
        return runner()
    except (SceneError, MeshError, DeviceError, FileNotFoundError) as exc:
        print(f"gpu-shading: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
