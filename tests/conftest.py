"""Shared fixtures: the wgpu device, or a skip when this machine has none."""

import pytest

from gpu_shading.errors import DeviceError
from gpu_shading.gpu.device import get_gpu


@pytest.fixture(scope="session")
def gpu():
    """The process-wide ``Gpu`` for ``GPU_SHADING_ADAPTER``; skips the test if no
    adapter is usable here."""
    try:
        return get_gpu()
    except DeviceError as exc:
        pytest.skip(f"no usable wgpu adapter: {exc}")
