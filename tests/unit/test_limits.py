"""Budgets and ranges (gpu_shading/limits.py): estimates against what is built."""

from __future__ import annotations

import numpy as np
import pytest

from gpu_shading import SceneError, limits, render, scene_from_dict
from gpu_shading.backends import reference
from gpu_shading.mesh import load_mesh, prepare
from gpu_shading.scene import MeshSpec


@pytest.mark.parametrize(
    "kind, params",
    [
        ("icosphere", {"subdivisions": 3, "radius": 1.0}),
        ("uv_sphere", {"segments": 32, "rings": 16, "radius": 1.0}),
        ("uv_sphere", {"segments": 7, "rings": 5, "radius": 1.0}),
        (
            "torus",
            {
                "major_radius": 1.0,
                "minor_radius": 0.3,
                "major_sections": 9,
                "minor_sections": 5,
            },
        ),
        ("cylinder", {"radius": 1.0, "height": 1.0, "sections": 11}),
        ("plane", {"size": (1.0, 1.0), "subdivisions": 7}),
        ("box", {"extents": (1.0, 1.0, 1.0)}),
    ],
)
def test_triangle_estimates_bound_what_is_built(kind, params):
    built = len(load_mesh(MeshSpec(kind, tuple(sorted(params.items())))).faces)
    est = limits.primitive_triangles(kind, params)
    assert built <= est <= 1.5 * built


def test_repeated_triangles_are_refused_on_the_reference_backend(tmp_path):
    """One screen-filling triangle repeated 200,000 times: ~1.1e8 pixel tests at
    32x32, ~35 s on the oracle; refused with the estimate. The GPU backends, which
    do this in seconds, are not limited."""
    n = 200_000
    head = (
        "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
        f"property float y\nproperty float z\nelement face {n}\n"
        "property list uchar int vertex_indices\nend_header\n"
    ).encode()
    faces = np.zeros(n, dtype=[("c", "u1"), ("i", "<i4", (3,))])
    faces["c"], faces["i"] = 3, [0, 1, 2]
    v = np.array([[-1, -1, 0], [1, -1, 0], [0, 1, 0]], "<f4")
    (tmp_path / "rep.ply").write_bytes(head + v.tobytes() + faces.tobytes())
    scene = scene_from_dict(
        {
            "output": {"size": [32, 32]},
            "camera": {"eye": [0, 0, 1.5]},
            "objects": [{"mesh": {"file": "rep.ply"}}],
        },
        source="rep.toml",
        base_dir=str(tmp_path),
    )
    with pytest.raises(
        SceneError, match=r"rep\.toml: the reference backend would test"
    ):
        render(scene)
    draw = prepare(scene)
    assert limits.reference_raster_estimate(draw, scene) > limits.MAX_REFERENCE_RASTER


def test_raster_estimate_bounds_the_reference_work():
    s = scene_from_dict(
        {
            "output": {"size": [64, 48]},
            "objects": [{"mesh": {"primitive": "icosphere", "subdivisions": 2}}],
        }
    )
    draw = prepare(s)
    tris = reference.setup(draw, s)
    X, Y = tris.X, tris.Y
    nx = (X.max(1) - X.min(1)) // 256 + 1
    ny = (Y.max(1) - Y.min(1)) // 256 + 1
    est = limits.reference_raster_estimate(draw, s)
    assert (nx * ny).sum() * 0.5 <= est <= 3 * (nx * ny).sum()


def test_gpu_range():
    assert limits.gpu_range_problem(0.0) is None
    assert limits.gpu_range_problem(-1e18) is None
    assert limits.gpu_range_problem(1e-18) is None
    assert "float32" in limits.gpu_range_problem(1e19)
    assert "float32" in limits.gpu_range_problem(-1e-19)
