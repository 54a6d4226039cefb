"""Load WGSL sources shipped with the package.

The files live in the repository's top-level ``wgsl/`` folder and are installed as the
data package ``gpu_shading.wgsl``; ``importlib.resources`` finds them in both editable
and normal installs. Running from a source tree that was never installed (PYTHONPATH)
falls back to the ``wgsl/`` folder beside the package.
"""

from __future__ import annotations

import functools
import importlib.resources
from pathlib import Path


def _wgsl_root():
    try:
        root = importlib.resources.files("gpu_shading.wgsl")
        if root.joinpath("lighting.wgsl").is_file():
            return root
    except ModuleNotFoundError:
        pass
    return Path(__file__).resolve().parents[2] / "wgsl"


@functools.cache
def wgsl_source(name: str) -> str:
    """The text of ``wgsl/<name>`` (e.g. ``"lighting.wgsl"``)."""
    path = _wgsl_root().joinpath(name)
    if not path.is_file():
        raise FileNotFoundError(f"WGSL file {name!r} not found in {_wgsl_root()}")
    return path.read_text(encoding="utf-8")


def wgsl_origin() -> str:
    """Where WGSL files are loaded from (for tests and ``gpu-shading info``)."""
    return str(_wgsl_root())


def compose(*names: str) -> str:
    """Concatenate whole WGSL files into one module (each file is valid on its own)."""
    return "\n".join(wgsl_source(n) for n in names)
