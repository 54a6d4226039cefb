"""The studies' scenes: a unit icosphere and a torus under the same three lights.

Every study, benchmark and script that times a sphere builds it here, so that their
numbers are about the same scene.
"""

from __future__ import annotations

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

#: The standard scene of the targets: icosphere of 6 subdivisions (81,920 triangles),
#: 512 x 512, Phong.
STANDARD_SUBDIVISIONS = 6
STANDARD_SIZE = 512


def lights() -> tuple:
    """An ambient, a point (with attenuation) and a directional light."""
    return (
        AmbientLight((0.05, 0.05, 0.05)),
        PointLight((3.0, 3.0, 4.0), (1.0, 0.95, 0.9), (1.0, 0.0, 0.01)),
        DirectionalLight((-1.0, 0.5, 0.5), (0.3, 0.3, 0.3)),
    )


def material(model: str = "phong") -> Material:
    """The studies' material; ``model``: ``phong`` (R.V)^n or ``blinn`` (N.H)^n."""
    # ka + kd + ks <= 1 (the lecture's constraint); an integer shininess so that the
    # f64 precision kernel can use repeated squaring (Vulkan has no 64-bit pow).
    return Material(
        ka=(0.1, 0.05, 0.05), kd=(0.6, 0.25, 0.2), ks=0.3, shininess=40.0, model=model
    )


def icosphere(subdivisions: int, radius: float = 1.0) -> MeshSpec:
    """An icosphere of 20 * 4^subdivisions triangles."""
    return MeshSpec("icosphere", (("radius", radius), ("subdivisions", subdivisions)))


def torus(sections: tuple[int, int]) -> MeshSpec:
    """A torus, R = 1, r = 0.4, ``sections`` = (major, minor)."""
    major, minor = sections
    params = {
        "major_radius": 1.0,
        "minor_radius": 0.4,
        "major_sections": int(major),
        "minor_sections": int(minor),
    }
    return MeshSpec("torus", tuple(sorted(params.items())))


def sphere_object(
    subdivisions: int, material: Material | None = None, **transform
) -> Object:
    """A unit icosphere object (``transform``: :func:`~gpu_shading.scene.make_transform`
    arguments)."""
    return Object(
        mesh=icosphere(subdivisions),
        material=material or Material(),
        transform=make_transform(**transform),
    )


def sphere_scene(
    subdivisions: int,
    size: int = STANDARD_SIZE,
    mode: str = "phong",
    interpolation: str = "perspective",
    model: str = "phong",
) -> Scene:
    """A unit icosphere at the origin seen from 3.2 units (it fills ~90 % of the
    frame height), :func:`lights`, ``size`` x ``size`` pixels."""
    return Scene(
        camera=Camera(eye=(0.0, 0.0, 3.2), fov_deg=40.0),
        lights=lights(),
        objects=(Object(mesh=icosphere(subdivisions), material=material(model)),),
        shading=Shading(mode=mode, interpolation=interpolation),
        output=Output(width=size, height=size),
        source="<study sphere>",
    )


def torus_scene(
    sections: tuple[int, int],
    size: int = STANDARD_SIZE,
    mode: str = "phong",
    interpolation: str = "perspective",
    model: str = "phong",
) -> Scene:
    """A :func:`torus` seen obliquely from above, so the silhouette includes the
    inner hole."""
    return Scene(
        camera=Camera(eye=(0.0, -2.6, 2.6), fov_deg=40.0, up=(0.0, 0.0, 1.0)),
        lights=lights(),
        objects=(Object(mesh=torus(sections), material=material(model)),),
        shading=Shading(mode=mode, interpolation=interpolation),
        output=Output(width=size, height=size),
        source="<study torus>",
    )


def triangles(obj: str, level) -> int:
    """Triangle count of a study mesh: ``obj`` ``sphere`` (level: subdivisions,
    20 * 4^s) or ``torus`` (level: (major, minor), 2 * major * minor)."""
    if obj == "sphere":
        return 20 * 4 ** int(level)
    major, minor = level
    return 2 * int(major) * int(minor)
