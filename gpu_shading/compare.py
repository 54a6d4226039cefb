"""Pixel-wise comparison of two renders: coverage apart from shading, error statistics,
and the mask of pixels whose centre lies on a raster-rule knife edge.

Two renders of the same scene can differ in two unrelated ways:

* **coverage** -- a pixel covered in one image only, or covered by a different
  triangle in each. Different rasterizers (lavapipe vs the oracle) snap and break
  fill-rule ties differently, so this may happen only where a pixel centre lies within
  about one sub-pixel step (1/256 px) of a triangle edge: :func:`edge_proximity_mask`
  computes those pixels from the oracle's exact integer edge functions.
* **shading** -- on pixels both cover with the same triangle, the colour differs by
  float32 arithmetic. Measured in 8-bit levels (LSB).

Levels are counted in one of two spaces:

* ``"linear8"`` (default for :class:`~gpu_shading.frame.RenderResult` inputs):
  ``color.quantize(linear)``, the 8-bit index that goes into the gamma LUT. This is
  where a float difference becomes an 8-bit difference; the sRGB LUT then stretches
  one index step into up to 13 output levels at the dark end (entry 1 -> 13), so a
  float32-vs-float64 flip of one index at a dark pixel would otherwise read as 13.
* ``"image"``: the 8-bit output image after the LUT (the only space a PNG file has).

>>> import numpy as np
>>> a = np.zeros((2, 2, 3), np.uint8); b = a.copy(); b[0, 0] = 3
>>> r = compare_images(a, b)
>>> r.max_abs, r.fraction_over(1), r.passes(3)
(3, 0.25, True)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import color
from .frame import SUBPIXEL, RenderResult, ScreenTriangles
from .mesh import prepare
from .raster import setup

#: Default knife-edge distance: one step of the oracle's 1/256 px sub-pixel grid.
EDGE_DISTANCE_PX = 1.0 / SUBPIXEL


# ----------------------------------------------------------------- knife-edge pixels


def edge_proximity_mask(
    tris: ScreenTriangles,
    width: int,
    height: int,
    distance_px: float = EDGE_DISTANCE_PX,
) -> np.ndarray:
    """Pixels whose centre lies within ``distance_px`` of an edge (the segment) of any
    of the oracle's screen triangles: ``bool [height, width]``.

    ``tris``: ``reference.setup(draw, scene)`` (clipped, snapped, int64 window
    coordinates in 1/256 px). The distance uses the exact integer edge function
    ``E = dX (p_y - Y_a) - dY (p_x - X_a)`` (int64, |E| < 2^48): the distance from the
    line is ``|E| / |AB|``; beyond the segment's ends, the distance to the nearer end.
    Candidates are the pixel centres in the 3 rows (or columns) nearest the edge at
    each column (row) it crosses, so the work grows with edge length, not area.
    """
    mask = np.zeros((height, width), dtype=bool)
    if len(tris.X) == 0:
        return mask
    # Every edge once: shared edges appear in two triangles.
    A = np.stack([tris.X, tris.Y], axis=-1)  # [T, 3, 2]
    a = A.reshape(-1, 2)
    b = A[:, [1, 2, 0]].reshape(-1, 2)
    a_first = (a[:, 0] < b[:, 0]) | ((a[:, 0] == b[:, 0]) & (a[:, 1] < b[:, 1]))
    lo = np.where(a_first[:, None], a, b)
    hi = np.where(a_first[:, None], b, a)
    edges = np.unique(np.concatenate([lo, hi], axis=1), axis=0)
    ax, ay, bx, by = (edges[:, k] for k in range(4))
    dX, dY = bx - ax, by - ay
    tol = distance_px * SUBPIXEL  # in sub-pixel units
    half = SUBPIXEL // 2
    out = []
    for major in (0, 1):  # 0: x-major edges (|dX| >= |dY|) step over columns
        sel = (np.abs(dX) >= np.abs(dY)) if major == 0 else (np.abs(dX) < np.abs(dY))
        if not sel.any():
            continue
        p0 = np.where(major == 0, ax, ay)[sel]
        p1 = np.where(major == 0, bx, by)[sel]
        q0 = np.where(major == 0, ay, ax)[sel]
        q1 = np.where(major == 0, by, bx)[sel]
        lo_m, hi_m = np.minimum(p0, p1), np.maximum(p0, p1)
        # Pixel indices along the major axis whose centres are within tol of the span.
        i0 = np.floor((lo_m - tol - half) / SUBPIXEL).astype(np.int64)
        i1 = np.ceil((hi_m + tol - half) / SUBPIXEL).astype(np.int64)
        n = i1 - i0 + 1
        edge = np.repeat(np.arange(len(p0)), n)
        i = np.repeat(i0, n) + (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n))
        c = i * SUBPIXEL + half  # centre coordinate along the major axis
        span = p1 - p0
        t = np.clip((c - p0[edge]) / np.where(span == 0, 1, span)[edge], 0.0, 1.0)
        q = q0[edge] + t * (q1 - q0)[edge]  # the edge's minor coordinate there
        j_mid = np.floor((q - half) / SUBPIXEL + 0.5).astype(np.int64)
        for dj in (-1, 0, 1):
            j = j_mid + dj
            if major == 0:
                out.append((np.flatnonzero(sel)[edge], i, j))
            else:
                out.append((np.flatnonzero(sel)[edge], j, i))
    e = np.concatenate([o[0] for o in out])
    px = np.concatenate([o[1] for o in out])
    py = np.concatenate([o[2] for o in out])
    ok = (px >= 0) & (px < width) & (py >= 0) & (py < height)
    e, px, py = e[ok], px[ok], py[ok]
    PX, PY = px * SUBPIXEL + half, py * SUBPIXEL + half
    ex, ey = dX[e], dY[e]
    E = ex * (PY - ay[e]) - ey * (PX - ax[e])  # exact int64
    len2 = ex * ex + ey * ey  # exact int64 (< 2^48)
    along = ex * (PX - ax[e]) + ey * (PY - ay[e])  # exact int64
    d_line = np.abs(E) / np.sqrt(np.maximum(len2, 1))
    d_a = np.hypot(PX - ax[e], PY - ay[e])
    d_b = np.hypot(PX - bx[e], PY - by[e])
    dist = np.where(along < 0, d_a, np.where(along > len2, d_b, d_line))
    near = dist <= tol
    mask[py[near], px[near]] = True
    return mask


def oracle_edge_mask(scene, draw=None, distance_px: float = EDGE_DISTANCE_PX):
    """:func:`edge_proximity_mask` for a scene, set up the oracle's way
    (``raster.setup``): ``bool [H, W]``."""
    draw = draw if draw is not None else prepare(scene)
    tris = setup(draw, scene)
    return edge_proximity_mask(
        tris, scene.output.width, scene.output.height, distance_px
    )


# ----------------------------------------------------------------- the report


def _delta_e_functions():
    """``(rgb_to_xyz, xyz_to_lab, delta_e_2000)`` from gpu_shading.color, or None
    while that module does not provide them."""
    names = ("rgb_to_xyz", "xyz_to_lab", "delta_e_2000")
    if all(hasattr(color, n) for n in names):
        return tuple(getattr(color, n) for n in names)
    return None


@dataclass(frozen=True)
class CompareReport:
    """What :func:`compare_images` found. Level counts are 8-bit levels in ``space``.

    ``diff``: int16 [H, W], the largest channel difference per compared pixel (-1
    where a pixel was not compared); ``histogram``: int64 [256], how many compared
    pixels differ by each number of levels.
    """

    shape: tuple[int, int]
    space: str
    compared: int
    max_abs: int
    rmse: float
    psnr: float
    histogram: np.ndarray
    diff: np.ndarray
    coverage_a: int | None = None
    coverage_b: int | None = None
    coverage_mismatch: int = 0
    coverage_mismatch_off_edge: int | None = None
    triangle_mismatch: int | None = None
    triangle_mismatch_off_edge: int | None = None
    mean_delta_e: float | None = None
    max_delta_e: float | None = None
    notes: tuple[str, ...] = field(default=())

    def fraction_over(self, tol_lsb: int) -> float:
        """Fraction of the compared pixels that differ by more than ``tol_lsb``."""
        if self.compared == 0:
            return 0.0
        return float(self.histogram[tol_lsb + 1 :].sum()) / self.compared

    def passes(
        self,
        tol_lsb: int,
        max_fraction_over: float = 1.0,
        fraction_tol_lsb: int | None = None,
    ) -> bool:
        """True when no compared pixel differs by more than ``tol_lsb``, at most
        ``max_fraction_over`` of them by more than ``fraction_tol_lsb`` (default
        ``tol_lsb``), and no coverage/triangle mismatch lies off the knife edges
        (any mismatch counts when no edge mask was given)."""
        if self.max_abs > tol_lsb:
            return False
        ftol = tol_lsb if fraction_tol_lsb is None else fraction_tol_lsb
        if self.fraction_over(ftol) > max_fraction_over:
            return False
        return self.unexplained_mismatches == 0

    @property
    def unexplained_mismatches(self) -> int:
        """Coverage and triangle-id mismatches not explained by a knife edge."""
        cov = (
            self.coverage_mismatch
            if self.coverage_mismatch_off_edge is None
            else self.coverage_mismatch_off_edge
        )
        tri = self.triangle_mismatch or 0
        if self.triangle_mismatch_off_edge is not None:
            tri = self.triangle_mismatch_off_edge
        return int(cov + tri)

    def percentile(self, q: float) -> int:
        """The ``q``-th percentile (0-100) of the per-pixel difference, in levels."""
        if self.compared == 0:
            return 0
        cum = np.cumsum(self.histogram)
        return int(np.searchsorted(cum, q / 100.0 * self.compared))

    def write_diff(self, path, gain: int = 32) -> Path:
        """Write :func:`difference_image` (``gain`` grey levels per LSB) as a PNG
        (``gpu-shading compare --diff``); returns the path."""
        import imageio.v3 as iio

        path = Path(path)
        iio.imwrite(path, difference_image(self, gain))
        return path

    def summary(self) -> str:
        H, W = self.shape
        lines = [
            f"compared {self.compared} of {H * W} pixels ({W}x{H}), "
            f"levels: {self.space}"
        ]
        if self.coverage_a is not None:
            cov = f"coverage: {self.coverage_a} vs {self.coverage_b} pixels, "
            cov += f"{self.coverage_mismatch} covered in one image only"
            if self.coverage_mismatch_off_edge is not None:
                cov += f" ({self.coverage_mismatch_off_edge} off the knife edges)"
            lines.append(cov)
        if self.triangle_mismatch is not None:
            tri = f"triangle id: {self.triangle_mismatch} pixels differ"
            if self.triangle_mismatch_off_edge is not None:
                tri += f" ({self.triangle_mismatch_off_edge} off the knife edges)"
            lines.append(tri)
        lines.append(
            f"shading: max {self.max_abs} LSB, p99.9 {self.percentile(99.9)} LSB, "
            f"RMSE {self.rmse:.4f} LSB, PSNR {self.psnr:.2f} dB, "
            f"> 1 LSB: {100 * self.fraction_over(1):.3f} %"
        )
        nz = np.flatnonzero(self.histogram)
        hist = ", ".join(f"{k}: {self.histogram[k]}" for k in nz[:12])
        lines.append(f"histogram (levels: pixels): {hist or 'empty'}")
        if self.mean_delta_e is not None:
            lines.append(
                f"CIEDE2000: mean {self.mean_delta_e:.4f}, max {self.max_delta_e:.4f}"
            )
        lines.extend(self.notes)
        return "\n".join(lines)


def _levels(x, space: str) -> np.ndarray:
    """int16 [H, W, 3] levels of an image or render in ``space``."""
    if isinstance(x, RenderResult):
        if space == "image":
            return x.image.astype(np.int16)
        return color.quantize(x.linear).astype(np.int16)
    a = np.asarray(x)
    if a.ndim == 3 and a.shape[-1] == 4:
        a = a[..., :3]
    if a.ndim != 3 or a.shape[-1] != 3:
        raise ValueError(f"image shape {a.shape}: must be [H, W, 3] (or 4 channels)")
    if a.dtype == np.uint8:
        return a.astype(np.int16)
    if np.issubdtype(a.dtype, np.floating):
        return color.quantize(a).astype(np.int16)
    raise ValueError(f"image dtype {a.dtype}: must be uint8 or float")


def _linear(x) -> np.ndarray:
    """Linear RGB float64 [H, W, 3] for Delta E (8-bit arrays are taken as sRGB)."""
    if isinstance(x, RenderResult):
        return np.asarray(x.linear, np.float64)
    a = np.asarray(x)[..., :3]
    if a.dtype == np.uint8:
        return color.srgb_to_linear(a / 255.0)
    return np.asarray(a, np.float64)


def ids_comparable(cov_a, tid_a, cov_b, tid_b) -> bool:
    """Whether two renders' triangle ids can be compared: both have an id on every
    pixel they cover (a pipeline render without ``primitive-index`` has -1
    everywhere). ``cov_*``: bool [H, W] coverage; ``tid_*``: int [H, W] ids."""
    return bool((tid_a[cov_a] >= 0).all() and (tid_b[cov_b] >= 0).all())


def compare_images(
    a: RenderResult | np.ndarray,
    b: RenderResult | np.ndarray,
    *,
    space: str | None = None,
    edge_mask: np.ndarray | None = None,
) -> CompareReport:
    """Compare two renders or images pixel by pixel.

    ``a``, ``b``: :class:`~gpu_shading.frame.RenderResult` or arrays ``uint8
    [H, W, 3|4]`` (8-bit images) or float ``[H, W, 3]`` (linear). ``space``:
    ``"linear8"`` or ``"image"`` (default: linear8 when both are RenderResults).
    ``edge_mask``: bool ``[H, W]`` of knife-edge pixels (:func:`oracle_edge_mask`);
    mismatches there are counted apart.

    When both carry a G-buffer, coverage mismatches (covered in one only) and
    triangle-id mismatches (where both have ids) are reported apart, and shading is
    compared on the pixels both cover with the same triangle; otherwise on all pixels.
    """
    both_results = isinstance(a, RenderResult) and isinstance(b, RenderResult)
    space = space or ("linear8" if both_results else "image")
    if space not in ("linear8", "image"):
        raise ValueError(f"space = {space!r}: must be 'linear8' or 'image'")
    la, lb = _levels(a, space), _levels(b, space)
    if la.shape != lb.shape:
        raise ValueError(f"image shapes differ: {la.shape[:2]} vs {lb.shape[:2]}")
    H, W = la.shape[:2]
    if edge_mask is not None and edge_mask.shape != (H, W):
        raise ValueError(f"edge_mask shape {edge_mask.shape}: must be {(H, W)}")
    ga = a.gbuffer if isinstance(a, RenderResult) else None
    gb = b.gbuffer if isinstance(b, RenderResult) else None
    compared = np.ones((H, W), dtype=bool)
    extra: dict = {}
    notes = []
    if ga is not None and gb is not None:
        ca, cb = ga.coverage, gb.coverage
        mismatch = ca != cb
        compared = ca & cb
        extra.update(
            coverage_a=int(ca.sum()),
            coverage_b=int(cb.sum()),
            coverage_mismatch=int(mismatch.sum()),
        )
        if edge_mask is not None:
            extra["coverage_mismatch_off_edge"] = int((mismatch & ~edge_mask).sum())
        if ids_comparable(ca, ga.triangle_id, cb, gb.triangle_id):
            tri = compared & (ga.triangle_id != gb.triangle_id)
            extra["triangle_mismatch"] = int(tri.sum())
            if edge_mask is not None:
                extra["triangle_mismatch_off_edge"] = int((tri & ~edge_mask).sum())
            compared = compared & ~tri
        else:
            notes.append("triangle id: not available in both renders")
    d = np.abs(la - lb).max(axis=-1)
    dc = d[compared]
    n = int(compared.sum())
    hist = np.bincount(dc.ravel(), minlength=256).astype(np.int64)[:256]
    err = (la - lb)[compared].astype(np.float64)
    rmse = float(np.sqrt(np.mean(err * err))) if n else 0.0
    psnr = float("inf") if rmse == 0.0 else float(20.0 * np.log10(255.0 / rmse))
    fns = _delta_e_functions()
    if fns is not None and n:
        rgb_to_xyz, xyz_to_lab, delta_e_2000 = fns
        lab_a = xyz_to_lab(rgb_to_xyz(_linear(a)[compared]))
        lab_b = xyz_to_lab(rgb_to_xyz(_linear(b)[compared]))
        de = delta_e_2000(lab_a, lab_b)
        extra.update(mean_delta_e=float(np.mean(de)), max_delta_e=float(np.max(de)))
    diff = np.where(compared, d, -1).astype(np.int16)
    return CompareReport(
        shape=(H, W),
        space=space,
        compared=n,
        max_abs=int(dc.max()) if n else 0,
        rmse=rmse,
        psnr=psnr,
        histogram=hist,
        diff=diff,
        notes=tuple(notes),
        **extra,
    )


def load_image(path: str | Path) -> np.ndarray:
    """A PNG (``uint8 [H, W, 3|4]``) or ``.npy`` file (uint8 or linear float)."""
    path = Path(path)
    if path.suffix.lower() == ".npy":
        return np.load(path)
    import imageio.v3 as iio

    img = np.asarray(iio.imread(path))
    if img.ndim == 2:  # greyscale
        img = np.repeat(img[..., None], 3, axis=-1)
    if img.dtype != np.uint8:
        raise ValueError(f"{path}: {img.dtype} PNG: only 8-bit images are compared")
    return img


def compare_files(path_a: str | Path, path_b: str | Path) -> CompareReport:
    """Compare two image files (PNG or .npy) -- ``gpu-shading compare A B``.

    Levels are those of the files themselves (``space="image"`` for 8-bit files;
    float .npy arrays are quantised as linear values).
    """
    a, b = load_image(path_a), load_image(path_b)
    space = "image" if a.dtype == np.uint8 and b.dtype == np.uint8 else "linear8"
    if space == "linear8":
        a, b = _as_float(a), _as_float(b)
    return compare_images(a, b, space=space)


def _as_float(a: np.ndarray) -> np.ndarray:
    """8-bit images as linear floats (sRGB-decoded), for comparison with a float one."""
    if a.dtype == np.uint8:
        return color.srgb_to_linear(a[..., :3] / 255.0)
    return a


def difference_image(report: CompareReport, gain: int = 32) -> np.ndarray:
    """A magnified difference image ``uint8 [H, W, 3]``: grey level ``gain`` x the
    per-pixel difference (saturating), pixels not compared in blue."""
    d = report.diff
    grey = np.clip(d.astype(np.int32) * gain, 0, 255).astype(np.uint8)
    out = np.repeat(grey[..., None], 3, axis=-1)
    out[d < 0] = (0, 0, 96)
    return out


__all__ = [
    "EDGE_DISTANCE_PX",
    "CompareReport",
    "compare_files",
    "compare_images",
    "difference_image",
    "edge_proximity_mask",
    "ids_comparable",
    "load_image",
    "oracle_edge_mask",
]
