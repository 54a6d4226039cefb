"""Test support: the package as a user gets it -- a wheel built from a clean copy of
the tree, installed into a fresh virtualenv outside the repository.

Used by tests/integration/test_packaging.py (the wheel's contents) and
tests/integration/test_pytest_plugin.py (the plugin's entry point). A clean copy,
because a local build/ folder left by an earlier install would otherwise go into the
wheel as it is; a venv without pip whose dependencies come from this interpreter's
site-packages through a plain path entry, so that the installed wheel -- not the
editable install's finder -- provides ``gpu_shading``.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import sysconfig
import venv
from dataclasses import dataclass
from pathlib import Path

from support import ROOT

#: What a clean copy of the tree leaves out.
NOT_COPIED = (".git", ".venv", "build", "dist", "out", "*.egg-info", "__pycache__")


def build_wheel(dest: Path) -> Path:
    """Build the package's wheel from a clean copy of the tree under ``dest``;
    returns the wheel's path."""
    src = dest / "src"
    shutil.copytree(
        ROOT,
        src,
        ignore=shutil.ignore_patterns(*NOT_COPIED, "gpu-shading-report"),
    )
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w",
         str(dest / "dist"), str(src)],
        check=True,
        capture_output=True,
    )  # fmt: skip
    (wheel,) = (dest / "dist").glob("gpu_shading-*.whl")
    return wheel


@dataclass(frozen=True)
class Installed:
    """A fresh virtualenv with the wheel installed: its interpreter and the
    site-packages folder the wheel went into."""

    python: Path
    site: Path


def install_in_fresh_venv(wheel: Path, dest: Path) -> Installed:
    """A venv in ``dest`` with ``wheel`` installed (no dependencies: those come from
    this interpreter's site-packages through ``deps.pth``)."""
    venv.EnvBuilder(with_pip=False).create(dest)
    py = dest / "bin" / "python"
    site = subprocess.run(
        [str(py), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", site,
         str(wheel)],
        check=True,
        capture_output=True,
    )  # fmt: skip
    (Path(site) / "deps.pth").write_text(sysconfig.get_path("purelib") + "\n")
    return Installed(python=py, site=Path(site))
