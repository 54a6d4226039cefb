"""The gpu-shading command (reference backend; the GPU backends test their own)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import imageio.v3 as iio
import numpy as np

from gpu_shading.cli import main

ROOT = Path(__file__).resolve().parents[2]
SCENE = ROOT / "demos" / "scenes" / "spheres.toml"


def test_render_png_and_linear(tmp_path, capsys):
    png = tmp_path / "a.png"
    assert (
        main(
            [
                "render",
                str(SCENE),
                "-o",
                str(png),
                "--size",
                "80x60",
                "--shading",
                "gouraud",
            ]
        )
        == 0
    )
    img = iio.imread(png)
    assert img.shape == (60, 80, 3) and img.dtype == np.uint8 and img.max() > 100
    npy = tmp_path / "a.npy"
    assert main(["render", str(SCENE), "-o", str(npy), "--size", "80x60"]) == 0
    lin = np.load(npy)
    assert lin.shape == (60, 80, 3) and 0 <= lin.min() and lin.max() <= 1
    assert "80x60" in capsys.readouterr().out


def test_explain_reports_energy_excess(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text(
        "[output]\nsize = [16, 16]\n[[objects]]\nmesh = { primitive = "
        '"box" }\nmaterial = { ka = 0.5, kd = 0.5, ks = 0.5 }\n'
    )
    assert main(["render", str(scene), "-o", str(tmp_path / "s.png"), "--explain"]) == 0
    out = capsys.readouterr().out
    assert "ka + kd + ks > 1" in out and "not rescaled" in out


def test_errors_are_one_clear_line(tmp_path, capsys):
    scene = tmp_path / "bad.toml"
    scene.write_text('[[lights]]\ntype = "spot"\ncutoff_deg = 95\n')
    assert main(["render", str(scene), "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert "lights[0].cutoff_deg = 95: must be in (0, 90]" in err
    assert "Traceback" not in err
    assert main(["render", str(SCENE), "-o", str(tmp_path / "x.bmpx")]) == 2
    assert "unknown image type" in capsys.readouterr().err


def test_console_script_runs_as_a_module():
    r = subprocess.run(
        [sys.executable, "-m", "gpu_shading.cli", "--help"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "render" in r.stdout and "compare" in r.stdout


def test_info_reports_adapter_features_and_limits(capsys, gpu):
    assert main(["info"]) == 0
    out = capsys.readouterr().out
    for word in (
        "adapter:",
        "backend:",
        "driver:",
        "shader-int64-atomic-min-max",
        "shader-f64",
        "timestamp-query",
        "max-storage-buffer-binding-size",
        "wgsl:",
    ):
        assert word in out
    assert "llvmpipe" in out or gpu.info.get("device", "") in out


def test_linear_tiff_round_trips_float32(tmp_path):
    tif = tmp_path / "a.tiff"
    npy = tmp_path / "a.npy"
    for out in (tif, npy):
        assert main(["render", str(SCENE), "-o", str(out), "--size", "40x30"]) == 0
    a = iio.imread(tif)
    assert a.dtype == np.float32 and a.shape == (30, 40, 3)
    np.testing.assert_array_equal(a, np.load(npy))


def _err(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.count("\n") == 1, err
    return err


def test_hostile_command_lines_are_one_line_errors(tmp_path, capsys):
    png = str(tmp_path / "x.png")
    assert main(["render", "/dev/zero", "-o", png]) == 2
    assert "/dev/zero: not a regular file" in _err(capsys)
    (tmp_path / "afile").write_text("x")
    assert main(["render", str(SCENE), "-o", str(tmp_path / "afile" / "x.png")]) == 2
    assert "cannot create its folder" in _err(capsys)
    scene = tmp_path / "long.toml"
    scene.write_text(f'[[objects]]\nmesh = {{ file = "{"m" * 300}.obj" }}\n')
    assert main(["render", str(scene), "-o", png]) == 2
    assert "objects[0].mesh.file" in _err(capsys)
    assert main(["render", str(SCENE), "-o", png, "--size", "8192x8192"]) == 2
    assert "reference backend renders at most" in _err(capsys)


def test_size_beyond_the_limit_is_a_usage_error(capsys):
    import pytest

    with pytest.raises(SystemExit) as e:
        main(["render", str(SCENE), "-o", "x.png", "--size", "100000x100000"])
    assert e.value.code == 2
    assert "width and height must be in [1, 16384]" in capsys.readouterr().err


def test_an_internal_error_is_one_line_not_a_traceback(monkeypatch, tmp_path, capsys):
    import gpu_shading.cli as cli

    def boom(*a, **k):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(cli, "default_renderer", boom)
    assert main(["render", str(SCENE), "-o", str(tmp_path / "x.png")]) == 3
    assert "internal error: ZeroDivisionError: a bug" in _err(capsys)


def test_write_png_round_trips_through_imageio(tmp_path):
    """The CLI's standard-library PNG writer: every pixel back as written."""
    from gpu_shading.cli import write_png

    rng = np.random.default_rng(14)
    for shape in ((1, 1, 3), (7, 13, 3), (64, 37, 3)):
        img = rng.integers(0, 256, shape, dtype=np.uint8)
        write_png(tmp_path / "a.png", img)
        np.testing.assert_array_equal(iio.imread(tmp_path / "a.png"), img)
