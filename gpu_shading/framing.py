"""A good first picture of any mesh: framing, a default light rig, a neutral material.

A user's mesh comes in any unit and anywhere (a 1e-3 m part at (1e4, -3e3, 5e3), a
1e3 m building at the origin). Framing makes the camera independent of both:

1. The objects' **bounding sphere** in world space (:func:`bounding_sphere`): the
   smaller of the bounding box's circumscribed sphere and Ritter's sphere (Ritter,
   *An Efficient Bounding Sphere*, Graphics Gems 1990), over the vertices the faces use.
2. A **three-quarter view** (:data:`AZIMUTH_DEG` to the right of the front, and
   :data:`ELEVATION_DEG` above it, both measured in the frame of the camera's ``up``).
3. The eye at the distance where the sphere's silhouette fills :data:`FILL` of the
   half-frame in the tighter direction: a sphere of radius r seen from distance d
   subtends the half-angle ``asin(r / d)``, so ``d = r / sin(atan(FILL tan(a)))`` with
   ``a`` the smaller half field of view; orthographic cameras get a view height of
   ``2 r / FILL`` instead. ``near`` and ``far`` bracket the sphere with room to spare
   (``(d - r) / 2`` and ``2 (d + r)``), which keeps the depth range tight.

The default light rig is the lecture's model (6.2, 6.3) with three terms,

    I = I_a k_a + sum_l I_l (k_d max(N.L_l, 0) + k_s max(R_l.V, 0)^n),

an **ambient** light ``I_a``, a **key** light (directional, 40 degrees to the left of
and 35 degrees above the view direction: it models the form) and a weaker **fill**
light (directional, from the right, near eye height: it keeps the shadow side
readable). All are directional, so the rig needs no scale; they are placed relative to
the camera, so every fitted view is lit the same way. The neutral material
(:data:`NEUTRAL`) is grey with ``k_a + k_d + k_s = 1`` (the lecture's energy
constraint) and a specular term the key light makes visible.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .diagnose import warn_if_inside_out
from .mesh import load_mesh
from .scene import (
    AmbientLight,
    Camera,
    DirectionalLight,
    FileMaterials,
    Material,
    MeshSpec,
    Object,
    Output,
    Scene,
    Shading,
)

Vec = tuple[float, float, float]

#: Mesh files a command line takes in place of a scene.
MESH_SUFFIXES = (".obj", ".ply", ".stl", ".off", ".glb", ".gltf")

#: The three-quarter view: degrees to the right of the front, and above it.
AZIMUTH_DEG = 35.0
ELEVATION_DEG = 25.0
#: Fraction of the half-frame (the tighter direction) filled by the bounding sphere.
FILL = 0.9

#: The default rig, in the camera's frame: (azimuth to the right, elevation) of the
#: direction towards the light, in degrees, and its intensity I_l (grey).
AMBIENT_INTENSITY = 0.4
KEY = (-40.0, 35.0, 0.85)
FILL_LIGHT = (60.0, 10.0, 0.25)

#: Grey, k_a + k_d + k_s = 1; with n = 32 the highlight falls to half its peak 12
#: degrees from the mirror direction (cos(12 deg)^32 = 0.5).
NEUTRAL = Material(ka=0.15, kd=0.45, ks=0.4, shininess=32.0, model="phong")


@dataclass(frozen=True)
class Sphere:
    """A bounding sphere: ``center`` float64 [3] (world), ``radius`` > 0."""

    center: tuple[float, float, float]
    radius: float


def is_mesh_path(path: str | Path) -> bool:
    """True for a file name a command line should load as a mesh, not a scene."""
    return Path(path).suffix.lower() in MESH_SUFFIXES


# ------------------------------------------------------------------ bounding sphere


def bounding_sphere(points: np.ndarray) -> Sphere | None:
    """A tight bounding sphere of ``points`` (float64 [N, 3]); None when N = 0.

    The smaller of the box sphere (centre of the axis-aligned box, radius to the
    farthest point) and Ritter's sphere (start on the diameter between two far
    points, then grow towards the farthest point outside until none is). Both
    contain every point; neither is the minimal sphere, Ritter's is within ~5-20 %.
    A single point gets radius 1e-9 of its distance from the origin (or 1e-9).
    """
    p = np.asarray(points, np.float64).reshape(-1, 3)
    return _sphere(np.ascontiguousarray(p.T))


def _distance2(cols: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Squared distances of points by component ([3, N]) from ``c``: the squares
    summed in order, as ``((p - c) ** 2).sum(axis=1)`` sums them (the same bits)."""
    d = cols[0] - c[0]
    d2 = d * d
    for k in (1, 2):
        np.subtract(cols[k], c[k], out=d)
        d *= d
        d2 += d
    return d2


def _sphere(cols: np.ndarray) -> Sphere | None:
    """:func:`bounding_sphere` of points by component, float64 [3, N] contiguous."""
    if cols.shape[1] == 0:
        return None
    box_c = 0.5 * (cols.min(axis=1) + cols.max(axis=1))
    box_r = float(np.sqrt(_distance2(cols, box_c).max()))
    a = cols[:, np.argmax(_distance2(cols, cols[:, 0]))]
    b = cols[:, np.argmax(_distance2(cols, a))]
    c, r = 0.5 * (a + b), 0.5 * float(np.linalg.norm(b - a))
    for _ in range(64):  # each step takes in the farthest point; a few suffice
        d2 = _distance2(cols, c)
        far = int(np.argmax(d2))
        d = math.sqrt(d2[far])
        if d <= r * (1.0 + 1e-12):
            break
        r_new = 0.5 * (r + d)
        c = c + (d - r_new) / d * (cols[:, far] - c)
        r = r_new
    # The loop may stop early on pathological input: make sure every point is inside.
    r = max(r, float(np.sqrt(_distance2(cols, c).max())))
    center, radius = (c, r) if r < box_r else (box_c, box_r)
    if radius <= 0.0:
        radius = 1e-9 * max(1.0, float(np.abs(center).max()))
    return Sphere(tuple(float(x) for x in center), float(radius))


def world_points(scene: Scene) -> np.ndarray:
    """World positions ``float64 [N, 3]`` of the vertices the faces of every object
    use (unreferenced vertices do not count): the set framing has to see. A closed
    mesh wound inside out warns (:class:`~gpu_shading.diagnose.InsideOutWarning`):
    framed and lit from the front, it would show its unlit side."""
    return _world_columns(scene).T


def _world_columns(scene: Scene) -> np.ndarray:
    """:func:`world_points` by component: float64 [3, N], contiguous."""
    out = [np.zeros((3, 0))]
    for i, obj in enumerate(scene.objects):
        where = f"{scene.source}: objects[{i}]"
        m = load_mesh(obj.mesh, scene.base_dir, where, obj.normals == "file")
        if len(m.faces) == 0:
            continue
        if obj.mesh.kind == "file":
            where += f" ({Path(obj.mesh.get('file')).name})"
        used = m.used_columns()
        centre = 0.5 * (used.min(axis=1) + used.max(axis=1))
        warn_if_inside_out(m.positions, m.faces, where, m.face_geometry(), centre)
        world_from_model = obj.world_from_model()
        if np.array_equal(world_from_model, np.eye(4)):
            # What the product below gives for the identity: x*1 + 0 + 0 is x, and
            # -0.0 becomes 0.0.
            out.append(used + 0.0)
        else:
            rows = np.ascontiguousarray(used.T)
            world = rows @ world_from_model[:3, :3].T + world_from_model[:3, 3]
            out.append(np.ascontiguousarray(world.T))
    return out[-1] if len(out) == 2 else np.concatenate(out, axis=1)


def scene_sphere(scene: Scene) -> Sphere | None:
    """The bounding sphere of all objects of ``scene`` in world space."""
    return _sphere(_world_columns(scene))


# ------------------------------------------------------------------------ camera


def _frame(up) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(front, right, up) unit vectors for a given up: front is world +z made
    perpendicular to up (or -y when up is along z, the z-up convention's front)."""
    u = np.asarray(up, np.float64)
    u = u / np.linalg.norm(u)
    for ref in ((0.0, 0.0, 1.0), (0.0, -1.0, 0.0)):
        f = np.asarray(ref) - np.dot(ref, u) * u
        if np.linalg.norm(f) > 1e-6:
            break
    f = f / np.linalg.norm(f)
    return f, np.cross(u, f), u


def _direction(up, azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """Unit vector at (azimuth to the right of the front, elevation above it)."""
    f, r, u = _frame(up)
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    return math.cos(el) * (math.cos(az) * f + math.sin(az) * r) + math.sin(el) * u


def fit_camera(
    camera: Camera,
    sphere: Sphere,
    width: int,
    height: int,
    keep: frozenset[str] | set[str] = frozenset(),
) -> Camera:
    """``camera`` framed on ``sphere`` for a ``width`` x ``height`` image.

    Keeps the camera's ``projection``, ``fov_deg`` and ``up``; sets ``target`` to the
    sphere's centre and ``eye`` on the three-quarter view direction at the fitted
    distance; fits ``near``, ``far`` and (orthographic) ``height``, except those named
    in ``keep`` (values the scene gave explicitly).
    """
    c = np.asarray(sphere.center, np.float64)
    r = float(sphere.radius)
    view = _direction(camera.up, AZIMUTH_DEG, ELEVATION_DEG)
    aspect = width / height
    changes: dict = {}
    if camera.projection == "perspective":
        a_v = math.radians(camera.fov_deg) / 2.0
        a = min(a_v, math.atan(math.tan(a_v) * aspect))
        d = r / math.sin(math.atan(FILL * math.tan(a)))
    else:
        changes["height"] = 2.0 * r / (FILL * min(1.0, aspect))
        d = 2.0 * r
    changes["near"] = 0.5 * (d - r)
    changes["far"] = 2.0 * (d + r)
    changes = {k: v for k, v in changes.items() if k not in keep}
    eye = c + d * view
    return dataclasses.replace(
        camera,
        eye=tuple(float(x) for x in eye),
        target=tuple(float(x) for x in c),
        **changes,
    )


def fit_scene(scene: Scene, keep: frozenset[str] | set[str] = frozenset()) -> Scene:
    """``scene`` with its camera framed on all its objects (see :func:`fit_camera`);
    unchanged when no object has a face. Call it again after changing the output
    size: the fit depends on the aspect ratio."""
    sphere = scene_sphere(scene)
    if sphere is None:
        return scene
    cam = fit_camera(
        scene.camera, sphere, scene.output.width, scene.output.height, keep
    )
    return dataclasses.replace(scene, camera=cam)


# ------------------------------------------------------------------------ lights


def _camera_frame(camera: Camera) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(back, right, up) of the camera: back points from the target to the eye."""
    b = np.subtract(camera.eye, camera.target).astype(np.float64)
    b /= np.linalg.norm(b)
    s = np.cross(camera.up, b)
    s /= np.linalg.norm(s)
    return b, s, np.cross(b, s)


def _towards(camera: Camera, azimuth_deg: float, elevation_deg: float) -> Vec:
    b, s, u = _camera_frame(camera)
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    v = math.cos(el) * (math.cos(az) * b + math.sin(az) * s) + math.sin(el) * u
    return tuple(float(x) for x in v)


def default_lights(camera: Camera) -> tuple:
    """The default rig for ``camera``: (ambient, key, fill); directions are
    world-space vectors towards the light, fixed relative to the view."""
    return (
        AmbientLight(intensity=AMBIENT_INTENSITY),
        DirectionalLight(direction=_towards(camera, KEY[0], KEY[1]), intensity=KEY[2]),
        DirectionalLight(
            direction=_towards(camera, FILL_LIGHT[0], FILL_LIGHT[1]),
            intensity=FILL_LIGHT[2],
        ),
    )


def describe_light(light, camera: Camera) -> str:
    """One line on a light in the camera's terms (for the comments of a scene file):
    its role when it is part of :func:`default_lights`, where it comes from
    relative to the view, and its intensity."""
    names = ("ambient", "key light", "fill light")
    roles = dict(zip(default_lights(camera), names, strict=True))
    role = roles.get(light)
    kind = light.kind
    i = light.intensity
    inten = (
        f"{i[0]:g}"
        if i[0] == i[1] == i[2]
        else "[" + ", ".join(f"{x:g}" for x in i) + "]"
    )
    if kind == "ambient":
        return f"{role or 'ambient'}: I_a = {inten}, reflected as I_a k_a everywhere"
    b, s, u = _camera_frame(camera)
    if kind == "directional":
        v = np.asarray(light.direction, np.float64)
    else:
        v = np.subtract(light.position, camera.target)
    v = v / max(np.linalg.norm(v), 1e-300)
    az = math.degrees(math.atan2(np.dot(v, s), np.dot(v, b)))
    el = math.degrees(math.asin(np.clip(np.dot(v, u), -1.0, 1.0)))
    side = "right" if az > 0 else "left"
    where = f"{abs(az):.0f} deg to the {side} of the view, {el:.0f} deg above it"
    what = f"{role} ({kind})" if role else kind
    return f"{what}: from {where}, I_l = {inten}"


# ------------------------------------------------------------------------ scenes


#: The feature angle at which a mesh file without normals is split into smooth
#: patches (the default of PyVista's compute_normals and VTK's vtkPolyDataNormals):
#: a cube keeps its flat faces, a scanned surface stays smooth.
FEATURE_ANGLE_DEG = 30.0


def default_scene(
    mesh_path: str | Path,
    size: tuple[int, int] = (512, 512),
    shading: Shading | None = None,
) -> Scene:
    """The scene a mesh file gets on its own: one object with the file's own materials
    and colours (:class:`~gpu_shading.scene.FileMaterials`; faces without one get the
    neutral material), the file's normals when it has them and else area-weighted
    normals split at :data:`FEATURE_ANGLE_DEG`, the camera framed on it (perspective,
    35 degree vertical field of view), the file's lights plus the default ambient
    light when it has lights (glTF ``KHR_lights_punctual``) and else the default rig,
    a dark background.

    ``mesh_path``: OBJ (+ MTL), PLY, glTF / GLB, or any file trimesh loads (STL, OFF);
    ``size``: (width, height). Raises :class:`~gpu_shading.errors.MeshError` when the
    file is missing or cannot be loaded.
    """
    path = Path(mesh_path)
    spec = MeshSpec("file", (("file", path.name),))
    m = load_mesh(spec, str(path.parent), f"{path}: objects[0]")
    scene = Scene(
        camera=Camera(fov_deg=35.0),
        objects=(
            Object(
                mesh=spec,
                material=FileMaterials(default=NEUTRAL),
                name=path.stem,
                normals="file" if m.has_normals else "area",
                crease_deg=180.0 if m.has_normals else FEATURE_ANGLE_DEG,
            ),
        ),
        shading=shading or Shading(),
        output=Output(width=size[0], height=size[1], background=(0.02, 0.02, 0.025)),
        source=str(path),
        base_dir=str(path.parent),
    )
    scene = fit_scene(scene)
    if m.lights:
        lights = (AmbientLight(intensity=AMBIENT_INTENSITY), *m.lights)
    else:
        lights = default_lights(scene.camera)
    return dataclasses.replace(scene, lights=lights)
