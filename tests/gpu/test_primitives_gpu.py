"""Primitives on the GPU backends."""

from __future__ import annotations

from gpu_shading import api, compare
from gpu_shading.scene.toml import scene_from_dict


def test_a_millimetre_sphere_renders(gpu):
    """A scene framed on a uv_sphere of radius 1e-3 renders it (trimesh's mesh of it
    has no faces), on the GPU as in the oracle."""
    scene = scene_from_dict(
        {
            "output": {"size": [64, 48]},
            "lights": [{"type": "directional", "direction": [0.3, 0.5, 1.0]}],
            "objects": [{"mesh": {"primitive": "uv_sphere", "radius": 1e-3}}],
        }
    )
    ref = api.render(scene, backend="reference")
    assert ref.gbuffer.coverage.sum() > 0.2 * 64 * 48
    out = api.render(scene, backend="compute")
    assert compare.compare_images(out, ref).coverage_mismatch == 0
