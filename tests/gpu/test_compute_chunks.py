"""Meshes split into chunks by the compute backend (``plan_chunks``, ``RasterStage``).

A mesh whose per-face or per-vertex buffers exceed the device's
``max-storage-buffer-binding-size`` is rasterized and shaded chunk by chunk. On
lavapipe the real limit is 128 MiB (about 2 million triangles per chunk), so these tests
lower it with the test hook :meth:`~gpu_shading.gpu.device.Gpu.with_limits`: a mesh of
a few thousand triangles then splits into several chunks, and its render must equal the
unsplit render bit for bit -- image, linear colour, coverage, triangle id, depth and
barycentrics.

The limit also bounds the per-pixel buffers (the visibility buffer, 8 bytes a pixel;
linear colour and barycentrics, 16), so the outputs here are small: 40 x 32 pixels
need 20,480 bytes, and a limit that low allows 300 faces per chunk.

GPU tests run on lavapipe (GPU_SHADING_ADAPTER=cpu).
"""

from __future__ import annotations

import os
from dataclasses import replace

import numpy as np
import pytest
from test_compute import lights_scene, per_face, triangles, unlit

from gpu_shading import testing
from gpu_shading.backends import reference
from gpu_shading.errors import SceneError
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
    make_transform,
)

os.environ.setdefault("GPU_SHADING_ADAPTER", "cpu")
compute = pytest.importorskip("gpu_shading.backends.compute")

BINDING = "max-storage-buffer-binding-size"
W, H = 40, 32
#: 16 bytes per pixel (linear colour, barycentrics) is the least a limit may be here.
MIN_LIMIT = 16 * W * H


def limited(gpu, limit: int):
    return gpu.with_limits({BINDING: limit})


def assert_identical(a, b):
    """Two RenderResults equal bit for bit, G-buffer included."""
    assert np.array_equal(a.image, b.image)
    assert np.array_equal(a.linear, b.linear)
    ga, gb = a.gbuffer, b.gbuffer
    assert np.array_equal(ga.coverage, gb.coverage)
    assert np.array_equal(ga.triangle_id, gb.triangle_id)
    assert np.array_equal(ga.depth, gb.depth)
    assert np.array_equal(ga.bary, gb.bary)


def split_render(scene, draw, gpu, limit, **options):
    r = testing.ComputeProbe(scene, draw, gpu=limited(gpu, limit), **options)
    return r, r.render()


def chunk_bounds(r) -> list[int]:
    return [ch.face_base for ch in r.stage.chunks[1:]]


# --------------------------------------------------------------------- planning


def test_plan_chunks():
    limit = 1 << 16  # 1024 slots: 960 faces per chunk
    assert compute.faces_per_chunk(limit) == 960
    assert compute.plan_chunks(960, 2000, limit) == ([(0, 960)], False)
    assert compute.plan_chunks(0, 0, limit) == ([(0, 0)], False)
    ranges, own = compute.plan_chunks(5000, 2600, limit)
    assert own and len(ranges) == 6
    assert ranges[0][0] == 0 and ranges[-1][1] == 5000
    assert all(a[1] == b[0] for a, b in zip(ranges, ranges[1:], strict=False))
    sizes = [b - a for a, b in ranges]
    assert max(sizes) <= 960 and max(sizes) - min(sizes) <= 1
    # Few faces but more vertices than one binding holds: re-indexed, one chunk.
    assert compute.plan_chunks(10, 5000, limit) == ([(0, 10)], True)
    # The real limit: 5.2M triangles (icosphere, 9 subdivisions) in 3 chunks.
    ranges, own = compute.plan_chunks(5_242_880, 2_621_442, 1 << 27)
    assert own and len(ranges) == 3


def test_with_limits_only_lowers(gpu):
    assert limited(gpu, 4096).limits[BINDING] == 4096
    assert limited(gpu, 4096).device is gpu.device
    with pytest.raises(ValueError, match=BINDING):
        gpu.with_limits({BINDING: 2 * gpu.limits[BINDING]})
    with pytest.raises(ValueError, match="not a limit"):
        gpu.with_limits({"max-fun": 1})


# --------------------------------------------------------------------- identical


@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
def test_split_render_identical_to_unsplit(gpu, mode):
    """Every light kind, Phong and Blinn materials, vertex colours (1,568 faces), at
    limits giving 1 to 6 chunks: the same image and G-buffer bit for bit."""
    scene = lights_scene(mode, "perspective", size=(W, H))
    draw = prepare(scene)
    whole = testing.ComputeProbe(scene, draw)
    assert len(whole.stage.chunks) == 1
    ref = whole.render()
    counts = set()
    for limit in (MIN_LIMIT, 23_000, 27_000, 33_000, 41_000, 61_000, 1 << 17):
        r, out = split_render(scene, draw, gpu, limit)
        counts.add(len(r.stage.chunks))
        assert_identical(out, ref)
        if mode == "gouraud" and len(r.stage.chunks) > 1:
            # Vertices shared by two chunks are lit in each, with the same result.
            assert sum(ch.n_vertices for ch in r.stage.chunks) > len(draw.positions)
    assert counts == {1, 2, 3, 4, 5, 6}


@pytest.mark.parametrize(
    "options", [{"vis": "two-pass"}, {"wide": "i32"}, {"small": (0, 0)}], ids=str
)
def test_split_render_identical_in_every_visibility_scheme(gpu, options):
    """The two-pass scheme keeps the nearest depth of every chunk before any chunk
    picks its key; with every triangle large, each chunk's large list and records
    are its own."""
    scene = lights_scene("phong", "screen", size=(W, H))
    draw = prepare(scene)
    ref = testing.ComputeProbe(scene, draw, **options).render()
    for limit in (MIN_LIMIT, 33_000):
        r, out = split_render(scene, draw, gpu, limit, **options)
        assert len(r.stage.chunks) > 1
        assert_identical(out, ref)


def near_plane_scene(mode: str, n: int = 600) -> Scene:
    """n random triangles, each crossing the near plane (every face is clipped, most
    into a fan of two or more triangles), lit."""
    rng = np.random.default_rng(3)
    a = rng.uniform(-1, 1, (n, 3)) * [2.0, 2.0, 0.0] + [0.0, 0.0, -3.0]
    b = a + rng.uniform(-1, 1, (n, 3)) * [0.5, 0.5, 0.0] + [0.0, 0.0, 4.0]
    c = a + rng.uniform(-1, 1, (n, 3)) * [0.8, 0.8, 0.5]
    pos = np.stack([a, b, c], 1).reshape(-1, 3)
    return Scene(
        camera=Camera(eye=(0, 0, 0), target=(0, 0, -1), fov_deg=70, near=0.5, far=50),
        lights=(AmbientLight((0.1,) * 3), PointLight((0.5, 1.0, -1.0), (1, 1, 1))),
        objects=(
            Object(
                mesh=triangles(pos, np.arange(3 * n).reshape(n, 3)),
                material=Material(kd=(0.6, 0.5, 0.4), ks=(0.3,) * 3, shininess=20),
            ),
        ),
        shading=Shading(mode=mode),
        output=Output(width=W, height=H),
    )


@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
def test_clipped_fans_on_every_chunk_boundary(gpu, mode):
    """Every face is clipped, so every chunk boundary falls between two fans; the
    clipped triangles outgrow the room a chunk keeps for them (a sixteenth), so the
    chunks halve at the first frame until each holds its fans. The snapped triangles
    and the render equal the unsplit ones."""
    scene = near_plane_scene(mode)
    draw = prepare(scene)
    whole = testing.ComputeProbe(scene, draw)
    ref = whole.render()
    ref_tris = whole.screen_triangles()
    fans = np.bincount(ref_tris.face, minlength=draw.n_faces)
    assert (fans >= 1).all() and (fans >= 2).sum() > draw.n_faces // 2
    planned = len(compute.plan_chunks(draw.n_faces, len(draw.positions), MIN_LIMIT)[0])
    r, out = split_render(scene, draw, gpu, MIN_LIMIT)
    assert out.timings["frames"] > 1 and len(r.stage.chunks) > planned
    bounds = chunk_bounds(r)
    assert any(fans[b - 1] >= 2 and fans[b] >= 2 for b in bounds)
    assert_identical(out, ref)
    # Later frames need one pass and allocate nothing.
    created = r.created
    again = r.render()
    assert again.timings["frames"] == 1 and r.created == created
    assert_identical(again, ref)
    tris = r.screen_triangles()
    assert per_face(tris) == per_face(ref_tris)
    assert np.array_equal(tris.bary, ref_tris.bary)
    assert np.array_equal(tris.z, ref_tris.z) and np.array_equal(tris.w, ref_tris.w)


def coplanar_planes(z_of, camera, n: int) -> Scene:
    """Two overlapping planes of 2 n^2 faces each in the same surface z = z_of(x, y):
    object 0 (faces [0, 2 n^2)) and object 1, shifted by (0.8, 0.5)."""

    def plane(dx, dy):
        xs = np.linspace(-1.0, 1.0, n + 1)
        gx, gy = np.meshgrid(xs + dx, xs + dy)
        pos = np.stack([gx.ravel(), gy.ravel(), z_of(gx.ravel(), gy.ravel())], 1)
        i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        v = (i * (n + 1) + j).ravel()
        f = np.concatenate(
            [np.stack([v, v + 1, v + n + 2], 1), np.stack([v, v + n + 2, v + n + 1], 1)]
        )
        return triangles(pos, f)

    return unlit([plane(-0.4, -0.25), plane(0.4, 0.25)], camera, W, H)


def test_depth_ties_across_chunks(gpu):
    """Exact ties (orthographic, both planes at z = 0) and float32 rounding ties (a
    tilted plane in perspective) between faces of different chunks: the split render
    resolves each pixel as the unsplit one does -- exact ties to the lower face."""
    n = 16  # 512 faces per plane; 300 per chunk at MIN_LIMIT
    ortho = Camera(eye=(0, 0, 5), target=(0, 0, 0), projection="orthographic",
                   height=2.4, near=1, far=10)  # fmt: skip
    persp = Camera(eye=(0.2, 0.1, 3.2), target=(0, 0, 0), fov_deg=45)
    exact = coplanar_planes(lambda x, y: 0.0 * x, ortho, n)
    tilted = coplanar_planes(lambda x, y: 0.3 * x + 0.2 * y, persp, n)
    m = 2 * n * n
    for scene in (exact, tilted):
        draw = prepare(scene)
        ref = testing.ComputeProbe(scene, draw).render()
        ids = ref.gbuffer.triangle_id
        # Each plane alone: the pixels covered by both, and the face of each there.
        alone = [
            testing.ComputeProbe(replace(scene, objects=(o,))).render().gbuffer
            for o in scene.objects
        ]
        both = alone[0].coverage & alone[1].coverage
        face0, face1 = alone[0].triangle_id[both], alone[1].triangle_id[both] + m
        assert both.sum() > 100
        if scene is exact:
            assert (ids[both] == face0).all(), "exact ties go to the lower face"
        else:
            # A real fight: both planes win pixels of the overlap.
            assert (ids[both] == face0).any() and (ids[both] == face1).any()
        for limit in (MIN_LIMIT, 30_000, 45_000):
            r, out = split_render(scene, draw, gpu, limit)
            bounds = chunk_bounds(r)
            across = np.searchsorted(bounds, face0, "right") != np.searchsorted(
                bounds, face1, "right"
            )
            assert across.sum() > 100, "the two faces of a tie lie in two chunks"
            assert_identical(out, ref)


def test_split_render_counts_every_pixel_once(gpu):
    """A watertight plane split into chunks: no pixel covered twice (count_hits)."""
    scene = Scene(
        camera=Camera(eye=(0.3, 1.5, 2.0), target=(0, 0, 0), fov_deg=50),
        lights=(AmbientLight((1.0, 1.0, 1.0)), DirectionalLight()),
        objects=(
            Object(
                mesh=MeshSpec("plane", (("size", (3.0, 3.0)), ("subdivisions", 30))),
                transform=make_transform(rotate_deg=(-70, 0, 10)),
            ),
        ),
        shading=Shading(mode="phong"),
        output=Output(width=W, height=H),
    )
    r = testing.ComputeProbe(scene, gpu=limited(gpu, MIN_LIMIT), count_hits=True)
    out = r.render()
    assert len(r.stage.chunks) == 6
    hits = r.hits()
    assert out.gbuffer.coverage.sum() > 500
    assert hits.max() == 1 and np.array_equal(hits == 1, out.gbuffer.coverage)
    assert_identical(out, testing.ComputeProbe(scene).render())


def test_split_timestamps_sum_over_chunks(gpu):
    if not gpu.has("timestamp-query"):
        pytest.skip("adapter has no timestamp-query")
    scene = lights_scene("gouraud", "perspective", size=(W, H))
    r = testing.ComputeProbe(scene, gpu=limited(gpu, MIN_LIMIT), timestamps=True)
    out = r.render()
    assert len(r.stage.chunks) == 6
    # 8 raster passes and 2 shading ones per chunk; gather, args_shade, pack_rgb once
    assert len(r.stage.pass_names) == 6 * 10 + 3
    if r.stage.owned_active:  # the frame had large triangles: raster_owned from now
        r.render()
        assert len(r.stage.pass_names) == 6 * 11 + 3
        assert r.stage.pass_names.count("raster_owned") == 6
    for name in ("transform", "setup", "gather", "light_vertices", "shade"):
        assert out.timings[name] > 0.0


def test_raster_only_split(gpu):
    """ComputeRaster: given snapped triangles beyond one binding, in chunks of slots,
    rasterize as the oracle does (ties by the given order)."""
    scene = lights_scene("phong", "perspective", size=(W, H))
    draw = prepare(scene)
    tris = reference.setup(draw, scene)
    ref_t, _, _ = reference.rasterize(tris, W, H)
    r = testing.ComputeRaster(W, H, gpu=limited(gpu, MIN_LIMIT))
    got = r.rasterize(tris)
    assert len(r.stage.chunks) == -(-len(tris.X) // (MIN_LIMIT // 64 - 1))
    assert len(r.stage.chunks) > 1
    assert np.array_equal(got.tri_index, ref_t)
    again = r.rasterize(tris)
    assert np.array_equal(again.tri_index, ref_t)


# --------------------------------------------------------------------- refusals


def test_what_cannot_be_split_is_refused_before_any_gpu_work(gpu):
    scene = lights_scene("phong", "perspective", size=(W, H))
    # The visibility buffer (8 bytes a pixel) is one binding: output.size is refused.
    with pytest.raises(SceneError, match=r"output\.size = \[40, 32\].*visibility"):
        testing.ComputeProbe(scene, gpu=limited(gpu, 8 * W * H - 16))
    # Linear colour and barycentrics (16 bytes a pixel) are refused; the 8-bit image
    # alone still renders.
    r = testing.ComputeProbe(scene, gpu=limited(gpu, 8 * W * H))
    assert len(r.stage.chunks) > 1
    created = r.created
    with pytest.raises(SceneError, match=r"output\.size.*outputs=\('image',\)"):
        r.render()
    assert r.created == created
    image = r.render(linear=False, gbuffer=False).image
    assert np.array_equal(image, testing.ComputeProbe(scene).render().image)
    # More materials (64 bytes each: packing.MATERIAL_DTYPE) than the uniform table
    # (TABLE_SIZE) and one storage binding hold.
    many = unlit(
        [triangles([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])] * 1100,
        Camera(eye=(0, 0, 3)),
        W,
        H,
    )
    with pytest.raises(SceneError, match=r"1100 materials need 70400 bytes"):
        testing.ComputeProbe(many, gpu=limited(gpu, MIN_LIMIT))


@pytest.mark.parametrize("limit", [None, 27_000])
def test_a_moving_camera_rewrites_only_the_positions(gpu, limit):
    """A kept backend drawing the same mesh from a new eye (the viewer orbiting)
    writes the camera-relative positions into the buffers it has: the chunks and
    their buffers stay, and every output is what a new backend renders, whole or
    split."""
    from gpu_shading.backends import compute

    scene = lights_scene("phong", "perspective", size=(W, H))
    moved = scene.with_camera(eye=tuple(np.add(scene.camera.eye, (0.4, 0.2, -0.1))))
    g = gpu if limit is None else limited(gpu, limit)
    kept = compute.Backend(gpu=g)
    kept.render(scene)
    st = kept.stage(W, H)
    chunks, generation = list(st.chunks), st.generation
    out = kept.render(moved)
    assert st.chunks == chunks and st.generation == generation
    assert (len(chunks) > 1) == (limit is not None)
    assert_identical(out, compute.Backend(gpu=g).render(moved))
    assert_identical(kept.render(scene), compute.Backend(gpu=g).render(scene))
