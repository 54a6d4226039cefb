"""Small scenes built in Python for the tests."""

from __future__ import annotations

import numpy as np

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


def triangles(positions, indices, **params) -> MeshSpec:
    p = {
        "positions": tuple(map(tuple, np.asarray(positions, float).tolist())),
        "indices": tuple(map(tuple, np.asarray(indices).tolist())),
    }
    p.update(params)
    return MeshSpec("triangles", tuple(sorted(p.items())))


def ortho_pixels(width: int, height: int) -> Camera:
    """An orthographic camera whose world x, y equal window pixel coordinates:
    world (x, y, 0) lands at x_win = x, y_win = y (y down)."""
    cx, cy = width / 2.0, height / 2.0
    return Camera(
        eye=(cx, cy, -10.0),
        target=(cx, cy, 0.0),
        up=(0.0, -1.0, 0.0),
        projection="orthographic",
        height=float(height),
        near=1.0,
        far=100.0,
    )


def flat_scene(meshes, width=64, height=48, camera=None, mode="flat", **shading):
    objs = tuple(
        Object(mesh=m, material=Material(ka=1.0, kd=0.0, ks=0.0)) for m in meshes
    )
    return Scene(
        camera=camera or ortho_pixels(width, height),
        lights=(AmbientLight((1.0, 1.0, 1.0)),),
        objects=objs,
        shading=Shading(mode=mode, **shading),
        output=Output(width=width, height=height, gamma="none"),
    )


def lit_scene(mesh: MeshSpec, mode="phong", width=96, height=96, **kw) -> Scene:
    return Scene(
        camera=kw.get("camera", Camera(eye=(0, 0, 5), fov_deg=30)),
        lights=kw.get(
            "lights",
            (
                AmbientLight((0.05,) * 3),
                DirectionalLight((1.0, 1.0, 1.0), (1.0, 1.0, 1.0)),
            ),
        ),
        objects=(Object(mesh=mesh, material=kw.get("material", Material())),),
        shading=Shading(mode=mode),
        output=Output(width=width, height=height),
    )
