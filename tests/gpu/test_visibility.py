"""The exact visibility rule (raster rules 1-4 and 7 of
:mod:`gpu_shading.backends.reference`): the oracle computes it exactly, and the compute
backend (``rule="exact"``, ``wgsl/compute/rule_exact.wgsl``) picks the oracle's
triangle on every pixel -- demo scenes, hard cases, random soups, coplanar overlaps,
meshes far from the origin -- with colour within 1 framebuffer level.

GPU tests run on lavapipe (GPU_SHADING_ADAPTER=cpu), which has shader-f64 and
shader-int64; they skip where the adapter lacks them.
"""

from __future__ import annotations

import os
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from benchmarks.visibility import id_scene, triangle_mesh
from gpu_shading import color, testing
from gpu_shading import raster as oracle_raster
from gpu_shading.backends import reference
from gpu_shading.frame import SUBPIXEL
from gpu_shading.mesh import prepare
from gpu_shading.scene import Scene
from gpu_shading.scene.toml import load_scene

os.environ.setdefault("GPU_SHADING_ADAPTER", "cpu")

DEMOS = sorted(
    (Path(__file__).resolve().parents[2] / "demos" / "scenes").glob("*.toml")
)
ONE = oracle_raster.DEPTH_ONE
F32 = st.floats(width=32, allow_nan=False, allow_infinity=False)


def _f32_range(lo: float, hi: float):
    return st.floats(float(np.float32(lo)), float(np.float32(hi)), width=32)


# --------------------------------------------------------------------- the oracle


def _exact_floor_ratio(n: float, w: float, s: float) -> int:
    q = Fraction(s) * (Fraction(n) / Fraction(w) + 1) / 2 + Fraction(1, 2)
    return q.numerator // q.denominator


@settings(max_examples=300, deadline=None)
@given(
    x=st.floats(-40.0, 40.0, width=32),
    w=_f32_range(1e-3, 1e4),
    size=st.integers(1, 16384),
)
def test_snapping_is_the_exact_floor(x, w, size):
    """X = floor(128 W (x/w + 1) + 1/2) as the exact rational, whatever float64
    division rounds to (rules 3-4)."""
    x = float(np.clip(x, -33 * w, 33 * w))  # inside the guard band
    s = float(SUBPIXEL * size)
    got = oracle_raster._floor_ratio(np.array([x]), np.array([w]), s)[0]
    assert got == _exact_floor_ratio(x, w, s)


def test_snapping_on_grid_midpoints():
    """Values exactly on a rounding boundary (x_win 256 + 1/2 an integer) and one
    float32 step either side: the exact floor, where float64 x/w alone may err."""
    rng = np.random.default_rng(3)
    W = 512
    for _ in range(2000):
        X = int(rng.integers(-2000, 2000))
        w = np.float32(rng.uniform(0.5, 50.0))
        # x with 128 W (x/w + 1) + 1/2 = X: x = w ((X - 1/2) / (128 W) - 1)
        x0 = np.float32(float(w) * ((X - 0.5) / (128 * W) - 1.0))
        for x in (np.nextafter(x0, -np.inf), x0, np.nextafter(x0, np.inf)):
            s = float(SUBPIXEL * W)
            got = oracle_raster._floor_ratio(
                np.array([float(x)]), np.array([float(w)]), s
            )[0]
            assert got == _exact_floor_ratio(float(x), float(w), s)


@settings(max_examples=300, deadline=None)
@given(z=F32, w=_f32_range(1e-3, 1e5))
def test_vertex_depth_is_the_exact_floor(z, w):
    """Z = floor(2^28 z / w) clamped to [0, 2^28], exactly (rule 7)."""
    got = oracle_raster.vertex_depth(np.array([z]), np.array([w]))[0]
    q = Fraction(ONE) * Fraction(z) / Fraction(w)
    assert got == min(max(q.numerator // q.denominator, 0), ONE)


@settings(max_examples=300, deadline=None)
@given(
    A=st.integers(1, (1 << 47) - 1),
    e=st.tuples(st.floats(0, 1), st.floats(0, 1)),
    Z=st.tuples(*[st.integers(0, ONE)] * 3),
)
def test_pixel_depth_is_the_exact_floor(A, e, Z):
    """D = floor(sum E_k Z_k / A) exactly, for edge functions up to 2^47."""
    e1 = int(e[0] * A)
    e2 = int(e[1] * (A - e1))
    E = np.array([[A - e1 - e2, e1, e2]], np.int64)
    got = oracle_raster.pixel_depth(E, np.array([Z], np.int64), np.array([A]))[0]
    assert got == sum(int(a) * b for a, b in zip(E[0], Z, strict=True)) // A


def test_transform_products_are_exact():
    """Rule 1: fused or not, the float64 sums of float32 x float32 products round the
    same (each product is exact), so the order stated is all that defines them."""
    rng = np.random.default_rng(0)
    p = rng.normal(0, 100, (500, 3)).astype(np.float32)
    m = rng.normal(0, 1, (4, 4)).astype(np.float32)
    pd, md = p.astype(np.float64), m.astype(np.float64)
    for i in range(3):
        for j in range(4):
            prod = md[j, i] * pd[:, i]
            exact = [Fraction(float(a)) * Fraction(float(md[j, i])) for a in pd[:, i]]
            assert all(
                Fraction(float(a)) == b for a, b in zip(prod, exact, strict=True)
            )
    out = oracle_raster.transform(p, m)
    assert out.dtype == np.float64
    assert np.array_equal(out, out.astype(np.float32).astype(np.float64))


# --------------------------------------------------------------------- GPU vs oracle


@pytest.fixture(scope="module")
def exact(gpu):
    from gpu_shading.backends.compute.programs import rule_needs

    missing = rule_needs(gpu)
    if missing:
        pytest.skip(f"the exact rule needs {missing}")
    return gpu


def levels(linear: np.ndarray) -> np.ndarray:
    """Framebuffer levels: the 8-bit value before the gamma LUT."""
    return color.quantize(linear).astype(np.int64)


def assert_same_visibility(scene: Scene, gpu, **options) -> dict:
    """Triangle id equal to the oracle's on every pixel (coverage included), colour
    within 1 framebuffer level everywhere. Returns the level-difference counts."""
    draw = prepare(scene)
    ref = reference.render(scene, draw)
    out = testing.ComputeProbe(scene, draw, gpu=gpu, rule="exact", **options).render()
    a, b = out.gbuffer.triangle_id, ref.gbuffer.triangle_id
    bad = np.argwhere(a != b)
    assert not len(bad), (
        f"{len(bad)} pixels show another triangle; first (x={bad[0][1]}, "
        f"y={bad[0][0]}): GPU {a[tuple(bad[0])]}, oracle {b[tuple(bad[0])]}"
    )
    assert np.array_equal(out.gbuffer.depth, ref.gbuffer.depth)
    diff = np.abs(levels(out.linear) - levels(ref.linear)).max(axis=-1)
    assert diff.max() <= 1, f"colour differs by {diff.max()} framebuffer levels"
    return {int(k): int((diff == k).sum()) for k in np.unique(diff)}


@pytest.mark.parametrize("cull", [False, True], ids=["no_cull", "cull"])
@pytest.mark.parametrize("path", DEMOS, ids=[p.stem for p in DEMOS])
def test_demo_scene(exact, path, cull):
    scene = load_scene(path).with_shading(cull_backfaces=cull)
    assert_same_visibility(scene, exact)


def test_hard_cases(exact):
    from support.hard_cases import CASES

    for case in CASES:
        assert_same_visibility(case.build(), exact)


@pytest.mark.parametrize("opts", [{"vis": "two-pass"}, {"small": (0, 0)}], ids=str)
def test_other_paths_are_exact_too(exact, opts):
    """The two-pass visibility scheme and the tile path give the same ids."""
    assert_same_visibility(load_scene(DEMOS[0]), exact, **opts)


# Random scenes: unlit flat colours per object (an id difference shows as a colour
# difference), a perspective camera at `origin` + (0, 0, 4) looking down -z.


_mesh = triangle_mesh


def _scene(meshes, origin=(0.0, 0.0, 0.0), size=(48, 40), mode="flat") -> Scene:
    return id_scene(
        meshes, origin, size, mode, eye_offset=(0, 0, 4), ambient=1.0, gamma="none"
    )


PROPS = settings(
    max_examples=8,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
_point = st.tuples(
    st.floats(-2.5, 2.5), st.floats(-2.5, 2.5), st.floats(-3.0, 4.5)
)  # z up to 4.5: some vertices behind the eye (at z = 4), clipped
_soup = st.lists(st.tuples(_point, _point, _point), min_size=1, max_size=12)


@PROPS
@given(soup=_soup, mode=st.sampled_from(["flat", "gouraud", "phong"]))
def test_random_soup(exact, soup, mode):
    meshes = [_mesh(np.array(t), [[0, 1, 2]]) for t in soup]
    assert_same_visibility(_scene(meshes, mode=mode), exact)


def _coplanar(n, normal, offsets, rotation):
    """n quads in one plane through the origin with the given normal, each shifted
    in the plane and rotated: overlapping, at exactly one depth per point."""
    nrm = np.asarray(normal, float)
    nrm /= np.linalg.norm(nrm)
    u = np.cross(nrm, [0.3, 1.0, 0.1])
    u /= np.linalg.norm(u)
    v = np.cross(nrm, u)
    meshes = []
    for k in range(n):
        c, s = np.cos(rotation[k]), np.sin(rotation[k])
        ox, oy = offsets[k]
        corners = []
        for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            x, y = c * a - s * b + ox, s * a + c * b + oy
            corners.append(x * u + y * v)
        meshes.append(_mesh(corners, [[0, 1, 2], [0, 2, 3]]))
    return meshes


@PROPS
@given(
    n=st.integers(2, 6),
    normal=st.tuples(st.floats(-0.7, 0.7), st.floats(-0.7, 0.7), st.just(1.0)),
    data=st.data(),
)
def test_coplanar_overlaps(exact, n, normal, data):
    offsets = data.draw(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
                                 min_size=n, max_size=n))  # fmt: skip
    rotation = data.draw(st.lists(st.floats(0, 3.2), min_size=n, max_size=n))
    assert_same_visibility(_scene(_coplanar(n, normal, offsets, rotation)), exact)


@PROPS
@given(
    soup=_soup,
    exponent=st.integers(3, 7),
    direction=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)),
)
def test_far_from_the_origin(exact, soup, exponent, direction):
    origin = np.asarray(direction) * 10.0**exponent
    meshes = [_mesh(np.array(t) + origin, [[0, 1, 2]]) for t in soup]
    assert_same_visibility(_scene(meshes, origin), exact)


@pytest.mark.slow
@settings(max_examples=150, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
@given(soup=_soup, exponent=st.integers(0, 7), mode=st.sampled_from(["flat", "phong"]))
def test_random_soup_many(exact, soup, exponent, mode):
    origin = np.array([0.3, -0.2, 0.1]) * 10.0**exponent
    meshes = [_mesh(np.array(t) + origin, [[0, 1, 2]]) for t in soup]
    assert_same_visibility(_scene(meshes, origin, mode=mode), exact)


# --------------------------------------------------------------------- the fallback


def test_fallback_is_named(gpu):
    """Without shader-f64 (or shader-int64) ``auto`` falls back to float32 and
    ``exact`` is refused naming what is missing."""
    from dataclasses import replace

    from gpu_shading.backends.compute.programs import check_rule, rule_line
    from gpu_shading.errors import DeviceError

    gpu = replace(gpu, features=gpu.features | {"shader-f64", "shader-int64"})
    no_f64 = replace(gpu, features=gpu.features - {"shader-f64"})
    assert check_rule(no_f64, "auto", "i64") == "float32"
    assert check_rule(gpu, "float32", "i64") == "float32"
    with pytest.raises(DeviceError, match="shader-f64"):
        check_rule(no_f64, "exact", "i64")
    with pytest.raises(DeviceError, match="wide='i64'"):
        check_rule(gpu, "exact", "i32")
    assert check_rule(gpu, "auto", "i32") == "float32"
    assert "float32 fallback" in rule_line(no_f64) and "shader-f64" in rule_line(no_f64)
    with pytest.raises(ValueError, match="rule"):
        check_rule(gpu, "f16", "i64")


def test_info_and_explain_name_the_rule(exact, tmp_path, capsys):
    """``gpu-shading info`` and ``render --explain`` say which rule the compute
    backend gets here; on an adapter without shader-f64, the fallback and why."""
    from dataclasses import replace

    from gpu_shading.backends.compute.programs import rule_line
    from gpu_shading.cli import main

    assert main(["info"]) == 0
    assert "raster rule (compute): exact" in capsys.readouterr().out
    out = tmp_path / "s.png"
    argv = ["render", str(DEMOS[0]), "-o", str(out), "--backend", "compute"]
    assert main([*argv, "--explain"]) == 0
    assert "raster:   exact" in capsys.readouterr().out
    no_f64 = replace(exact, features=exact.features - {"shader-f64"})
    assert "float32 fallback (lacks shader-f64)" in rule_line(no_f64)


def test_visibility_study_rows(exact):
    """``python -m benchmarks --visibility``'s agreement rows on one small scene: the
    exact rule agrees with the oracle on every pixel."""
    from benchmarks import visibility

    rows = visibility.agreement(
        visibility.coplanar_stack(3).with_output(width=64, height=48), exact
    )
    assert [r["rule"] for r in rows] == ["exact", "float32"]
    assert rows[0]["id_pixels"] == 0 and max(rows[0]["levels"]) <= 1
