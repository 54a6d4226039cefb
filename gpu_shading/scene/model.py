"""The scene model: camera, lights, materials, meshes, shading and output settings.

A scene is a tree of frozen dataclasses, built in Python or read from a TOML file
(:mod:`gpu_shading.scene.toml`). Building one coerces what has one obvious meaning --
a grey scalar where a colour is expected, a list where a tuple is, a name where an enum
is -- and leaves everything else as given: :func:`gpu_shading.scene.validate.validate`,
which every render applies to every scene however it was built, checks types, ranges
and degenerate set-ups and names the field (``<python>: camera.target = [0, 0, 3]:
must differ from eye``).

The lecture's light sources (6.2) are :class:`AmbientLight`, :class:`DirectionalLight`
(a position ``(x, y, z, 0)``: the direction *towards* the light), :class:`PointLight`
(``(x, y, z, 1)``) and :class:`SpotLight`; point and spot lights may carry the distance
attenuation ``f_att = min(1, 1 / (c0 + c1 d + c2 d^2))`` (Foley et al., eq. 16.8).
Materials (6.3) have per-channel ``k_a``, ``k_d``, ``k_s`` and a shininess ``n`` with
the ``phong`` or ``blinn`` specular term, or the physically based ``cook_torrance``
model (``k_s`` = F0, ``roughness``, ``metallic``; see :mod:`gpu_shading.lighting`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from numbers import Real

import numpy as np

from ..color import Gamma
from ..enums import Choice
from ..shading import FlatSample, Interpolation, ShadingMode

Vec3 = tuple[float, float, float]


class Projection(Choice):
    """A camera's projection: perspective (``fov_deg``) or orthographic (``height``)."""

    PERSPECTIVE = "perspective"
    ORTHOGRAPHIC = "orthographic"


class ReflectionModel(Choice):
    """A material's reflection model (lecture 6.3): Phong ``(R.V)^n``, Blinn-Phong
    ``(N.H)^n``, the microfacet Cook-Torrance model, or ``unlit``: no lighting at all,
    the colour ``k_d`` (times the vertex colour) as it is -- for masks, labels and
    segmentation renders, whose 8-bit output is that colour byte for byte after the
    gamma (an OBJ's ``illum 0``, glTF's ``KHR_materials_unlit``)."""

    PHONG = "phong"
    BLINN = "blinn"
    COOK_TORRANCE = "cook_torrance"
    UNLIT = "unlit"


class VertexColors(Choice):
    """Whether a material's ``k_a`` and ``k_d`` are multiplied by the mesh's colours:
    ``auto`` where the mesh has vertex or face colours (a file's own), or always
    (``True``) or never (``False``)."""

    AUTO = "auto"


class NormalWeight(Choice):
    """How an object's vertex normals are made: averaged face normals weighted
    uniformly, by face area or by corner angle, or the mesh's own (``file``)."""

    UNIFORM = "uniform"
    AREA = "area"
    ANGLE = "angle"
    FILE = "file"


PROJECTIONS = Projection.names()
REFLECTION_MODELS = ReflectionModel.names()
NORMAL_WEIGHTS = NormalWeight.names()
#: Primitive mesh kinds (:class:`MeshSpec`); their parameters and defaults are
#: :data:`gpu_shading.primitives.PARAMS`.
PRIMITIVES = ("icosphere", "uv_sphere", "torus", "box", "cylinder", "plane")
MESH_KINDS = (*PRIMITIVES, "file", "triangles")


def _is_number(x) -> bool:
    return isinstance(x, Real) and not isinstance(x, bool)


def coerce_vec3(value, grey: bool):
    """``value`` as a tuple of three floats where it is three real numbers (or, with
    ``grey``, one: a grey colour or intensity); anything else is returned as given,
    for validation to name."""
    if grey and _is_number(value):
        try:
            return (float(value),) * 3
        except OverflowError:
            return value
    if isinstance(value, (tuple, list, np.ndarray)) and len(value) == 3:
        if all(_is_number(x) for x in value):
            try:
                return tuple(float(x) for x in value)
            except OverflowError:
                return value
    return value


def coerce_enum(enum: type[Choice], value):
    """``enum(value)`` where ``value`` names a member, else ``value`` as given."""
    try:
        return enum(value)
    except (ValueError, TypeError):
        return value


class _Fields:
    """Mixin: coerce the fields named in ``_VEC3`` (three numbers), ``_GREY`` (also a
    single number) and ``_ENUMS`` ({field: enum}) after construction."""

    _VEC3: tuple[str, ...] = ()
    _GREY: tuple[str, ...] = ()
    _ENUMS: dict = {}

    def __post_init__(self):
        for name in self._VEC3:
            value = coerce_vec3(getattr(self, name), name in self._GREY)
            object.__setattr__(self, name, value)
        for name, enum in self._ENUMS.items():
            object.__setattr__(self, name, coerce_enum(enum, getattr(self, name)))


# ------------------------------------------------------------------------ dataclasses


@dataclass(frozen=True)
class Camera(_Fields):
    """Look-at camera. ``fov_deg`` is the vertical field of view (perspective);
    ``height`` the vertical extent of the view volume (orthographic)."""

    _VEC3 = ("eye", "target", "up")
    _ENUMS = {"projection": Projection}

    eye: Vec3 = (0.0, 0.0, 4.0)
    target: Vec3 = (0.0, 0.0, 0.0)
    up: Vec3 = (0.0, 1.0, 0.0)
    projection: Projection = Projection.PERSPECTIVE
    fov_deg: float = 40.0
    height: float = 2.0
    near: float = 0.1
    far: float = 100.0


@dataclass(frozen=True)
class AmbientLight(_Fields):
    _VEC3 = _GREY = ("intensity",)

    intensity: Vec3 = (0.1, 0.1, 0.1)
    kind = "ambient"


@dataclass(frozen=True)
class DirectionalLight(_Fields):
    """``direction`` points from the surface to the light: position ``(x,y,z,0)``."""

    _VEC3 = ("direction", "intensity")
    _GREY = ("intensity",)

    direction: Vec3 = (1.0, 1.0, 1.0)
    intensity: Vec3 = (1.0, 1.0, 1.0)
    kind = "directional"


@dataclass(frozen=True)
class PointLight(_Fields):
    _VEC3 = ("position", "intensity", "attenuation")
    _GREY = ("intensity",)

    position: Vec3 = (0.0, 0.0, 5.0)
    intensity: Vec3 = (1.0, 1.0, 1.0)
    attenuation: Vec3 = (1.0, 0.0, 0.0)
    kind = "point"


@dataclass(frozen=True)
class SpotLight(_Fields):
    """A point light restricted to a cone around ``direction`` (from the light out);
    inside the cone the intensity falls off as ``cos(angle) ** exponent``."""

    _VEC3 = ("position", "direction", "intensity", "attenuation")
    _GREY = ("intensity",)

    position: Vec3 = (0.0, 0.0, 5.0)
    direction: Vec3 = (0.0, 0.0, -1.0)
    cutoff_deg: float = 30.0
    exponent: float = 1.0
    intensity: Vec3 = (1.0, 1.0, 1.0)
    attenuation: Vec3 = (1.0, 0.0, 0.0)
    kind = "spot"


Light = AmbientLight | DirectionalLight | PointLight | SpotLight
LIGHT_TYPES: dict[str, type] = {
    "ambient": AmbientLight,
    "directional": DirectionalLight,
    "point": PointLight,
    "spot": SpotLight,
}


@dataclass(frozen=True)
class Material(_Fields):
    """Phong material: per-channel reflection coefficients and shininess ``n``.

    ``vertex_colors``: multiply ``ka`` and ``kd`` per channel by the mesh's vertex (or
    face) colours: ``"auto"`` (the default) where the mesh has colours, ``True``,
    ``False``. ``model = "unlit"`` shows ``kd`` (times the colours) without lighting.
    ``model = "cook_torrance"`` reads ``ks`` as the Fresnel reflectance at normal
    incidence F0 (about 0.04 for plastics), ``roughness`` in (0, 1] (GGX
    ``alpha = roughness^2``) and ``metallic`` in [0, 1] (F0 blends towards ``kd``, the
    diffuse term fades out); ``shininess`` is unused there, and the other models
    ignore ``roughness`` and ``metallic``.
    """

    _VEC3 = _GREY = ("ka", "kd", "ks")
    _ENUMS = {"model": ReflectionModel, "vertex_colors": VertexColors}

    ka: Vec3 = (0.2, 0.2, 0.2)
    kd: Vec3 = (0.6, 0.6, 0.6)
    ks: Vec3 = (0.2, 0.2, 0.2)
    shininess: float = 32.0
    model: ReflectionModel = ReflectionModel.PHONG
    vertex_colors: bool | VertexColors = VertexColors.AUTO
    roughness: float = 0.5
    metallic: float = 0.0

    def energy_excess(self) -> list[int]:
        """Channels where ``ka + kd + ks > 1`` (the lecture's constraint). A
        Cook-Torrance material splits the energy itself (``lighting.cook_torrance``):
        its reflected light stays within what arrives while ``kd`` and F0 = ``ks``
        are <= 1, so only ``ka + max(kd, ks) > 1`` counts there."""
        if self.model == ReflectionModel.UNLIT:
            return []  # nothing is reflected: kd is shown as it is
        if self.model == ReflectionModel.COOK_TORRANCE:
            s = np.add(self.ka, np.maximum(self.kd, self.ks))
        else:
            s = np.add(np.add(self.ka, self.kd), self.ks)
        return [int(i) for i in np.nonzero(s > 1.0 + 1e-12)[0]]


@dataclass(frozen=True)
class MeshSpec:
    """Where an object's triangles come from.

    ``kind`` is a primitive name (:data:`PRIMITIVES`: ``icosphere``, ``uv_sphere``,
    ``torus``, ``box``, ``cylinder``, ``plane``), ``file`` (anything trimesh loads) or
    ``triangles`` (inline arrays). ``params`` holds the kind's parameters as a sorted
    tuple of (key, value); a dict is accepted and sorted. A primitive's missing
    parameters get their defaults when the scene is validated.
    """

    kind: str
    params: tuple = ()

    def __post_init__(self):
        if isinstance(self.params, dict):
            object.__setattr__(self, "params", tuple(sorted(self.params.items())))

    def get(self, key: str, default=None):
        return dict(self.params).get(key, default)


@dataclass(frozen=True)
class FileMaterials:
    """An object's materials as its mesh file defines them (OBJ + MTL, glTF): each
    face gets its file material, converted to the lecture's terms
    (:mod:`gpu_shading.materials`), except where ``by_name`` overrides it by the
    file's material name; faces the file gives no material (or a file without
    materials) get ``default``. ``by_name``: a sorted tuple of (name, Material); a
    dict is accepted and sorted."""

    by_name: tuple = ()
    default: Material = field(default_factory=Material)

    def __post_init__(self):
        if isinstance(self.by_name, dict):
            object.__setattr__(self, "by_name", tuple(sorted(self.by_name.items())))

    def for_name(self, name: str) -> Material | None:
        """The override for the file's material ``name``, or None."""
        return dict(self.by_name).get(name)


IDENTITY = ((1.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0),
            (0.0, 0.0, 0.0, 1.0))  # fmt: skip


@dataclass(frozen=True)
class Object(_Fields):
    """One mesh in the scene. ``material``: one :class:`Material` for every face, or
    :class:`FileMaterials`: the mesh file's own (the default for a mesh file given
    alone)."""

    _ENUMS = {"normals": NormalWeight}

    mesh: MeshSpec
    material: Material | FileMaterials = field(default_factory=Material)
    #: world_from_model, row-major 4x4 as a tuple of 4 row tuples.
    transform: tuple = IDENTITY
    normals: NormalWeight = NormalWeight.AREA
    crease_deg: float = 180.0
    name: str = ""
    #: Weld duplicated vertices before normals are averaged: None (off), 0.0 (equal
    #: positions) or a tolerance (vertices closer than tol / 2 per axis, transitively).
    weld: float | None = None

    def __post_init__(self):
        super().__post_init__()
        # A list of lists or an array becomes a tuple of float tuples (hashable);
        # anything but 4 x 4 real numbers is left for validation to name.
        t = self.transform
        if isinstance(t, np.ndarray):
            t = t.tolist()
        if (
            isinstance(t, (list, tuple))
            and len(t) == 4
            and all(
                isinstance(r, (list, tuple))
                and len(r) == 4
                and all(_is_number(x) for x in r)
                for r in t
            )
        ):
            try:
                rows = tuple(tuple(float(x) for x in r) for r in t)
            except OverflowError:
                return
            object.__setattr__(self, "transform", rows)

    def world_from_model(self) -> np.ndarray:
        return np.array(self.transform, dtype=np.float64)


@dataclass(frozen=True)
class Shading(_Fields):
    _ENUMS = {
        "mode": ShadingMode,
        "flat_sample": FlatSample,
        "interpolation": Interpolation,
    }

    mode: ShadingMode = ShadingMode.PHONG
    flat_sample: FlatSample = FlatSample.CENTROID
    interpolation: Interpolation = Interpolation.PERSPECTIVE
    cull_backfaces: bool = False


@dataclass(frozen=True)
class Output(_Fields):
    _VEC3 = _GREY = ("background",)

    width: int = 512
    height: int = 512
    background: Vec3 = (0.0, 0.0, 0.0)
    #: :class:`~gpu_shading.color.Gamma` (``"srgb"``, ``"none"``) or a positive
    #: exponent (a plain power law).
    gamma: Gamma | float = Gamma.SRGB

    def __post_init__(self):
        super().__post_init__()
        if isinstance(self.gamma, str):
            object.__setattr__(self, "gamma", coerce_enum(Gamma, self.gamma))


@dataclass(frozen=True)
class Scene:
    camera: Camera = field(default_factory=Camera)
    lights: tuple[Light, ...] = ()
    objects: tuple[Object, ...] = ()
    shading: Shading = field(default_factory=Shading)
    output: Output = field(default_factory=Output)
    source: str = "<python>"
    #: folder that relative mesh file paths are resolved against
    base_dir: str = "."

    def __post_init__(self):
        # Lists (the obvious way to write them in Python) become tuples: a scene is
        # hashable, the key of the backends' caches.
        for name in ("lights", "objects"):
            value = getattr(self, name)
            if isinstance(value, list):
                object.__setattr__(self, name, tuple(value))

    def with_shading(self, **changes) -> Scene:
        return dataclasses.replace(
            self, shading=dataclasses.replace(self.shading, **changes)
        )

    def with_output(self, **changes) -> Scene:
        return dataclasses.replace(
            self, output=dataclasses.replace(self.output, **changes)
        )

    def with_camera(self, **changes) -> Scene:
        return dataclasses.replace(
            self, camera=dataclasses.replace(self.camera, **changes)
        )

    def explain(self) -> list[str]:
        """Remarks on the scene that are legal but worth knowing (``--explain``)."""
        notes = []
        for i, obj in enumerate(self.objects):
            if not isinstance(obj.material, Material):
                continue  # the file's materials: --explain lists them per file
            excess = obj.material.energy_excess()
            if excess:
                chans = ", ".join("RGB"[c] for c in excess)
                sum_ = (
                    "ka + max(kd, ks)"
                    if obj.material.model == ReflectionModel.COOK_TORRANCE
                    else "ka + kd + ks"
                )
                notes.append(
                    f"objects[{i}].material: {sum_} > 1 in channel(s) {chans} "
                    "(the lecture's energy constraint); rendered as given, not rescaled"
                )
        return notes


def _rotation(deg: Vec3) -> np.ndarray:
    """Rotation about x, then y, then z (degrees): R = Rz @ Ry @ Rx."""
    ax, ay, az = np.radians(deg)
    cx, sx, cy, sy, cz, sz = (
        np.cos(ax),
        np.sin(ax),
        np.cos(ay),
        np.sin(ay),
        np.cos(az),
        np.sin(az),
    )
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def make_transform(translate=(0, 0, 0), rotate_deg=(0, 0, 0), scale=(1, 1, 1)) -> tuple:
    """world_from_model = T @ R @ S as a row-major tuple of tuples."""
    m = np.eye(4)
    m[:3, :3] = _rotation(rotate_deg) @ np.diag(np.broadcast_to(scale, 3))
    m[:3, 3] = translate
    return tuple(tuple(float(x) for x in row) for row in m)
