"""The study's error of a render against the exact surface.

The tessellated sphere is *inscribed* in the true one, so the coverage error is the
geometric error of the silhouette:

* **coverage** -- per-pixel covered area against ``analytic.render(samples=8)``
  (8 x 8 stratified rays a pixel), over the silhouette band
  (:func:`coverage_errors`). Supersampled renders (``spp`` =
  s x s: rendered at s W x s H) are box-filtered first, which puts their sub-samples
  at the truth's own stratified offsets.
* **shading** -- on pixels fully covered in both and away from the silhouette, against
  ``analytic.render(samples=s)``: the same sub-samples as the render, so sampling is
  not counted as shading error (:func:`shading_errors`).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from gpu_shading import color

from . import analytic
from .design import Point


def box_filter(a: np.ndarray, s: int) -> np.ndarray:
    """Average ``s x s`` blocks: ``[s H, s W, ...]`` -> float64 ``[H, W, ...]`` (how
    an image rendered at s x the size becomes s x s samples per pixel)."""
    if s == 1:
        return np.asarray(a, np.float64)
    H, W = a.shape[0] // s, a.shape[1] // s
    b = np.asarray(a, np.float64).reshape((H, s, W, s) + a.shape[2:])
    return b.mean(axis=(1, 3))


def interior_mask(coverage: np.ndarray) -> np.ndarray:
    """Pixels whose 3 x 3 neighbourhood is fully covered: bool [H, W] from
    ``coverage`` float [H, W] in [0, 1] (away from every silhouette)."""
    full = coverage >= 1.0
    out = np.zeros_like(full)
    if full.shape[0] < 3 or full.shape[1] < 3:
        return out
    inner = np.ones((full.shape[0] - 2, full.shape[1] - 2), bool)
    for dy in range(3):
        for dx in range(3):
            inner &= full[dy : dy + full.shape[0] - 2, dx : dx + full.shape[1] - 2]
    out[1:-1, 1:-1] = inner
    return out


def coverage_errors(coverage: np.ndarray, truth: np.ndarray) -> dict:
    """Silhouette error of a coverage image (float [H, W] in [0, 1]) against an area
    coverage ``truth`` (float [H, W]), over the band of pixels where either is
    partial or they differ: ``band_pixels``, ``area_error_px`` (sum |c - c_true|),
    ``mean_abs``, ``rmse``, ``max``."""
    d = np.abs(np.asarray(coverage, np.float64) - truth)
    partial = lambda c: (c > 0.0) & (c < 1.0)  # noqa: E731
    band = partial(truth) | partial(coverage) | (d > 0)
    n = int(band.sum())
    db = d[band]
    return {
        "band_pixels": n,
        "area_error_px": float(d.sum()),
        "mean_abs": float(db.mean()) if n else 0.0,
        "rmse": float(np.sqrt(np.mean(db * db))) if n else 0.0,
        "max": float(db.max()) if n else 0.0,
    }


def _lab(linear: np.ndarray) -> np.ndarray:
    return color.xyz_to_lab(color.rgb_to_xyz(np.clip(linear, 0.0, 1.0)))


def shading_errors(
    linear: np.ndarray, truth_linear: np.ndarray, mask: np.ndarray
) -> dict:
    """Errors of ``linear`` (float [H, W, 3]) against ``truth_linear`` on ``mask``
    (bool [H, W]): ``rmse`` / ``max`` / ``p99`` (of the per-pixel largest channel) in
    linear 8-bit levels, and CIEDE2000 (``delta_e_mean``, ``delta_e_p99``,
    ``delta_e_max``; 1 is about one just-noticeable difference); ``{"pixels": 0}`` on
    an empty mask."""
    n = int(mask.sum())
    if n == 0:
        return {"pixels": 0}
    a = np.asarray(linear, np.float64)[mask]
    b = np.asarray(truth_linear, np.float64)[mask]
    d = np.abs(a - b) * 255.0
    de = color.delta_e_2000(_lab(a), _lab(b))
    per_pixel = d.max(axis=-1)
    return {
        "pixels": n,
        "rmse": float(np.sqrt(np.mean(d * d))),
        "max": float(d.max()),
        "p99": float(np.percentile(per_pixel, 99)),
        "delta_e_mean": float(de.mean()),
        "delta_e_p99": float(np.percentile(de, 99)),
        "delta_e_max": float(de.max()),
    }


class Truth:
    """Analytic renders, cached by (object, model, size, samples): the truth does not
    depend on tessellation or shading mode. ``seconds``: what each took."""

    def __init__(self):
        self._cache: dict = {}
        self.seconds: dict[str, float] = {}

    def get(self, point: Point, samples: int) -> analytic.AnalyticResult:
        key = (point.object, point.model, point.size, samples)
        if key not in self._cache:
            t0 = time.perf_counter()
            # The truth's level is irrelevant (exact surface); any valid one will do.
            probe = dataclasses.replace(
                point, level=0 if point.object == "sphere" else (8, 4)
            )
            self._cache[key] = analytic.render(probe.scene(), samples)
            self.seconds["/".join(map(str, key))] = time.perf_counter() - t0
        return self._cache[key]


def evaluate(
    point: Point, linear: np.ndarray, coverage: np.ndarray, truth: Truth, samples: int
) -> dict:
    """Coverage and shading errors of a render at ``point.s`` x the point's size
    (``linear`` float [sH, sW, 3], ``coverage`` float [sH, sW]), box-filtered to the
    point's size; ``samples``: the truth's rays a pixel per axis for coverage."""
    s = point.s
    lin = box_filter(linear, s)
    cov = box_filter(coverage, s)
    t_cov = truth.get(point, samples)
    t_shade = truth.get(point, s) if s != samples else t_cov
    mask = interior_mask(t_cov.coverage) & (cov >= 1.0)
    return {
        "coverage": coverage_errors(cov, t_cov.coverage)
        | {"truth_samples": samples * samples},
        "shading": shading_errors(lin, t_shade.linear, mask) | {"truth_samples": s * s},
    }
