"""Files from other tools on all three backends: the Cornell box's red and green
walls from its own MTL, a vertex-coloured scan, Khronos glTF samples and a GLB
written by trimesh match the oracle as any scene does; unlit renders are byte-exact;
``backend = "auto"`` picks the compute backend where an adapter exists."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

from gpu_shading import compare, render
from gpu_shading.backends import reference
from gpu_shading.color import gamma_lut
from gpu_shading.mesh import prepare
from gpu_shading.scene import FileMaterials, Material

from support.filecases import (
    BOX,
    BOX_VERTEX_COLOURS,
    cornell_scene,
    file_scene,
    write_face_colour_ply,
    write_trimesh_glb,
    write_vertex_colour_ply,
)
from support.imagecheck import check_against_oracle
from support.tolerances import TOLERANCES as TOL

BACKENDS = ("pipeline", "compute")


def _check_all(name, scene):
    """Both GPU backends against the oracle, as every scene is compared."""
    draw = prepare(scene)
    oracle = reference.render(scene, draw)
    assert oracle.gbuffer.coverage.sum() > 200, name
    edges = compare.oracle_edge_mask(scene, draw, TOL["edge_distance_px"])
    for backend in BACKENDS:
        result = render(scene, backend=backend, outputs=("image", "gbuffer"))
        check_against_oracle(f"{name}-{backend}", result, oracle, edges)
    return oracle


@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
def test_cornell_box_shows_its_red_and_green_walls(gpu, mode):
    """Looking in through the open front: every pixel of the red wall is red, of
    the green wall green (the red one on the left), of the light white (Ka 20: the
    ambient term alone saturates it)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # its textures, Ke and d are not simulated
        scene = cornell_scene((96, 96), mode)
        oracle = _check_all(f"cornell-{mode}", scene)
        draw = prepare(scene)
    img = oracle.image.astype(int)
    gb = oracle.gbuffer
    material = np.full(gb.coverage.shape, -1)
    material[gb.coverage] = draw.face_material[gb.triangle_id[gb.coverage]]

    def pixels(kd, ka=None):
        ids = [i for i, m in enumerate(draw.materials) if m.kd == kd
               and (ka is None or m.ka == ka)]  # fmt: skip
        mask = np.isin(material, ids)
        assert mask.sum() > 40, kd
        return img[mask], np.nonzero(mask)[1]

    red, red_x = pixels((1.0, 0.0, 0.0))
    green, green_x = pixels((0.0, 1.0, 0.0))
    light, _ = pixels((1.0, 1.0, 1.0), ka=(20.0, 20.0, 20.0))
    assert (red[:, 0] > 60).all() and (red[:, 1:] == 0).all()
    assert (green[:, 1] > 60).all() and (green[:, 0::2] == 0).all()
    assert red_x.mean() < 30 < 66 < green_x.mean()
    assert (light == 255).all()


def test_vertex_coloured_scan_shows_its_colours(gpu, tmp_path):
    scene = file_scene(write_vertex_colour_ply(tmp_path / "scan.ply"), (80, 80))
    oracle = _check_all("scan", scene)
    # Colour follows position: the upper right (+x, +y) is more red and green than
    # the lower left.
    img = oracle.image.astype(int)
    cov = oracle.gbuffer.coverage
    ys, xs = np.nonzero(cov)
    ur = img[ys[(xs > 45) & (ys < 35)], xs[(xs > 45) & (ys < 35)]].mean(0)
    ll = img[ys[(xs < 35) & (ys > 45)], xs[(xs < 35) & (ys > 45)]].mean(0)
    assert ur[0] > ll[0] + 30 and ur[1] > ll[1] + 30


@pytest.mark.parametrize("path", [BOX, BOX_VERTEX_COLOURS], ids=lambda p: p.stem)
def test_khronos_gltf_samples_match_the_oracle(gpu, path):
    scene = file_scene(path, (64, 64))
    oracle = _check_all(path.stem, scene)
    if path == BOX:  # baseColorFactor (0.8, 0, 0): red and nothing else
        lit = oracle.image[oracle.gbuffer.coverage].astype(int)
        assert lit[:, 0].max() > 60 and lit[:, 1:].max() <= lit[:, 0].max() // 8


def test_trimesh_glb_scene_matches_the_oracle(gpu, tmp_path):
    scene = file_scene(write_trimesh_glb(tmp_path / "scene.glb"), (96, 96))
    _check_all("glb", scene)


@pytest.mark.parametrize("gamma", ["none", "srgb"])
@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
def test_unlit_renders_are_byte_exact(gpu, tmp_path, gamma, mode):
    """Face colours under an unlit material: every covered pixel of all three
    backends is its face's colour through the gamma LUT, byte for byte ([0, 200, 0]
    stays [0, 200, 0] with gamma "none"), whatever the shading mode."""
    colours = np.array([[0, 200, 0], [255, 0, 0], [12, 34, 56], [1, 254, 128]])
    ply = write_face_colour_ply(tmp_path / "labels.ply", colours)
    unlit = Material(model="unlit", kd=1.0)
    scene = file_scene(ply, (48, 48), mode, material=FileMaterials(default=unlit))
    scene = dataclasses.replace(scene, lights=())
    scene = scene.with_output(gamma=gamma)
    want = gamma_lut(gamma)[0][colours]
    for backend in ("reference", *BACKENDS):
        r = render(scene, backend=backend, outputs=("image", "gbuffer"))
        cov = r.gbuffer.coverage
        assert cov.sum() > 300
        got = r.image[cov]
        match = (got[:, None, :] == want[None]).all(axis=2).any(axis=1)
        assert match.all(), (backend, np.unique(got[~match], axis=0)[:5])
        # The visible faces' colours all appear (the box shows three sides).
        assert len(np.unique(got, axis=0)) >= 3


def test_an_unlit_material_colour_is_exact_on_a_primitive(gpu):
    from gpu_shading.scene import MeshSpec, Object, Output, Scene

    scene = Scene(
        objects=(
            Object(
                mesh=MeshSpec("icosphere"),
                material=Material(model="unlit", kd=(0.0, 200 / 255, 0.0)),
            ),
        ),
        output=Output(width=32, height=32, gamma="none"),
    )
    for backend in ("reference", *BACKENDS):
        r = render(scene, backend=backend, outputs=("image", "gbuffer"))
        assert (r.image[r.gbuffer.coverage] == [0, 200, 0]).all(), backend


def test_backend_auto_is_the_compute_backend_here(gpu):
    from gpu_shading import Renderer, api

    scene = cornell_scene((24, 24))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert render(scene).backend == "compute"
    r = Renderer()
    assert (r.requested, r.backend) == ("auto", "compute")
    assert "adapter" in api.auto_reason()
