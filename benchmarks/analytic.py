"""Ground truth for exact geometry: per-pixel ray casting of spheres and tori (float64).

The tessellated renders approximate a smooth surface; this module renders the surface
itself, with the same camera, lights, material and lighting formulas
(:func:`gpu_shading.lighting.shade`), so that the accuracy study can separate the
error of tessellation and interpolation from everything else.

* Sphere (``icosphere`` / ``uv_sphere`` primitives): ``|o + t d|^2 = r^2``, the nearer
  root of the quadratic, normal ``p / r``.
* Torus (``torus`` primitive, axis z in model space):
  ``(|p|^2 + R^2 - r^2)^2 = 4 R^2 (x^2 + y^2)``. The ray gives a quartic in t whose
  roots are the eigenvalues of its companion matrix (vectorised over pixels with
  ``numpy.linalg.eigvals``), polished by two Newton steps; the normal is the gradient
  ``4 (|p|^2 + R^2 - r^2) p - 8 R^2 (x, y, 0)``.

Rays are cast in model space (the object's inverse transform), normals return through
the inverse transpose. ``samples`` > 1 casts ``samples x samples`` stratified rays per
pixel and box-filters them: the per-pixel *area* coverage and the area-averaged colour
that silhouette anti-aliasing converges to.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gpu_shading import camera, lighting
from gpu_shading.backends.reference import view_vectors
from gpu_shading.errors import SceneError
from gpu_shading.scene import Scene

SPHERES = ("icosphere", "uv_sphere")


@dataclass(frozen=True)
class AnalyticResult:
    """linear: float64 [H, W, 3] (area-averaged over the samples, background
    included); coverage: float64 [H, W] covered fraction of each pixel; center_hit:
    bool [H, W] whether the ray through the pixel centre hits (samples=1: the same as
    coverage > 0); triangle-free, so there is no G-buffer."""

    linear: np.ndarray
    coverage: np.ndarray
    center_hit: np.ndarray


def _sphere(o, d, r):
    a = np.sum(d * d, -1)
    b = np.sum(o * d, -1)
    c = np.sum(o * o, -1) - r * r
    disc = b * b - a * c
    hit = disc >= 0
    sq = np.sqrt(np.where(hit, disc, 0.0))
    t0 = (-b - sq) / a
    t1 = (-b + sq) / a
    t = np.where(t0 > 0, t0, t1)
    hit &= t > 0
    p = o + t[..., None] * d
    return hit, np.where(hit, t, np.inf), p / r


def _torus(o, d, R, r):
    G = np.sum(d * d, -1)
    Hh = 2.0 * np.sum(o * d, -1)
    I_ = np.sum(o * o, -1) + R * R - r * r
    k = 4.0 * R * R
    a4 = G * G
    a3 = 2.0 * G * Hh
    a2 = Hh * Hh + 2.0 * G * I_ - k * (d[..., 0] ** 2 + d[..., 1] ** 2)
    a1 = 2.0 * Hh * I_ - 2.0 * k * (o[..., 0] * d[..., 0] + o[..., 1] * d[..., 1])
    a0 = I_ * I_ - k * (o[..., 0] ** 2 + o[..., 1] ** 2)
    shape = a4.shape
    n = a4.size
    comp = np.zeros((n, 4, 4))
    comp[:, 1, 0] = comp[:, 2, 1] = comp[:, 3, 2] = 1.0
    coeffs = np.stack([a3, a2, a1, a0], -1).reshape(n, 4) / a4.reshape(n, 1)
    comp[:, 0, :] = -coeffs
    roots = np.linalg.eigvals(comp)
    real = np.abs(roots.imag) <= 1e-6 * (1.0 + np.abs(roots.real))
    t = np.where(real & (roots.real > 1e-9), roots.real, np.inf).min(axis=1)
    t = t.reshape(shape)
    hit = np.isfinite(t)
    tt = np.where(hit, t, 0.0)
    for _ in range(2):  # Newton polish of the (possibly eigen-solver-rounded) root
        f = (((a4 * tt + a3) * tt + a2) * tt + a1) * tt + a0
        df = ((4 * a4 * tt + 3 * a3) * tt + 2 * a2) * tt + a1
        step = np.where(np.abs(df) > 1e-300, f / np.where(df == 0, 1.0, df), 0.0)
        tt = np.where(hit & (np.abs(step) < 1e-3), tt - step, tt)
    p = o + tt[..., None] * d
    s = np.sum(p * p, -1)[..., None] + R * R - r * r
    grad = 4.0 * s * p - 8.0 * R * R * np.concatenate(
        [p[..., :2], np.zeros_like(p[..., :1])], -1
    )
    return hit, np.where(hit, tt, np.inf), grad


def _trace(scene: Scene, x: np.ndarray, y: np.ndarray):
    """Nearest hit of every object: (hit, P world, N world, object index)."""
    W, H = scene.output.width, scene.output.height
    o_w, d_w = camera.pixel_rays(scene.camera, W, H, x, y)
    best_t = np.full(x.shape, np.inf)
    P = np.zeros(x.shape + (3,))
    N = np.zeros(x.shape + (3,))
    obj_idx = np.zeros(x.shape, np.int64)
    for i, obj in enumerate(scene.objects):
        m = obj.world_from_model()
        model_from_world = np.linalg.inv(m)
        o = o_w @ model_from_world[:3, :3].T + model_from_world[:3, 3]
        d = d_w @ model_from_world[:3, :3].T  # not unit: t stays the world distance
        kind = obj.mesh.kind
        if kind in SPHERES:
            hit, t, n_model = _sphere(o, d, obj.mesh.get("radius"))
        elif kind == "torus":
            hit, t, n_model = _torus(
                o, d, obj.mesh.get("major_radius"), obj.mesh.get("minor_radius")
            )
        else:
            raise SceneError(
                f"{scene.source}: objects[{i}].mesh.primitive = {kind!r}: "
                "the analytic renderer knows only spheres and tori"
            )
        closer = hit & (t < best_t)
        best_t = np.where(closer, t, best_t)
        n_world = lighting.safe_normalize(n_model @ model_from_world[:3, :3])
        t_hit = np.where(hit, t, 0.0)
        P = np.where(closer[..., None], o_w + t_hit[..., None] * d_w, P)
        N = np.where(closer[..., None], n_world, N)
        obj_idx = np.where(closer, i, obj_idx)
    return np.isfinite(best_t), P, N, obj_idx


def render(scene: Scene, samples: int = 1) -> AnalyticResult:
    """Ray-cast the scene's spheres and tori; ``samples`` x ``samples`` rays a pixel."""
    if samples < 1:
        raise SceneError(f"samples = {samples}: must be >= 1")
    W, H = scene.output.width, scene.output.height
    mats = lighting.MaterialArrays.table(tuple(o.material for o in scene.objects))
    bg = np.clip(np.asarray(scene.output.background, np.float64), 0.0, 1.0)
    acc = np.zeros((H, W, 3))
    cov = np.zeros((H, W))
    offsets = (np.arange(samples) + 0.5) / samples
    yy, xx = np.mgrid[0:H, 0:W].astype(np.float64)
    rows = max(1, (1 << 18) // W)  # bound the eigen-solver's batch
    for sy in offsets:
        for sx in offsets:
            for r0 in range(0, H, rows):
                sl = slice(r0, min(H, r0 + rows))
                hit, P, N, idx = _trace(scene, xx[sl] + sx, yy[sl] + sy)
                col = lighting.shade(
                    P, N, view_vectors(scene, P), mats.take(idx), scene.lights
                )
                acc[sl] += np.where(hit[..., None], col, bg)
                cov[sl] += hit
    n = samples * samples
    center_hit, *_ = _trace(scene, xx + 0.5, yy + 0.5)
    return AnalyticResult(linear=acc / n, coverage=cov / n, center_hit=center_hit)
