"""Where f64 stops paying off: one WGSL kernel, the same per-pixel Phong lighting in
f32 and f64, against float64 numpy.

``benchmarks/wgsl/precision.wgsl`` with ``real_f32.wgsl`` or
``real_f64.wgsl`` (``shader-f64``) shades the hit points of pixel-centre rays on
the standard sphere, with the whole scene moved 10^k units from the origin; errors are
in linear 8-bit levels, the output's resolution.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from gpu_shading import camera, color, lighting
from gpu_shading.backends import reference
from gpu_shading.scene import AmbientLight, DirectionalLight, PointLight, Scene

from . import timing
from .scenes import STANDARD_SUBDIVISIONS, sphere_scene


def _sphere_hits(scene: Scene, size: int):
    """Points and unit normals where pixel-centre rays hit the scene's unit sphere at
    the origin: (P float64 [n, 3], N float64 [n, 3])."""
    y, x = np.mgrid[0:size, 0:size] + 0.5
    o, d = camera.pixel_rays(scene.camera, size, size, x.reshape(-1), y.reshape(-1))
    b = np.sum(o * d, 1)
    disc = b * b - (np.sum(o * o, 1) - 1.0)
    hit = disc >= 0
    t = -b[hit] - np.sqrt(disc[hit])
    P = o[hit] + t[:, None] * d[hit]
    return P, P / np.linalg.norm(P, axis=1, keepdims=True)


def _precision_params(scene: Scene, shift: np.ndarray, n_pixels: int) -> np.ndarray:
    amb = next(x for x in scene.lights if isinstance(x, AmbientLight))
    pt = next(x for x in scene.lights if isinstance(x, PointLight))
    dl = next(x for x in scene.lights if isinstance(x, DirectionalLight))
    m = scene.objects[0].material
    p = np.concatenate(
        [
            np.asarray(scene.camera.eye) + shift,
            np.asarray(pt.position) + shift,
            pt.intensity,
            pt.attenuation,
            lighting.safe_normalize(np.asarray(dl.direction)),
            dl.intensity,
            amb.intensity,
            m.ka,
            m.kd,
            m.ks,
            [m.shininess, n_pixels],
        ]
    )
    return p.astype(np.float64)


#: The benchmarks' own WGSL (the precision kernel), outside the package.
WGSL = Path(__file__).resolve().parent / "wgsl"


class PrecisionKernel:
    """``benchmarks/wgsl/precision.wgsl`` with the f32 or f64 scalar file (the entry
    ``precision_f32.wgsl`` or ``precision_f64.wgsl``),
    dispatched over n pixels (inputs and outputs in that precision)."""

    def __init__(self, gpu, precision: str):
        import wgpu

        from gpu_shading.gpu.shaders import load

        self.gpu, self.device = gpu, gpu.device
        self.dtype = np.float64 if precision == "f64" else np.float32
        src = load(f"precision_{precision}.wgsl", root=str(WGSL))
        module = self.device.create_shader_module(code=src)
        self.pipeline = self.device.create_compute_pipeline(
            layout="auto", compute={"module": module, "entry_point": "shade_pixels"}
        )
        self.timer = timing.PassTimer(gpu, 1) if gpu.has("timestamp-query") else None
        self._wgpu = wgpu

    def __call__(self, P, N, params, repeats: int = 1):
        """Shade ``repeats`` times; returns (colours float64 [n, 3], median GPU
        seconds of the pass (timestamps) or None, median wall seconds from submit to
        done)."""
        wgpu = self._wgpu
        d = self.device
        S = wgpu.BufferUsage.STORAGE
        bufs = [
            d.create_buffer_with_data(
                data=np.ascontiguousarray(a, self.dtype).tobytes(), usage=S
            )
            for a in (P, N, params)
        ]
        n = len(P)
        nbytes = 3 * n * np.dtype(self.dtype).itemsize
        out = d.create_buffer(size=nbytes, usage=S | wgpu.BufferUsage.COPY_SRC)
        bg = d.create_bind_group(
            layout=self.pipeline.get_bind_group_layout(0),
            entries=[
                {"binding": i, "resource": {"buffer": b, "offset": 0, "size": b.size}}
                for i, b in enumerate(bufs + [out])
            ],
        )
        times, walls = [], []
        for _ in range(repeats):
            t0 = time.perf_counter()
            enc = d.create_command_encoder()
            desc = {}
            if self.timer is not None:
                desc["timestamp_writes"] = self.timer.writes("shade")
            cp = enc.begin_compute_pass(**desc)
            cp.set_pipeline(self.pipeline)
            cp.set_bind_group(0, bg)
            cp.dispatch_workgroups(-(-n // 64))
            cp.end()
            if self.timer is not None:
                self.timer.resolve(enc)
            d.queue.submit([enc.finish()])
            # Wait for the dispatch by reading 16 bytes of its output (wgpu 0.32's
            # on_submitted_work_done_sync fails with a cffi callback type error).
            d.queue.read_buffer(out, 0, 16)
            walls.append(time.perf_counter() - t0)
            if self.timer is not None:
                times.append(self.timer.seconds()["shade"])
        res = np.frombuffer(d.queue.read_buffer(out), self.dtype).reshape(n, 3)
        for b in bufs + [out]:
            b.destroy()
        gpu_s = float(np.median(times)) if times else None
        return res.astype(np.float64), gpu_s, float(np.median(walls))


def precision_study(gpu, size: int, offsets, repeats: int = 10, progress=None):
    """Per-pixel Phong lighting of the standard sphere in f32 and f64 against float64
    numpy, with the scene moved ``offset`` along (1, 1, 1)/sqrt(3).

    Variants: ``f32-world`` (world coordinates rounded to f32, as a float32 vertex
    buffer holds them), ``f32-camera`` (camera-relative: the eye subtracted in float64
    before the rounding, as the pipeline backend packs its buffers), ``f64-world``.
    Returns a list of records (levels are linear 8-bit levels)."""
    scene = sphere_scene(STANDARD_SUBDIVISIONS, size)
    P, N = _sphere_hits(scene, size)
    mats = lighting.MaterialArrays.table((scene.objects[0].material,))
    truth = lighting.shade(
        P, N, reference.view_vectors(scene, P), mats.take(np.zeros(len(P), int)),
        scene.lights,
    )  # fmt: skip
    truth_levels = color.quantize(truth)
    kernels = {"f32": PrecisionKernel(gpu, "f32")}
    if gpu.has("shader-f64"):
        kernels["f64"] = PrecisionKernel(gpu, "f64")
    axis = np.ones(3) / np.sqrt(3.0)
    out = []
    for offset in offsets:
        shift = offset * axis
        variants = {"f32-world": ("f32", P + shift, shift)}
        # Camera-relative: world minus the (shifted) eye, in float64, then rounded.
        eye = np.asarray(scene.camera.eye) + shift
        variants["f32-camera"] = ("f32", P + shift - eye, shift - eye)
        if "f64" in kernels:
            variants["f64-world"] = ("f64", P + shift, shift)
        for name, (prec, pts, sh) in variants.items():
            params = _precision_params(scene, sh, len(P))
            col, gpu_s, wall_s = kernels[prec](pts, N, params, repeats)
            d = np.abs(col - truth) * 255.0
            flips = np.any(color.quantize(col) != truth_levels, axis=-1)
            out.append(
                {
                    "offset": float(offset),
                    "variant": name,
                    "precision": prec,
                    "pixels": int(len(P)),
                    "max_levels": float(d.max()),
                    "rmse_levels": float(np.sqrt(np.mean(d * d))),
                    "p99_levels": float(np.percentile(d.max(-1), 99)),
                    "level_flip_fraction": float(flips.mean()),
                    "gpu_ms": None if gpu_s is None else 1e3 * gpu_s,
                    "wall_ms": 1e3 * wall_s,
                }
            )
        if progress is not None:
            progress.step(f"precision offset {offset:g}")
    return out


def precision_summary(records: list[dict]) -> list[str]:
    """Sentences on where f64 stops paying off, from :func:`precision_study`."""
    by = {}
    for r in records:
        by.setdefault(r["variant"], {})[r["offset"]] = r
    lines = []
    f32 = by.get("f32-world", {})
    f64 = by.get("f64-world", {})
    cam = by.get("f32-camera", {})
    if not f32:
        return lines
    offs = sorted(f32)
    ok = [o for o in offs if f32[o]["max_levels"] <= 1.0]
    bad = [o for o in offs if f32[o]["max_levels"] > 1.0]
    first_bad = bad[0] if bad else None
    if first_bad is None:
        lines.append(
            f"f32 in world coordinates stays within 1 linear 8-bit level of float64 "
            f"at every offset measured (up to {offs[-1]:g}): f64 does not pay off here."
        )
    else:
        last_ok = max([o for o in ok if o < first_bad], default=None)
        lines.append(
            f"f32 in world coordinates: max error {f32[first_bad]['max_levels']:.2f} "
            f"levels once the scene lies {first_bad:g} units from the origin"
            + (
                f" (within 1 level up to {last_ok:g}: "
                f"{f32[last_ok]['max_levels']:.3f} levels there)"
                if last_ok is not None
                else ""
            )
            + "."
        )
    if f64:
        worst = max(f64.values(), key=lambda r: r["max_levels"])
        flip32 = f32[offs[0]]["level_flip_fraction"]
        flip64 = f64[offs[0]]["level_flip_fraction"]
        lines.append(
            f"f64 stays within {worst['max_levels']:.2g} levels at every offset; "
            f"against the 8-bit output it pays off only where f32 exceeds a level, "
            f"and changes 8-bit levels on {100 * flip32:.3f} % (f32) vs "
            f"{100 * flip64:.3f} % (f64) of the pixels at offset {offs[0]:g} (values "
            "on a quantiser boundary)."
        )
        t32 = [r["gpu_ms"] for r in f32.values() if r["gpu_ms"] is not None]
        t64 = [r["gpu_ms"] for r in f64.values() if r["gpu_ms"] is not None]
        w32 = [r["wall_ms"] for r in f32.values()]
        w64 = [r["wall_ms"] for r in f64.values()]
        timed = (
            f"GPU pass f64 {np.median(t64):.3f} ms vs f32 {np.median(t32):.3f} ms "
            f"({np.median(t64) / np.median(t32):.2f}x); "
            if t32 and t64
            else ""
        )
        lines.append(
            f"Kernel time (median over offsets), {f32[offs[0]]['pixels']} pixels: "
            f"{timed}submit to done f64 {np.median(w64):.3f} ms vs f32 "
            f"{np.median(w32):.3f} ms."
        )
    if cam:
        worst = max(cam.values(), key=lambda r: r["max_levels"])
        lines.append(
            f"Camera-relative f32 (how the pipeline backend packs its buffers) stays "
            f"within {worst['max_levels']:.3f} levels at every offset: it removes the "
            f"need for f64 in the lighting."
        )
    return lines
