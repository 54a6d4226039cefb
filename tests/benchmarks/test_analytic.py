"""The analytic ground truth (studies/analytic.py): ray-cast spheres and tori."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks import analytic
from gpu_shading import SceneError
from gpu_shading.backends import reference
from gpu_shading.scene import (
    Camera,
    DirectionalLight,
    Material,
    MeshSpec,
    Object,
    Output,
    Scene,
    Shading,
    make_transform,
)


def torus_spec(R=1.0, r=0.35, major=48, minor=24):
    return MeshSpec(
        "torus",
        tuple(
            sorted(
                {
                    "major_radius": R,
                    "minor_radius": r,
                    "major_sections": major,
                    "minor_sections": minor,
                }.items()
            )
        ),
    )


def sphere_spec(sub=3, radius=1.0):
    return MeshSpec("icosphere", (("radius", radius), ("subdivisions", sub)))


def scene_of(
    mesh, size=64, eye=(0.0, 0.0, 5.0), height=3.0, transform=None, mode="phong"
):
    obj = Object(mesh=mesh, material=Material(ka=0.1, kd=0.6, ks=0.3, shininess=20))
    if transform is not None:
        obj = Object(mesh=mesh, material=obj.material, transform=transform)
    return Scene(
        camera=Camera(
            eye=eye, up=(0.0, 1.0, 0.0), projection="orthographic", height=height
        ),
        lights=(DirectionalLight((0.3, 0.5, 1.0), (1.0,) * 3),),
        objects=(obj,),
        shading=Shading(mode=mode),
        output=Output(width=size, height=size),
    )


def test_sphere_area_coverage_is_pi_r_squared():
    s = scene_of(sphere_spec(radius=1.0), size=64, height=3.0)
    res = analytic.render(s, samples=4)
    px = 3.0 / 64
    area = res.coverage.sum() * px * px
    assert area == pytest.approx(np.pi, rel=5e-3)
    assert res.coverage[32, 32] == 1.0 and res.coverage[0, 0] == 0.0
    assert np.isfinite(res.linear).all()


def test_torus_seen_along_its_axis_covers_the_annulus():
    R, r = 1.0, 0.35
    s = scene_of(torus_spec(R, r), size=96, height=3.0)
    res = analytic.render(s, samples=4)
    px = 3.0 / 96
    assert res.coverage.sum() * px * px == pytest.approx(4 * np.pi * R * r, rel=5e-3)
    assert res.coverage[48, 48] == 0.0  # the hole


def test_torus_hits_lie_on_the_surface_with_unit_normals():
    R, r = 1.2, 0.4
    t = make_transform(translate=(0.2, -0.1, 0.0), rotate_deg=(60.0, 10.0, 0.0))
    s = scene_of(torus_spec(R, r), size=48, transform=t, height=3.6)
    H = W = 48
    yy, xx = np.mgrid[0:H, 0:W] + 0.5
    hit, P, N, _ = analytic._trace(s, xx, yy)
    assert hit.sum() > 200
    inv = np.linalg.inv(np.array(t))
    p = P[hit] @ inv[:3, :3].T + inv[:3, 3]
    f = (np.sum(p * p, 1) + R * R - r * r) ** 2 - 4 * R * R * np.sum(p[:, :2] ** 2, 1)
    assert np.abs(f).max() < 1e-9
    np.testing.assert_allclose(np.linalg.norm(N[hit], axis=1), 1.0)
    # Normals face the viewer where the ray enters.
    assert np.all(np.sum(N[hit] * np.array([0, 0, 1.0]), 1) > -1e-9)


def test_tessellated_torus_converges_to_the_analytic_torus():
    errs = []
    for major, minor in ((12, 6), (48, 24), (192, 96)):
        s = scene_of(
            torus_spec(major=major, minor=minor),
            size=64,
            height=3.0,
            eye=(0.0, -3.0, 4.0),
        )
        truth = analytic.render(s)
        r = reference.render(s)
        both = truth.center_hit & r.gbuffer.coverage
        errs.append(np.sqrt(np.mean((r.linear[both] - truth.linear[both]) ** 2)))
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 2e-3


def test_unsupported_shape_is_a_clear_error():
    s = scene_of(MeshSpec("box", (("extents", (1.0, 1.0, 1.0)),)))
    with pytest.raises(SceneError, match=r"objects\[0\]\.mesh\.primitive = 'box'"):
        analytic.render(s)
