"""The Mach-band measurement on the GPU backends."""

from __future__ import annotations

import numpy as np
import pytest

import gpu_shading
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


@pytest.mark.gpu
@pytest.mark.parametrize("backend", ["pipeline", "compute"])
def test_gpu_backends_measure_the_same_bands(backend, bands, setup, gpu):
    if backend not in gpu_shading.available_backends():
        pytest.skip(f"backend {backend!r} is not in this installation")
    got = measure_all(backend, setup)
    for mode, m in got.items():
        ref = bands[mode]
        np.testing.assert_allclose(m.edges_px, ref.edges_px)
        # float32 shading and interpolation: on lavapipe the pipeline and compute
        # backends were within 3e-6 (c0), 1.5e-5 (c1) and 2e-7 (bands) of the
        # oracle; a GPU's float32 arithmetic may round differently.
        np.testing.assert_allclose(m.c0, ref.c0, atol=5e-5)
        np.testing.assert_allclose(m.c1, ref.c1, atol=5e-4)
        np.testing.assert_allclose(m.overshoot, ref.overshoot, atol=1e-5)
        np.testing.assert_allclose(m.undershoot, ref.undershoot, atol=1e-5)
