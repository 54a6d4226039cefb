"""Scenes that render background only, each for a named cause
(tests/unit/test_diagnose.py, tests/gpu/test_diagnose_gpu.py)."""

from __future__ import annotations

import dataclasses

from gpu_shading.scene import (
    AmbientLight,
    Camera,
    MeshSpec,
    Object,
    Output,
    Scene,
    Shading,
    make_transform,
)

BOX = Object(MeshSpec("box", (("extents", (2.0, 2.0, 2.0)),)))


#: One triangle facing -z: seen from the default camera (on +z) it is a back face.
AWAY = Object(
    MeshSpec(
        "triangles",
        (
            ("indices", ((0, 2, 1),)),
            ("positions", ((-1.0, -1.0, 0.0), (1.0, -1.0, 0.0), (0.0, 1.0, 0.0))),
        ),
    )
)


def scene_with(obj=BOX, **camera) -> Scene:
    return Scene(
        camera=Camera(**camera),
        lights=(AmbientLight(0.5),),
        objects=(obj,),
        output=Output(width=24, height=24),
        source="case.toml",
    )


def moved(obj, translate):
    return dataclasses.replace(obj, transform=make_transform(translate))


CAUSES = {
    "behind": (scene_with(moved(BOX, (0, 0, 10))), "behind the camera"),
    "beside": (scene_with(moved(BOX, (40, 0, 0))), "outside the view frustum"),
    "too_near": (scene_with(near=20.0, far=30.0), "nearer than near = 20"),
    "too_far": (scene_with(moved(BOX, (0, 0, -500))), "beyond far = 100"),
    "mixed": (
        Scene(
            lights=(AmbientLight(0.5),),
            objects=(moved(BOX, (0, 0, -500)), moved(BOX, (40, 0, 0))),
            output=Output(width=24, height=24),
        ),
        "12 beside the view",
    ),
    "culled": (
        dataclasses.replace(scene_with(AWAY), shading=Shading(cull_backfaces=True)),
        "facing away from the camera and cull_backfaces = true",
    ),
    "tiny": (
        scene_with(
            dataclasses.replace(BOX, transform=make_transform(scale=(1e-4,) * 3))
        ),
        "too small or seen edge-on: they cover no pixel centre at 24x24",
    ),
    "no_objects": (Scene(lights=(AmbientLight(0.5),)), "no objects"),
}
