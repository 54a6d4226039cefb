"""The compute backend's raster stage alone (``gpu_shading.backends.compute``), fed the
same snapped vertices as the oracle: coverage and triangle ids must be identical to
``reference.rasterize``, shared edges watertight, large triangles complete.

GPU tests run on lavapipe (GPU_SHADING_ADAPTER=cpu).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gpu_shading import testing
from gpu_shading.backends import reference
from gpu_shading.frame import SUBPIXEL, ScreenTriangles
from gpu_shading.mesh import prepare
from gpu_shading.scene.toml import load_scene

from support.tolerances import TOLERANCES

os.environ.setdefault("GPU_SHADING_ADAPTER", "cpu")
compute = pytest.importorskip("gpu_shading.backends.compute")

DEMOS = sorted(
    (Path(__file__).resolve().parents[2] / "demos" / "scenes").glob("*.toml")
)
W, H = 40, 32  # soup tests: small, and not a multiple of the 16-px tile
# Both raster paths: one invocation per triangle (the default for triangles this
# small) and 16 x 16 tiles for all (small=(0, 0)), with 16 or 1 rows per invocation;
# tiles owned by one workgroup without atomics (by default with the one-pass
# visibility once a frame had large triangles; owned_max=2048: from the first
# frame), with atomics for every item (owned_max=0), or owned up to the first item
# of a tile and the rest with atomics (owned_max=1). Each also with the edge
# functions in pairs of i32 (adapters without shader-int64).
PATHS = {
    "small": {},
    "tiles": {"small": (0, 0)},
    "tiles_owned": {"small": (0, 0), "owned_max": 2048},
    "tiles_atomic": {"small": (0, 0), "owned_max": 0},
    "tiles_spill": {"small": (0, 0), "owned_max": 1},
    "tiles_1row": {"small": (0, 0), "tile_rows": 1},
    "small_i32": {"wide": "i32"},
    "tiles_i32": {"small": (0, 0), "wide": "i32"},
}


@pytest.fixture(scope="module")
def raster(gpu):
    """ComputeRaster instances shared by the tests of this module, by options."""
    cache = {}

    def get(width, height, **options):
        key = (width, height, tuple(sorted(options.items())))
        if key not in cache:
            cache[key] = testing.ComputeRaster(width, height, gpu=gpu, **options)
        return cache[key]

    return get


def screen_tris(X, Y, z=None, face=None) -> ScreenTriangles:
    """Triangles from snapped window coordinates int [T, 3] (1/256 px), oriented and
    with degenerate ones removed by the oracle's own ``orient``."""
    X = np.asarray(X, np.int64).reshape(-1, 3)
    Y = np.asarray(Y, np.int64).reshape(-1, 3)
    T = len(X)
    z = np.full((T, 3), 0.5) if z is None else np.asarray(z, np.float64).reshape(T, 3)
    face = np.arange(T) if face is None else np.asarray(face, np.int64)
    eye = np.broadcast_to(np.eye(3), (T, 3, 3))
    return reference.orient(X, Y, z, np.ones((T, 3)), face, eye, False)


def mismatch_message(ref_t, got_t, tris) -> str:
    bad = np.argwhere(ref_t != got_t)
    j, i = bad[0]
    return (
        f"{len(bad)} pixels differ; first at (x={i}, y={j}): oracle triangle "
        f"{ref_t[j, i]}, GPU {got_t[j, i]} (of {len(tris.X)})"
    )


# --------------------------------------------------------------------- demo scenes


def assert_same_or_depth_tie(tris, ref_t, got_t) -> int:
    """Coverage identical; a pixel may go to a different triangle only where the
    oracle's float64 depths of the two differ by less than float32 interpolation can
    resolve (TOLERANCES["compute_depth_tie_abs"]). ``ref_t``, ``got_t``: int [H, W]
    indices into ``tris``. Returns the number of such ties."""
    assert np.array_equal(got_t >= 0, ref_t >= 0), "coverage differs"
    ties = np.argwhere(got_t != ref_t)
    for j, i in ties:
        gap = _oracle_depth(tris, got_t[j, i], i, j) - _oracle_depth(
            tris, ref_t[j, i], i, j
        )
        assert 0 <= gap <= TOLERANCES["compute_depth_tie_abs"], (
            f"pixel (x={i}, y={j}): GPU triangle {got_t[j, i]} is {gap:.3g} behind "
            f"the oracle's {ref_t[j, i]}"
        )
    return len(ties)


def covering_index(tris, face: int, i: int, j: int) -> int:
    """The index of the triangle of ``face`` in ``tris`` that covers pixel (i, j)
    by the oracle's rules (integer edge functions, top-left rule), or -1."""
    px, py = i * SUBPIXEL + SUBPIXEL // 2, j * SUBPIXEL + SUBPIXEL // 2
    for k in np.nonzero(tris.face == face)[0]:
        X, Y = tris.X[k], tris.Y[k]
        ok = True
        for a, b in ((1, 2), (2, 0), (0, 1)):
            dx, dy = X[b] - X[a], Y[b] - Y[a]
            E = dx * (py - Y[a]) - dy * (px - X[a])
            top_left = (dy == 0 and dx > 0) or dy < 0
            ok &= E > 0 or (E == 0 and top_left)
        if ok:
            return int(k)
    return -1


def assert_faces_same_or_depth_tie(tris, ref_t, got_face) -> int:
    """:func:`assert_same_or_depth_tie` for a GPU result given as face ids (a
    G-buffer's triangle_id): each differing pixel is mapped to the face's triangle
    that covers it."""
    ref_face = np.where(ref_t >= 0, tris.face[np.maximum(ref_t, 0)], -1)
    got_t = ref_t.copy()
    for j, i in np.argwhere(got_face != ref_face):
        got_t[j, i] = (
            covering_index(tris, got_face[j, i], i, j) if got_face[j, i] >= 0 else -1
        )
    return assert_same_or_depth_tie(tris, ref_t, got_t)


@pytest.mark.parametrize(
    "opts", [{"vis": "atomic64"}, {"vis": "two-pass"}, {"wide": "i32"}], ids=str
)
@pytest.mark.parametrize("path", DEMOS, ids=[p.stem for p in DEMOS])
def test_demo_scene_coverage_identical(raster, path, opts):
    """The oracle's snapped triangles through the GPU raster stage: coverage pixel
    for pixel, triangle ids too except at float32 depth ties (two faces meeting at a
    fold, e.g. a cylinder's cap and far wall; none in most scenes)."""
    scene = load_scene(path)
    W_, H_ = scene.output.width, scene.output.height
    for cull in (False, True):
        s = scene.with_shading(cull_backfaces=cull)
        tris = reference.setup(prepare(s), s)
        ref_t, _, _ = reference.rasterize(tris, W_, H_)
        got = raster(W_, H_, **opts).rasterize(tris)
        assert (ref_t >= 0).sum() > 1000, "the scene should cover something"
        ties = assert_same_or_depth_tie(tris, ref_t, got.tri_index)
        assert ties <= 1e-4 * (ref_t >= 0).sum()
        if raster(W_, H_, **opts).rule == "exact":  # the oracle's depth, no ties
            assert ties == 0
            assert np.array_equal(got.tri_index, ref_t)


# --------------------------------------------------------------------- soups

# Vertex coordinates: anywhere on the sub-pixel grid, exactly on pixel centres (edges
# and vertices through centres: the top-left rule decides), or on pixel corners;
# some beyond the viewport (box clipping).
_coord_x = st.one_of(
    st.integers(-3 * SUBPIXEL, (W + 3) * SUBPIXEL),
    st.integers(-2, W + 2).map(lambda i: i * SUBPIXEL + SUBPIXEL // 2),
    st.integers(-2, W + 2).map(lambda i: i * SUBPIXEL),
)
_coord_y = st.one_of(
    st.integers(-3 * SUBPIXEL, (H + 3) * SUBPIXEL),
    st.integers(-2, H + 2).map(lambda i: i * SUBPIXEL + SUBPIXEL // 2),
    st.integers(-2, H + 2).map(lambda i: i * SUBPIXEL),
)
_vertex = st.tuples(_coord_x, _coord_y)
_soup = st.lists(st.tuples(_vertex, _vertex, _vertex), min_size=1, max_size=14)


def _examples(n: int) -> int:
    """At least ``n`` examples (each costs a few ms), more under a profile that asks
    for more (conftest.py: HYPOTHESIS_PROFILE=thorough)."""
    return max(n, settings.default.max_examples)


SOUP_SETTINGS = settings(
    max_examples=_examples(200),
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)


def _soup_arrays(soup):
    a = np.array(soup, np.int64)  # [T, 3, 2]
    return a[..., 0], a[..., 1]


@SOUP_SETTINGS
@given(soup=_soup, data=st.data())
def test_soup_identical_to_oracle(raster, soup, data):
    """Overlapping triangles at distinct constant depths: ids identical, pixel for
    pixel, including pixel centres exactly on edges and vertices."""
    X, Y = _soup_arrays(soup)
    T = len(X)
    layer = data.draw(st.permutations(range(T)))
    z = np.repeat((np.array(layer, np.float64)[:, None] + 1.0) / (T + 1.0), 3, axis=1)
    face = np.array(data.draw(st.permutations(range(T))))
    tris = screen_tris(X, Y, z, face)
    ref_t, _, _ = reference.rasterize(tris, W, H)
    for path in PATHS.values():
        got = raster(W, H, **path).rasterize(tris)
        assert np.array_equal(got.tri_index, ref_t), mismatch_message(
            ref_t, got.tri_index, tris
        )


@SOUP_SETTINGS
@given(soup=_soup, data=st.data())
def test_soup_sloped_depth(raster, soup, data):
    """Random depths per vertex: coverage identical; where the winner differs, the
    two candidates' oracle depths are within float32 interpolation error (a tie) --
    and under the exact rule (the default where the adapter has it) ids and depths
    are the oracle's exactly."""
    X, Y = _soup_arrays(soup)
    T = len(X)
    z = np.array(
        data.draw(st.lists(st.floats(0.0, 1.0), min_size=3 * T, max_size=3 * T))
    )
    tris = screen_tris(X, Y, z.reshape(T, 3))
    ref_t, ref_depth, _ = reference.rasterize(tris, W, H)
    got = raster(W, H).rasterize(tris)
    assert_same_or_depth_tie(tris, ref_t, got.tri_index)
    if raster(W, H).rule == "exact":  # the fixed-point depth of rule 7: identical
        assert np.array_equal(got.tri_index, ref_t), mismatch_message(
            ref_t, got.tri_index, tris
        )
        assert np.array_equal(got.depth, ref_depth)
    # Every path computes the same depths (the tile paths step them down a column,
    # the small path per pixel): identical results.
    for name in ("tiles", "tiles_owned", "tiles_atomic", "tiles_spill", "tiles_1row"):
        tiles = raster(W, H, **PATHS[name]).rasterize(tris)
        assert np.array_equal(tiles.tri_index, got.tri_index), name
        assert np.array_equal(tiles.depth, got.depth), name


def _egcd(a: int, b: int) -> tuple[int, int, int]:
    """(g, s, t) with s a + t b = g = gcd(a, b) (up to sign)."""
    if b == 0:
        return a, 1, 0
    g, s, t = _egcd(b, a % b)
    return g, t, s - (a // b) * t


def thin_slivers(width: int, height: int, n: int, seed: int = 7):
    """Triangles of twice-area 3 that hold one pixel centre p strictly inside (their
    edge functions are 1, 1, 1 there), with vertices a million sub-pixels and more
    away: p + D, p + w and p - w - D for D coprime and D x w = 1. p is never in the
    top row of its 16 x 16 tile, so a tile column's walk starts above it, outside."""
    rng = np.random.default_rng(seed)
    X, Y = np.zeros((n, 3), np.int64), np.zeros((n, 3), np.int64)
    k = 0
    while k < n:
        i, j = int(rng.integers(0, width)), int(rng.integers(1, height))
        if j % 16 == 0:
            continue
        p = (i * S + S // 2, j * S + S // 2)
        dx = int(rng.integers(1_000_000, 2_000_000)) * int(rng.choice([-1, 1]))
        dy = int(rng.integers(1, 1_000_000)) * int(rng.choice([-1, 1]))
        g, a, b = _egcd(dx, dy)
        if abs(g) != 1:
            continue
        w = (-b * g, a * g)  # dx w_y - dy w_x = 1
        v = [(p[0] + dx, p[1] + dy), (p[0] + w[0], p[1] + w[1]),
             (p[0] - w[0] - dx, p[1] - w[1] - dy)]  # fmt: skip
        if max(abs(c) for q in v for c in q) >= 1 << 23:
            continue
        X[k], Y[k] = [q[0] for q in v], [q[1] for q in v]
        k += 1
    return X, Y


def _walk_start_quotient(tris, ref_t) -> int:
    """The largest |floor(N / A)| (compute/rule_exact.wgsl) at the top pixel of the
    16-row tile column above a covered pixel, in Python integers."""
    most = 0
    for j, i in np.argwhere(ref_t >= 0):
        t = ref_t[j, i]
        X, Y = [int(v) for v in tris.X[t]], [int(v) for v in tris.Y[t]]
        Z = [int(np.floor(float(z) * (1 << 28))) for z in tris.z[t]]
        A = (X[1] - X[0]) * (Y[2] - Y[0]) - (Y[1] - Y[0]) * (X[2] - X[0])
        px, py = i * S + S // 2, (j // 16) * 16 * S + S // 2
        E = [(X[b] - X[a]) * (py - Y[a]) - (Y[b] - Y[a]) * (px - X[a])
             for a, b in ((1, 2), (2, 0), (0, 1))]  # fmt: skip
        most = max(most, abs((E[1] * (Z[1] - Z[0]) + E[2] * (Z[2] - Z[0])) // A))
    return most


@pytest.mark.parametrize("path", ["small", "tiles_owned", "tiles_atomic", "tiles_1row"])
def test_far_slivers_exact_depth(raster, path):
    """Thin slivers (twice-area 3) from vertices millions of sub-pixels away, random
    depths: where a tile column's walk starts, above the covered pixel, floor(N / A)
    is near 2^60, and the float64 candidate is hundreds off; the walk
    (compute/rule_exact.wgsl floor_div, two float64 stages) must still give every
    covered pixel the oracle's fixed-point depth. (With one stage 162 of the 258
    covered pixels got another depth on the 16-row tile paths. Spanning more than
    64 px, they are never small: compute/raster.wgsl classify_tri.)"""
    r = raster(W, H, **PATHS[path])
    if r.rule != "exact":
        pytest.skip("the exact raster rule needs shader-f64 and shader-int64")
    X, Y = thin_slivers(W, H, 300)
    z = np.random.default_rng(3).uniform(0.0, 1.0, (300, 3))
    tris = screen_tris(X, Y, z)
    assert len(tris.X) == 300
    ref_t, ref_depth, _ = reference.rasterize(tris, W, H)
    assert (ref_t >= 0).sum() > 200, "each sliver should cover its pixel"
    assert _walk_start_quotient(tris, ref_t) > 1 << 58
    got = r.rasterize(tris)
    assert np.array_equal(got.tri_index, ref_t), mismatch_message(
        ref_t, got.tri_index, tris
    )
    assert np.array_equal(got.depth, ref_depth)


def test_small_boxes_at_the_side_limit_exact_depth(gpu):
    """Small triangles whose boxes reach the largest side ``small`` allows (64 x 64
    pixels) with depths from 0 to 1: the inline rasterization computes each pixel's
    N = E_1 dZ_1 + E_2 dZ_2 in plain i64 (compute/rule_exact.wgsl pixel_depth; up to
    2^57 here) and must give every covered pixel the oracle's triangle and
    fixed-point depth."""
    w, h = 100, 100
    r = testing.ComputeRaster(w, h, gpu=gpu, small=(4096, 64))
    if r.rule != "exact":
        pytest.skip("the exact raster rule needs shader-f64 and shader-int64")
    rng = np.random.default_rng(11)
    side = 64 * S - 1  # pixel centres 0 .. 63 of the box
    X, Y, z = [], [], []
    for k in range(40):
        x0, y0 = rng.integers(0, 30 * S, 2)
        # Corners of the box and a random third vertex; both orientations.
        xs = [x0, x0 + side, x0 + rng.integers(0, side + 1)]
        ys = [y0, y0 + rng.integers(0, side + 1), y0 + side]
        X.append(xs if k % 4 < 2 else xs[::-1])
        Y.append(ys if k % 4 < 2 else ys[::-1])
        z.append(rng.permutation([0.0, 1.0, rng.uniform()]))
    tris = screen_tris(X, Y, z)
    ref_t, ref_depth, _ = reference.rasterize(tris, w, h)
    got = r.rasterize(tris)
    assert not r.stage.owned_active, "every triangle should be small"
    assert np.array_equal(got.tri_index, ref_t), mismatch_message(
        ref_t, got.tri_index, tris
    )
    assert np.array_equal(got.depth, ref_depth)
    with pytest.raises(ValueError, match=r"small = \(64, 65\).*\[0, 64\]"):
        testing.ComputeRaster(w, h, gpu=gpu, small=(64, 65))


@pytest.mark.parametrize("path", ["small", "small_i32"])
def test_small_boxes_of_every_shape_around_the_mask(raster, path):
    """Small triangles whose pixel boxes are every shape from 1 x 1 to 9 x 9 pixels,
    overlapping, some over the image's edges: compute/raster.wgsl's raster_box takes
    boxes up to 2 x 2 through mask_2x2, up to MASK_W x MASK_H = 8 x 4 through mask_box
    (a coverage mask, then one write per set bit), up to 8 x 8 through two masks
    (rows 0-3, then 4-7) and larger ones through its writing loop; every pixel must
    get the oracle's triangle and depth."""
    w, h = 48, 40
    r = raster(w, h, **PATHS[path])
    rng = np.random.default_rng(5)
    X, Y, z = [], [], []
    for nx in range(1, 10):
        for ny in range(1, 10):
            for k in range(8):
                x0 = int(rng.integers(-3, w - nx + 3))
                y0 = int(rng.integers(-3, h - ny + 3))
                # Extents that take in exactly the pixel centres x0 .. x0 + nx - 1
                # (and y0 .. y0 + ny - 1): a vertex on each side of the box.
                lo_x = x0 * S + S // 2 - int(rng.integers(0, S))
                hi_x = (x0 + nx - 1) * S + S // 2 + int(rng.integers(0, S))
                lo_y = y0 * S + S // 2 - int(rng.integers(0, S))
                hi_y = (y0 + ny - 1) * S + S // 2 + int(rng.integers(0, S))
                xs = [lo_x, hi_x, int(rng.integers(lo_x, hi_x + 1))]
                ys = [int(rng.integers(lo_y, hi_y + 1)), lo_y, hi_y]
                X.append(xs if k % 2 else xs[::-1])
                Y.append(ys if k % 2 else ys[::-1])
                z.append(rng.uniform(0.0, 1.0, 3))
    tris = screen_tris(X, Y, z)
    assert len(tris.X) > 500
    ref_t, ref_depth, _ = reference.rasterize(tris, w, h)
    got = r.rasterize(tris)
    assert not r.stage.owned_active, "every triangle should be small"
    assert np.array_equal(got.tri_index, ref_t), mismatch_message(
        ref_t, got.tri_index, tris
    )
    if r.rule == "exact":
        assert np.array_equal(got.depth, ref_depth)


@pytest.mark.parametrize("path", ["small", "tiles_atomic"])
def test_huge_triangles_over_a_corner_exact_depth(raster, path):
    """Triangles a million sub-pixels across whose box clipped to the image is a
    small corner of it, with depths from 0 to 1: their N = E_1 dZ_1 + E_2 dZ_2
    (about 2^70) exceeds the plain i64 of the small path's pixel depth, so they must
    not be classified small (compute/raster.wgsl classify_tri: a triangle spanning
    64 px or more never is); every covered pixel gets the oracle's triangle and
    fixed-point depth. (Classified by their box alone, all 378 covered pixels got
    another depth.)"""
    r = raster(W, H, **PATHS[path])
    if r.rule != "exact":
        pytest.skip("the exact raster rule needs shader-f64 and shader-int64")
    far = 1 << 21
    # Each with an edge across the image near one corner.
    X = [[-far, 20 * S + far, -far], [W * S + far, W * S - 25 * S - far, W * S + far]]
    Y = [[-far, -far, 18 * S + far], [H * S + far, H * S + far, H * S - 15 * S - far]]
    tris = screen_tris(X, Y, [[0.0, 1.0, 0.3], [1.0, 0.0, 0.6]])
    ref_t, ref_depth, _ = reference.rasterize(tris, W, H)
    assert (ref_t >= 0).sum() > 200
    got = r.rasterize(tris)
    assert np.array_equal(got.tri_index, ref_t), mismatch_message(
        ref_t, got.tri_index, tris
    )
    assert np.array_equal(got.depth, ref_depth)


def test_owned_tiles_from_the_frame_after_large_triangles(gpu):
    """By default the owned-tile passes are compiled and used only once a frame had
    large triangles (from the next frame on); the result is the same before and
    after. Small triangles alone never compile them."""
    X, Y = MESHES["grid_coarse"]  # 25-px cells: small triangles
    small = screen_tris(X, Y)
    # 8 rows: pipelines of their own (compiled per device and configuration).
    r = testing.ComputeRaster(100, 80, gpu=gpu, tile_rows=8)
    first = r.rasterize(small)
    r.rasterize(small)
    assert not r.stage.owned_active
    assert "raster_owned" not in dict(r.stage.pipelines)  # not compiled
    large = screen_tris([[0, 90 * S, 0]], [[0, 0, 70 * S]])
    a = r.rasterize(large)  # through raster_tiles' atomics
    assert r.stage.owned_active
    b = r.rasterize(large)  # owned tiles
    assert "raster_owned" in dict(r.stage.pipelines)
    assert np.array_equal(a.tri_index, b.tri_index) and (a.tri_index >= 0).any()
    assert np.array_equal(a.depth, b.depth)
    assert np.array_equal(r.rasterize(small).tri_index, first.tri_index)


def test_owned_max_checked(gpu):
    """owned_max is an int in [0, 2048], and more than 0 only with the one-pass
    visibility."""
    with pytest.raises(ValueError, match="owned_max = 4096"):
        testing.ComputeRaster(W, H, gpu=gpu, owned_max=4096)
    with pytest.raises(ValueError, match="one-pass visibility"):
        testing.ComputeRaster(W, H, gpu=gpu, vis="two-pass", owned_max=8)


def _oracle_depth(tris, t, i, j) -> float:
    """The oracle's depth of triangle t at pixel (i, j), float64."""
    X, Y = tris.X[t], tris.Y[t]
    px, py = i * SUBPIXEL + SUBPIXEL // 2, j * SUBPIXEL + SUBPIXEL // 2
    E = [
        (X[b] - X[a]) * (py - Y[a]) - (Y[b] - Y[a]) * (px - X[a])
        for a, b in ((1, 2), (2, 0), (0, 1))
    ]
    area = reference.signed_area(X[None], Y[None])[0]
    return float(np.dot(np.array(E, np.float64) / area, tris.z[t]))


@settings(max_examples=_examples(80), deadline=None)
@given(soup=_soup, data=st.data())
def test_exact_ties_go_to_lowest_face(raster, soup, data):
    """All triangles at one constant depth: every tie is exact on the GPU, and each
    pixel goes to the covering triangle with the lowest (face, index)."""
    X, Y = _soup_arrays(soup)
    T = len(X)
    face = np.array(data.draw(st.lists(st.integers(0, 5), min_size=T, max_size=T)))
    tris = screen_tris(X, Y, None, face)
    got = raster(W, H).rasterize(tris)
    tiles = raster(W, H, **PATHS["tiles"]).rasterize(tris)
    expect = np.full((H, W), -1, np.int64)
    # Oracle coverage of each triangle alone; visit in descending (face, index) so
    # the lowest one is written last.
    for t in np.lexsort((np.arange(len(tris.X)), tris.face))[::-1]:
        one = ScreenTriangles(*(a[t : t + 1] for a in _fields(tris)))
        cov, _, _ = reference.rasterize(one, W, H)
        expect[cov >= 0] = t
    assert np.array_equal(got.tri_index, expect)
    assert np.array_equal(tiles.tri_index, expect)


def _fields(tris):
    return (tris.X, tris.Y, tris.z, tris.w, tris.face, tris.bary)


@settings(max_examples=_examples(60), deadline=None)
@given(soup=_soup, data=st.data())
def test_visibility_paths_identical(raster, soup, data):
    """The 32-bit two-pass scheme gives exactly the 64-bit atomic's result."""
    X, Y = _soup_arrays(soup)
    T = len(X)
    z = np.array(data.draw(st.lists(st.sampled_from([0.25, 0.5, 0.75]), min_size=3 * T,
                                    max_size=3 * T)))  # fmt: skip
    tris = screen_tris(X, Y, z.reshape(T, 3))
    for path in (PATHS["small"], PATHS["tiles"]):
        a = raster(W, H, vis="atomic64", **path).rasterize(tris)
        b = raster(W, H, vis="two-pass", **path).rasterize(tris)
        assert np.array_equal(a.tri_index, b.tri_index)
        assert np.array_equal(a.depth, b.depth)


# --------------------------------------------------------------------- watertight


def grid_mesh(nx, ny, x0, y0, cell, jitter=0.0, seed=0):
    """A grid of nx x ny quads (two triangles each) in sub-pixel units, inner
    vertices jittered by up to ``jitter`` cells; shared vertices are exactly shared."""
    rng = np.random.default_rng(seed)
    gx, gy = np.meshgrid(np.arange(nx + 1), np.arange(ny + 1), indexing="ij")
    px = x0 + gx * cell
    py = y0 + gy * cell
    inner = (gx > 0) & (gx < nx) & (gy > 0) & (gy < ny)
    px = px + np.where(inner, rng.uniform(-jitter, jitter, px.shape) * cell, 0)
    py = py + np.where(inner, rng.uniform(-jitter, jitter, py.shape) * cell, 0)
    px, py = np.round(px).astype(np.int64), np.round(py).astype(np.int64)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    v = lambda a, b: ((i + a) * (ny + 1) + (j + b)).ravel()  # noqa: E731
    f = np.concatenate(
        [
            np.stack([v(0, 0), v(1, 0), v(1, 1)], 1),
            np.stack([v(0, 0), v(1, 1), v(0, 1)], 1),
        ]
    )
    return px.ravel()[f], py.ravel()[f]


def fan_mesh(cx, cy, radius, n):
    """n triangles around a centre vertex (a regular polygon), in sub-pixel units."""
    a = np.linspace(0.0, 2 * np.pi, n + 1)
    rx = np.round(cx + radius * np.cos(a)).astype(np.int64)
    ry = np.round(cy + radius * np.sin(a)).astype(np.int64)
    X = np.stack([np.full(n, cx), rx[:-1], rx[1:]], 1)
    Y = np.stack([np.full(n, cy), ry[:-1], ry[1:]], 1)
    return X, Y


def sliver_mesh(apex, y_top, y_bottom, x_line, n):
    """n long slivers from one far apex to consecutive points on a vertical line."""
    ys = np.round(np.linspace(y_top, y_bottom, n + 1)).astype(np.int64)
    X = np.stack([np.full(n, apex[0]), np.full(n, x_line), np.full(n, x_line)], 1)
    Y = np.stack([np.full(n, apex[1]), ys[:-1], ys[1:]], 1)
    return X, Y


S = SUBPIXEL
MESHES = {
    "grid_fine": grid_mesh(30, 20, 5 * S + 37, 3 * S + 11, 3 * S),  # 3-px cells
    "grid_coarse": grid_mesh(4, 3, 2 * S + 100, 1 * S + 7, 25 * S),
    "grid_jittered": grid_mesh(12, 9, 4 * S + 5, 4 * S + 201, 9 * S, jitter=0.3),
    # vertices on pixel centres: edges through rows of centres
    "grid_on_centres": grid_mesh(8, 6, 3 * S + S // 2, 2 * S + S // 2, 12 * S),
    "fan": fan_mesh(50 * S + 3, 40 * S + 77, 37 * S, 64),
    "slivers": sliver_mesh(
        (-400 * S, 41 * S), 2 * S + 9, 78 * S + 100, 95 * S + 17, 50
    ),
}


@pytest.mark.parametrize("path", sorted(PATHS))
@pytest.mark.parametrize("name", sorted(MESHES))
def test_shared_edges_covered_exactly_once(raster, name, path):
    X, Y = MESHES[name]
    tris = screen_tris(X, Y)
    assert len(tris.X) == len(X), "no triangle of the mesh is degenerate"
    Wm, Hm = 100, 80
    got = raster(Wm, Hm, count_hits=True, **PATHS[path]).rasterize(tris)
    ref_t, _, _ = reference.rasterize(tris, Wm, Hm)
    inside = ref_t >= 0
    assert inside.sum() > 500
    assert got.hits.max() == 1, f"{(got.hits > 1).sum()} pixels covered twice"
    assert np.array_equal(got.hits == 1, inside)
    assert np.array_equal(got.tri_index, ref_t)


@pytest.mark.parametrize(
    "opts", [{"vis": "atomic64"}, {"vis": "two-pass"}, {"wide": "i32"}], ids=str
)
def test_fullscreen_pair_4096(raster, opts):
    """llvmpipe ends an invocation after 65,535 loop iterations: a full-screen pair
    of triangles at 4096 x 4096 (2^24 pixels) must still be rasterized completely,
    every pixel exactly once."""
    n = 4096
    X = np.array([[0, n * S, n * S], [0, n * S, 0]])
    Y = np.array([[0, n * S, 0], [0, n * S, n * S]])
    tris = screen_tris(X, Y)
    got = raster(n, n, count_hits=True, **opts).rasterize(tris)
    assert int((got.tri_index >= 0).sum()) == n * n
    assert int((got.hits == 1).sum()) == n * n


def test_item_capacity_grows(raster):
    """More (triangle, tile) items than the initial capacity: the stage grows its
    buffers, renders again, and the result is still exact."""
    Wm, Hm = 64, 64
    r = raster(Wm, Hm)
    before = r.stage.item_capacity
    T = 300  # 300 triangles x 16 tiles > 4096 items
    rng = np.random.default_rng(1)
    X = np.tile([-5 * S, 80 * S, -5 * S], (T, 1)) + rng.integers(0, S, (T, 3))
    Y = np.tile([-5 * S, -5 * S, 80 * S], (T, 1)) + rng.integers(0, S, (T, 3))
    z = np.repeat(rng.permutation(T)[:, None] / T + 0.01, 3, axis=1)
    tris = screen_tris(X, Y, z)
    got = r.rasterize(tris)
    ref_t, _, _ = reference.rasterize(tris, Wm, Hm)
    assert r.stage.item_capacity > before
    assert np.array_equal(got.tri_index, ref_t)
