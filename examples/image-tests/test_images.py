"""Image tests of gpu-shading renders through the package's pytest plugin
(docs/image-tests.md). Nothing to configure: installing gpu-shading registers the
``gpu_shading_image`` fixture.

    pytest examples/image-tests                              # compare with baseline/
    pytest examples/image-tests --gpu-shading-generate       # write missing baselines
    pytest examples/image-tests --gpu-shading-update-failed  # accept a wanted change

The committed baselines were rendered on lavapipe: run with GPU_SHADING_ADAPTER=cpu
to compare with them bit for bit (on a hardware GPU they are another environment,
reported as an environment mismatch).

What you should see: 8 passed and 2 xfailed, the deliberately failing comparisons.
One renders the sphere in Gouraud shading against the Phong baseline of
``test_sphere``: its entry in gpu-shading-report/index.html shows the highlight
Gouraud loses (lecture 6.4) as the bright red pixels of the difference image. The other
asks the render pipeline to match the float64 oracle exactly: about 1 % of its pixels
are one level off (float32 against float64), the dark red ones.
"""

from __future__ import annotations

import pytest

from gpu_shading import (
    AmbientLight,
    Camera,
    Material,
    MeshSpec,
    Object,
    Output,
    PointLight,
    Scene,
    make_transform,
)

#: A scene file, read from this folder (relative paths are the test file's).
SPHERE = "scenes/sphere.toml"


def torus_scene() -> Scene:
    """A tilted torus under a point light, built in Python: 96 x 96, 1,152 faces."""
    return Scene(
        camera=Camera(eye=(0.0, 1.2, 4.0), fov_deg=38),
        lights=(AmbientLight(0.2), PointLight(position=(3.0, 4.0, 5.0), intensity=0.9)),
        objects=(
            Object(
                MeshSpec("torus", {"major_sections": 32, "minor_sections": 18}),
                Material(ka=(0.2, 0.1, 0.1), kd=(0.7, 0.3, 0.2), ks=0.4, shininess=40),
                transform=make_transform(rotate_deg=(60.0, 0.0, 20.0)),
            ),
        ),
        output=Output(width=96, height=96, background=(0.05, 0.05, 0.08)),
    )


def test_sphere(gpu_shading_image):
    # backend "auto": the compute backend where a wgpu adapter is found.
    gpu_shading_image(SPHERE)


def test_sphere_on_the_oracle(gpu_shading_image):
    # The float64 oracle needs no adapter; its images are exact, like compute's.
    gpu_shading_image(SPHERE, backend="reference", shading="gouraud")


@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
def test_torus_modes(gpu_shading_image, mode):
    gpu_shading_image(torus_scene(), backend="compute", shading=mode)


@pytest.mark.gpu_shading_image(backend="pipeline")
def test_torus_on_the_pipeline(gpu_shading_image):
    # The render pipeline keeps a small default tolerance (the driver rasterises).
    comparison = gpu_shading_image(torus_scene(), interpolation="screen")
    assert comparison.backend == "pipeline"


def test_two_views(gpu_shading_image):
    # Several images in one test: each gets its own name, and its own baseline.
    scene = torus_scene()
    for eye in ((0.0, 1.2, 4.0), (3.0, 2.0, 2.5)):
        gpu_shading_image(scene.with_camera(eye=eye), name=f"view_{eye[0]:g}")


def test_compute_matches_the_oracle(gpu_shading_image):
    # No stored image: the float64 oracle of the same scene is the baseline, with
    # the project's own tolerances and knife-edge rule.
    comparison = gpu_shading_image.against_oracle(torus_scene(), backend="compute")
    assert comparison.report.compared > 1000


@pytest.mark.xfail(
    strict=True,
    reason="Gouraud lights only the vertices and loses the highlight Phong keeps",
)
def test_gouraud_loses_the_highlight(gpu_shading_image):
    # A deliberately failing comparison: an expected failure never writes a
    # baseline, so it can borrow test_sphere's.
    gpu_shading_image(SPHERE, shading="gouraud", name="test_sphere")


@pytest.mark.xfail(
    strict=True,
    reason="float32 interpolation puts ~1 % of the pixels one level off the oracle",
)
def test_the_pipeline_is_not_exact_against_the_oracle(gpu_shading_image):
    # A deliberately failing comparison: no pixel may differ at all (atol = 0), but
    # the pipeline's own tolerance allows 0.1 % of the pixels one level off.
    gpu_shading_image.against_oracle(torus_scene(), backend="pipeline", atol=0)
