"""The wheel: the WGSL sources ship inside it and load through importlib.resources;
the benchmarks stay outside it, and run against an installed wheel from their folder."""

from __future__ import annotations

import os
import shutil
import subprocess
import zipfile
from pathlib import Path

from gpu_shading.gpu.shaders import load

from support import ROOT
from support.wheel import build_wheel, install_in_fresh_venv


def test_wgsl_loads_from_the_editable_install():
    from gpu_shading.gpu.shaders import wgsl_origin, wgsl_source

    assert "fn " in wgsl_source("common/lighting.wgsl")
    assert Path(wgsl_origin()).resolve() == (ROOT / "wgsl").resolve()


def test_wheel_ships_wgsl_and_loads_it_when_installed(tmp_path):
    # Built from a clean copy of the tree, installed in a fresh venv whose
    # dependencies come from this interpreter (tests/support/wheel.py).
    wheel = build_wheel(tmp_path)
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
    installed = install_in_fresh_venv(wheel, tmp_path / "venv")
    py, site = installed.python, installed.site
    probe = (
        "import gpu_shading.gpu.shaders as s; print(s.wgsl_origin()); "
        "print(len(s.wgsl_source('common/lighting.wgsl'))); "
        "print(len(s.load('compute/shade_wide32.wgsl')))"
    )
    out = subprocess.run(
        [str(py), "-c", probe], capture_output=True, text=True, check=True, cwd=tmp_path
    ).stdout.split()
    assert Path(out[0]).resolve().is_relative_to(site.resolve())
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
    assert Path(where[0]).resolve().is_relative_to(site.resolve())
    assert Path(where[1]).resolve().is_relative_to(tmp_path / "bench")
    # The installed command says where the benchmarks are.
    cli = subprocess.run(
        [str(py), "-m", "gpu_shading.cli", "bench"], capture_output=True, text=True
    )
    assert cli.returncode == 2 and "python -m benchmarks" in cli.stderr
