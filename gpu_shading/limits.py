"""Budgets and number ranges: what is refused up front, and why.

Three kinds of limit, all checked when a scene is loaded or before a render starts,
never half-way through one:

* **float32 range.** The GPU backends compute in float32; the oracle in float64. A
  value that overflows (``|x| > 3.4e38``) or flushes to zero (``|x| < 1.2e-38``) in
  float32 would make the GPU images differ from the oracle's. The shaders also form
  products of two scene values (``I_l * k_d``, squared distances), so every scene
  number must be 0 or have a magnitude in ``[GPU_MIN, GPU_MAX] = [1e-18, 1e18]``: any
  product of two such numbers is a normal float32. World-space mesh coordinates must
  satisfy ``|x| <= GPU_MAX``; smaller coordinates that flush to zero in float32 move a
  vertex by less than 1.2e-38 and are accepted.
* **Triangles: what the machine holds.** Primitive parameters are turned into a
  triangle count before any mesh is built (:func:`primitive_triangles`), and a mesh
  file's count is known as soon as it is read; a count whose preparation would need
  more memory than the host has available (:data:`HOST_BYTES_PER_TRIANGLE` each,
  measured at the peak of loading, normals with crease splitting and the GPU upload)
  is refused with both figures, before the work starts (:func:`check_triangles`).
  The GPU backends then check their buffers against the adapter's limits (the compute
  backend splits the geometry into chunks that fit a binding). The float64 oracle
  keeps a budget of its own, :data:`MAX_REFERENCE_TRIANGLES` (it is an oracle: its
  time and memory grow with every pixel of every triangle).
* **Reference output size.** The float64 oracle keeps several per-pixel arrays:
  :data:`MAX_REFERENCE_PIXELS` bounds its time and memory.
"""

from __future__ import annotations

import math
import os

import numpy as np

from . import primitives
from .camera import clip_from_world, view_from_world
from .errors import SceneError

#: Smallest and largest non-zero magnitude accepted for a scene number (see above).
GPU_MIN = 1e-18
GPU_MAX = 1e18

#: Triangles per scene on the reference backend, all objects together: 2M keep its
#: worst case (crease splitting included) well inside a minute on a 2-core machine
#: (docs/performance.md, "Figures behind the code"). The GPU backends take any count
#: the host's memory and the adapter's buffers hold.
MAX_REFERENCE_TRIANGLES = 2_000_000

#: Host memory per triangle at the peak of loading a mesh file, its normals (crease
#: splitting included) and the GPU upload (on lavapipe the GPU's buffers are host
#: memory too): the most `python -m benchmarks --large` measured from 4.4M triangles
#: up, with a margin (docs/performance.md, "Large meshes").
HOST_BYTES_PER_TRIANGLE = 450

#: Triangle indices are 32-bit on the GPU (u32 index and triangle-id buffers).
MAX_TRIANGLES = 2**32 - 2


def available_memory() -> int | None:
    """Bytes of host memory available to a new allocation (Linux: MemAvailable of
    /proc/meminfo; elsewhere the free physical pages), or None when unknown."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


#: Output pixels on the reference backend: 4096x4096 keeps its time in seconds and its
#: memory in a few GB; 8192x8192 would need about four times that (docs/performance.md,
#: "Figures behind the code").
MAX_REFERENCE_PIXELS = 4096 * 4096


def gpu_range_problem(x: float) -> str | None:
    """Why ``x`` cannot be used by the float32 GPU backends, or None when it can."""
    if x == 0.0 or (GPU_MIN <= abs(x) <= GPU_MAX):
        return None
    return (
        f"outside the float32 range the GPU backends compute in "
        f"(0 or {GPU_MIN:g} <= |x| <= {GPU_MAX:g})"
    )


def primitive_triangles(kind: str, params: dict) -> int:
    """Triangle count of a primitive from its parameters (before building it; 0 for
    a mesh that is not a primitive)."""
    if kind not in primitives.PARAMS:
        return 0
    return primitives.triangle_count(kind, params)


#: Counts below this are not checked against the host's memory (reading it costs a
#: system call; 1M triangles need ~0.7 GB).
MEMORY_CHECK_FROM = 1_000_000


def check_triangles(total: int, where: str, what: str) -> None:
    """Refuse ``total`` triangles the host cannot prepare: more than
    :data:`MAX_TRIANGLES`, or more than the available memory holds at
    :data:`HOST_BYTES_PER_TRIANGLE` each (both figures in the message)."""
    if total > MAX_TRIANGLES:
        raise SceneError(
            f"{where}: {what} makes {total:,} triangles; the GPU's 32-bit indices "
            f"hold {MAX_TRIANGLES:,} (gpu_shading.limits.MAX_TRIANGLES)"
        )
    if total < MEMORY_CHECK_FROM:
        return
    need = total * HOST_BYTES_PER_TRIANGLE
    have = available_memory()
    if have is not None and need > have:
        raise SceneError(
            f"{where}: {what} makes {total:,} triangles; preparing them needs about "
            f"{need / 2**30:.1f} GiB of memory ({HOST_BYTES_PER_TRIANGLE} bytes per "
            f"triangle, gpu_shading.limits.HOST_BYTES_PER_TRIANGLE) and "
            f"{have / 2**30:.1f} GiB are available"
        )


def check_reference_triangles(total: int, where: str) -> None:
    """Refuse more than :data:`MAX_REFERENCE_TRIANGLES` on the reference backend."""
    if total > MAX_REFERENCE_TRIANGLES:
        raise SceneError(
            f"{where}: {total:,} triangles; the reference backend (the float64 "
            f"oracle) renders at most {MAX_REFERENCE_TRIANGLES:,} "
            "(gpu_shading.limits.MAX_REFERENCE_TRIANGLES): use --backend compute or "
            "--backend pipeline, which take what the machine holds"
        )


def check_output(width: int, height: int, backend: str, where: str = "") -> None:
    """Refuse an output the backend cannot produce in reasonable time or memory."""
    prefix = f"{where}: " if where else ""
    if backend == "reference" and width * height > MAX_REFERENCE_PIXELS:
        side = math.isqrt(MAX_REFERENCE_PIXELS)
        raise SceneError(
            f"{prefix}output.size = [{width}, {height}]: {width * height:,} pixels; "
            f"the reference backend renders at most {MAX_REFERENCE_PIXELS:,} "
            f"({side}x{side}); use --backend pipeline or compute for larger images"
        )


#: Clipping precision (see :func:`check_clip_precision`): a triangle that crosses the
#: near or far plane may reach this far from the eye, in units of ``far`` and ``near``.
CLIP_REACH_FAR = 1e3
CLIP_REACH_NEAR = 1e6


def check_clip_precision(positions, faces, cam, where: str) -> None:
    """Refuse triangles too large to be clipped in float32.

    The GPU backends clip a triangle crossing the near or far plane in float32 clip
    space; the new vertex is off by about ``D * 2^-24``, where ``D`` is the distance
    of the triangle's vertices from the eye. Measured on lavapipe with a ground plane
    seen at a grazing angle (48x48, more than 2 pixels off by more than 3 levels):
    the pipeline and compute images leave the oracle's from ``D`` ~ 7e6 ``near`` or
    ~2e4 ``far``, whichever is smaller (a plane of size 1e8 at near 0.1, far 100
    vanishes). Such a triangle is refused when ``D > min(1e3 far, 1e6 near)``, a
    margin of at least 7 below every failure measured. Triangles that cross neither
    plane are not clipped there and have no such limit (a 2e6 triangle facing the
    camera renders alike on every backend).

    positions: float64 [n, 3] world space; faces: int64 [m, 3].
    """
    if len(faces) == 0:
        return
    view = view_from_world(cam)
    depth = -(positions @ view[2, :3] + view[2, 3])  # distance in front of the eye
    if len(depth) and depth.min() > cam.near and depth.max() < cam.far:
        return  # every vertex between near and far: no face crosses either plane
    d = depth[faces]
    lo, hi = d.min(axis=1), d.max(axis=1)
    crosses = ((lo < cam.near) & (hi > cam.near)) | ((lo < cam.far) & (hi > cam.far))
    if not crosses.any():
        return
    reach = min(CLIP_REACH_FAR * cam.far, CLIP_REACH_NEAR * cam.near)
    dist = np.linalg.norm(positions - np.asarray(cam.eye), axis=1)[faces].max(axis=1)
    bad = crosses & (dist > reach)
    if bad.any():
        f = int(np.argmax(bad))
        raise SceneError(
            f"{where}: faces[{f}] reaches {dist[f]:.3g} from the eye and crosses the "
            f"{'near' if lo[f] < cam.near < hi[f] else 'far'} plane; float32 "
            f"clipping is exact enough up to min(1e3 far, 1e6 near) = {reach:.3g} "
            "(camera.near, camera.far): cut the mesh smaller, or move near/far"
        )


#: Pixel tests of the reference rasterizer (the sum of the triangles' screen bounding
#: boxes): about half a minute on a 2-core machine (docs/performance.md, "Figures behind
#: the code"); one screen-filling triangle repeated 2,000,000 times needs ~1e9 even at
#: 48x36.
MAX_REFERENCE_RASTER = 100_000_000


def reference_raster_estimate(draw, scene) -> int:
    """Pixel tests the reference backend will make: per triangle, its screen bounding
    box clipped to the viewport (the whole viewport when a vertex is behind the eye,
    0 when the triangle is outside one frustum plane). float64, vectorised."""
    if draw.n_faces == 0:
        return 0
    W, H = scene.output.width, scene.output.height
    m = clip_from_world(scene.camera, W, H)
    clip = draw.positions @ m[:, :3].T + m[:, 3]  # [N, 4]
    c = clip[draw.faces]  # [M, 3, 4]
    x, y, z, w = c[..., 0], c[..., 1], c[..., 2], c[..., 3]
    outside = ((x > w).all(1) | (x < -w).all(1) | (y > w).all(1) | (y < -w).all(1)) | (
        (z < 0).all(1) | (z > w).all(1)
    )
    behind = (w <= 0).any(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        sx = (x / w + 1) * (W / 2)
        sy = (1 - y / w) * (H / 2)
    nx = np.clip(np.ceil(sx.max(1)) - np.floor(sx.min(1)), 0, W)
    ny = np.clip(np.ceil(sy.max(1)) - np.floor(sy.min(1)), 0, H)
    area = np.where(behind, W * H, np.nan_to_num(nx * ny, nan=W * H))
    return int(np.where(outside, 0, area).sum())


def check_reference_work(draw, scene) -> None:
    """Refuse a reference render above :data:`MAX_REFERENCE_TRIANGLES` triangles or
    :data:`MAX_REFERENCE_RASTER` pixel tests."""
    check_reference_triangles(draw.n_faces, scene.source)
    n = reference_raster_estimate(draw, scene)
    if n > MAX_REFERENCE_RASTER:
        raise SceneError(
            f"{scene.source}: the reference backend would test ~{n:,} pixels "
            f"({draw.n_faces:,} triangles' screen bounding boxes at "
            f"{scene.output.width}x{scene.output.height}); the limit is "
            f"{MAX_REFERENCE_RASTER:,} (~30 s): use a GPU backend or a smaller size"
        )
