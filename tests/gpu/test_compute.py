"""The compute backend end to end (``gpu_shading.backends.compute``): float32 transform
and setup against the float64 oracle, shading error distribution, determinism,
near-plane clipping, both visibility schemes, buffer reuse.

GPU tests run on lavapipe (GPU_SHADING_ADAPTER=cpu).
"""

from __future__ import annotations

import json
import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_compute_raster import assert_faces_same_or_depth_tie

from gpu_shading import api, testing
from gpu_shading.backends import reference
from gpu_shading.backends.compute.bindings import (
    C_ITEMS,
    C_LARGE,
    C_SPILL,
    TABLE_SIZE,
)
from gpu_shading.backends.compute.programs import TABLES_STORAGE, TABLES_UNIFORM
from gpu_shading.compare import compare_images
from gpu_shading.errors import DeviceError, SceneError
from gpu_shading.gpu.device import Gpu
from gpu_shading.mesh import prepare
from gpu_shading.scene import (
    AmbientLight,
    Camera,
    DirectionalLight,
    Material,
    MeshSpec,
    Object,
    Output,
    PointLight,
    Scene,
    Shading,
    SpotLight,
    make_transform,
)
from gpu_shading.scene.toml import load_scene

from support.scenes import ortho_pixels
from support.tolerances import TOLERANCES

os.environ.setdefault("GPU_SHADING_ADAPTER", "cpu")
compute = pytest.importorskip("gpu_shading.backends.compute")

DEMO_DIR = Path(__file__).resolve().parents[2] / "demos" / "scenes"
DEMOS = sorted(DEMO_DIR.glob("*.toml"))


def triangles(positions, indices, colors=None) -> MeshSpec:
    p = {
        "positions": tuple(map(tuple, np.asarray(positions, float).tolist())),
        "indices": tuple(map(tuple, np.asarray(indices).tolist())),
    }
    if colors is not None:
        p["colors"] = tuple(map(tuple, np.asarray(colors, float).tolist()))
    return MeshSpec("triangles", tuple(sorted(p.items())))


def unlit(meshes, camera, width, height, **shading) -> Scene:
    """Ambient-only scene: colour = ka (distinct per object) -- coverage tests."""
    objs = tuple(
        Object(
            mesh=m,
            material=Material(
                ka=(0.2 + 0.1 * (i % 7),) * 3, kd=(0.0,) * 3, ks=(0.0,) * 3
            ),
        )  # fmt: skip
        for i, m in enumerate(meshes)
    )
    return Scene(
        camera=camera,
        lights=(AmbientLight((1.0, 1.0, 1.0)),),
        objects=objs,
        shading=Shading(mode="flat", **shading),
        output=Output(width=width, height=height, gamma="none"),
    )


def lights_scene(mode: str, interpolation: str, size=(160, 120)) -> Scene:
    """Every light kind, Phong and Blinn materials, vertex colours, a plane at a
    grazing angle (perspective vs screen interpolation differ there)."""
    n = 12
    xs = np.linspace(-3, 3, n + 1)
    gx, gz = np.meshgrid(xs, xs)
    pos = np.stack([gx.ravel(), np.full(gx.size, -1.0), gz.ravel()], 1)
    col = np.stack(
        [(gx.ravel() + 3) / 6, (gz.ravel() + 3) / 6, np.full(gx.size, 0.5)], 1
    )
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    v = (i * (n + 1) + j).ravel()
    faces = np.concatenate(
        [np.stack([v, v + n + 1, v + 1], 1), np.stack([v + 1, v + n + 1, v + n + 2], 1)]
    )
    plane = Object(
        mesh=triangles(pos, faces, col),
        material=Material(
            kd=(0.6, 0.6, 0.6), ks=(0.3,) * 3, shininess=8, vertex_colors=True
        ),  # fmt: skip
    )
    ball = Object(
        mesh=MeshSpec("icosphere", (("radius", 0.8), ("subdivisions", 3))),
        material=Material(
            ka=(0.1, 0.05, 0.05),
            kd=(0.7, 0.2, 0.2),
            ks=(0.5,) * 3,
            shininess=60,
            model="blinn",
        ),  # fmt: skip
        transform=make_transform(translate=(0.6, -0.2, 0.0)),
    )
    return Scene(
        camera=Camera(eye=(0.0, 1.2, 4.0), target=(0.0, -0.5, 0.0), fov_deg=50),
        lights=(
            AmbientLight((0.06, 0.06, 0.06)),
            PointLight((2.0, 3.0, 3.0), (0.9, 0.9, 0.8), (1.0, 0.05, 0.01)),
            SpotLight((-1.5, 2.5, 1.0), (0.4, -1.0, -0.2), 25.0, 8.0, (0.8, 0.8, 1.0)),
            DirectionalLight((-1.0, 0.7, 0.3), (0.25, 0.25, 0.25)),
        ),
        objects=(plane, ball),
        shading=Shading(mode=mode, interpolation=interpolation),
        output=Output(width=size[0], height=size[1], background=(0.05, 0.05, 0.1)),
    )


# --------------------------------------------------------------------- helpers


def per_face(tris) -> dict:
    """face -> tuple of its snapped triangles ((X0, Y0, ...), ...), in order."""
    out: dict = {}
    for k in range(len(tris.face)):
        out.setdefault(int(tris.face[k]), []).append(
            tuple(tris.X[k].tolist()) + tuple(tris.Y[k].tolist())
        )
    return {f: tuple(v) for f, v in out.items()}


def _vertex_distance(ta, tb) -> int:
    """Largest vertex difference (grid units) between two faces' snapped triangles,
    triangle by triangle; a triangle may have vertices 1 and 2 swapped (orient() can
    order a near-degenerate triangle differently in float32 and float64)."""
    worst = 0
    for a, b in zip(ta, tb, strict=True):
        a, b = np.reshape(a, (2, 3)), np.reshape(b, (2, 3))
        d = min(np.abs(a - b).max(), np.abs(a - b[:, [0, 2, 1]]).max())
        worst = max(worst, int(d))
    return worst


def snap_differences(gpu_tris, ref_tris):
    """(faces whose snapped triangles differ, largest difference in grid units of a
    vertex among faces with the same number of triangles)."""
    a, b = per_face(gpu_tris), per_face(ref_tris)
    differ, worst = set(), 0
    for f in set(a) | set(b):
        ta, tb = a.get(f, ()), b.get(f, ())
        if ta == tb:
            continue
        differ.add(f)
        if len(ta) == len(tb):
            worst = max(worst, _vertex_distance(ta, tb))
    return differ, worst


def end_to_end(scene: Scene, **options):
    """Render with the GPU and the oracle; returns (gpu result, oracle result, the
    GPU's snapped triangles, the oracle's)."""
    draw = prepare(scene)
    r = testing.ComputeProbe(scene, draw, **options)
    out = r.render()
    g_tris = r.screen_triangles()
    o_tris = reference.setup(draw, scene)
    ref = reference.render(scene, draw)
    return out, ref, g_tris, o_tris


def check_raster_explained(scene: Scene, **options):
    """The GPU's G-buffer equals the oracle's raster run on the GPU's own snapped
    triangles (coverage exactly, ids but for float32 depth ties); against the oracle's
    own set-up, pixels differ only where a face's float32 snap differs from float64
    (by at most one grid unit) or at a depth tie.
    Returns (mismatched pixels, explained by snapping, worst snap difference)."""
    out, ref, g_tris, o_tris = end_to_end(scene, **options)
    W, H = scene.output.width, scene.output.height
    t, _, _ = reference.rasterize(g_tris, W, H)
    assert_faces_same_or_depth_tie(g_tris, t, out.gbuffer.triangle_id)
    differ, worst = snap_differences(g_tris, o_tris)
    assert worst <= TOLERANCES["compute_snap_units"]
    a, b = out.gbuffer.triangle_id, ref.gbuffer.triangle_id
    bad = a != b
    explained = bad & (np.isin(a, list(differ)) | np.isin(b, list(differ)))
    # The rest: depth ties among the oracle's own triangles, or nothing.
    o_t, _, _ = reference.rasterize(o_tris, W, H)
    assert_faces_same_or_depth_tie(o_tris, o_t, np.where(explained, b, a))
    assert np.isfinite(out.linear).all()
    if _exact_rule(options):
        # The exact raster rule (tests/gpu/test_visibility.py): the oracle's snapped
        # triangles and depths to the bit, so nothing differs and nothing is a tie.
        assert not differ and not bad.any(), f"{bad.sum()} pixels, faces {differ}"
        order = np.lexsort((np.arange(len(o_tris.face)), o_tris.face))  # (face, fan)
        assert np.array_equal(g_tris.z, o_tris.z[order])
        assert np.array_equal(out.gbuffer.depth, ref.gbuffer.depth)
    return int(bad.sum()), int(explained.sum()), worst


def _exact_rule(options: dict) -> bool:
    """Whether a probe with these options runs the exact raster rule here."""
    from gpu_shading.gpu.device import get_gpu

    wide = "i32" if options.get("wide") == "i32" else "i64"
    missing = compute.programs.rule_needs(get_gpu(), wide)
    return options.get("rule", "auto") != "float32" and not missing


# --------------------------------------------------------------------- end to end


@pytest.mark.parametrize("cull", [False, True], ids=["no_cull", "cull"])
@pytest.mark.parametrize("path", DEMOS, ids=[p.stem for p in DEMOS])
def test_demo_scene_end_to_end(gpu, path, cull):
    scene = load_scene(path).with_shading(cull_backfaces=cull)
    check_raster_explained(scene)
    if cull:  # the GPU culls the faces the oracle culls (but where snaps differ)
        draw = prepare(scene)
        unculled = load_scene(path)
        differ, _ = snap_differences(
            testing.ComputeProbe(unculled, draw).screen_triangles(),
            reference.setup(draw, unculled),
        )
        kept_gpu = set(testing.ComputeProbe(scene, draw).screen_triangles().face)
        kept_ref = set(reference.setup(draw, scene).face)
        assert (kept_gpu ^ kept_ref) <= differ


def test_dense_sphere_end_to_end(gpu):
    """20,480 small triangles: the exact rule matches the oracle on every pixel; under
    the float32 rule, float32 snapping differs from the oracle's by one grid unit at
    some vertices and the pixels that differ are exactly those of such faces."""
    scene = Scene(
        camera=Camera(eye=(0.2, 0.3, 3.0), fov_deg=40),
        lights=(AmbientLight((0.1,) * 3), DirectionalLight((1, 1, 1), (0.8,) * 3)),
        objects=(
            Object(mesh=MeshSpec("icosphere", (("radius", 1.0), ("subdivisions", 5)))),
        ),
        shading=Shading(mode="phong"),
        output=Output(width=256, height=256),
    )
    bad, explained, worst = check_raster_explained(scene)
    assert bad == explained and worst <= 1
    # The float32 fallback: the same explanation holds.
    bad, explained, worst = check_raster_explained(scene, rule="float32")
    assert bad == explained and worst <= 1


def test_faces_in_random_order_are_walked_spatially_with_the_same_image(
    gpu, monkeypatch
):
    """A mesh in random face order (a scan's, or a shuffle's), with exact duplicates
    of some faces after them (depth ties the lowest face must win): setup walks it in
    a spatial order (raster.setup_order), and the G-buffer is the oracle's on every
    pixel and the image the same as walked in the faces' own order."""
    from gpu_shading.backends.compute import raster

    sphere = Object(mesh=MeshSpec("icosphere", (("radius", 1.0), ("subdivisions", 4))))
    base = Scene(
        camera=Camera(eye=(0.2, 0.3, 3.0), fov_deg=40),
        lights=(AmbientLight((0.1,) * 3), DirectionalLight((1, 1, 1), (0.8,) * 3)),
        objects=(sphere,),
        shading=Shading(mode="phong"),
        output=Output(width=128, height=128),
    )
    draw = prepare(base)
    rng = np.random.default_rng(30)
    faces = draw.faces[rng.permutation(draw.n_faces)]
    faces = np.concatenate([faces, faces[rng.choice(len(faces), 300, replace=False)]])
    mesh = triangles(draw.positions, faces)
    scene = replace(base, objects=(replace(sphere, mesh=mesh),))
    assert raster.setup_order(draw.positions, faces) is not None
    if _exact_rule({}):
        bad, _, _ = check_raster_explained(scene)
        assert bad == 0
    p = testing.ComputeProbe(scene)
    walked = p.render().image
    assert p.stage.chunks[0].setup_order is not p.stage.chunks[0].faces
    monkeypatch.setattr(raster, "COHERENT_SHARE", 0.0)  # the faces' own order
    q = testing.ComputeProbe(scene)
    own = q.render().image
    assert q.stage.chunks[0].setup_order is q.stage.chunks[0].faces
    assert np.array_equal(walked, own)


def test_dyadic_orthographic_scene_exact(gpu):
    """Dyadic vertices, orthographic camera, power-of-two viewport: float32 and
    float64 transforms snap identically, so the images' coverage and ids are the
    oracle's exactly (layers at distinct depths, so no depth tie either)."""
    W, H = 64, 32
    rng = np.random.default_rng(7)
    meshes = []
    for layer in range(6):
        p = rng.integers(-8 * 64, 72 * 64, size=(3, 3)) / 64.0  # 1/64-px steps
        p[:, 1] = rng.integers(-4 * 64, 36 * 64, size=3) / 64.0
        p[:, 2] = 1.0 + layer
        meshes.append(triangles(p, [[0, 1, 2]]))
    scene = unlit(meshes, ortho_pixels(W, H), W, H)
    out, ref, g_tris, o_tris = end_to_end(scene)
    assert per_face(g_tris) == per_face(o_tris)
    assert out.gbuffer.coverage.sum() > 300
    assert np.array_equal(out.gbuffer.triangle_id, ref.gbuffer.triangle_id)


NEAR_CASES = {
    # view-space vertices: the eye at 0 looks down -z; near = 0.5, so z > -0.5 is
    # clipped away and z > 0 is behind the eye
    "one_behind": [[-1.5, -1.0, -3.0], [1.5, -0.8, -3.0], [0.2, 1.2, 1.0]],
    "two_behind": [[0.0, -0.3, -2.0], [3.0, -2.0, 1.0], [-2.0, 2.5, 1.0]],
    "straddles_near_only": [[-1.5, -1.0, -3.0], [1.5, -0.8, -0.3], [0.2, 1.2, -0.2]],
    # beyond the far plane (50) on one side
    "crosses_far": [[-1.5, -1.0, -3.0], [30.0, 0.0, -80.0], [0.2, 1.2, -3.0]],
    # far beyond the 8192-px guard band to the left and below: clipped there
    "crosses_guard_band": [
        [-2000.0, -1.0, -3.0],
        [1.5, -0.8, -3.0],
        [0.2, -900.0, -2.0],
    ],
}


@pytest.mark.parametrize("interpolation", ["perspective", "screen"])
@pytest.mark.parametrize("case", sorted(NEAR_CASES))
def test_clipping(gpu, case, interpolation):
    pos = NEAR_CASES[case]
    scene = unlit(
        [triangles(pos, [[0, 1, 2]])],
        Camera(eye=(0, 0, 0), target=(0, 0, -1), fov_deg=60, near=0.5, far=50),
        96,
        64,
        interpolation=interpolation,
    )
    scene = replace(scene, shading=replace(scene.shading, mode="phong"))
    bad, explained, _ = check_raster_explained(scene)
    out, ref, g_tris, _ = end_to_end(scene)
    assert len(g_tris.X) >= 1 and (g_tris.w > 0).all()
    assert out.gbuffer.coverage.sum() > 100
    r = compare_images(out, ref)
    assert r.max_abs <= TOLERANCES["compute_image_max_lsb"], r.summary()


def test_triangle_entirely_behind_the_eye(gpu):
    pos = [[-1.0, -1.0, 2.0], [1.0, -1.0, 2.0], [0.0, 1.0, 3.0]]
    scene = unlit(
        [triangles(pos, [[0, 1, 2]])],
        Camera(eye=(0, 0, 0), target=(0, 0, -1), fov_deg=60, near=0.5, far=50),
        48,
        32,
    )
    draw = prepare(scene)
    r = testing.ComputeProbe(scene, draw)
    out = r.render()
    assert len(r.screen_triangles().X) == 0
    assert not out.gbuffer.coverage.any()
    assert np.isfinite(out.linear).all()
    assert (out.image == out.image[0, 0]).all()


def test_degenerate_triangles_produce_nothing(gpu):
    """Zero-area faces (a repeated vertex, collinear vertices, all three equal) next
    to a real one: only the real one covers pixels, and nothing is NaN."""
    pos = [[2, 2, 0], [30, 3, 0], [10, 25, 0], [5, 5, 0], [20, 20, 0], [35, 35, 0]]
    idx = [[0, 1, 2], [3, 3, 4], [3, 4, 5], [4, 4, 4]]
    W, H = 40, 40
    scene = unlit([triangles(pos, idx)], ortho_pixels(W, H), W, H)
    scene = replace(scene, shading=replace(scene.shading, mode="phong"))
    r = testing.ComputeProbe(scene)
    out = r.render()
    assert set(np.unique(out.gbuffer.triangle_id)) == {-1, 0}
    assert out.gbuffer.coverage.sum() > 100
    assert np.isfinite(out.linear).all() and np.isfinite(out.gbuffer.bary).all()
    assert sorted(set(r.screen_triangles().face.tolist())) == [0]


# --------------------------------------------------------------------- shading


@pytest.mark.parametrize("interpolation", ["perspective", "screen"])
@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
def test_shading_against_oracle(gpu, mode, interpolation):
    scenes = [lights_scene(mode, interpolation)]
    scenes += [
        load_scene(p).with_shading(mode=mode, interpolation=interpolation)
        for p in DEMOS
    ]
    for scene in scenes:
        draw = prepare(scene)
        renderer = testing.ComputeProbe(scene, draw)
        out = renderer.render()
        ref = reference.render(scene, draw)
        r = compare_images(out, ref)
        assert r.compared > 0.1 * scene.output.width * scene.output.height
        assert r.coverage_mismatch == 0, r.summary()
        assert r.max_abs <= TOLERANCES["compute_image_max_lsb"], r.summary()
        assert r.fraction_over(1) <= TOLERANCES["compute_over_1lsb_fraction"], (
            r.summary()
        )
        # The G-buffer's barycentrics are the oracle's (float32) on faces snapped
        # alike (a vertex one grid unit off moves them by ~(1/256 px) / size).
        differ, _ = snap_differences(
            renderer.screen_triangles(), reference.setup(draw, scene)
        )
        both = out.gbuffer.triangle_id == ref.gbuffer.triangle_id
        both &= out.gbuffer.coverage & ~np.isin(out.gbuffer.triangle_id, list(differ))
        assert np.abs(out.gbuffer.bary[both] - ref.gbuffer.bary[both]).max() < 1e-4
        assert np.array_equal(out.gbuffer.coverage, ref.gbuffer.coverage)


def test_gouraud_and_phong_differ_where_the_lecture_says(gpu):
    """Not a tautology check of the mode switch: the specular highlight on the ball
    is lost by Gouraud and kept by Phong, as in the oracle."""
    peaks = {}
    for mode in ("gouraud", "phong"):
        scene = lights_scene(mode, "perspective")
        peaks[mode] = testing.ComputeProbe(scene).render().linear.max()
    assert peaks["phong"] > peaks["gouraud"]


# --------------------------------------------------------------------- determinism


def zfight_scene(size=64) -> Scene:
    """Coplanar overlapping quads: a pair in the tilted plane z = 0.2 x + 0.1 y + 1
    (depths equal up to float32 rounding, which decides pixel by pixel) and a pair in
    a plane facing the camera (depths exactly equal: the lower face wins)."""

    def tilted(x0, y0, x1, y1):
        return [[x, y, 0.2 * x + 0.1 * y + 1.0] for x, y in
                ((x0, y0), (x1, y0), (x0, y1), (x1, y1))]  # fmt: skip

    def facing(x0, y0, x1, y1):
        return [[x, y, 30.0] for x, y in ((x0, y0), (x1, y0), (x0, y1), (x1, y1))]

    quads = [
        tilted(2, 2, 40, 28),
        tilted(14, 6, 62, 30),
        facing(2, 36, 40, 62),
        facing(20, 34, 62, 60),
    ]
    quad = [[0, 1, 3], [0, 3, 2]]
    cam = Camera(eye=(32, 32, -60), target=(32, 32, 0), up=(0, -1, 0), fov_deg=60)
    return unlit([triangles(p, quad) for p in quads], cam, size, size)


def test_zfighting_100_renders_bit_identical(gpu):
    scene = zfight_scene()
    r = testing.ComputeProbe(scene)
    first = r.render()
    ids = first.gbuffer.triangle_id
    # A real fight: in the tilted pair's overlap both quads win pixels.
    overlap = ids[10:26, 18:38]
    assert (overlap <= 1).any() and (overlap >= 2).any() and (overlap <= 3).all()
    for _ in range(99):
        again = r.render(linear=False)
        assert np.array_equal(again.image, first.image)
        assert np.array_equal(again.gbuffer.triangle_id, ids)
        assert np.array_equal(again.gbuffer.depth, first.gbuffer.depth)


def test_exact_depth_ties_go_to_the_lowest_face(gpu):
    """Orthographic, parallel to the image plane: two overlapping quads have exactly
    the same depth everywhere; the overlap belongs to the lower face index."""
    W = H = 64
    a = [[4, 4, 5], [40, 4, 5], [4, 40, 5], [40, 40, 5]]
    b = [[20, 20, 5], [60, 20, 5], [20, 60, 5], [60, 60, 5]]
    quad = [[0, 1, 3], [0, 3, 2]]
    scene = unlit([triangles(b, quad), triangles(a, quad)], ortho_pixels(W, H), W, H)
    ids = testing.ComputeProbe(scene).render().gbuffer.triangle_id
    overlap = ids[21:40, 21:40]  # inside both quads
    assert overlap.max() <= 1, "faces 0, 1 (the first quad) win every tie"


@pytest.mark.parametrize("scene_name", ["zfight", "lights"])
def test_visibility_schemes_identical(gpu, scene_name):
    scene = (
        zfight_scene() if scene_name == "zfight" else lights_scene("phong", "screen")
    )
    draw = prepare(scene)
    a = testing.ComputeProbe(scene, draw, vis="atomic64").render()
    b = testing.ComputeProbe(scene, draw, vis="two-pass").render()
    assert np.array_equal(a.image, b.image)
    assert np.array_equal(a.gbuffer.triangle_id, b.gbuffer.triangle_id)
    assert np.array_equal(a.gbuffer.depth, b.gbuffer.depth)
    assert np.array_equal(a.linear, b.linear)


def test_watertight_mesh_end_to_end(gpu):
    """A finely subdivided plane, perspective, through transform and setup: no pixel
    is covered twice, and every pixel inside the plane's outline once."""
    scene = Scene(
        camera=Camera(eye=(0.3, 1.5, 2.0), target=(0, 0, 0), fov_deg=50),
        lights=(AmbientLight((1.0, 1.0, 1.0)),),
        objects=(
            Object(
                mesh=MeshSpec("plane", (("size", (3.0, 3.0)), ("subdivisions", 40))),
                transform=make_transform(rotate_deg=(-70, 0, 10)),
            ),
        ),
        shading=Shading(mode="flat"),
        output=Output(width=128, height=96),
    )
    r = testing.ComputeProbe(scene, count_hits=True)
    out = r.render()
    hits = r.hits()
    assert out.gbuffer.coverage.sum() > 3000
    assert hits.max() == 1
    assert np.array_equal(hits == 1, out.gbuffer.coverage)


# --------------------------------------------------------------------- resources


def test_second_frame_allocates_nothing(gpu):
    scene = lights_scene("gouraud", "perspective")
    r = testing.ComputeProbe(scene)
    r.render(linear=False, gbuffer=False)
    before = r.created
    for _ in range(3):
        r.render(linear=False, gbuffer=False)
    assert r.created == before
    # The first frame with the extra outputs allocates them (and their bind group)
    # once; after that no frame in either mode allocates anything.
    r.render()
    with_extras = r.created
    assert with_extras["buffers"] > before["buffers"]
    for _ in range(2):
        r.render()
        r.render(linear=False, gbuffer=False)
    assert r.created == with_extras


def test_a_frame_reads_back_its_image_and_counters_in_one_map(gpu, monkeypatch):
    """A frame of the 8-bit image alone maps one staging buffer: the image with the
    counters after it (each map waits for the queue and copies out); the counters it
    read are the ones the stage's own read-back gives."""
    from gpu_shading.gpu import readback

    scene = lights_scene("phong", "perspective")
    b = compute.Backend(gpu)
    b.render(scene, ("image",))
    maps = []
    real = readback.map_read

    def counted(staging, size=None):
        maps.append(staging)
        return real(staging, size)

    monkeypatch.setattr(readback, "map_read", counted)
    image = b.render(scene, ("image",)).image
    assert len(maps) == 1
    st = b.stage(scene.output.width, scene.output.height)
    enc = st.encoder()
    st.encode(enc)
    st.encode_readback(enc)
    gpu.device.queue.submit([enc.finish()])
    assert np.array_equal(st.counters, st.read_counters())
    assert np.array_equal(image, b.render(scene, ("image",)).image)


def test_clip_capacity_grows_then_stays(gpu):
    """Hundreds of triangles crossing the near plane overflow the initial clipped-fan
    capacity: the first frame grows the buffers and renders again, matching the
    oracle; later frames need one pass and allocate nothing."""
    rng = np.random.default_rng(3)
    n = 600
    a = rng.uniform(-1, 1, (n, 3)) * [2.0, 2.0, 0.0] + [0.0, 0.0, -3.0]
    b = a + rng.uniform(-1, 1, (n, 3)) * [0.5, 0.5, 0.0] + [0.0, 0.0, 4.0]
    c = a + rng.uniform(-1, 1, (n, 3)) * [0.8, 0.8, 0.5]
    pos = np.stack([a, b, c], 1).reshape(-1, 3)
    scene = unlit(
        [triangles(pos, np.arange(3 * n).reshape(n, 3))],
        Camera(eye=(0, 0, 0), target=(0, 0, -1), fov_deg=70, near=0.5, far=50),
        64,
        48,
    )
    draw = prepare(scene)
    r = testing.ComputeProbe(scene, draw)
    assert r.stage.clip_capacity < n
    first = r.render()
    assert first.timings["frames"] > 1
    created = r.created
    second = r.render()
    assert second.timings["frames"] == 1 and r.created == created
    assert np.array_equal(first.image, second.image)
    bad, explained, _ = check_raster_explained(scene)
    assert bad == explained
    # Exporting the snapped triangles may be what grows the buffers, too.
    fresh = testing.ComputeProbe(scene, draw).screen_triangles()
    assert per_face(fresh) == per_face(r.screen_triangles())
    assert (fresh.face >= 0).all() and len(fresh.face) > n


def test_large_list_grows_then_stays(gpu):
    """Only the large triangles (and clipped fans) have records: a dense mesh's take
    the default large list, 1/64 of its faces or 4096, not one per face. With
    every triangle large (small=(0, 0)) the 6,400 faces overflow that list: the first
    frame grows it and renders again, the image the same as the small path's and the
    oracle's; later frames need one pass and allocate nothing."""
    n = 40
    gx, gy = np.meshgrid(np.linspace(-1, 1, 2 * n + 1), np.linspace(-1, 1, n + 1))
    pos = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], 1)
    i = (np.arange(n)[:, None] * (2 * n + 1) + np.arange(2 * n)).ravel()
    quads = np.stack([i, i + 1, i + 2 * n + 2, i + 2 * n + 1], 1)
    faces = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    camera = Camera(eye=(0, 0, 3), target=(0, 0, 0), fov_deg=45, near=0.5, far=10)
    scene = unlit([triangles(pos, faces)], camera, 160, 120)
    draw = prepare(scene)
    small = testing.ComputeProbe(scene, draw)
    ch = small.stage.chunks[0]
    assert ch.n_faces == 6400 and ch.large_capacity == 4096
    assert ch.record_capacity == ch.clip_capacity + ch.large_capacity
    ref = small.render()
    r = testing.ComputeProbe(scene, draw, small=(0, 0))
    first = r.render()
    assert first.timings["frames"] > 1
    assert int(r.stage.counters[0, C_LARGE]) == 6400
    assert r.stage.chunks[0].large_capacity >= 6400
    created = r.created
    second = r.render()
    assert second.timings["frames"] == 1 and r.created == created
    for out in (first, second):
        assert np.array_equal(out.image, ref.image)
        assert np.array_equal(out.gbuffer.triangle_id, ref.gbuffer.triangle_id)
    bad, explained, _ = check_raster_explained(scene, small=(0, 0))
    assert bad == explained


def test_timestamps_per_pass(gpu):
    if not gpu.has("timestamp-query"):
        pytest.skip("adapter has no timestamp-query")
    out = testing.ComputeProbe(lights_scene("phong", "perspective"),
                                  timestamps=True).render()  # fmt: skip
    for name in ("transform", "setup", "raster_tiles", "shade"):
        assert out.timings[name] >= 0.0
    assert out.timings["shade"] > 0.0


def test_api_render(gpu):
    scene = lights_scene("phong", "perspective", size=(48, 32))
    out = api.render(scene, backend="compute")
    assert out.backend == "compute" and out.image.shape == (32, 48, 3)
    assert out.gbuffer.coverage.any()


def _fake_gpu(features, limits=None) -> Gpu:
    return Gpu(
        adapter=None,
        device=None,
        features=frozenset(features),
        limits=limits or {"max-storage-buffer-binding-size": 1 << 27},
        info={"device": "fake"},
    )


def test_adapter_capabilities_resolved_or_refused_clearly():
    no64 = _fake_gpu([])
    assert compute.check_device(no64, "auto") == ("two-pass", "i32")
    with pytest.raises(DeviceError, match="shader-int64"):
        compute.check_device(no64, "auto", wide="i64")
    with pytest.raises(DeviceError, match="shader-int64-atomic-min-max"):
        compute.check_device(no64, "atomic64")
    int64 = _fake_gpu(["shader-int64"])
    assert compute.check_device(int64, "auto") == ("two-pass", "i64")
    with pytest.raises(DeviceError, match="shader-int64-atomic-min-max"):
        compute.check_device(int64, "atomic64")
    full = _fake_gpu(["shader-int64", "shader-int64-atomic-min-max"])
    assert compute.check_device(full, "auto") == ("atomic64", "i64")
    assert compute.check_device(full, "auto", "i32") == ("two-pass", "i32")
    # The output size is the scene's to fix: one check, one error type (SceneError).
    with pytest.raises(SceneError, match=r"output\.size = \[8192, 8192\].*visibility"):
        compute.check_output(full, 8192, 8192)
    with pytest.raises(ValueError, match="vis"):
        compute.check_device(full, "fast")


def _code_tokens(src: str) -> set[str]:
    import re

    code = "\n".join(line.split("//")[0] for line in src.splitlines())
    return set(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", code))


def test_i32_modules_use_no_64_bit_types():
    """What an adapter without shader-int64 compiles: no i64 / u64 anywhere."""
    from gpu_shading.gpu.shaders import load

    raster = load(compute.programs.raster_entry("i32", "two-pass"))
    shade = load(compute.programs.shade_entry("i32"))
    for src in (raster, shade):
        assert not {"i64", "u64"} & _code_tokens(src)
    assert "i64" in _code_tokens(load("compute/wide64.wgsl"))


@pytest.mark.parametrize("mode", ["flat", "phong"])
def test_wide_i32_identical_to_i64(gpu, mode):
    """Edge functions in i32 pairs (adapters without shader-int64) give the i64
    path's images and G-buffers bit for bit, clipped triangles included (both under
    the float32 raster rule, the one an adapter without shader-int64 gets)."""
    for scene in (lights_scene(mode, "perspective"), zfight_scene()):
        draw = prepare(scene)
        a = testing.ComputeProbe(scene, draw, vis="two-pass", rule="float32").render()
        b = testing.ComputeProbe(scene, draw, wide="i32").render()
        assert np.array_equal(a.image, b.image)
        assert np.array_equal(a.linear, b.linear)
        assert np.array_equal(a.gbuffer.triangle_id, b.gbuffer.triangle_id)
        assert np.array_equal(a.gbuffer.depth, b.gbuffer.depth)
        assert np.array_equal(a.gbuffer.bary, b.gbuffer.bary)


def test_bench_backends_table(gpu, capsys, tmp_path):
    """``python -m benchmarks --backends`` (the compute backend's part of
    the bench module): one frame of one scene, a table and the JSON rows."""
    from benchmarks import bench

    assert [prepare(bench.bench_scene(s)).n_faces for s in bench.SCENES] == [
        327680,
        1280,
        322,
    ]
    out = tmp_path / "rows.json"
    argv = ["--backends", "--scenes", "quad", "--frames", "1", "--warmup", "0"]
    assert bench.main([*argv, "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "quad" in text and "compute" in text
    (row,) = json.loads(out.read_text())
    assert row["scene"] == "quad" and row["compute_ms"] > 0
    with pytest.raises(SystemExit):
        bench.main([])


@pytest.mark.parametrize("size", [(1, 1), (3, 1), (7, 5), (13, 3)])
def test_packed_rgb_readback_any_pixel_count(size):
    """pack_rgb writes three words per four pixels: images whose pixel count is not a
    multiple of four come back whole, writable, and as the RGBA8 pixels shaded (the
    extras path's linear colour, quantised through the same LUT)."""
    from gpu_shading import color
    from gpu_shading.scene.toml import load_scene

    scene = load_scene(DEMO_DIR / "lowpoly_sphere.toml", size=size)
    r = api.Renderer("compute")
    img = r.render(scene).image
    full = r.render(scene, outputs=("image", "linear"))
    W, H = size
    assert img.shape == (H, W, 3) and img.dtype == np.uint8 and img.flags.writeable
    assert np.array_equal(img, full.image)
    lut = color.gamma_lut(scene.output.gamma)
    assert np.array_equal(img, color.apply_lut(full.linear, lut))


@pytest.mark.parametrize("quads", [True, False], ids=["quads", "pixels"])
def test_gather_lists_every_covered_pixel_once(gpu, quads):
    """The shade pass runs over gather's list: the covered pixels (per-pixel path), or
    the quads of four pixels that hold one (an unsplit mesh's quads), each once; every
    background pixel gets the background colour."""
    scene = lights_scene("phong", "perspective", size=(48, 41))
    r = testing.ComputeProbe(scene)
    r.frame.quads = quads
    out = r.render()
    b = r.backend
    count = int(np.frombuffer(b.device.queue.read_buffer(b.pix_count), np.uint32)[0])
    pixels = b.res._named["pixels"]  # the one the frame used
    listed = np.frombuffer(b.device.queue.read_buffer(pixels), np.uint32)[:count]
    covered = np.flatnonzero(out.gbuffer.coverage.ravel())
    want = np.unique(covered // 4) if quads else covered
    assert count == len(want) > 0
    assert np.array_equal(np.sort(listed), want)
    bg = out.image[~out.gbuffer.coverage]
    assert (bg == bg[0]).all()


@pytest.mark.parametrize("size", [(1, 1), (3, 1), (7, 5), (13, 3), (48, 41)])
@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
def test_quads_and_pixels_bit_identical(gpu, mode, size):
    """An unsplit mesh is shaded by quads of four pixels straight into the packed RGB8
    image (background pixels of a quad shaded as face 0 and dropped); a split mesh
    per pixel. Both give the same bits: image, linear colour, barycentrics, and the
    extras' background, at pixel counts that are not multiples of four."""
    scene = lights_scene(mode, "perspective", size=size)
    r = testing.ComputeProbe(scene, timestamps=True)
    r.frame.quads = False
    pixels = r.render()
    assert "pack_rgb" in r.stage.pass_names
    fresh = testing.ComputeProbe(scene)  # by quads from its first frame
    fresh.render()
    assert "image" not in fresh.backend.res._named  # no RGBA8 image made
    r.frame.quads = True
    for reuse in (False, True):  # a neighbour's triangle data reused or read again
        r.frame.reuse = reuse
        quads = r.render()
        assert "pack_rgb" not in r.stage.pass_names
        assert np.array_equal(quads.image, pixels.image)
        assert np.array_equal(quads.linear, pixels.linear)
        assert np.array_equal(quads.gbuffer.bary, pixels.gbuffer.bary)
    assert quads.gbuffer.coverage.any() or size[0] * size[1] < 16


@pytest.mark.parametrize("gamma", ["none", "srgb"])
def test_background_pixel_is_the_oracles_at_a_rounding_boundary(gamma):
    """gather writes the background's 8-bit pixel as the host computed it: quantised
    from the float64 colour like the oracle, also where float32 would round the
    other way (128.5 / 255 is 129 in float64, 128 after a cast to float32)."""
    from gpu_shading.scene.toml import load_scene

    scene = load_scene(DEMO_DIR / "lowpoly_sphere.toml", size=(16, 12))
    scene = replace(
        scene,
        output=replace(scene.output, background=(128.5 / 255, 0.25, 1.0), gamma=gamma),
    )
    got = api.Renderer("compute").render(scene).image
    ref = api.Renderer("reference").render(scene, outputs=("image", "gbuffer"))
    bg = ~ref.gbuffer.coverage
    assert bg.any()
    assert np.array_equal(got[bg], ref.image[bg])


def test_owned_tiles_from_the_second_frame(gpu):
    """The renderer rasterizes a first frame's large triangles with raster_tiles'
    atomics and turns the owned tiles on from the next frame (compiling them only
    then): the counters show which path ran, and the images are identical."""
    scene = load_scene(DEMO_DIR / "lowpoly_sphere.toml")
    p = testing.ComputeProbe(scene, gpu=gpu)
    first = p.render(linear=False, gbuffer=False).image.copy()
    c = p.stage.counters[0]  # as the frame read them, with its image
    assert c[C_SPILL] > 0 and c[C_ITEMS] == 0, "first frame: every item with atomics"
    assert p.stage.owned_active
    second = p.render(linear=False, gbuffer=False).image
    c = p.stage.counters[0]
    assert c[C_ITEMS] > 0 and c[C_SPILL] == 0, "then: owned tiles"
    assert np.array_equal(first, second)


@pytest.mark.parametrize("mode", ["gouraud", "phong"])
def test_light_tables_beyond_the_uniform_buffer(gpu, mode):
    """Lights and materials are read from uniform buffers of TABLE_SIZE entries;
    a scene with more lights gets them from storage buffers. Dark point lights
    (intensity 0) add exact zeros, so the scene with 1,100 lights renders the same
    bits as without them, through the other tables."""
    scene = lights_scene(mode, "perspective")
    dark = tuple(
        PointLight(position=(0.1 * k, 2.0, 1.0), intensity=(0.0, 0.0, 0.0))
        for k in range(1100 - len(scene.lights))
    )
    many = replace(scene, lights=scene.lights + dark)
    assert len(many.lights) > TABLE_SIZE
    a, b = testing.ComputeProbe(scene), testing.ComputeProbe(many)
    assert a.frame.tables == TABLES_UNIFORM and b.frame.tables == TABLES_STORAGE
    out_a, out_b = a.render(), b.render()
    assert np.array_equal(out_a.image, out_b.image)
    assert np.array_equal(out_a.linear, out_b.linear)


# ----------------------------------------------------------- clipped-fan mapping


def _clip_case(case: str) -> Scene:
    return unlit(
        [triangles(NEAR_CASES[case], [[0, 1, 2]])],
        Camera(eye=(0, 0, 0), target=(0, 0, -1), fov_deg=60, near=0.5, far=50),
        96,
        64,
    )


@pytest.mark.parametrize("case", sorted(NEAR_CASES))
def test_clipped_fan_mapping_where_a_face_may_clip(gpu, case):
    """A frame whose mesh box crosses a plane of raster rule 2 keeps the shade
    pass's clipped-fan mapping; its faces do make fans (C_CLIP)."""
    scene = _clip_case(case)
    scene = replace(scene, shading=replace(scene.shading, mode="phong"))
    p = testing.ComputeProbe(scene)
    assert p.frame.clips
    out = p.render()
    assert out.timings["frames"] == 1
    assert p.stage.clipped()


@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
def test_unclipped_shader_bit_identical(gpu, mode):
    """A scene inside every plane is shaded without the clipped-fan mapping (its
    own pipeline), to the same bits as with it."""
    scene = lights_scene(mode, "perspective")
    p = testing.ComputeProbe(scene)
    assert not p.frame.clips
    without = p.render()
    assert not p.stage.clipped() and without.timings["frames"] == 1
    assert "shade_extras_unclipped" in p.frame.pipelines
    p.frame.clips = True
    with_it = p.render()
    assert np.array_equal(without.image, with_it.image)
    assert np.array_equal(without.linear, with_it.linear)
    assert np.array_equal(without.gbuffer.bary, with_it.gbuffer.bary)


def test_frame_rendered_again_when_its_faces_clip_after_all(gpu):
    """may_clip's bound is conservative; should a frame it passed make clipped fans
    all the same, the counters show it and the frame is rendered again with the
    mapping: the image is the one rendered with it from the start."""
    scene = replace(_clip_case("one_behind"), shading=Shading(mode="phong"))
    ref = testing.ComputeProbe(scene).render()
    p = testing.ComputeProbe(scene)
    p.frame.clips = False  # as if the bound had missed it
    out = p.render()
    assert out.timings["frames"] == 2 and p.frame.clips
    assert np.array_equal(out.image, ref.image)
    assert np.array_equal(out.gbuffer.bary, ref.gbuffer.bary)


def test_may_clip_cases():
    """The box test on its own: inside, across each kind of plane, at a plane within
    the margin, not finite."""
    from gpu_shading.backends.compute.raster import may_clip
    from gpu_shading.gpu.packing import clip_from_gpu

    cam = Camera(eye=(0, 0, 0), target=(0, 0, -1), fov_deg=60, near=0.5, far=50)
    scene = unlit([], cam, 96, 64)
    m = clip_from_gpu(scene, np.zeros(3))

    def clips(lo, hi):
        return may_clip(np.array(lo, float), np.array(hi, float), m, 96, 64)

    assert not clips([-1, -1, -4], [1, 1, -2])
    assert clips([-1, -1, -4], [1, 1, -0.3])  # the near plane
    assert clips([-1, -1, -4], [1, 1, 0.5])  # behind the eye
    assert clips([-1, -1, -80], [1, 1, -2])  # the far plane
    assert clips([-5000, -1, -4], [1, 1, -2])  # the guard band
    assert clips([-1, -1, -4], [1, 1, -0.5 + 1e-9])  # within the margin
    assert clips([-1, -1, -4], [1, np.nan, -2])
    assert clips([-1, -1, -4], [1, np.inf, -2])


@settings(max_examples=200, deadline=None)
@given(
    centre=st.tuples(*[st.floats(-1e4, 1e4)] * 3),
    size=st.tuples(*[st.floats(1e-3, 1e3)] * 3),
    towards=st.tuples(*[st.floats(-1, 1)] * 3),
    distance=st.floats(0.6, 20),
    u=st.lists(st.tuples(*[st.floats(0, 1)] * 3), min_size=1, max_size=16),
    near=st.floats(1e-3, 0.6),
    width=st.integers(1, 4096),
)
def test_may_clip_false_means_every_point_inside(
    centre, size, towards, distance, u, near, width
):
    """Where may_clip says no, every point of the box, transformed as the GPU does
    (float32 positions, float32 matrix, reference.raster.transform's rounding), is
    inside every plane: no face of such a mesh can be clipped. Boxes seen from near
    them, their nearest corner just beyond the near plane or before it."""
    from hypothesis import assume

    from gpu_shading.backends.compute.raster import may_clip
    from gpu_shading.frame import guard, plane_distances
    from gpu_shading.gpu.packing import clip_from_gpu
    from gpu_shading.raster import transform

    c, half = np.array(centre), np.array(size) / 2
    d = np.array(towards)
    assume(np.linalg.norm(d) > 0.1 and abs(d[1]) < 0.9 * np.linalg.norm(d))  # up: +y
    reach = distance * np.linalg.norm(half)
    eye = c + d / np.linalg.norm(d) * reach
    # near relative to the distance: the nearest corner is just beyond it, or inside.
    cam = Camera(
        eye=tuple(eye), target=tuple(c), fov_deg=50, near=near * reach, far=1e6
    )
    scene = unlit([], cam, width, 64)
    m = clip_from_gpu(scene, eye)
    lo, hi = c - half, c + half
    assume(not may_clip(lo - eye, hi - eye, m, width, 64))
    corners = np.stack(np.meshgrid(*zip(lo, hi, strict=True), indexing="ij"), -1)
    corners = corners.reshape(8, 3)
    pts = np.concatenate([corners, lo + np.array(u) * (hi - lo)])
    p32 = (pts - eye).astype(np.float32)
    clip = transform(p32, m.astype(np.float32))
    assert (plane_distances(clip, guard(width, 64)) >= 0).all()


def _spikes(n: int = 600) -> MeshSpec:
    """n triangles side by side, each with one vertex behind the origin, and below
    them n in front of it."""
    x = np.arange(n) * 0.5 - n * 0.25
    lo, hi = np.full(n, -0.5), np.full(n, 0.5)
    spikes = [[x - 0.2, lo, np.full(n, -3.0)], [x + 0.2, lo, np.full(n, -3.0)]]
    spikes.append([x, hi, np.full(n, 1.0)])
    flat = [[x - 0.2, lo - 1, np.full(n, -3.0)], [x + 0.2, lo - 1, np.full(n, -3.0)]]
    flat.append([x, hi - 1, np.full(n, -3.0)])
    p = np.concatenate(
        [np.stack([np.stack(c, 1) for c in tri], 1) for tri in (spikes, flat)]
    ).reshape(-1, 3)
    return triangles(p, np.arange(6 * n).reshape(2 * n, 3))


def test_a_frame_rebinds_after_another_grew_the_shared_buffers(gpu):
    """Two scenes of one mesh and size share the raster stage's buffers. One whose
    clipped fans outgrow them grows them in place; the other, rendered again, binds
    the new buffers (its barycentrics are the ones it had)."""
    mesh = _spikes()
    far = unlit([mesh], Camera(eye=(0, 0, 6), target=(0, 0, 0), fov_deg=80), 96, 64)
    near = replace(far, camera=Camera(eye=(0, 0, 0), target=(0, 0, -1), fov_deg=80))
    b = compute.Backend(gpu)
    first = b.render(far).gbuffer.bary  # shaded from the screen triangles
    assert np.abs(first).sum() > 0
    st = b.stage(96, 64)
    generation = st.generation
    assert b.render(near).timings["frames"] > 1  # grown, rendered again
    assert st.generation > generation
    assert np.array_equal(b.render(far).gbuffer.bary, first)


def test_a_new_camera_makes_no_buffers_and_no_bind_groups(gpu):
    """The viewer's path: each frame a new scene, the camera moved. After the first
    two, a new camera writes the mesh's positions and the frame's uniforms into the
    buffers there are, and binds them with the bind groups there are."""
    scene = lights_scene("phong", "perspective")
    b = compute.Backend(gpu)

    def moved(k):
        eye = (0.1 * k, 1.2, 4.0)
        return replace(scene, camera=replace(scene.camera, eye=eye))

    for k in range(2):
        b.render(moved(k), ("image",))
    made = dict(b.res.created)
    images = [b.render(moved(k), ("image",)).image.copy() for k in range(2, 5)]
    assert dict(b.res.created) == made
    assert not np.array_equal(images[0], images[1])  # the camera did move


def test_the_next_mesh_takes_over_the_raster_buffers_there_are(gpu):
    """A kept renderer's next mesh (a batch's next file), unsplit like the one before
    and no larger than its buffers, rasterizes in that mesh's buffers, textures and
    bind groups (raster.Spare), with the image a fresh renderer gives; a mesh far
    larger gets new ones; the first mesh again, the image it had."""

    def sized(name):
        scene = load_scene(DEMO_DIR / name)
        return replace(scene, output=replace(scene.output, width=96, height=64))

    big, small = sized("knot_file.toml"), sized("lowpoly_sphere.toml")
    b = compute.Backend(gpu)
    first = b.render(big, ("image",)).image.copy()
    st = b.stage(96, 64)
    (old,) = st.chunks
    kept = {a: getattr(old, a) for a in ("positions", "faces", "tris", "items", "bg0")}
    textures = b.res.created["textures"]
    image = b.render(small, ("image",)).image.copy()
    (ch,) = st.chunks
    assert ch is not old and ch.n_faces < old.n_faces
    for attr, obj in kept.items():
        assert getattr(ch, attr) is obj, attr
    assert ch.positions.n == ch.n_vertices and ch.faces.n == ch.n_faces
    # The raster stage made no texture (the shading inputs of the mesh did).
    assert b.res.created["textures"] - textures < 4
    assert np.array_equal(image, compute.Backend(gpu).render(small, ("image",)).image)
    assert np.array_equal(b.render(big, ("image",)).image, first)
    # A mesh walked in a spatial order (setup_order), then one in its own order:
    # the second writes its faces into the first's order table, keeping the group.
    scattered = replace(
        big, objects=(replace(big.objects[0], mesh=_small_triangles(3000)),)
    )
    b.render(scattered, ("image",))
    (ch,) = st.chunks
    assert ch.setup_order is not ch.faces
    bg0 = ch.bg0
    assert np.array_equal(b.render(small, ("image",)).image, image)
    assert st.chunks[0].bg0 is bg0
    huge = replace(
        big, objects=(replace(big.objects[0], mesh=_small_triangles(40000)),)
    )
    b.render(huge, ("image",))
    (ch,) = st.chunks
    assert ch.tris is not kept["tris"] and ch.positions is not kept["positions"]


def _small_triangles(n: int) -> MeshSpec:
    """``n`` small random triangles about the origin."""
    rng = np.random.default_rng(5)
    c = rng.uniform(-1, 1, (n, 1, 3))
    p = (c + rng.uniform(-0.02, 0.02, (n, 3, 3))).reshape(-1, 3)
    return triangles(p, np.arange(3 * n).reshape(n, 3))
