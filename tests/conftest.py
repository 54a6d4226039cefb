"""Shared fixtures. GPU tests run on lavapipe (GPU_SHADING_ADAPTER=cpu)."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("GPU_SHADING_ADAPTER", "cpu")


@pytest.fixture(scope="session")
def gpu():
    """The process-wide adapter/device; skips (with the reason) when none exists."""
    from gpu_shading.errors import DeviceError
    from gpu_shading.gpu.device import get_gpu

    try:
        return get_gpu()
    except DeviceError as exc:
        pytest.skip(f"no wgpu adapter: {exc}")
