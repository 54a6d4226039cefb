"""A mesh file given alone on the GPU backends: framed and lit as on the oracle."""

from __future__ import annotations

import numpy as np
import pytest

from gpu_shading import compare, framing
from gpu_shading.backends import reference
from gpu_shading.cli import main
from gpu_shading.mesh import prepare

from support.framing_cases import (
    CASES,
    FAR,
    SIZE,
    case_id,
    frame_checks,
)
from support.imagecheck import check_against_oracle
from support.tolerances import TOLERANCES as TOL


@pytest.mark.parametrize("case", CASES, ids=[case_id(c) for c in CASES])
def test_mesh_alone_on_the_gpu_matches_the_oracle(gpu, mesh_files, case):
    from gpu_shading.backends import compute, pipeline

    scene = framing.default_scene(mesh_files[case], size=SIZE)
    draw = prepare(scene)
    oracle = reference.render(scene, draw)
    edges = compare.oracle_edge_mask(scene, draw, TOL["edge_distance_px"])
    name = case_id(case)
    got = pipeline.Backend(gpu).render(scene, draw=draw)
    frame_checks(got, scene, f"{name}-pipeline")
    check_against_oracle(f"{name}-pipeline", got, oracle, edges)
    got = compute.render(scene, draw)
    frame_checks(got, scene, f"{name}-compute")
    check_against_oracle(
        f"{name}-compute",
        got,
        oracle,
        edges,
        max_lsb=TOL["compute_image_max_lsb"],
        max_fraction_over_1=TOL["compute_over_1lsb_fraction"],
    )


def test_cli_renders_a_mesh_file_on_every_backend(mesh_files, tmp_path, capsys):
    import imageio.v3 as iio

    path = mesh_files[("obj", 1e-3, FAR)]
    images = {}
    for backend in ("reference", "pipeline", "compute"):
        png = tmp_path / f"{backend}.png"
        argv = ["render", str(path), "-o", str(png), "--size", "96x72"]
        assert main([*argv, "--backend", backend]) == 0, capsys.readouterr().err
        images[backend] = iio.imread(png)
    assert capsys.readouterr().err == ""  # lit and framed: nothing to warn about
    for img in images.values():
        assert img.shape == (72, 96, 3)
    ref = images["reference"].astype(int)
    for backend in ("pipeline", "compute"):
        # Output levels: the sRGB LUT stretches a dark framebuffer level
        # (docs/backends.md).
        diff = np.abs(images[backend].astype(int) - ref).max(axis=2)
        assert np.mean(diff > 1) < 0.01, backend
