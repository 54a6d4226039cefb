"""The WGSL sources ship inside the wheel and load through importlib.resources."""

from __future__ import annotations

import subprocess
import sys
import sysconfig
import venv
import zipfile
from pathlib import Path

from gpu_shading.gpu.shaders import load

ROOT = Path(__file__).resolve().parents[1]


def test_wgsl_loads_from_the_editable_install():
    from gpu_shading.gpu.shaders import wgsl_origin, wgsl_source

    assert "fn " in wgsl_source("common/lighting.wgsl")
    assert Path(wgsl_origin()).resolve() == (ROOT / "wgsl").resolve()


def test_wheel_ships_wgsl_and_loads_it_when_installed(tmp_path):
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "-q",
            "-w",
            str(tmp_path / "dist"),
            str(ROOT),
        ],
        check=True,
        capture_output=True,
    )
    (wheel,) = (tmp_path / "dist").glob("gpu_shading-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    shipped = {n for n in names if n.startswith("gpu_shading/wgsl/")}
    expected = {
        f"gpu_shading/wgsl/{p.relative_to(ROOT / 'wgsl').as_posix()}"
        for p in (ROOT / "wgsl").rglob("*.wgsl")
    }
    assert expected and expected <= shipped
    assert any("/" in n.removeprefix("gpu_shading/wgsl/") for n in expected)
    # A fresh venv with only the wheel installed; its dependencies come from this
    # interpreter's site-packages through a plain path entry (no editable finder).
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    py = env_dir / "bin" / "python"
    site = subprocess.run(
        [str(py), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--no-deps",
            "-q",
            "--target",
            site,
            str(wheel),
        ],
        check=True,
        capture_output=True,
    )
    (Path(site) / "deps.pth").write_text(sysconfig.get_path("purelib") + "\n")
    probe = (
        "import gpu_shading.gpu.shaders as s; print(s.wgsl_origin()); "
        "print(len(s.wgsl_source('common/lighting.wgsl'))); "
        "print(len(s.load('compute/shade_wide32.wgsl')))"
    )
    out = subprocess.run(
        [str(py), "-c", probe], capture_output=True, text=True, check=True, cwd=tmp_path
    ).stdout.split()
    assert Path(out[0]).resolve().is_relative_to(Path(site).resolve())
    assert int(out[1]) == len((ROOT / "wgsl" / "common" / "lighting.wgsl").read_text())
    assert int(out[2]) == len(load("compute/shade_wide32.wgsl"))
