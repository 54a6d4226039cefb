"""Meshes as real files hold them, on the GPU backends: strips and welded patches
match the oracle."""

from __future__ import annotations

import pytest

from gpu_shading.mesh import prepare

from support.meshgen import scene_with, teapot_like_scene


@pytest.mark.parametrize("backend", ["pipeline", "compute"])
@pytest.mark.parametrize(
    "rings, segments",
    [(40, 60), pytest.param(300, 450, marks=pytest.mark.slow, id="head-270k")],
)
def test_tristrip_head_and_welded_teapot_match_the_oracle(
    tmp_path, gpu, backend, rings, segments
):
    """A 'scan' stored as PLY strips (binary, big-endian, as the Stanford scans are)
    -- 4,680 triangles in `make test`, 269,100 (the size of the scanned head) in
    `make bench` -- and the welded teapot-like mesh, on the GPU backends."""
    from gpu_shading import compare, render
    from gpu_shading.backends import reference

    from support.imagecheck import check_against_oracle
    from support.meshgen import strip_sphere, write_strip_ply
    from support.tolerances import TOLERANCES as TOL

    pos, strips = strip_sphere(rings, segments)
    write_strip_ply(tmp_path / "head.ply", pos, strips, "binary_big_endian")
    head = scene_with(tmp_path, '{ file = "head.ply" }', "material = { ks = 0.4 }\n")
    head = head.with_output(width=96, height=96)
    for name, scene in (
        ("head", head),
        ("teapot", teapot_like_scene(tmp_path, "true")),
    ):
        draw = prepare(scene)
        if name == "head":
            assert draw.n_faces == 2 * segments * (rings - 1)
        result = render(scene, backend=backend)
        oracle = reference.render(scene, draw)
        assert oracle.gbuffer.coverage.sum() > 1000
        edges = compare.oracle_edge_mask(scene, draw, TOL["edge_distance_px"])
        check_against_oracle(f"{name}-{backend}", result, oracle, edges)
