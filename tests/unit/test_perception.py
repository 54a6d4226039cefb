"""Mach bands measured on flat, Gouraud and Phong shading (gpu_shading.perception)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import gpu_shading
from gpu_shading import perception
from gpu_shading.errors import SceneError
from gpu_shading.mesh import prepare
from gpu_shading.perception import (
    LateralInhibition,
    faceted_cylinder,
    kink_band_peak,
    mach_band_scene,
    measure,
    relative_luminance,
    step_band_peak,
)

from support.perception_cases import (
    TOL,
    _left_right,
)

# --------------------------------------------------------------------- luminance


def test_relative_luminance_of_white_and_primaries():
    assert relative_luminance([1.0, 1.0, 1.0]) == pytest.approx(1.0, abs=TOL["exact"])
    # BT.709 prints the weights to 4 decimals; the XYZ matrix is derived from the
    # primaries' chromaticities.
    np.testing.assert_allclose(
        relative_luminance(np.eye(3)), [0.2126, 0.7152, 0.0722], atol=5e-5
    )


def test_relative_luminance_keeps_leading_shape_and_rejects_non_rgb():
    rgb = np.random.default_rng(1).random((4, 5, 3))
    y = relative_luminance(rgb)
    assert y.shape == (4, 5)
    assert y[2, 3] == pytest.approx(rgb[2, 3] @ relative_luminance(np.eye(3)))
    with pytest.raises(ValueError, match="shape"):
        relative_luminance(np.zeros((4, 2)))


# --------------------------------------------------------------------- the eye


def test_dog_kernel_has_unit_sum_is_symmetric_and_inhibits_around_the_centre():
    model = LateralInhibition()
    k = model.kernel()
    assert len(k) == 2 * model.radius_px + 1
    assert k.sum() == pytest.approx(1.0, abs=TOL["exact"])
    np.testing.assert_allclose(k, k[::-1], atol=TOL["exact"])
    c = model.radius_px
    assert k[c] > 0 and k[c + int(2 * model.sigma_surround_px)] < 0


def test_dog_of_a_pure_step_overshoots_on_the_bright_side_undershoots_on_the_dark():
    model = LateralInhibition()
    x = np.arange(400) + 0.5
    step = np.where(x < 200, 0.2, 0.7)
    D = model.band(step)
    R = model.response(step)
    peak = step_band_peak(0.5, model)
    assert peak > 0.05
    # The bright side rises above its own level, the dark side dips below its own
    # (by a little less than D, which is measured against the blurred step).
    assert 0.5 * peak < R[200:240].max() - 0.7 < peak
    assert 0.5 * peak < 0.2 - R[160:200].min() < peak
    assert D[200:240].max() == pytest.approx(peak, rel=TOL["dog_rel"])
    assert -D[160:200].min() == pytest.approx(peak, rel=TOL["dog_rel"])
    # Far from the step the eye sees the true levels.
    np.testing.assert_allclose(R[:100], 0.2, atol=1e-9)
    np.testing.assert_allclose(R[300:], 0.7, atol=1e-9)


def test_band_grows_with_the_surround_weight():
    x = np.arange(300) + 0.5
    step = np.where(x < 150, 0.0, 1.0)
    peaks = [
        LateralInhibition(surround_weight=k).band(step).max() for k in (0.2, 0.5, 0.8)
    ]
    assert peaks[0] < peaks[1] < peaks[2]


def test_dog_reproduces_a_linear_ramp_and_puts_bands_at_its_knees():
    """Mach's own figure: a ramp between two plateaus looks bright where it meets
    the upper plateau and dark where it meets the lower one."""
    model = LateralInhibition()
    x = np.arange(400) + 0.5
    ramp = np.clip((x - 150) / 100, 0.0, 1.0) * 0.6 + 0.2  # knees at 150 and 250
    D = model.band(ramp)
    r = model.radius_px
    np.testing.assert_allclose(D[150 + r : 250 - r], 0.0, atol=1e-12)
    slope = 0.6 / 100
    peak = kink_band_peak(slope, model)
    assert D[240:260].max() == pytest.approx(peak, rel=TOL["dog_rel"])
    assert -D[140:160].min() == pytest.approx(peak, rel=TOL["dog_rel"])
    assert D[140:160].max() < 0.1 * peak and D[240:260].min() > -0.1 * peak


@pytest.mark.parametrize(
    "kw",
    [
        {"sigma_center_px": 0.0},
        {"sigma_center_px": 7.0},
        {"sigma_surround_px": float("nan")},
        {"surround_weight": 1.0},
        {"surround_weight": -0.1},
    ],
)
def test_lateral_inhibition_rejects_bad_parameters(kw):
    with pytest.raises(ValueError):
        LateralInhibition(**kw)


# --------------------------------------------------------------------- the scene


def test_faceted_cylinder_sides_have_the_documented_normals_and_triangles(setup):
    draw = prepare(setup.scene)
    theta = setup.face_angles()
    want = np.stack([np.sin(theta), np.zeros_like(theta), np.cos(theta)], axis=1)
    np.testing.assert_allclose(draw.face_normals[0::2], want, atol=1e-12)
    np.testing.assert_allclose(draw.face_normals[1::2], want, atol=1e-12)
    # Radial vertex normals, as given (normals="file").
    p = draw.positions
    radial = p * [1, 0, 1] / np.linalg.norm(p * [1, 0, 1], axis=1, keepdims=True)
    np.testing.assert_allclose(draw.normals, radial, atol=1e-12)


def test_faceted_cylinder_rejects_too_few_sections():
    with pytest.raises(ValueError, match="sections"):
        faceted_cylinder(2, 1.0, 1.0)


def test_gbuffer_sides_change_where_the_geometry_puts_the_edges(setup):
    result = gpu_shading.render(setup.scene, shading="flat")
    row = setup.scene.output.height // 2
    side = np.where(
        result.gbuffer.triangle_id[row] >= 0, result.gbuffer.triangle_id[row] // 2, -1
    )
    x = np.arange(setup.scene.output.width) + 0.5
    change = np.nonzero(side[1:] != side[:-1])[0]  # between pixel i and i + 1
    x_v = setup.window_x(setup.edge_points())
    visible = np.append(setup.front_sides(), setup.front_sides()[-1] + 1)
    expected = np.sort(x_v[visible % setup.sections])
    assert len(change) == len(expected)
    assert np.all((x[change] <= expected) & (expected <= x[change + 1]))
    np.testing.assert_array_equal(side, setup.side_at(x))


def test_measure_rejects_a_setup_whose_geometry_disagrees_with_the_gbuffer(setup):
    wrong = dataclasses.replace(setup, sections=10)  # the mesh still has 12 sides
    with pytest.raises(ValueError, match="geometry says"):
        measure("flat", setup=wrong)


def test_measure_rejects_an_image_too_narrow_for_the_eye_model():
    with pytest.raises(ValueError, match="no edge"):
        measure("flat", setup=mach_band_scene(sections=16, width=64))


def test_measure_names_a_bad_backend_and_row(setup):
    with pytest.raises(SceneError, match="backend"):
        measure("flat", backend="raytracer", setup=setup)
    with pytest.raises(ValueError, match="row"):
        measure("flat", setup=setup, row=setup.scene.output.height)


# --------------------------------------------------------------------- the numbers


def test_every_interior_edge_is_measured(bands, setup):
    assert setup.sections == 12
    for m in bands.values():
        # Edges at +-15 and +-45 degrees; those at +-75 are the silhouette (the
        # sides at +-90 degrees are seen edge-on).
        want = setup.window_x(setup.edge_points())[[11, 0, 1, 2]]
        np.testing.assert_allclose(m.edges_px, want)


def test_flat_c0_jump_equals_the_adjacent_faces_diffuse_difference(bands, setup):
    m = bands["flat"]
    left, right = _left_right(setup, m)
    want = setup.diffuse_luminance(right) - setup.diffuse_luminance(left)
    np.testing.assert_allclose(m.c0, want, atol=TOL["fit_exact"])
    np.testing.assert_allclose(m.c1, 0.0, atol=TOL["fit_exact"])
    assert m.max_c0 > 0.3


def test_gouraud_is_continuous_but_its_slope_jumps_by_the_analytic_amount(bands, setup):
    m = bands["gouraud"]
    np.testing.assert_allclose(m.c0, 0.0, atol=TOL["snap_c0"])
    # Within side theta the colour is linear in x / r between the vertex colours
    # Y_kd cos(phi - a) at x / r = sin(phi), so its slope is
    # -Y_kd (tan(theta) cos(a) - sin(a)) and the jump -Y_kd cos(a) dtan(theta).
    left, right = _left_right(setup, m)
    y_kd = float(relative_luminance(setup.kd))
    a = math.radians(setup.light_deg)
    want = -y_kd * math.cos(a) * (np.tan(right) - np.tan(left))
    np.testing.assert_allclose(m.c1, want, rtol=TOL["snap_c1_rel"])
    assert m.max_c1 > 0.5


def test_phong_has_no_jump_and_a_much_smaller_slope_jump_of_the_analytic_size(
    bands, setup
):
    m = bands["phong"]
    np.testing.assert_allclose(m.c0, 0.0, atol=TOL["phong_c0"])
    # The renormalised lerp of two unit normals Delta apart turns at d(angle)/dt =
    # sin(Delta) at both ends, so at the edge (angle phi_e) the slope per x / r on a
    # side of projected width w is -Y_kd sin(phi_e - a) sin(Delta) / w: it jumps
    # because the two sides' widths differ.
    phi = setup.vertex_angles()
    n = setup.sections
    j = m.right_side
    w_l = np.sin(phi[j]) - np.sin(phi[(j - 1) % n])
    w_r = np.sin(phi[(j + 1) % n]) - np.sin(phi[j])
    y_kd = float(relative_luminance(setup.kd))
    a = math.radians(setup.light_deg)
    want = -y_kd * np.sin(phi[j] - a) * math.sin(2 * math.pi / n) * (1 / w_r - 1 / w_l)
    np.testing.assert_allclose(m.c1, want, rtol=TOL["phong_c1_rel"])


def test_lecture_ordering_flat_strongest_gouraud_next_phong_weakest(bands):
    flat, gouraud, phong = bands["flat"], bands["gouraud"], bands["phong"]
    # C0: only flat shading jumps.
    assert flat.max_c0 > 1000 * max(gouraud.max_c0, phong.max_c0)
    # C1: Gouraud's kinks are sharper than Phong's (flat has none within a side).
    assert gouraud.max_c1 > 1.5 * phong.max_c1 > 100 * flat.max_c1
    assert np.all(np.abs(gouraud.c1) > np.abs(phong.c1))
    # What the eye model sees, edge by edge and overall.
    bf, bg, bp = (np.maximum(m.overshoot, m.undershoot) for m in bands.values())
    assert np.all(bf > bg) and np.all(bg > bp) and np.all(bp > 0)
    assert flat.max_band > 10 * gouraud.max_band
    assert gouraud.max_band > 1.4 * phong.max_band


def test_flat_bands_are_the_dog_of_a_step_of_the_measured_jump(bands):
    m = bands["flat"]
    want = np.array([step_band_peak(c, m.model) for c in m.c0])
    np.testing.assert_allclose(m.overshoot, want, rtol=TOL["dog_rel"])
    np.testing.assert_allclose(m.undershoot, want, rtol=TOL["dog_rel"])


def test_gouraud_ridges_make_bright_bands_of_the_dog_kink_size(bands):
    """The lit cylinder is a dome: every Gouraud kink bends down (c1 < 0), so the
    eye sees a bright line at each edge and no dark one."""
    m = bands["gouraud"]
    assert np.all(m.c1 < 0)
    want = np.array([kink_band_peak(c / m.radius_px, m.model) for c in m.c1])
    np.testing.assert_allclose(m.overshoot, want, rtol=TOL["dog_rel"])
    np.testing.assert_allclose(m.undershoot, 0.0, atol=1e-6)


def test_profiles_have_the_image_width_and_match_the_rendered_strip(bands, setup):
    W, H = setup.scene.output.width, setup.scene.output.height
    for mode, m in bands.items():
        assert m.mode == mode and m.backend == "reference"
        for a in (m.x_px, m.luminance, m.response, m.band, m.side):
            assert a.shape == (W,)
        assert m.strip.shape == (H, W, 3) and m.strip.dtype == np.uint8
        assert np.all(m.luminance[m.side < 0] == 0.0)
        assert m.luminance[m.side >= 0].min() > 0.0


def test_table_lists_every_mode(bands):
    text = perception.table(bands)
    for mode in ("flat", "gouraud", "phong"):
        assert mode in text
