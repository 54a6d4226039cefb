"""The study's error of a render against the exact surface.

The tessellated sphere is *inscribed* in the true one, so the coverage error is the
geometric error of the silhouette:

* **coverage** -- per-pixel covered area against ``analytic.render(samples=8)``
  (8 x 8 stratified rays a pixel), over the silhouette band
  (:func:`gpu_shading.compare.coverage_errors`). Supersampled renders (``spp`` =
  s x s: rendered at s W x s H) are box-filtered first, which puts their sub-samples
  at the truth's own stratified offsets.
* **shading** -- on pixels fully covered in both and away from the silhouette, against
  ``analytic.render(samples=s)``: the same sub-samples as the render, so sampling is
  not counted as shading error (:func:`gpu_shading.compare.shading_errors`).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from ..compare import box_filter, coverage_errors, interior_mask, shading_errors
from . import analytic
from .design import Point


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
