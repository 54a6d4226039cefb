"""The oracle's raster rules and shading (gpu_shading.backends.reference)."""

from __future__ import annotations

import numpy as np
import pytest

from gpu_shading.backends import reference
from gpu_shading.backends.reference import rasterize
from gpu_shading.frame import SUBPIXEL, ScreenTriangles
from gpu_shading.mesh import prepare
from gpu_shading.scene import (
    AmbientLight,
    Camera,
    DirectionalLight,
    Material,
    MeshSpec,
    Object,
    Output,
    Scene,
    Shading,
)

from support.scenes import flat_scene, lit_scene, ortho_pixels, triangles


def screen_tris(X, Y) -> ScreenTriangles:
    """Raw snapped triangles (1/256 px units) for the raster stage."""
    X, Y = np.asarray(X, np.int64), np.asarray(Y, np.int64)
    T = len(X)
    return reference.orient(
        X,
        Y,
        np.zeros((T, 3)),
        np.ones((T, 3)),
        np.arange(T, dtype=np.int64),
        np.broadcast_to(np.eye(3), (T, 3, 3)).copy(),
        False,
    )


def hits(tris: ScreenTriangles, W: int, H: int) -> np.ndarray:
    """Per-pixel hit counts of every triangle separately (no depth test)."""
    count = np.zeros((H, W), int)
    for t in range(len(tris.X)):
        one = ScreenTriangles(
            tris.X[t : t + 1],
            tris.Y[t : t + 1],
            tris.z[t : t + 1],
            tris.w[t : t + 1],
            tris.face[t : t + 1],
            tris.bary[t : t + 1],
        )
        idx, _, _ = rasterize(one, W, H)
        count += idx >= 0
    return count


def grid_px(n):
    return n * SUBPIXEL


def test_shared_edge_covers_every_pixel_once_including_centres_on_the_edge():
    W = H = 16
    # A square split along its diagonal; the diagonal passes through pixel centres
    # (i + 0.5, i + 0.5), and the outer edges run exactly along pixel-centre lines.
    a, b, c, d = (0.5, 0.5), (12.5, 0.5), (12.5, 12.5), (0.5, 12.5)
    tri = [[a, b, c], [a, c, d]]
    X = np.array([[grid_px(p[0]) for p in t] for t in tri])
    Y = np.array([[grid_px(p[1]) for p in t] for t in tri])
    n = hits(screen_tris(X, Y), W, H)
    assert n.max() == 1
    # Top-left rule on the square's outline: left column x=0.5 and top row y=0.5 are
    # in, right column x=12.5 and bottom row y=12.5 are out -> exactly 12 x 12 pixels.
    assert n.sum() == 144
    assert n[0, 0] == 1 and n[0, 12] == 0 and n[12, 0] == 0
    assert n[:12, :12].all()


def test_fan_around_a_vertex_on_a_pixel_centre_covers_each_pixel_once():
    W = H = 32
    cx, cy = grid_px(16.5), grid_px(16.5)  # the shared vertex is a pixel centre
    angles = np.linspace(0, 2 * np.pi, 13)[:-1]
    rim = np.stack(
        [
            cx + np.round(np.cos(angles) * 12 * SUBPIXEL),
            cy + np.round(np.sin(angles) * 12 * SUBPIXEL),
        ],
        1,
    ).astype(np.int64)
    X = np.array([[cx, rim[i, 0], rim[(i + 1) % 12, 0]] for i in range(12)])
    Y = np.array([[cy, rim[i, 1], rim[(i + 1) % 12, 1]] for i in range(12)])
    n = hits(screen_tris(X, Y), W, H)
    assert n.max() == 1
    assert n[16, 16] == 1  # the centre pixel: exactly one of the 12 triangles owns it
    # Every pixel centre strictly inside the 12-gon is covered.
    yy, xx = np.mgrid[0:H, 0:W]
    px, py = xx * SUBPIXEL + 128, yy * SUBPIXEL + 128
    r = np.hypot(px - cx, py - cy) / SUBPIXEL
    assert (n[r < 11.5] == 1).all()


@pytest.mark.parametrize("seed", range(5))
def test_random_triangulated_grid_is_watertight(seed):
    rng = np.random.default_rng(seed)
    W = H = 40
    n = 6
    g = np.stack(np.meshgrid(np.arange(n + 1), np.arange(n + 1)), -1).reshape(-1, 2)
    pts = (g * 6 + 2) * SUBPIXEL + 128  # grid points on pixel centres
    inner = (g[:, 0] > 0) & (g[:, 0] < n) & (g[:, 1] > 0) & (g[:, 1] < n)
    # Jitter interior points by < 0.15 cell (6 px = 1536 units): quads stay convex.
    pts[inner] += rng.integers(-200, 200, (inner.sum(), 2))
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    v00 = (i * (n + 1) + j).ravel()
    quads = np.stack([v00, v00 + 1, v00 + n + 2, v00 + n + 1], 1)
    flip = rng.random(len(quads)) < 0.5
    t1 = np.where(flip[:, None], quads[:, [0, 1, 2]], quads[:, [0, 1, 3]])
    t2 = np.where(flip[:, None], quads[:, [0, 2, 3]], quads[:, [1, 2, 3]])
    faces = np.concatenate([t1, t2])
    cnt = hits(screen_tris(pts[faces, 0], pts[faces, 1]), W, H)
    assert cnt.max() == 1
    # The outline is the square from grid point 0 to n: pixel centres 2..37 (top-left
    # rule includes the left/top sides, excludes right/bottom): 36 x 36 pixels.
    assert cnt.sum() == 36 * 36


def test_zero_area_triangles_produce_nothing():
    X = np.array([[0, 2560, 5120], [256, 256, 256]])
    Y = np.array([[0, 2560, 5120], [0, 1280, 2560]])
    tris = screen_tris(X, Y)
    assert len(tris.X) == 0
    idx, depth, b = rasterize(tris, 32, 32)
    assert (idx < 0).all() and np.isinf(depth).all() and np.isfinite(b).all()


def test_depth_ties_go_to_the_lower_triangle_index():
    W = H = 16
    tri = [[1.0, 1.0], [14.0, 1.0], [1.0, 14.0]]
    pos = [[x, y, 0.0] for x, y in tri]
    scene = flat_scene([triangles(pos, [[0, 1, 2], [0, 1, 2]])], W, H)
    gb = reference.render(scene).gbuffer
    ids = gb.triangle_id[gb.coverage]
    assert len(ids) > 50 and (ids == 0).all()


def _near_scene(zs):
    """A triangle in front of a perspective camera at the origin looking down -z,
    with vertex depths zs (negative = in front)."""
    pos = [[-1.0, -1.0, zs[0]], [1.0, -1.0, zs[1]], [0.0, 1.0, zs[2]]]
    return Scene(
        camera=Camera(eye=(0, 0, 0), target=(0, 0, -1), fov_deg=90, near=0.5, far=50),
        objects=(
            Object(
                mesh=triangles(pos, [[0, 1, 2]]),
                material=Material(ka=1.0, kd=0.0, ks=0.0),
            ),
        ),
        lights=(AmbientLight((1.0, 1.0, 1.0)),),
        shading=Shading(mode="gouraud"),
        output=Output(width=64, height=64, gamma="none"),
    )


@pytest.mark.parametrize(
    "zs, expect",
    [
        ((-2.0, -2.0, -2.0), "all"),
        ((-2.0, -2.0, 3.0), "partial"),  # one vertex behind the eye
        ((-2.0, 3.0, 3.0), "partial"),  # two vertices behind the eye
        ((2.0, 3.0, 3.0), "none"),  # entirely behind the eye
    ],
)
def test_triangles_crossing_the_near_plane_render_their_visible_part(zs, expect):
    scene = _near_scene(zs)
    r = reference.render(scene)
    cov = r.gbuffer.coverage
    assert np.isfinite(r.linear).all() and np.isfinite(r.gbuffer.bary).all()
    assert np.isfinite(r.gbuffer.depth[cov]).all()
    if expect == "none":
        assert not cov.any()
        return
    assert cov.sum() > 20
    # Visible pixels are exactly those whose view ray hits the triangle in front of
    # the near plane: check against an independent ray cast at pixel centres.
    draw = prepare(scene)
    P = draw.positions
    H, W = cov.shape
    yy, xx = np.mgrid[0:H, 0:W]
    t = np.tan(np.radians(45))
    d = np.stack(
        [
            ((xx + 0.5) / W * 2 - 1) * t,
            (1 - (yy + 0.5) / H * 2) * t,
            -np.ones_like(xx, float),
        ],
        -1,
    )
    e1, e2 = P[1] - P[0], P[2] - P[0]
    nrm = np.cross(e1, e2)
    s = (P[0] @ nrm) / (d @ nrm)
    X = d * s[..., None]
    # barycentric inside test of the hit point
    v2 = X - P[0]
    d00, d01, d11 = e1 @ e1, e1 @ e2, e2 @ e2
    d20, d21 = v2 @ e1, v2 @ e2
    den = d00 * d11 - d01 * d01
    bv = (d11 * d20 - d01 * d21) / den
    bw = (d00 * d21 - d01 * d20) / den
    hit = (bv > 0.02) & (bw > 0.02) & (bv + bw < 0.98) & (s * 1.0 > 0.5 + 0.05)
    hit &= -X[..., 2] > 0.5 + 0.05
    assert cov[hit].all()  # every clearly-visible pixel is covered
    miss = ((bv < -0.02) | (bw < -0.02) | (bv + bw > 1.02)) | (-X[..., 2] < 0.45)
    assert not cov[miss].any()
    # Depth at covered pixels equals the ray cast's z_ndc (interpolated on screen).
    n, f = scene.camera.near, scene.camera.far
    dv = -X[..., 2]
    z_ndc = (f / (n - f) * -dv + n * f / (n - f)) / dv
    np.testing.assert_allclose(r.gbuffer.depth[hit], z_ndc[hit], atol=2e-3)
    assert (r.gbuffer.depth[cov] >= 0).all() and (r.gbuffer.depth[cov] <= 1).all()


def test_full_frame_triangle_far_outside_the_viewport_is_clipped_to_the_guard_band():
    W, H = 64, 48
    big = 1e7
    pos = [[-big, -big, 0.0], [big, -big, 0.0], [0.0, big, 0.0]]
    scene = flat_scene([triangles(pos, [[0, 1, 2]])], W, H)
    r = reference.render(scene)
    assert r.gbuffer.coverage.all()
    assert np.isfinite(r.gbuffer.bary).all()
    np.testing.assert_allclose(r.gbuffer.bary.sum(-1), 1.0, atol=1e-9)


def test_barycentrics_interpolate_vertex_attributes_exactly():
    W = H = 32
    pos = [[2.0, 2.0, 0.0], [30.0, 2.0, 0.0], [2.0, 30.0, 0.0]]
    cols = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    mesh = triangles(pos, [[0, 1, 2]], colors=tuple(map(tuple, cols)))
    scene = Scene(
        camera=ortho_pixels(W, H),
        lights=(AmbientLight((1.0, 1.0, 1.0)),),
        objects=(
            Object(
                mesh=mesh, material=Material(ka=1.0, kd=0.0, ks=0.0, vertex_colors=True)
            ),
        ),
        shading=Shading(mode="gouraud"),
        output=Output(width=W, height=H, gamma="none"),
    )
    r = reference.render(scene)
    # Pixel (10, 5): centre (10.5, 5.5): b1 = (10.5 - 2)/28, b2 = (5.5 - 2)/28.
    np.testing.assert_allclose(
        r.linear[5, 10], [1 - 12 / 28, 8.5 / 28, 3.5 / 28], atol=1e-12
    )


def _analytic_sphere(scene: Scene, radius=1.0):
    """Exact per-pixel Phong shading of a unit sphere at the origin, orthographic."""
    from gpu_shading import camera, lighting

    W, H = scene.output.width, scene.output.height
    cam = scene.camera
    view = camera.view_from_world(cam)
    s, u = view[0, :3], view[1, :3]
    f = -view[2, :3]
    yy, xx = np.mgrid[0:H, 0:W]
    ox = ((xx + 0.5) / W * 2 - 1) * cam.height * W / H / 2
    oy = (1 - (yy + 0.5) / H * 2) * cam.height / 2
    origin = np.asarray(cam.eye) + ox[..., None] * s + oy[..., None] * u
    b = origin @ f
    c = np.sum(origin * origin, -1) - radius**2
    disc = b * b - c
    hit = disc > 0
    t = -b - np.sqrt(np.where(hit, disc, 0))
    P = origin + t[..., None] * f
    N = P / radius
    mats = lighting.MaterialArrays.table(tuple(o.material for o in scene.objects))
    col = lighting.shade(
        P,
        N,
        np.broadcast_to(camera.view_direction(cam), P.shape),
        mats.take(np.zeros(P.shape[:2], int)),
        scene.lights,
    )
    return hit, col


def test_finely_tessellated_sphere_under_phong_converges_to_the_analytic_solution():
    cam = Camera(eye=(0, 0, 5), projection="orthographic", height=2.4)
    errors = []
    for sub in (2, 4, 6):
        scene = lit_scene(
            MeshSpec("icosphere", (("radius", 1.0), ("subdivisions", sub))),
            width=128,
            height=128,
            camera=cam,
            material=Material(ka=0.1, kd=0.6, ks=0.4, shininess=20),
        )
        r = reference.render(scene)
        hit, truth = _analytic_sphere(scene)
        # Compare away from the silhouette, where both cover the pixel.
        both = hit & r.gbuffer.coverage
        yy, xx = np.mgrid[0:128, 0:128]
        rr = np.hypot((xx + 0.5) / 128 * 2.4 - 1.2, (yy + 0.5) / 128 * 2.4 - 1.2)
        core = both & (rr < 0.95)
        errors.append(np.abs(r.linear[core] - truth[core]).max())
    print("max error per subdivision level:", errors)
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1 / 255  # subdivision 6 (81,920 faces): within one 8-bit LSB
    assert errors[0] > 5 * errors[2]


def test_gouraud_misses_a_highlight_between_vertices_that_phong_keeps():
    # Light and eye along the normal of one face of an icosahedron: the highlight
    # peaks at that face's centre, far from every vertex.
    import trimesh.creation

    ico = trimesh.creation.icosphere(subdivisions=0)
    n0 = tuple(float(x) for x in ico.face_normals[0])
    mesh = MeshSpec("icosphere", (("radius", 1.0), ("subdivisions", 0)))
    mat = Material(ka=0.0, kd=0.2, ks=0.8, shininess=80)
    lights = (DirectionalLight(n0, (1.0, 1.0, 1.0)),)
    up = (0.0, 0.0, 1.0) if abs(n0[2]) < 0.9 else (0.0, 1.0, 0.0)
    cam = Camera(
        eye=tuple(5 * x for x in n0), up=up, projection="orthographic", height=2.4
    )
    peaks = {}
    for mode in ("gouraud", "phong"):
        scene = lit_scene(mesh, mode, 97, 97, camera=cam, lights=lights, material=mat)
        peaks[mode] = reference.render(scene).linear.max()
    # Analytic: at the face centre N = L = V, so I = kd + ks = 1.
    assert peaks["phong"] > 0.99
    assert peaks["gouraud"] < 0.5 * peaks["phong"]


def test_empty_scene_is_background():
    scene = Scene(
        output=Output(width=8, height=4, background=(0.5, 0.25, 0.0), gamma="none")
    )
    r = reference.render(scene)
    assert (r.image == [128, 64, 0]).all()
    assert not r.gbuffer.coverage.any()


def test_perspective_interpolation_matches_ray_casting_and_screen_does_not():
    # One big triangle of a floor seen at a grazing angle; the vertex colour's red
    # channel equals the world z coordinate (scaled), so the exact value per pixel is
    # known from a ray cast.
    pos = [[-4.0, 0.0, 2.0], [4.0, 0.0, 2.0], [0.0, 0.0, -30.0]]
    zs = np.array([p[2] for p in pos])
    red = (zs + 30.0) / 32.0
    cols = tuple((float(r), 0.0, 0.0) for r in red)
    mesh = triangles(pos, [[0, 1, 2]], colors=cols)
    W = H = 64
    cam = Camera(eye=(0.0, 0.6, 3.0), target=(0.0, 0.0, -10.0), fov_deg=60)
    base = Scene(
        camera=cam,
        lights=(AmbientLight((1.0, 1.0, 1.0)),),
        objects=(
            Object(
                mesh=mesh, material=Material(ka=1.0, kd=0.0, ks=0.0, vertex_colors=True)
            ),
        ),
        output=Output(width=W, height=H, gamma="none"),
    )
    persp = reference.render(base.with_shading(mode="gouraud"))
    screen = reference.render(base.with_shading(mode="gouraud", interpolation="screen"))
    cov = persp.gbuffer.coverage
    assert (cov == screen.gbuffer.coverage).all() and cov.sum() > 500
    # Ray cast: pixel centre ray hits y = 0 at world z.
    from gpu_shading import camera

    inv = np.linalg.inv(camera.clip_from_world(cam, W, H))
    yy, xx = np.mgrid[0:H, 0:W]
    ndc = np.stack(
        [
            (xx + 0.5) / W * 2 - 1,
            1 - (yy + 0.5) / H * 2,
            np.ones_like(xx, float),
            np.ones_like(xx, float),
        ],
        -1,
    )
    far = ndc @ inv.T
    far = far[..., :3] / far[..., 3:]
    d = far - np.asarray(cam.eye)
    t = -cam.eye[1] / d[..., 1]
    z = cam.eye[2] + t * d[..., 2]
    truth = (z + 30.0) / 32.0
    # Not exact: the raster uses vertices snapped to 1/256 px, so barycentrics move by
    # up to ~1e-3 where the far vertex sits near the horizon.
    np.testing.assert_allclose(persp.linear[cov][:, 0], truth[cov], atol=2e-3)
    err_screen = np.abs(screen.linear[cov][:, 0] - truth[cov])
    assert err_screen.max() > 0.2  # the scanline's "wrong" ratios
