"""gpu_shading.compare: statistics on known images, coverage kept apart from shading,
the knife-edge mask against brute force, file comparison, failure artefacts."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from gpu_shading import color, compare
from gpu_shading.frame import SUBPIXEL, GBuffer, RenderResult, ScreenTriangles

from support.imagecheck import check_against_oracle


def _result(linear, coverage=None, tri=None) -> RenderResult:
    linear = np.asarray(linear, np.float64)
    H, W = linear.shape[:2]
    gb = None
    if coverage is not None:
        tri = np.where(coverage, 0, -1) if tri is None else tri
        gb = GBuffer(
            coverage=coverage,
            depth=np.where(coverage, 0.5, np.inf),
            triangle_id=tri,
            bary=np.zeros((H, W, 3)),
        )
    return RenderResult(
        linear=linear,
        image=color.apply_lut(linear, color.gamma_lut("srgb")),
        gbuffer=gb,
        backend="test",
    )


def test_statistics_of_known_differences():
    a = np.full((10, 10, 3), 100, np.uint8)
    b = a.copy()
    b[0, 0] = (103, 100, 100)  # 3 levels in one channel
    b[1, :5, 1] = 101  # 1 level in five pixels
    r = compare.compare_images(a, b)
    assert r.space == "image" and r.compared == 100
    assert r.max_abs == 3
    assert r.histogram[0] == 94 and r.histogram[1] == 5 and r.histogram[3] == 1
    assert r.fraction_over(1) == pytest.approx(0.01)
    assert r.fraction_over(0) == pytest.approx(0.06)
    # RMSE over every channel value: sqrt((9 + 5) / 300)
    assert r.rmse == pytest.approx(np.sqrt(14 / 300))
    assert r.psnr == pytest.approx(20 * np.log10(255 / np.sqrt(14 / 300)))
    assert r.percentile(50) == 0 and r.percentile(99.5) == 3
    assert r.passes(3) and not r.passes(2)
    assert not r.passes(3, max_fraction_over=0.005, fraction_tol_lsb=1)
    assert r.passes(3, max_fraction_over=0.01, fraction_tol_lsb=1)


def test_identical_images():
    a = np.random.default_rng(1).integers(0, 256, (7, 9, 3)).astype(np.uint8)
    r = compare.compare_images(a, a)
    assert r.max_abs == 0 and r.rmse == 0.0 and r.psnr == float("inf")
    assert "max 0 LSB" in r.summary()


def test_coverage_is_reported_apart_from_shading():
    H, W = 6, 8
    lin = np.full((H, W, 3), 0.5)
    cov_a = np.zeros((H, W), bool)
    cov_a[1:5, 1:7] = True
    cov_b = cov_a.copy()
    cov_b[1, 1] = False  # covered in a only
    cov_b[4, 6] = False  # covered in a only
    tri_a = np.where(cov_a, 0, -1)
    tri_b = np.where(cov_b, 0, -1)
    tri_b[2, 3] = 7  # both cover, different triangle
    lin_b = lin.copy()
    lin_b[2, 3] = 1.0  # a different colour there must not count as shading
    lin_b[3, 3] = 0.5 + 2.0 / 255.0  # a real shading difference: 2 levels
    edges = np.zeros((H, W), bool)
    edges[1, 1] = True  # one of the two coverage mismatches is on a knife edge
    r = compare.compare_images(
        _result(lin, cov_a, tri_a), _result(lin_b, cov_b, tri_b), edge_mask=edges
    )
    assert r.space == "linear8"
    assert (r.coverage_a, r.coverage_b) == (24, 22)
    assert r.coverage_mismatch == 2 and r.coverage_mismatch_off_edge == 1
    assert r.triangle_mismatch == 1 and r.triangle_mismatch_off_edge == 1
    assert r.compared == 22 - 1
    assert r.max_abs == 2  # the triangle-id pixel (128 levels) is not compared
    assert r.diff[2, 3] == -1 and r.diff[0, 0] == -1 and r.diff[3, 3] == 2
    assert r.unexplained_mismatches == 2 and not r.passes(3)
    summary = r.summary()
    assert "2 covered in one image only (1 off the knife edges)" in summary
    assert "triangle id: 1 pixels differ (1 off the knife edges)" in summary


def test_linear8_space_avoids_the_lut_stretch():
    """One linear level at the dark end is 13 sRGB levels (LUT entry 1 -> 13)."""
    lin = np.zeros((2, 2, 3))
    lin_b = lin.copy()
    lin_b[0, 0, 0] = 1.0 / 255.0
    cov = np.ones((2, 2), bool)
    a, b = _result(lin, cov), _result(lin_b, cov)
    assert compare.compare_images(a, b).max_abs == 1
    assert compare.compare_images(a, b, space="image").max_abs == 13


def test_shape_mismatch_is_an_error():
    with pytest.raises(ValueError, match="shapes differ"):
        compare.compare_images(
            np.zeros((2, 2, 3), np.uint8), np.zeros((2, 3, 3), np.uint8)
        )
    with pytest.raises(ValueError, match="space"):
        compare.compare_images(np.zeros((2, 2, 3)), np.zeros((2, 2, 3)), space="hsv")


def _triangles(pts) -> ScreenTriangles:
    """ScreenTriangles from snapped vertex coordinates int64 [T, 3, 2]."""
    pts = np.asarray(pts, np.int64)
    T = len(pts)
    return ScreenTriangles(
        X=pts[..., 0],
        Y=pts[..., 1],
        z=np.zeros((T, 3)),
        w=np.ones((T, 3)),
        face=np.arange(T),
        bary=np.broadcast_to(np.eye(3), (T, 3, 3)),
    )


def _brute_force_mask(tris, W, H, distance_px):
    ys, xs = np.mgrid[0:H, 0:W]
    PX, PY = xs * SUBPIXEL + SUBPIXEL // 2, ys * SUBPIXEL + SUBPIXEL // 2
    out = np.zeros((H, W), bool)
    for t in range(len(tris.X)):
        for k in range(3):
            ax, ay = tris.X[t, k], tris.Y[t, k]
            bx, by = tris.X[t, (k + 1) % 3], tris.Y[t, (k + 1) % 3]
            ex, ey = bx - ax, by - ay
            s = np.clip(((PX - ax) * ex + (PY - ay) * ey) / (ex * ex + ey * ey), 0, 1)
            d = np.hypot(PX - (ax + s * ex), PY - (ay + s * ey))
            out |= d <= distance_px * SUBPIXEL
    return out


@pytest.mark.parametrize("distance_px", [1.0 / 256.0, 0.05, 0.7])
def test_edge_mask_matches_brute_force(distance_px):
    rng = np.random.default_rng(7)
    W, H = 40, 30
    # Random triangles, some reaching beyond the image, plus axis-aligned edges.
    pts = rng.integers(-5 * SUBPIXEL, 45 * SUBPIXEL, (25, 3, 2))
    pts = np.concatenate([pts, [[[128, 128], [3000, 128], [128, 5000]]]])
    tris = _triangles(pts)
    got = compare.edge_proximity_mask(tris, W, H, distance_px)
    want = _brute_force_mask(tris, W, H, distance_px)
    np.testing.assert_array_equal(got, want)
    assert got.any()


def test_edge_mask_catches_centres_exactly_on_an_edge():
    # A vertical edge at x = 3.5 px passes through the centres of column 3 only.
    x = 3 * SUBPIXEL + SUBPIXEL // 2
    tris = _triangles([[[x, 0], [x, 10 * SUBPIXEL], [9 * SUBPIXEL, 0]]])
    mask = compare.edge_proximity_mask(tris, 12, 12)
    assert mask[:10, 3].all()
    # One sub-pixel step away is still within 1/256 px; two steps are not.
    tris = _triangles([[[x + 1, 0], [x + 1, 10 * SUBPIXEL], [9 * SUBPIXEL, 0]]])
    assert compare.edge_proximity_mask(tris, 12, 12)[5, 3]
    tris = _triangles([[[x + 2, 0], [x + 2, 10 * SUBPIXEL], [9 * SUBPIXEL, 0]]])
    assert not compare.edge_proximity_mask(tris, 12, 12)[5, 3]


def test_compare_files_png_and_npy(tmp_path: Path):
    import imageio.v3 as iio

    a = np.full((5, 6, 3), 50, np.uint8)
    b = a.copy()
    b[2, 2, 2] = 58
    iio.imwrite(tmp_path / "a.png", a)
    iio.imwrite(tmp_path / "b.png", b)
    r = compare.compare_files(tmp_path / "a.png", tmp_path / "b.png")
    assert r.max_abs == 8 and r.compared == 30 and r.space == "image"
    assert r.passes(8) and not r.passes(7)
    np.save(tmp_path / "a.npy", np.full((5, 6, 3), 0.5))
    np.save(tmp_path / "b.npy", np.full((5, 6, 3), 0.5 + 1.0 / 255.0))
    r = compare.compare_files(tmp_path / "a.npy", tmp_path / "b.npy")
    assert r.space == "linear8" and r.max_abs == 1
    assert "compared 30 of 30 pixels (6x5)" in r.summary()


def test_delta_e_when_the_colour_module_provides_it():
    lin = np.random.default_rng(3).uniform(0, 1, (4, 4, 3))
    cov = np.ones((4, 4), bool)
    same = compare.compare_images(_result(lin, cov), _result(lin, cov))
    shifted = compare.compare_images(
        _result(lin, cov), _result(np.clip(lin + 0.05, 0, 1), cov)
    )
    if hasattr(color, "delta_e_2000"):
        assert same.mean_delta_e == pytest.approx(0.0, abs=1e-9)
        assert (
            shifted.mean_delta_e > 0.5 and shifted.max_delta_e >= shifted.mean_delta_e
        )
        assert "CIEDE2000" in shifted.summary()
    else:
        assert same.mean_delta_e is None and "CIEDE2000" not in shifted.summary()


def test_difference_image_magnifies():
    a = np.zeros((3, 3, 3), np.uint8)
    b = a.copy()
    b[1, 1] = 2
    img = compare.difference_image(compare.compare_images(a, b), gain=50)
    assert img.dtype == np.uint8 and img[1, 1, 0] == 100 and img[0, 0, 0] == 0


def test_write_diff_for_the_cli(tmp_path: Path):
    import imageio.v3 as iio

    a = np.zeros((3, 4, 3), np.uint8)
    b = a.copy()
    b[2, 3] = 5
    path = compare.compare_images(a, b).write_diff(tmp_path / "d.png", gain=10)
    img = iio.imread(path)
    assert img.shape == (3, 4, 3) and img[2, 3, 0] == 50 and img[0, 0, 0] == 0


def test_failed_check_leaves_images_and_names_the_folder():
    lin = np.full((8, 8, 3), 0.4)
    cov = np.ones((8, 8), bool)
    bad = lin.copy()
    bad[2:4, 2:4] = 0.6
    with pytest.raises(AssertionError) as info:
        check_against_oracle(
            "unit-test", _result(bad, cov), _result(lin, cov), np.zeros((8, 8), bool)
        )
    message = str(info.value)
    folder = Path(re.search(r"in (\S+gpu-shading-unit-test-\S+)", message).group(1))
    assert {"a.png", "b.png", "diff.png", "coverage.png", "report.txt"} <= {
        p.name for p in folder.iterdir()
    }
    assert "max difference 51 LSB" in message


# --------------------------------------- error measures against a continuous truth
