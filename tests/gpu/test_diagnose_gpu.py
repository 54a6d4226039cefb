"""The GPU backends warn of a background-only render as the oracle does."""

from __future__ import annotations

import pytest

from gpu_shading import render
from gpu_shading.diagnose import (
    BackgroundOnlyWarning,
)

from support.diagnose_cases import (
    CAUSES,
)


@pytest.mark.parametrize("backend", ["pipeline", "compute"])
def test_gpu_backends_warn_too(gpu, backend):
    scene, words = CAUSES["beside"]
    with pytest.warns(BackgroundOnlyWarning, match=words):
        render(scene, backend=backend)
