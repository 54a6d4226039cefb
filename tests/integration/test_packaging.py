"""The wheel: the WGSL sources ship inside it and load through importlib.resources;
the benchmarks stay outside it, and run against an installed wheel from their folder."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import venv
import zipfile
from pathlib import Path

from gpu_shading.gpu.shaders import load

ROOT = Path(__file__).resolve().parents[2]


def test_wgsl_loads_from_the_editable_install():
    from gpu_shading.gpu.shaders import wgsl_origin, wgsl_source

    assert "fn " in wgsl_source("common/lighting.wgsl")
    assert Path(wgsl_origin()).resolve() == (ROOT / "wgsl").resolve()


def test_wheel_ships_wgsl_and_loads_it_when_installed(tmp_path):
    # Built from a clean copy of the tree: a local build/ folder left by an earlier
    # install would otherwise go into the wheel as it is.
    src = tmp_path / "src"
    shutil.copytree(
        ROOT,
        src,
        ignore=shutil.ignore_patterns(
            ".git", ".venv", "build", "dist", "out", "*.egg-info", "__pycache__"
        ),
    )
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
            str(src),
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
    # The benchmarks (and their WGSL) are not in the wheel.
    assert not [n for n in names if "benchmarks" in n or "studies" in n]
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
    # The benchmarks run against the installed wheel: a copy of benchmarks/ (and the
    # demo scenes it reads) in a folder without the source tree.
    shutil.copytree(ROOT / "benchmarks", tmp_path / "bench" / "benchmarks")
    shutil.copytree(ROOT / "demos" / "scenes", tmp_path / "bench" / "demos" / "scenes")
    run = subprocess.run(
        [str(py), "-m", "benchmarks", "--backends", "--scenes", "quad", "--frames",
         "1", "--warmup", "0"],
        capture_output=True, text=True, cwd=tmp_path / "bench",
        env={**os.environ, "GPU_SHADING_ADAPTER": "cpu"},
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert "pipeline/compute" in run.stdout and "CPU:" in run.stdout
    where = subprocess.run(
        [str(py), "-c", "import gpu_shading, benchmarks; "
         "print(gpu_shading.__file__); print(benchmarks.__file__)"],
        capture_output=True, text=True, cwd=tmp_path / "bench", check=True,
    ).stdout.split()  # fmt: skip
    assert Path(where[0]).resolve().is_relative_to(Path(site).resolve())
    assert Path(where[1]).resolve().is_relative_to(tmp_path / "bench")
    # The installed command says where the benchmarks are.
    cli = subprocess.run(
        [str(py), "-m", "gpu_shading.cli", "bench"], capture_output=True, text=True
    )
    assert cli.returncode == 2 and "python -m benchmarks" in cli.stderr
