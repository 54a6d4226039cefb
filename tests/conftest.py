"""Shared fixtures. GPU tests run on lavapipe (GPU_SHADING_ADAPTER=cpu)."""

from __future__ import annotations

import os

import pytest
from hypothesis import settings

os.environ.setdefault("GPU_SHADING_ADAPTER", "cpu")

# Property-based tests: a quick profile for `make test`, a thorough one (>= 1000
# examples per property) for `make bench` (HYPOTHESIS_PROFILE=thorough).
settings.register_profile("quick", max_examples=40)
settings.register_profile("thorough", max_examples=1000)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "quick"))


@pytest.fixture(scope="session")
def gpu():
    """The process-wide adapter/device; skips (with the reason) when none exists."""
    from gpu_shading.errors import DeviceError
    from gpu_shading.gpu.device import get_gpu

    try:
        return get_gpu()
    except DeviceError as exc:
        pytest.skip(f"no wgpu adapter: {exc}")
