"""One validation for every scene, on every backend: a scene built in Python with a
degenerate camera is a SceneError naming the field, and a primitive without
parameters renders with the defaults."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from gpu_shading import SceneError, render, validate
from gpu_shading.scene import (
    Camera,
    DirectionalLight,
    MeshSpec,
    Object,
    Output,
    Scene,
)

BACKENDS = ["reference", "pipeline", "compute"]


def sphere_scene(**camera) -> Scene:
    return Scene(
        camera=Camera(**camera),
        lights=(DirectionalLight(),),
        objects=(Object(MeshSpec("icosphere", (("subdivisions", 1),))),),
        output=Output(width=32, height=24),
    )


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize(
    "camera, field, why",
    [
        ({"eye": (0, 0, 3), "target": (0, 0, 3)}, "camera.target", "must differ"),
        ({"fov_deg": 0}, "camera.fov_deg", r"must be in \(0, 180\)"),
        ({"near": 5, "far": 1}, "camera.near", r"must be < far \(1\)"),
        ({"up": (0, 0, -2)}, "camera.up", "parallel to the view direction"),
        ({"eye": (0, 0, float("nan"))}, "camera.eye", "must be finite"),
        ({"projection": "fisheye"}, "camera.projection", "must be one of"),
        ({"fov_deg": "40"}, "camera.fov_deg", "must be a number"),
    ],
)
def test_a_bad_python_camera_is_a_scene_error_naming_the_field(
    backend, camera, field, why
):
    scene = sphere_scene(**camera)
    with warnings.catch_warnings():
        # No numpy RuntimeWarning (nor any other) before the error.
        warnings.simplefilter("error")
        with pytest.raises(SceneError, match=rf"^<python>: {field} = .*{why}"):
            render(scene, backend=backend)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_primitive_without_parameters_gets_the_defaults(backend):
    partial = Scene(
        lights=(DirectionalLight(),),
        objects=(Object(MeshSpec("icosphere", (("subdivisions", 2),))),),
        output=Output(width=40, height=30),
    )
    full = validate(partial)
    assert dict(full.objects[0].mesh.params) == {"subdivisions": 2, "radius": 1.0}
    bare = Scene(
        lights=partial.lights,
        objects=(Object(MeshSpec("icosphere")),),
        output=partial.output,
    )
    a = render(partial, backend=backend).image
    b = render(bare, backend=backend).image  # subdivisions 2 is the default too
    assert a.any() and np.array_equal(a, b)
