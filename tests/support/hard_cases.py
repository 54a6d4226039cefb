"""The catalogue of adversarial scenes. Each case builds a Scene and may state the
answer it must give (beyond "no crash, no NaN/Inf, agrees with the oracle").

Every case runs on every backend (tests/gpu/test_hard_cases.py).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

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
)

from support.scenes import ortho_pixels

W, H = 48, 40
WHITE = (1.0, 1.0, 1.0)


def tri_mesh(positions, indices, **extra) -> MeshSpec:
    p = {
        "positions": tuple(tuple(float(x) for x in row) for row in positions),
        "indices": tuple(tuple(int(i) for i in row) for row in indices),
    }
    for k, v in extra.items():
        p[k] = tuple(tuple(float(x) for x in row) for row in v)
    return MeshSpec("triangles", tuple(sorted(p.items())))


def pixel_camera(width=W, height=H) -> Camera:
    """Orthographic camera: world (x, y, 0) -> window (x, y), y down."""
    return ortho_pixels(width, height)


def persp_camera(eye=(0.0, 0.0, 3.0), target=(0.0, 0.0, 0.0), **kw) -> Camera:
    return Camera(eye=eye, target=target, fov_deg=kw.pop("fov_deg", 50.0), **kw)


def make(
    objects, camera=None, lights=None, mode="phong", width=W, height=H, **shading
) -> Scene:
    return Scene(
        camera=camera or persp_camera(),
        lights=lights
        if lights is not None
        else (AmbientLight((0.1,) * 3), DirectionalLight((0.3, 0.4, 1.0), WHITE)),
        objects=tuple(objects),
        shading=Shading(mode=mode, **shading),
        output=Output(width=width, height=height, background=(0.1, 0.2, 0.3)),
    )


def obj(mesh, **mat) -> Object:
    normals = mat.pop("normals", "area")
    m = Material(**({"ka": 0.2, "kd": 0.5, "ks": 0.3, "shininess": 16.0} | mat))
    return Object(mesh=mesh, material=m, normals=normals)


def one_triangle(positions) -> Scene:
    """A lit scene of one triangle (vertices 0, 1, 2) under the default camera."""
    return make([obj(tri_mesh(positions, [[0, 1, 2]]))])


QUAD = [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]]
QUAD_IDX = [[0, 1, 2], [0, 2, 3]]


@dataclass(frozen=True)
class Case:
    name: str
    group: str
    build: Callable[[], Scene]
    #: extra assertion on a RenderResult (the answer defined analytically), or None
    check: Callable | None = None
    #: coverage is compared to the oracle only where pixel centres are clear of edges
    note: str = ""
    tags: tuple = field(default_factory=tuple)


def _expect_background(r):
    assert not r.gbuffer.coverage.any() if r.gbuffer is not None else True


def _expect_covered(min_px):
    def check(r):
        cov = r.gbuffer.coverage if r.gbuffer is not None else None
        if cov is not None:
            assert cov.sum() >= min_px, f"only {cov.sum()} pixels covered"

    return check


def _expect_colour(rgb, atol=1.5 / 255):
    def check(r):
        cov = (
            r.gbuffer.coverage
            if r.gbuffer is not None
            else np.ones(r.linear.shape[:2], bool)
        )
        assert cov.any()
        np.testing.assert_allclose(
            r.linear[cov], np.broadcast_to(rgb, r.linear[cov].shape), atol=atol
        )

    return check


def _lit_quad(lights, **mat):
    return make(
        [obj(tri_mesh(QUAD, QUAD_IDX), **mat)],
        lights=lights,
        mode="phong",
        camera=persp_camera(eye=(0.0, 0.0, 3.0)),
    )


CASES: list[Case] = [
    # ------------------------------------------------------------------ geometry
    Case(
        "zero_area_and_collinear",
        "geometry",
        lambda: make(
            [
                obj(
                    tri_mesh(
                        [
                            [0, 0, 0],
                            [1, 1, 0],
                            [2, 2, 0],
                            [0.5, 0.5, 0],
                            [-1, -1, 0],
                            [1, -1, 0],
                            [0, 1, 0],
                        ],
                        [[0, 1, 2], [0, 3, 1], [4, 5, 6], [3, 3, 3]],
                    )
                )
            ]
        ),
        _expect_covered(100),
        "collinear and repeated-vertex triangles produce nothing",
    ),
    Case(
        "sliver_1e-6_px",
        "geometry",
        lambda: make(
            [
                obj(
                    tri_mesh(
                        [
                            [2.0, 2.5, 0.0],
                            [46.0, 2.5 + 1e-6, 0.0],
                            [46.0, 2.5 + 2e-6, 0.0],
                        ],
                        [[0, 1, 2]],
                    ),
                    ka=1.0,
                    kd=0.0,
                    ks=0.0,
                )
            ],
            camera=pixel_camera(),
            lights=(AmbientLight(WHITE),),
        ),
        None,
        "a 1e-6 px sliver: covers 0 or a few px",
    ),
    Case(
        "triangle_far_larger_than_viewport",
        "geometry",
        lambda: one_triangle([[-1e6, -1e6, 0.0], [1e6, -1e6, 0.0], [0.0, 1e6, 0.0]]),
        _expect_covered(W * H),
    ),
    Case(
        "one_vertex_behind_eye",
        "geometry",
        lambda: one_triangle([[-1.0, -0.5, 0.0], [1.0, -0.5, 0.0], [0.0, 0.3, 6.0]]),
        _expect_covered(50),
    ),
    Case(
        "two_vertices_behind_eye",
        "geometry",
        lambda: one_triangle([[-1.0, -0.5, 0.0], [1.0, -0.5, 5.0], [0.0, 0.3, 6.0]]),
        _expect_covered(20),
    ),
    Case(
        "entirely_behind_eye",
        "geometry",
        lambda: one_triangle([[-1.0, -0.5, 4.0], [1.0, -0.5, 5.0], [0.0, 0.3, 6.0]]),
        _expect_background,
    ),
    Case(
        "vertex_on_eye_plane_w0",
        "geometry",
        lambda: one_triangle([[-1.0, -0.5, 0.0], [1.0, -0.5, 0.0], [0.0, 0.5, 3.0]]),
        _expect_covered(50),
        "vertex 2 has w = 0 exactly (it lies in the eye plane)",
    ),
    Case(
        "far_from_origin_1e5",
        "geometry",
        lambda: _far_scene(),
        _expect_covered(300),
        "vertices 1e5 units out, the camera 3 units away",
    ),
    Case(
        "z_fighting_coplanar",
        "geometry",
        lambda: make(
            [
                obj(tri_mesh(QUAD, QUAD_IDX), ka=1.0, kd=0.0, ks=0.0),
                obj(
                    tri_mesh(
                        [[-0.5, -1.5, 0.0], [1.5, -0.5, 0.0], [0.0, 1.5, 0.0]],
                        [[0, 1, 2]],
                    ),
                    ka=(0.0, 0.0, 1.0),
                    kd=0.0,
                    ks=0.0,
                ),
            ],
            lights=(AmbientLight(WHITE),),
        ),
        None,
        "coplanar overlap: the lower triangle index wins ties in the oracle and the "
        "compute backend; deterministic in every backend",
    ),
    Case(
        "vertices_on_pixel_centres",
        "geometry",
        lambda: make(
            [
                obj(
                    tri_mesh(
                        [
                            [4.5, 4.5, 0],
                            [40.5, 4.5, 0],
                            [40.5, 30.5, 0],
                            [4.5, 30.5, 0],
                        ],
                        QUAD_IDX,
                    ),
                    ka=1.0,
                    kd=0.0,
                    ks=0.0,
                )
            ],
            camera=pixel_camera(),
            lights=(AmbientLight(WHITE),),
        ),
        lambda r: _check_exact_rectangle(r, 4, 40, 4, 30),
        "edges through pixel centres: the top-left rule owns the left and top rows",
    ),
    Case(
        "duplicate_and_unreferenced_vertices",
        "geometry",
        lambda: make(
            [
                obj(
                    tri_mesh(
                        [
                            [-1, -1, 0],
                            [1, -1, 0],
                            [1, 1, 0],
                            [-1, 1, 0],
                            [-1, -1, 0],
                            [1, 1, 0],
                            [5, 5, 5],
                            [7, 7, 7],
                        ],
                        [[0, 1, 2], [4, 5, 3]],
                    )
                )
            ]
        ),
        _expect_covered(300),
    ),
    Case(
        "non_manifold_edge",
        "geometry",
        lambda: make(
            [
                obj(
                    tri_mesh(
                        [
                            [-1, 0, 0],
                            [1, 0, 0],
                            [0, 1, 0],
                            [0, -1, 0.5],
                            [0, -0.7, -0.8],
                        ],
                        [[0, 1, 2], [1, 0, 3], [0, 1, 4]],
                    )
                )
            ]
        ),
        _expect_covered(100),
        "three faces share one edge",
    ),
    # ------------------------------------------------------------------ normals
    Case(
        "zero_length_input_normals",
        "normals",
        lambda: make(
            [
                obj(
                    tri_mesh(
                        QUAD,
                        QUAD_IDX,
                        normals=[[0, 0, 0], [0, 0, 1], [0, 0, 0], [0, 0, 1]],
                    ),
                    normals="file",
                )
            ]
        ),
        _expect_covered(300),
        "zero normals fall back to the computed vertex normals",
    ),
    Case(
        "non_unit_input_normals",
        "normals",
        lambda: make(
            [
                obj(
                    tri_mesh(
                        QUAD,
                        QUAD_IDX,
                        normals=[[0, 0, 7], [0, 0, 0.01], [0, 0, 3], [0, 0, 1e5]],
                    ),
                    normals="file",
                )
            ]
        ),
        None,
        "renormalised: same image as unit normals",
    ),
    Case(
        "normals_opposite_to_winding",
        "normals",
        lambda: make(
            [obj(tri_mesh(QUAD, QUAD_IDX, normals=[[0, 0, -1]] * 4), normals="file")]
        ),
        None,
        "used as given: the quad is lit from behind, i.e. ambient only",
    ),
    Case(
        "cancelling_face_normals",
        "normals",
        lambda: make(
            [
                obj(
                    tri_mesh(
                        [[-1, -1, 0], [1, -1, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 1]]
                    )
                )
            ]
        ),
        _expect_covered(100),
        "two coincident faces with opposite winding",
    ),
    # ------------------------------------------------------------------ lighting
    Case(
        "n_dot_l_exactly_zero",
        "lighting",
        lambda: _lit_quad(
            (DirectionalLight((1.0, 0.0, 0.0), WHITE),),
            ka=0.0,
            kd=0.5,
            ks=0.5,
            shininess=1.0,
        ),
        _expect_colour(0.0),
        "grazing light: no diffuse, no specular",
    ),
    Case(
        "n_dot_l_slightly_negative",
        "lighting",
        lambda: _lit_quad(
            (DirectionalLight((1.0, 0.0, -1e-7), WHITE),),
            ka=0.0,
            kd=0.5,
            ks=0.5,
            shininess=0.0,
        ),
        _expect_colour(0.0),
        "no specular on the dark side, even n=0",
    ),
    Case(
        "light_exactly_at_surface_point",
        "lighting",
        lambda: make(
            [obj(tri_mesh(QUAD, QUAD_IDX), ka=0.3, kd=0.5, ks=0.2)],
            lights=(
                AmbientLight(WHITE),
                PointLight((1.0, 1.0, 0.0), WHITE, (0.0, 0.0, 1.0)),
            ),
            mode="gouraud",
        ),
        None,
        "L = 0 at a vertex: that vertex gets ambient only",
    ),
    Case(
        "eye_in_plane_of_triangle",
        "lighting",
        lambda: make(
            [obj(tri_mesh([[-1, 0, -1], [1, 0, -1], [0, 0, -3]], [[0, 1, 2]]))],
            camera=persp_camera(eye=(0.0, 0.0, 1.0), target=(0.0, 0.0, -2.0)),
        ),
        _expect_background,
        "seen edge-on: zero area, nothing drawn",
    ),
    *[
        Case(
            f"shininess_{n:g}",
            "lighting",
            (
                lambda n=n: _lit_quad(
                    (AmbientLight((0.05,) * 3), PointLight((0.3, 0.2, 2.0), WHITE)),
                    ka=0.2,
                    kd=0.4,
                    ks=0.4,
                    shininess=n,
                )
            ),
            None,
            "pow(0, 0) = 1; pow near 1",
        )
        for n in (0.0, 1e-3, 1e4, 1e6)
    ],
    Case(
        "spot_exactly_at_cutoff",
        "lighting",
        lambda: _lit_quad(
            (SpotLight((0.0, 0.0, 1.0), (0.0, 0.0, -1.0), 45.0, 1.0, WHITE),),
            ka=0.0,
            kd=1.0,
            ks=0.0,
            shininess=1.0,
        ),
        None,
        "the cone's boundary (cos = cos cutoff) is inside",
    ),
    Case(
        "attenuation_c0_zero_at_distance_zero",
        "lighting",
        lambda: _lit_quad(
            (PointLight((0.0, 0.0, 0.0), WHITE, (0.0, 1.0, 1.0)),),
            ka=0.0,
            kd=1.0,
            ks=0.0,
        ),
        None,
        "min(1, 1/0) = 1, never inf",
    ),
    Case(
        "colour_sum_above_one",
        "lighting",
        lambda: _lit_quad(
            (AmbientLight((3.0,) * 3), DirectionalLight((0.0, 0.0, 1.0), (5.0,) * 3)),
            ka=1.0,
            kd=1.0,
            ks=1.0,
        ),
        _expect_colour(1.0),
        "the sum is clamped once, explicitly, in every backend",
    ),
    # ------------------------------------------------------------------ empty
    Case(
        "empty_mesh",
        "input",
        lambda: make([obj(tri_mesh(np.zeros((0, 3)), np.zeros((0, 3))))]),
        _expect_background,
        "an empty mesh renders the background, no error",
    ),
]


def _far_scene() -> Scene:
    c = 1e5
    return make(
        [
            Object(
                mesh=MeshSpec("icosphere", (("radius", 1.0), ("subdivisions", 2))),
                material=Material(),
                transform=(
                    (1.0, 0, 0, c),
                    (0, 1.0, 0, c),
                    (0, 0, 1.0, c),
                    (0, 0, 0, 1.0),
                ),
            )
        ],
        camera=persp_camera(eye=(c, c, c + 3.0), target=(c, c, c)),
    )


def _check_exact_rectangle(r, x0, x1, y0, y1):
    cov = r.gbuffer.coverage
    want = np.zeros_like(cov)
    want[y0:y1, x0:x1] = True
    assert (cov == want).all(), f"{(cov != want).sum()} pixels differ"


BY_NAME = {c.name: c for c in CASES}
