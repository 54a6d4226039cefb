"""Test support: compare a GPU render with the oracle and, on failure, leave the
evidence behind -- both images, a magnified difference image, the coverage mismatch
and the report -- in a temporary folder named in the assertion message."""

from __future__ import annotations

import re
import tempfile
from pathlib import Path

import numpy as np

from gpu_shading.compare import CompareReport, compare_images, difference_image
from gpu_shading.frame import RenderResult

from support.tolerances import TOLERANCES as TOL

#: Each pixel of the difference image becomes a MAGNIFY x MAGNIFY block.
MAGNIFY = 4
#: Grey level per LSB of difference in the difference image.
DIFF_GAIN = 64


def _png(path: Path, img: np.ndarray) -> None:
    import imageio.v3 as iio

    iio.imwrite(path, np.ascontiguousarray(img, dtype=np.uint8))


def write_artefacts(
    name: str, a: RenderResult, b: RenderResult, report: CompareReport
) -> Path:
    """Write ``a.png``, ``b.png``, ``diff.png`` (magnified, ``DIFF_GAIN`` grey levels
    per LSB; blue = not compared), ``coverage.png`` (red: only in a, green: only in b)
    and ``report.txt`` into a new temporary folder; returns it."""
    safe = re.sub(r"[^A-Za-z0-9_.-]+", "_", name)[:80]
    folder = Path(tempfile.mkdtemp(prefix=f"gpu-shading-{safe}-"))
    _png(folder / "a.png", a.image)
    _png(folder / "b.png", b.image)
    diff = difference_image(report, gain=DIFF_GAIN)
    _png(folder / "diff.png", np.kron(diff, np.ones((MAGNIFY, MAGNIFY, 1), np.uint8)))
    if a.gbuffer is not None and b.gbuffer is not None:
        cov = np.zeros(a.image.shape, np.uint8)
        cov[a.gbuffer.coverage & ~b.gbuffer.coverage] = (255, 0, 0)
        cov[b.gbuffer.coverage & ~a.gbuffer.coverage] = (0, 255, 0)
        _png(folder / "coverage.png", cov)
    (folder / "report.txt").write_text(report.summary() + "\n", encoding="utf-8")
    return folder


def check_against_oracle(
    name: str,
    result: RenderResult,
    oracle: RenderResult,
    edge_mask: np.ndarray,
    max_lsb: int = TOL["image_max_lsb"],
    max_fraction_over_1: float = TOL["image_over_1lsb_fraction"],
) -> CompareReport:
    """Assert that ``result`` matches ``oracle``: shading within ``max_lsb`` (linear
    8-bit levels), at most ``max_fraction_over_1`` of the common pixels more than 1 LSB
    off, and coverage / triangle-id mismatches only on knife-edge pixels."""
    report = compare_images(result, oracle, edge_mask=edge_mask)
    problems = []
    if report.max_abs > max_lsb:
        problems.append(f"max difference {report.max_abs} LSB > {max_lsb}")
    if report.fraction_over(1) > max_fraction_over_1:
        problems.append(
            f"{100 * report.fraction_over(1):.3f} % of pixels > 1 LSB "
            f"(allowed {100 * max_fraction_over_1:.3f} %)"
        )
    if report.coverage_mismatch_off_edge:
        problems.append(
            f"{report.coverage_mismatch_off_edge} coverage mismatches off the edges"
        )
    if report.triangle_mismatch_off_edge:
        problems.append(
            f"{report.triangle_mismatch_off_edge} triangle-id mismatches off the edges"
        )
    if problems:
        folder = write_artefacts(name, result, oracle, report)
        raise AssertionError(
            f"{name}: {'; '.join(problems)}. Images (a = GPU, b = oracle) in "
            f"{folder}\n{report.summary()}"
        )
    return report
