"""The Mach-band measurement on the GPU backends."""

from __future__ import annotations

import numpy as np
import pytest

import gpu_shading
from gpu_shading.perception import (
    measure_all,
)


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
