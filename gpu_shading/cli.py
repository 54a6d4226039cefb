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

from .api import BACKENDS, default_renderer
from .errors import DeviceError, MeshError, SceneError
from .scene import INTERPOLATIONS, SHADING_MODES, load_scene

LINEAR_SUFFIXES = (".npy", ".exr", ".tif", ".tiff")


def parse_size(text: str) -> tuple[int, int]:
    """``WxH`` -> (width, height), for ``--size`` options."""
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


def write_png(path: Path, image: np.ndarray) -> None:
    """An 8-bit RGB PNG of ``image`` (uint8 [H, W, 3]) with the standard library
    alone: imageio's plugin look-up and PIL's import cost ~80 ms of a ~0.8 s cold
    start. One IDAT of filter-0 rows, deflated (PNG spec, ISO/IEC 15948)."""
    import struct
    import zlib

    img = np.ascontiguousarray(image, np.uint8)
    h, w = img.shape[:2]
    rows = np.zeros((h, 1 + 3 * w), np.uint8)  # filter byte 0 (None) per row
    rows[:, 1:] = img.reshape(h, 3 * w)

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)  # 8-bit RGB
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", header))
        f.write(chunk(b"IDAT", zlib.compress(rows.tobytes(), 6)))
        f.write(chunk(b"IEND", b""))


def save_result(result, path: Path) -> None:
    """PNG (8-bit, gamma-encoded per the scene) or the linear float image (.npy, .exr,
    .tiff)."""
    path.parent.mkdir(parents=True, exist_ok=True)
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
    from .gpu.device import describe
    from .gpu.shaders import wgsl_origin

    print(describe())
    print(f"wgsl:     {wgsl_origin()}")
    return 0


def _effective_scene(scene, args):
    """The scene as rendered: the file's, with --shading, --interpolation, --size."""
    if args.shading:
        scene = scene.with_shading(mode=args.shading)
    if args.interpolation:
        scene = scene.with_shading(interpolation=args.interpolation)
    if args.size:
        scene = scene.with_output(width=args.size[0], height=args.size[1])
    return scene


def cmd_render(args) -> int:
    scene = _effective_scene(load_scene(args.scene), args)
    options = {}
    if args.no_specialize:
        if args.backend == "reference":
            raise SceneError(
                "--no-specialize selects the general shader of a GPU backend: use it "
                "with --backend pipeline or --backend compute"
            )
        options["specialize"] = False
    if args.explain:
        explain(scene, args)
    renderer = default_renderer(args.backend, **options)
    before = len(renderer.compilations()) if args.explain else 0
    # Read back only what the output file needs: the 8-bit image for a PNG.
    linear = Path(args.output).suffix.lower() in LINEAR_SUFFIXES
    t0 = time.perf_counter()
    result = renderer.render(scene, outputs=("linear",) if linear else ("image",))
    dt = time.perf_counter() - t0
    if args.explain and args.backend != "reference":
        new = renderer.compilations()[before:]
        explain_compiled(renderer.compilations(scene), new)
    save_result(result, Path(args.output))
    h, w = result.image.shape[:2]
    print(f"{args.output}: {w}x{h}, backend {result.backend}, {dt * 1000:.1f} ms")
    return 0


def explain(scene, args) -> None:
    """Print what the scene calls for (``--explain``)."""
    print(f"scene:    {scene.source}")
    sh = scene.shading
    print(
        f"shading:  {sh.mode}, interpolation {sh.interpolation}, "
        f"cull_backfaces={sh.cull_backfaces}"
    )
    kinds: dict[str, int] = {}
    for light in scene.lights:
        kinds[light.kind] = kinds.get(light.kind, 0) + 1
    print("lights:   " + (", ".join(f"{n} {k}" for k, n in kinds.items()) or "none"))
    print(f"objects:  {len(scene.objects)}")
    print(f"gamma:    {scene.output.gamma}")
    from .features import explain as feature_lines

    for line in feature_lines(
        scene, backend=args.backend, specialize=not args.no_specialize
    ):
        print(line)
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
    r.add_argument("--size", type=parse_size, help="WxH")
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
        forward = {"bench": "gpu_shading.studies.bench", "view": "gpu_shading.viewer"}
        module = forward[argv[0]]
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
