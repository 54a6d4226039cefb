"""Shared fixtures, and the test layers by folder.

* ``unit/`` -- no adapter: the models, formulas, meshes, the oracle, scene files. A
  unit test that reaches for a device fails (:func:`_no_adapter`), so the folder
  stays runnable on a machine without Vulkan.
* ``gpu/`` -- needs a wgpu adapter (lavapipe in CI, ``GPU_SHADING_ADAPTER=cpu``):
  marked ``gpu`` automatically.
* ``integration/`` -- the front ends end to end: the command line, the notebook, the
  viewer, animations, packaging, the demos, fuzzed files (marked ``integration``).
* ``benchmarks/`` -- the benchmarks' own machinery (outside the package).
* ``support/`` -- helpers shared by the tests, imported as ``support.<name>``.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

os.environ.setdefault("GPU_SHADING_ADAPTER", "cpu")

#: Fixtures shared by a folder's tests and another's (unit and gpu).
pytest_plugins = ["support.framing_cases", "support.perception_cases"]

# Property-based tests: a quick profile for `make test`, a thorough one (>= 1000
# examples per property) for `make bench` (HYPOTHESIS_PROFILE=thorough).
settings.register_profile("quick", max_examples=40)
settings.register_profile("thorough", max_examples=1000)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "quick"))

TESTS = Path(__file__).resolve().parent
#: Folder -> the marker every test in it gets.
FOLDER_MARKS = {"gpu": "gpu", "integration": "integration", "benchmarks": "benchmarks"}


def _folder(item) -> str:
    try:
        return Path(item.fspath).resolve().relative_to(TESTS).parts[0]
    except ValueError:
        return ""


def pytest_collection_modifyitems(config, items):
    for item in items:
        mark = FOLDER_MARKS.get(_folder(item))
        if mark:
            item.add_marker(getattr(pytest.mark, mark))


@pytest.fixture(autouse=True)
def _no_adapter(request, monkeypatch):
    """Unit tests run without an adapter: getting one there is an error, not a skip
    (the test belongs in gpu/)."""
    if _folder(request.node) != "unit":
        yield
        return
    from gpu_shading.errors import DeviceError
    from gpu_shading.gpu import device

    def refuse(choice):
        raise DeviceError(
            f"{request.node.nodeid}: a unit test asked for a wgpu adapter; tests that "
            "need one live in tests/gpu/ (or tests/integration/)"
        )

    monkeypatch.setattr(device, "_gpu_for", refuse)
    # backend = "auto" decides once per process: not from a refused adapter.
    from gpu_shading import api

    api._auto_choice.cache_clear()
    yield
    api._auto_choice.cache_clear()


@pytest.fixture(scope="session")
def gpu():
    """The process-wide adapter/device; skips (with the reason) when none exists."""
    from gpu_shading.errors import DeviceError
    from gpu_shading.gpu.device import get_gpu

    try:
        return get_gpu()
    except DeviceError as exc:
        pytest.skip(f"no wgpu adapter: {exc}")
