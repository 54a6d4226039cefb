"""The gpu-shading command: scene and mesh files in, images and reports out."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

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
    big = ["render", str(SCENE), "-o", png, "--size", "8192x8192"]
    assert main([*big, "--backend", "reference"]) == 2
    assert "reference backend renders at most" in _err(capsys)
    assert main(big) == 2  # auto: the compute backend's own limit, named
    assert "output.size = [8192, 8192]: the visibility buffer needs" in _err(capsys)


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


# ------------------------------------------------------------- mesh files from others


def test_render_a_file_alone_on_the_gpu_by_default(tmp_path, capsys):
    """`gpu-shading render cornell_box.obj`: the compute backend (auto) with its own
    materials, each ignored feature one warning line."""
    from gpu_shading.mesh import forget_files

    from support.filecases import CORNELL

    forget_files()
    png = tmp_path / "c.png"
    assert main(["render", str(CORNELL), "-o", str(png), "--size", "48x48"]) == 0
    out, err = capsys.readouterr()
    assert "48x48, backend compute (auto)" in out
    lines = [line for line in err.splitlines() if line.startswith("warning: ")]
    assert len(lines) == 3 and all("cornell_box.obj" in line for line in lines), err
    img = iio.imread(png).astype(int)
    assert (img[..., 0] > img[..., 1] + 50).sum() > 50  # the red wall, from outside
    assert main(["render", str(CORNELL), "-o", str(png), "--backend", "reference"]) == 0
    assert "backend reference," in capsys.readouterr().out


def test_info_and_explain_list_what_the_file_gives(tmp_path, capsys):
    from support.filecases import CORNELL, CUBE_VERTEX_COLOURS

    assert main(["info", str(CORNELL)]) == 0
    out = capsys.readouterr().out
    assert "material: red (cornell_box.mtl line 7, 2 faces)" in out
    assert "Kd 1 0 0" in out and "ignored:" in out and "textures (map_Ka" in out
    assert main(["info", str(CUBE_VERTEX_COLOURS)]) == 0
    out = capsys.readouterr().out
    assert "vertex colours: multiply k_a and k_d" in out and "cube.mtl" in out
    png = str(tmp_path / "e.png")
    assert (
        main(["render", str(CORNELL), "-o", png, "--size", "24x24", "--explain"]) == 0
    )
    out = capsys.readouterr().out
    assert "backend:  compute (auto: adapter" in out
    assert "material: green (cornell_box2.mtl line 15, 2 faces)" in out


def test_scene_for_a_file_renders_what_the_file_alone_renders(tmp_path, capsys):
    from support.filecases import CORNELL

    toml = tmp_path / "cornell.toml"
    assert main(["scene", str(CORNELL), "-o", str(toml), "--size", "40x40"]) == 0
    text = toml.read_text()
    assert "[objects.materials.red]" in text and "# material: red" in text
    a, b = tmp_path / "a.png", tmp_path / "b.png"
    assert main(["render", str(CORNELL), "-o", str(a), "--size", "40x40"]) == 0
    assert main(["render", str(toml), "-o", str(b)]) == 0
    capsys.readouterr()
    np.testing.assert_array_equal(iio.imread(a), iio.imread(b))


def test_backend_auto_without_an_adapter_is_the_oracle(tmp_path):
    """With no adapter of the kind asked for (GPU_SHADING_ADAPTER=gpu on a machine
    without a GPU), auto renders on the oracle and says why."""
    code = (
        "from gpu_shading import api;"
        "print(api.resolve_backend('auto'), '|', api.auto_reason())"
    )
    env = {**__import__("os").environ, "GPU_SHADING_ADAPTER": "gpu"}
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    ).stdout
    backend, why = (s.strip() for s in out.split("|"))
    if backend == "reference":
        assert why.startswith("no wgpu adapter (GPU_SHADING_ADAPTER=gpu")
    else:  # a machine with a GPU
        assert backend == "compute" and why.startswith("adapter ")


def test_the_command_line_keeps_freed_memory_on_glibc():
    import platform

    from gpu_shading.cli import keep_freed_memory

    assert keep_freed_memory() is (platform.libc_ver()[0] == "glibc")


@pytest.mark.parametrize("backend", ["compute", "pipeline", "reference"])
def test_a_render_lets_go_of_its_mesh_file_before_the_frame(
    tmp_path, monkeypatch, backend
):
    # The file is not read again after it was let go: the oracle's triangle budget
    # is checked when the mesh is prepared, not at every frame.
    import trimesh

    from gpu_shading import mesh

    path = tmp_path / "m.ply"
    path.write_bytes(trimesh.exchange.ply.export_ply(trimesh.creation.icosphere(2)))
    held = []
    real = mesh.forget_files
    monkeypatch.setattr(
        "gpu_shading.cli.forget_files",
        lambda: held.append(len(mesh._FILE_CACHE)) or real(),
    )
    png = tmp_path / "m.png"
    assert main(["render", str(path), "-o", str(png), "--backend", backend]) == 0
    assert held == [1] and not mesh._FILE_CACHE and iio.imread(png).any()
