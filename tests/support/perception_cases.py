"""The Mach-band set-up, its measurement and the tolerances the perception tests share
(tests/unit/test_perception.py, tests/gpu/test_perception_gpu.py)."""

from __future__ import annotations

import pytest

from gpu_shading.perception import (
    mach_band_scene,
    measure_all,
)

#: Tolerances, and why each is what it is.
TOL = {
    # float64 sums of a few products: rounding only.
    "exact": 1e-12,
    # Flat and Gouraud profiles are exactly constant / linear within a side, so the
    # cubic fits reproduce them to rounding (least squares on ~16 points, values
    # scaled by 1/r_px: a few ulps times the condition number).
    "fit_exact": 1e-8,
    # The rasterizer snaps vertices to 1/256 px, so a Gouraud kink sits up to 1/512 px
    # from the exact edge: |c0| <= |slope| / 512 px ~ 1e-5, and the sides' widths
    # (60-120 px) are off by up to 1/256 px, 1e-4 relative in c1.
    "snap_c0": 2e-5,
    "snap_c1_rel": 1e-4,
    # Phong's profile is curved within a side: the cubic's extrapolated slope was
    # within 0.1 % of the analytic value; 1 % leaves room for a GPU backend's
    # float32 normals.
    "phong_c1_rel": 0.01,
    # Phong's value is continuous; the fits' extrapolation error is ~1e-6.
    "phong_c0": 1e-4,
    # The DoG is sampled at whole pixels and truncated at 4 surround sigmas, the
    # analytic peaks are for continuous Gaussians: measured ~1 % apart.
    "dog_rel": 0.03,
}


@pytest.fixture(scope="module")
def setup():
    return mach_band_scene()


@pytest.fixture(scope="module")
def bands(setup):
    return measure_all("reference", setup)


def _left_right(setup, m):
    theta = setup.face_angles()
    return theta[m.left_side], theta[m.right_side]
