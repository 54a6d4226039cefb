"""Smoke tests of the perception and figure demos: demos.mach_bands,
demos.color_solids and demos.brdf_lobes."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

import gpu_shading
from gpu_shading import camera, color
from gpu_shading.mesh import prepare

pytest.importorskip("matplotlib")

from demos import brdf_lobes, color_solids, mach_bands  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
DEMOS = ("demos.mach_bands", "demos.color_solids", "demos.brdf_lobes")
#: Positions unprojected from z_ndc: the depth plane comes from vertices snapped to
#: 1/256 px, so it differs slightly from the true face (measured up to 2e-5 in
#: colour). Screen-space instead of perspective-correct interpolation is off by 0.08.
TOL_UNPROJECT = 1e-4


@pytest.mark.parametrize("name", DEMOS)
def test_importing_a_demo_writes_and_prints_nothing(name, tmp_path):
    code = f"import sys; sys.path.insert(0, {str(ROOT)!r}); import {name}"
    run = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout == ""
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------- mach_bands


def test_mach_bands_writes_the_figure_and_the_table(tmp_path, capsys):
    paths = mach_bands.render(tmp_path)
    png, txt = paths
    assert png == tmp_path / "mach_bands.png" and txt == tmp_path / "mach_bands.txt"
    img = iio.imread(png)
    assert img.ndim == 3 and img.shape[0] > 800 and img.shape[1] > 800
    table = txt.read_text(encoding="utf-8")
    assert table.strip() in capsys.readouterr().out
    rows = {line.split()[0]: line.split()[1:] for line in table.splitlines()[1:]}
    assert list(rows) == ["flat", "gouraud", "phong"]
    # The table's numbers are the lecture's ordering: C0 only in flat, and the
    # overshoot decreasing from flat to Phong.
    c0 = {m: float(v[1]) for m, v in rows.items()}
    over = {m: float(v[3]) for m, v in rows.items()}
    assert c0["flat"] > 0.1 and c0["gouraud"] < 1e-3 and c0["phong"] < 1e-3
    assert over["flat"] > over["gouraud"] > over["phong"] > 0


# --------------------------------------------------------------------- color_solids


def test_color_solids_writes_two_views_of_each_solid(tmp_path):
    paths = color_solids.render(tmp_path)
    assert [p.name for p in paths] == [
        "color_solids_rgb_cube.png",
        "color_solids_hsv_hexcone.png",
    ]
    s = color_solids.SIZE
    cube, hexcone = (iio.imread(p) for p in paths)
    for img in (cube, hexcone):
        assert img.shape == (s, 2 * s + 6, 3) and img.dtype == np.uint8
    # The cube seen from beyond white: the brightest pixel is white, near the middle.
    left = cube[:, :s].astype(int)
    y, x = np.unravel_index(np.argmax(left.sum(axis=2)), left.shape[:2])
    assert left[y, x].min() >= 250
    assert abs(y - s / 2) < 0.1 * s and abs(x - s / 2) < 0.1 * s
    # The hexcone from above: white at the centre of the V = 1 top.
    assert hexcone[s // 2, s // 2].min() >= 250


def _pixel_positions(scene):
    """Rendered linear colours and the world positions they show, covered pixels
    only: float64 [n, 3] each. The positions come from the depth buffer (pixel
    centre and z_ndc unprojected), not from the interpolation under test."""
    result = gpu_shading.render(scene)
    gb = result.gbuffer
    W, H = scene.output.width, scene.output.height
    jj, ii = np.nonzero(gb.coverage)
    ndc = np.stack(
        [
            (ii + 0.5) / W * 2.0 - 1.0,
            1.0 - (jj + 0.5) / H * 2.0,
            gb.depth[jj, ii],
            np.ones(len(ii)),
        ],
        axis=1,
    )
    world_from_clip = np.linalg.inv(camera.clip_from_world(scene.camera, W, H))
    P = ndc @ world_from_clip.T
    return result.linear[jj, ii], P[:, :3] / P[:, 3:]


def test_rgb_cube_pixels_show_their_own_coordinates():
    for scene in color_solids.scenes()["color_solids_rgb_cube"]:
        rgb, P = _pixel_positions(scene)
        assert len(rgb) > 0.3 * color_solids.SIZE**2
        np.testing.assert_allclose(rgb, P, atol=TOL_UNPROJECT)


def test_hexcone_pixels_show_hsv_to_rgb_of_their_hexcone_coordinates():
    """Gouraud interpolation of the vertex colours is the HSV solid itself: RGB is
    linear within each sector, and no triangle crosses a sector boundary."""
    for scene in color_solids.scenes()["color_solids_hsv_hexcone"]:
        rgb, P = _pixel_positions(scene)
        assert len(rgb) > 0.2 * color_solids.SIZE**2
        want = color.hsv_to_rgb(color_solids.hexcone_hsv(P))
        np.testing.assert_allclose(rgb, want, atol=TOL_UNPROJECT)


def test_hexcone_coordinates_round_trip_and_put_the_hues_at_the_corners():
    rng = np.random.default_rng(7)
    hsv = np.stack(
        [
            rng.uniform(0, 360, 500),
            rng.uniform(0.01, 1, 500),
            rng.uniform(0.01, 1, 500),
        ],
        axis=1,
    )
    back = color_solids.hexcone_hsv(color_solids.hexcone_position(hsv))
    np.testing.assert_allclose(back, hsv, atol=1e-9)
    corners = color_solids.hexcone_position(
        np.stack([np.arange(6) * 60.0, np.ones(6), np.ones(6)], axis=1)
    )
    np.testing.assert_allclose(np.linalg.norm(corners[:, [0, 2]], axis=1), 1.0)
    np.testing.assert_allclose(corners[:, 1], 1.0)
    # Red at +x, then counter-clockwise seen from above (+y): yellow towards -z.
    np.testing.assert_allclose(corners[0], [1.0, 1.0, 0.0], atol=1e-12)
    assert corners[1, 2] < 0


def test_hexcone_vertex_colours_are_hsv_to_rgb_of_the_vertices():
    spec = color_solids.hsv_hexcone()
    pos = np.array(spec.get("positions"))
    rgb = np.array(spec.get("colors"))
    np.testing.assert_allclose(
        rgb, color.hsv_to_rgb(color_solids.hexcone_hsv(pos)), atol=1e-12
    )
    # apex black, top centre white, corners the six primaries and secondaries
    np.testing.assert_allclose(rgb[:2], [[0, 0, 0], [1, 1, 1]])
    np.testing.assert_allclose(
        rgb[2:],
        [[1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 1, 1], [0, 0, 1], [1, 0, 1]],
        atol=1e-12,
    )


def test_rgb_cube_is_closed_and_wound_outwards():
    scene = color_solids.scenes()["color_solids_rgb_cube"][0]
    draw = prepare(scene)
    centroids = draw.positions[draw.faces].mean(axis=1)
    outward = np.sum(draw.face_normals * (centroids - 0.5), axis=1)
    assert len(draw.faces) == 12 and np.all(outward > 0)
    np.testing.assert_allclose(draw.colors, draw.positions)


# --------------------------------------------------------------------- brdf_lobes


def test_lobes_peak_at_the_mirror_direction_and_blinn_is_wider():
    for inc in brdf_lobes.INCIDENCE_DEG:
        theta, phong, blinn = brdf_lobes.lobes(inc, 20.0)
        i = int(np.argmin(np.abs(theta - inc)))
        assert theta[i] == pytest.approx(inc)
        assert phong[i] == pytest.approx(1.0) and blinn[i] == pytest.approx(1.0)
        assert np.argmax(phong) == i and np.argmax(blinn) == i
        # In the plane of incidence angle(N, H) = angle(R, V) / 2.
        off = np.abs(theta - inc) > 1.0
        assert np.all(blinn[off & (phong > 0)] > phong[off & (phong > 0)])
        _, _, blinn4 = brdf_lobes.lobes(inc, 80.0)
        near = np.abs(theta - inc) < 15.0
        np.testing.assert_allclose(blinn4[near], phong[near], atol=0.02)
        # Light and viewer on the same side of N, beyond 90 degrees from R: nothing.
        assert np.all(phong[theta < inc - 90.0] == 0.0)


def test_brdf_lobes_writes_the_figure(tmp_path):
    path = brdf_lobes.render(tmp_path)
    assert path == tmp_path / "brdf_lobes.png"
    img = iio.imread(path)
    assert img.shape[0] > 400 and img.shape[1] > 800
    # Not a blank figure: the lobes' colours are there.
    assert len(np.unique(img.reshape(-1, img.shape[-1]), axis=0)) > 100
