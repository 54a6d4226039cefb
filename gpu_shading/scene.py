"""Scene model: camera, lights, materials, meshes, shading and output settings.

A scene is a tree of frozen dataclasses, loaded from TOML (:func:`load_scene`) or
built in Python. Loading validates every key: unknown keys, wrong types and
out-of-range values raise :class:`~gpu_shading.errors.SceneError` naming the file,
the key path and the value, for example
``scene.toml: lights[2].cutoff_deg = 95: must be in (0, 90]``.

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
import math
import stat
import tomllib
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .diagnose import NoLightsWarning
from .errors import SceneError
from .limits import check_triangles, gpu_range_problem, primitive_triangles
from .shading import FLAT_SAMPLES, SHADING_MODES, ShadingMode

Vec3 = tuple[float, float, float]

INTERPOLATIONS = ("perspective", "screen")
REFLECTION_MODELS = ("phong", "blinn", "cook_torrance")
NORMAL_WEIGHTS = ("uniform", "area", "angle")
PROJECTIONS = ("perspective", "orthographic")
PRIMITIVES = ("icosphere", "uv_sphere", "torus", "box", "cylinder", "plane")

#: Largest output size accepted when loading; the GPU backends also check the device's
#: own ``max-texture-dimension-2d`` before they render.
MAX_SIZE = 16384
#: Largest scene file read (bytes): a scene is a few kB; inline meshes may be larger.
MAX_SCENE_BYTES = 64 << 20


def short_repr(value: Any, limit: int = 120) -> str:
    """``repr(value)`` cut to ``limit`` characters, for one-line error messages (an
    inline mesh or a 5,000-digit integer must not flood the terminal)."""
    try:
        s = repr(value)
    except ValueError:  # int too long for str() (sys.set_int_max_str_digits)
        return f"<an integer of about {int(value.bit_length() * 0.30103):,} digits>"
    if len(s) <= limit:
        return s
    return f"{s[: limit - 20]}... ({len(s):,} characters)"


def _vec3(value) -> tuple[float, float, float]:
    """A scalar (grey) or a 3-sequence as a tuple of floats, so Python-built scenes
    accept the same shorthand as scene files and stay hashable."""
    try:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return (float(value),) * 3
        t = tuple(float(x) for x in value)
    except (OverflowError, TypeError, ValueError):
        raise SceneError(f"{short_repr(value)}: must be one number or three") from None
    if len(t) != 3:
        raise SceneError(f"{short_repr(value)}: must be one number or three")
    return t


class _Vectors:
    """Mixin: coerce the fields named in ``_VEC3`` with :func:`_vec3`."""

    _VEC3: tuple[str, ...] = ()

    def __post_init__(self):
        for name in self._VEC3:
            object.__setattr__(self, name, _vec3(getattr(self, name)))


# ------------------------------------------------------------------------ dataclasses


@dataclass(frozen=True)
class Camera(_Vectors):
    """Look-at camera. ``fov_deg`` is the vertical field of view (perspective);
    ``height`` the vertical extent of the view volume (orthographic)."""

    _VEC3 = ("eye", "target", "up")

    eye: Vec3 = (0.0, 0.0, 4.0)
    target: Vec3 = (0.0, 0.0, 0.0)
    up: Vec3 = (0.0, 1.0, 0.0)
    projection: str = "perspective"
    fov_deg: float = 40.0
    height: float = 2.0
    near: float = 0.1
    far: float = 100.0


@dataclass(frozen=True)
class AmbientLight(_Vectors):
    _VEC3 = ("intensity",)

    intensity: Vec3 = (0.1, 0.1, 0.1)
    kind = "ambient"


@dataclass(frozen=True)
class DirectionalLight(_Vectors):
    """``direction`` points from the surface to the light: position ``(x,y,z,0)``."""

    _VEC3 = ("direction", "intensity")

    direction: Vec3 = (1.0, 1.0, 1.0)
    intensity: Vec3 = (1.0, 1.0, 1.0)
    kind = "directional"


@dataclass(frozen=True)
class PointLight(_Vectors):
    _VEC3 = ("position", "intensity", "attenuation")

    position: Vec3 = (0.0, 0.0, 5.0)
    intensity: Vec3 = (1.0, 1.0, 1.0)
    attenuation: Vec3 = (1.0, 0.0, 0.0)
    kind = "point"


@dataclass(frozen=True)
class SpotLight(_Vectors):
    """A point light restricted to a cone around ``direction`` (from the light out);
    inside the cone the intensity falls off as ``cos(angle) ** exponent``."""

    _VEC3 = ("position", "direction", "intensity", "attenuation")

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
class Material(_Vectors):
    """Phong material: per-channel reflection coefficients and shininess ``n``.

    ``vertex_colors``: multiply ``ka`` and ``kd`` per channel by the vertex colours.
    ``model = "cook_torrance"`` reads ``ks`` as the Fresnel reflectance at normal
    incidence F0 (about 0.04 for plastics), ``roughness`` in (0, 1] (GGX
    ``alpha = roughness^2``) and ``metallic`` in [0, 1] (F0 blends towards ``kd``, the
    diffuse term fades out); ``shininess`` is unused there, and the other models
    ignore ``roughness`` and ``metallic``.
    """

    _VEC3 = ("ka", "kd", "ks")

    ka: Vec3 = (0.2, 0.2, 0.2)
    kd: Vec3 = (0.6, 0.6, 0.6)
    ks: Vec3 = (0.2, 0.2, 0.2)
    shininess: float = 32.0
    model: str = "phong"
    vertex_colors: bool = False
    roughness: float = 0.5
    metallic: float = 0.0

    def energy_excess(self) -> list[int]:
        """Channels where ``ka + kd + ks > 1`` (the lecture's constraint). A
        Cook-Torrance material splits the energy itself (``lighting.cook_torrance``):
        its reflected light stays within what arrives while ``kd`` and F0 = ``ks``
        are <= 1, so only ``ka + max(kd, ks) > 1`` counts there."""
        if self.model == "cook_torrance":
            s = np.add(self.ka, np.maximum(self.kd, self.ks))
        else:
            s = np.add(np.add(self.ka, self.kd), self.ks)
        return [int(i) for i in np.nonzero(s > 1.0 + 1e-12)[0]]


@dataclass(frozen=True)
class MeshSpec:
    """Where an object's triangles come from.

    ``kind`` is a primitive name (``icosphere``, ``uv_sphere``, ``torus``, ``box``,
    ``cylinder``, ``plane``), ``file`` (anything trimesh loads) or ``triangles`` (inline
    arrays). ``params`` holds the kind's parameters as a sorted tuple of (key, value).
    """

    kind: str
    params: tuple = ()

    def get(self, key: str, default=None):
        return dict(self.params).get(key, default)


@dataclass(frozen=True)
class Object:
    mesh: MeshSpec
    material: Material = field(default_factory=Material)
    #: world_from_model, row-major 4x4 as a tuple of 4 row tuples.
    transform: tuple = ((1.0, 0, 0, 0), (0, 1.0, 0, 0), (0, 0, 1.0, 0), (0, 0, 0, 1.0))
    normals: str = "area"
    crease_deg: float = 180.0
    name: str = ""
    #: Weld duplicated vertices before normals are averaged: None (off), 0.0 (equal
    #: positions) or a tolerance (vertices closer than tol / 2 per axis, transitively).
    weld: float | None = None

    def world_from_model(self) -> np.ndarray:
        return np.array(self.transform, dtype=np.float64)


@dataclass(frozen=True)
class Shading:
    mode: ShadingMode = ShadingMode.PHONG
    flat_sample: str = "centroid"
    interpolation: str = "perspective"
    cull_backfaces: bool = False

    def __post_init__(self):
        # The one place a mode name becomes a ShadingMode (ValueError if unknown).
        object.__setattr__(self, "mode", ShadingMode(self.mode))


@dataclass(frozen=True)
class Output(_Vectors):
    _VEC3 = ("background",)

    width: int = 512
    height: int = 512
    background: Vec3 = (0.0, 0.0, 0.0)
    #: ``"srgb"``, ``"none"`` or a positive exponent (plain power law).
    gamma: str | float = "srgb"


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
            excess = obj.material.energy_excess()
            if excess:
                chans = ", ".join("RGB"[c] for c in excess)
                sum_ = (
                    "ka + max(kd, ks)"
                    if obj.material.model == "cook_torrance"
                    else "ka + kd + ks"
                )
                notes.append(
                    f"objects[{i}].material: {sum_} > 1 in channel(s) {chans} "
                    "(the lecture's energy constraint); rendered as given, not rescaled"
                )
        return notes


# --------------------------------------------------------------------------- validation


class _Reader:
    """Reads one TOML table, tracking the key path for error messages."""

    def __init__(self, source: str, data: Any, path: str):
        self.source, self.path = source, path
        if not isinstance(data, dict):
            self.fail(data, "must be a table")
        self.data = data
        self.used: set[str] = set()

    def key(self, k: str) -> str:
        return f"{self.path}.{k}" if self.path else k

    def fail(self, value: Any, why: str, key: str | None = None):
        where = self.key(key) if key is not None else (self.path or "<root>")
        raise SceneError(f"{self.source}: {where} = {short_repr(value)}: {why}")

    def has(self, k: str) -> bool:
        return k in self.data

    def raw(self, k: str, default: Any = None) -> Any:
        self.used.add(k)
        return self.data.get(k, default)

    def sub(self, k: str) -> _Reader:
        return _Reader(self.source, self.raw(k, {}), self.key(k))

    def finish(self):
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            k = unknown[0]
            self.fail(
                self.data[k], f"unknown key (known: {', '.join(sorted(self.used))})", k
            )

    def to_float(self, x, k, shown=None) -> float:
        """``float(x)``; an integer beyond the float64 range is an error, not an
        OverflowError."""
        try:
            return float(x)
        except OverflowError:
            self.fail(
                x if shown is None else shown,
                "is beyond the float64 range (|x| < 1.8e308)",
                k,
            )

    def gpu_range(self, out, k, shown) -> None:
        """Every component of ``out`` must be representable by the float32 GPU
        backends (:func:`gpu_shading.limits.gpu_range_problem`)."""
        for i, x in enumerate(out):
            why = gpu_range_problem(x)
            if why is not None:
                comp = f"component {i} ({x:g}) is " if len(out) > 1 else "is "
                self.fail(shown, comp + why, k)

    def number(self, k, default, lo=None, hi=None, lo_open=False, hi_open=False):
        v = self.raw(k, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(v, "must be a number", k)
        v = self.to_float(v, k)
        if not math.isfinite(v):
            self.fail(v, "must be finite", k)
        bad = (lo is not None and (v < lo or (lo_open and v == lo))) or (
            hi is not None and (v > hi or (hi_open and v == hi))
        )
        if bad:
            left = "(" if lo_open else "["
            right = ")" if hi_open else "]"
            lo_s = "-inf" if lo is None else f"{lo:g}"
            hi_s = "inf" if hi is None else f"{hi:g}"
            self.fail(v, f"must be in {left}{lo_s}, {hi_s}{right}", k)
        self.gpu_range((v,), k, v)
        return v

    def integer(self, k, default, lo=None, hi=None):
        v = self.raw(k, default)
        if isinstance(v, bool) or not isinstance(v, int):
            self.fail(v, "must be an integer", k)
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            self.fail(v, f"must be in [{lo}, {hi}]", k)
        return v

    def boolean(self, k, default):
        v = self.raw(k, default)
        if not isinstance(v, bool):
            self.fail(v, "must be true or false", k)
        return v

    def choice(self, k, default, options):
        v = self.raw(k, default)
        if v not in options:
            self.fail(v, f"must be one of {', '.join(map(repr, options))}", k)
        return v

    def vec(self, k, default, n=3, lo=None, nonzero=False, scalar_ok=False):
        v = self.raw(k, default)
        if scalar_ok and isinstance(v, (int, float)) and not isinstance(v, bool):
            v = [v] * n
        if (
            not isinstance(v, (list, tuple))
            or len(v) != n
            or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in v)
        ):
            extra = " (or one number)" if scalar_ok else ""
            self.fail(v, f"must be a list of {n} numbers{extra}", k)
        out = tuple(self.to_float(x, k, v) for x in v)
        if not all(math.isfinite(x) for x in out):
            self.fail(v, "must be finite", k)
        if lo is not None and any(x < lo for x in out):
            self.fail(v, f"every component must be >= {lo:g}", k)
        self.gpu_range(out, k, v)
        # Exactly zero only: after the range check any other vector has a component
        # >= 1e-18 and normalises in float64 and float32 alike (scale-free).
        if nonzero and not any(out):
            self.fail(v, "must not be the zero vector", k)
        return out


def _read_camera(r: _Reader) -> tuple[Camera, bool, frozenset[str]]:
    """The camera as written, whether to frame it on the objects, and the keys the
    file gave (a fit keeps those). ``fit = true``, or leaving out both ``eye`` and
    ``target``, asks for the fit (:mod:`gpu_shading.framing`)."""
    d = Camera()
    fit = r.boolean("fit", False) if r.has("fit") else None
    given = frozenset(k for k in ("eye", "target", "near", "far", "height") if r.has(k))
    if fit is None:
        fit = not ({"eye", "target"} & given)
    elif fit and {"eye", "target"} & given:
        k = sorted({"eye", "target"} & given)[0]
        r.fail(
            r.data[k],
            "fit = true places the camera: leave out eye and target, "
            "or set fit = false",
            k,
        )
    cam = Camera(
        eye=r.vec("eye", d.eye),
        target=r.vec("target", d.target),
        up=r.vec("up", d.up, nonzero=True),
        projection=r.choice("projection", d.projection, PROJECTIONS),
        fov_deg=r.number("fov_deg", d.fov_deg, 0, 180, lo_open=True, hi_open=True),
        height=r.number("height", d.height, 0, None, lo_open=True),
        near=r.number("near", d.near, 0, None, lo_open=True),
        far=r.number("far", d.far, 0, None, lo_open=True),
    )
    r.finish()
    return cam, fit, given


def _check_camera(r: _Reader, cam: Camera) -> None:
    """What only the whole camera (as written, or as fitted) can get wrong."""
    if cam.near >= cam.far:
        r.fail(cam.near, f"must be < far ({cam.far:g})", "near")
    problem = camera_degeneracy(cam)
    if problem is not None:
        key, why = problem
        r.fail(list(getattr(cam, key)), why, key)


def camera_degeneracy(cam: Camera) -> tuple[str, str] | None:
    """``(key, why)`` when the look-at frame is undefined, else None.

    Both tests are relative, so they do not depend on the scene's scale: the eye must
    differ from the target by more than float64 rounding of their coordinates
    (``|target - eye| > 1e-12 max(|eye|, |target|)``), and the angle between ``up``
    and the view direction must exceed ~1e-9 rad (both vectors normalised first).
    """
    eye, target = np.asarray(cam.eye, float), np.asarray(cam.target, float)
    view = target - eye
    scale = max(float(np.max(np.abs(eye))), float(np.max(np.abs(target))))
    dist = float(np.max(np.abs(view)))
    if dist == 0.0 or dist <= 1e-12 * scale:
        return (
            "target",
            f"must differ from eye {list(cam.eye)} (relative to their size)",
        )
    up = np.asarray(cam.up, float)
    up_max = float(np.max(np.abs(up)))
    if up_max == 0.0:
        return "up", "must not be the zero vector"
    f, u = view / dist, up / up_max
    f, u = f / np.linalg.norm(f), u / np.linalg.norm(u)
    if np.linalg.norm(np.cross(f, u)) < 1e-9:
        return "up", "must not be parallel to the view direction"
    return None


def _read_attenuation(r: _Reader):
    att = r.vec("attenuation", (1.0, 0.0, 0.0), lo=0.0)
    return att


def _read_light(r: _Reader) -> Light:
    kind = r.choice("type", None, tuple(LIGHT_TYPES))
    if kind == "ambient":
        light = AmbientLight(
            intensity=r.vec("intensity", (0.1,) * 3, lo=0, scalar_ok=True)
        )
    elif kind == "directional":
        light = DirectionalLight(
            direction=r.vec("direction", (1.0, 1.0, 1.0), nonzero=True),
            intensity=r.vec("intensity", (1.0,) * 3, lo=0, scalar_ok=True),
        )
    elif kind == "point":
        light = PointLight(
            position=r.vec("position", (0.0, 0.0, 5.0)),
            intensity=r.vec("intensity", (1.0,) * 3, lo=0, scalar_ok=True),
            attenuation=_read_attenuation(r),
        )
    else:
        light = SpotLight(
            position=r.vec("position", (0.0, 0.0, 5.0)),
            direction=r.vec("direction", (0.0, 0.0, -1.0), nonzero=True),
            cutoff_deg=r.number("cutoff_deg", 30.0, 0, 90, lo_open=True),
            exponent=r.number("exponent", 1.0, 0),
            intensity=r.vec("intensity", (1.0,) * 3, lo=0, scalar_ok=True),
            attenuation=_read_attenuation(r),
        )
    r.finish()
    return light


def _read_material(r: _Reader) -> Material:
    d = Material()
    m = Material(
        ka=r.vec("ka", d.ka, lo=0, scalar_ok=True),
        kd=r.vec("kd", d.kd, lo=0, scalar_ok=True),
        ks=r.vec("ks", d.ks, lo=0, scalar_ok=True),
        shininess=r.number("shininess", d.shininess, 0),
        model=r.choice("model", d.model, REFLECTION_MODELS),
        vertex_colors=r.boolean("vertex_colors", d.vertex_colors),
        roughness=r.number("roughness", d.roughness, 0, 1, lo_open=True),
        metallic=r.number("metallic", d.metallic, 0, 1),
    )
    r.finish()
    return m


_PRIMITIVE_PARAMS: dict[str, dict[str, tuple]] = {
    # name: (default, kind, lo)
    "icosphere": {"subdivisions": (2, "int", 0, 8), "radius": (1.0, "num", 0)},
    "uv_sphere": {
        "segments": (32, "int", 3, 4096),
        "rings": (16, "int", 2, 4096),
        "radius": (1.0, "num", 0),
    },
    "torus": {
        "major_radius": (1.0, "num", 0),
        "minor_radius": (0.35, "num", 0),
        "major_sections": (48, "int", 3, 8192),
        "minor_sections": (24, "int", 3, 8192),
    },
    "box": {"extents": ((2.0, 2.0, 2.0), "vec", 0)},
    "cylinder": {
        "radius": (1.0, "num", 0),
        "height": (2.0, "num", 0),
        "sections": (16, "int", 3, 8192),
    },
    "plane": {"size": ((2.0, 2.0), "vec2", 0), "subdivisions": (1, "int", 1, 4096)},
}


def _read_mesh(r: _Reader) -> MeshSpec:
    if r.has("primitive"):
        kind = r.choice("primitive", None, PRIMITIVES)
        params = {}
        for key, spec in _PRIMITIVE_PARAMS[kind].items():
            default, typ, lo = spec[0], spec[1], spec[2]
            if typ == "int":
                params[key] = r.integer(key, default, lo, spec[3])
            elif typ == "num":
                params[key] = r.number(key, default, lo, None, lo_open=True)
            elif typ == "vec":
                params[key] = r.vec(key, default, 3, lo=1e-12, scalar_ok=True)
            else:
                params[key] = r.vec(key, default, 2, lo=1e-12, scalar_ok=True)
        n_tri = primitive_triangles(kind, params)
        shown = ", ".join(
            f"{k} = {params[k]}"
            for k, s in _PRIMITIVE_PARAMS[kind].items()
            if s[1] == "int"
        )
        check_triangles(n_tri, f"{r.source}: {r.path}", f"{kind} {shown}".strip())
    elif r.has("file"):
        kind = "file"
        path = r.raw("file")
        if not isinstance(path, str) or not path:
            r.fail(path, "must be a file path", "file")
        params = {"file": path}
    elif r.has("positions"):
        kind = "triangles"
        params = {}
        for key in ("positions", "indices", "normals", "colors"):
            v = r.raw(key)
            if v is None:
                continue
            if not isinstance(v, list):
                r.fail(v, "must be a list", key)
            try:
                params[key] = _freeze(v)
            except RecursionError:
                r.fail("[[[...]]]", "nested too deeply (rows of numbers expected)", key)
        if "indices" not in params:
            r.fail(
                None, "an inline mesh needs 'indices' (triangles, 3 per row)", "indices"
            )
    else:
        r.fail(r.data, "needs one of 'primitive', 'file' or 'positions'")
    r.finish()
    return MeshSpec(kind=kind, params=tuple(sorted(params.items())))


def _freeze(v, depth: int = 0):
    """Lists to tuples (hashable); inline mesh data is at most 2 levels deep, so a
    deeper nesting is refused before Python's recursion limit is reached."""
    if isinstance(v, list):
        if depth >= 3:
            raise RecursionError
        return tuple(_freeze(x, depth + 1) for x in v)
    return v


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


def _read_object(r: _Reader, materials: dict[str, Material]) -> Object:
    mesh = (
        _read_mesh(r.sub("mesh")) if r.has("mesh") else r.fail(None, "missing", "mesh")
    )
    mat_raw = r.raw("material", None)
    if mat_raw is None:
        material = Material()
    elif isinstance(mat_raw, str):
        if mat_raw not in materials:
            r.fail(
                mat_raw,
                f"no such material (defined: {', '.join(materials) or 'none'})",
                "material",
            )
        material = materials[mat_raw]
    else:
        r.used.discard("material")
        material = _read_material(r.sub("material"))
    if r.has("transform"):
        t = r.raw("transform")
        ok = (
            isinstance(t, list)
            and len(t) == 4
            and all(
                isinstance(row, list)
                and len(row) == 4
                and all(
                    isinstance(x, (int, float))
                    and not isinstance(x, bool)
                    and math.isfinite(x)
                    for x in row
                )
                for row in t
            )
        )
        if not ok:
            r.fail(t, "must be a 4x4 list of finite numbers (row-major)", "transform")
        transform = tuple(
            tuple(r.to_float(x, "transform", t) for x in row) for row in t
        )
        r.gpu_range([x for row in transform for x in row], "transform", t)
        m3 = np.array(transform)[:3, :3]
        # Relative test: |det| against the product of the row lengths (Hadamard's
        # bound), so a uniformly tiny or huge scale is not called singular.
        bound = float(np.prod(np.linalg.norm(m3, axis=1)))
        if bound == 0.0 or abs(np.linalg.det(m3)) <= 1e-12 * bound:
            r.fail(t, "is singular (its 3x3 part has zero determinant)", "transform")
    else:
        scale = r.vec("scale", (1.0, 1.0, 1.0), scalar_ok=True)
        if any(s == 0.0 for s in scale):
            r.fail(list(scale), "must be non-zero in every component", "scale")
        transform = make_transform(
            r.vec("translate", (0.0, 0.0, 0.0)),
            r.vec("rotate_deg", (0.0, 0.0, 0.0)),
            scale,
        )
    normals = r.choice("normals", "area", NORMAL_WEIGHTS + ("file",))
    weld_raw = r.raw("weld", False)
    if weld_raw is False:
        weld = None
    elif weld_raw is True:
        weld = 0.0
    elif isinstance(weld_raw, (int, float)) and not isinstance(weld_raw, bool):
        weld = r.number("weld", weld_raw, 0)
    else:
        r.fail(weld_raw, "must be true, false or a tolerance (a number >= 0)", "weld")
    if weld is not None and normals == "file":
        r.fail(
            weld_raw,
            "welding merges vertices before normals are averaged; with "
            "normals = 'file' the file's normals are used as given (drop one)",
            "weld",
        )
    name = r.raw("name", "")
    if not isinstance(name, str):
        r.fail(name, "must be a string", "name")
    obj = Object(
        mesh=mesh,
        material=material,
        transform=transform,
        normals=normals,
        crease_deg=r.number("crease_deg", 180.0, 0, 180),
        name=name,
        weld=weld,
    )
    r.finish()
    return obj


def _read_output(r: _Reader) -> Output:
    size = r.raw("size", [512, 512])
    if (
        not isinstance(size, list)
        or len(size) != 2
        or any(isinstance(s, bool) or not isinstance(s, int) for s in size)
    ):
        r.fail(size, "must be [width, height] (integers)", "size")
    w, h = size
    if not (1 <= w <= MAX_SIZE and 1 <= h <= MAX_SIZE):
        r.fail(size, f"width and height must be in [1, {MAX_SIZE}]", "size")
    gamma = r.raw("gamma", "srgb")
    if isinstance(gamma, str):
        if gamma not in ("srgb", "none"):
            r.fail(gamma, "must be 'srgb', 'none' or a positive exponent", "gamma")
    elif isinstance(gamma, (int, float)) and not isinstance(gamma, bool):
        gamma = r.number("gamma", gamma, 0, 10, lo_open=True)
    else:
        r.fail(gamma, "must be 'srgb', 'none' or a positive exponent", "gamma")
    out = Output(
        width=w,
        height=h,
        gamma=gamma,
        background=r.vec("background", (0.0, 0.0, 0.0), lo=0, scalar_ok=True),
    )
    r.finish()
    return out


def _read_shading(r: _Reader) -> Shading:
    s = Shading(
        mode=r.choice("mode", "phong", SHADING_MODES),
        flat_sample=r.choice("flat_sample", "centroid", FLAT_SAMPLES),
        interpolation=r.choice("interpolation", "perspective", INTERPOLATIONS),
        cull_backfaces=r.boolean("cull_backfaces", False),
    )
    r.finish()
    return s


def scene_from_dict(
    data: dict,
    source: str = "<dict>",
    base_dir: str = ".",
    size: tuple[int, int] | None = None,
) -> Scene:
    """Build and validate a Scene from a parsed TOML document.

    ``size`` (width, height) replaces ``[output] size`` before the camera is fitted
    (a fit depends on the aspect ratio). A camera with ``fit = true`` or without
    ``eye`` and ``target`` is framed on the objects, and ``lights = "default"`` gives
    the default rig (:mod:`gpu_shading.framing`). Objects without lights: a
    :class:`~gpu_shading.diagnose.NoLightsWarning`, as the image will be black.
    """
    root = _Reader(source, data, "")
    cam_reader = root.sub("camera")
    camera, fit, given = _read_camera(cam_reader)
    shading = _read_shading(root.sub("shading"))
    output = _read_output(root.sub("output"))
    if size is not None:
        output = dataclasses.replace(output, width=size[0], height=size[1])
    materials = {}
    mats = root.sub("materials")
    for name in list(mats.data):
        mats.used.add(name)
        materials[name] = _read_material(mats.sub(name))
    lights_raw = root.raw("lights", [])
    if lights_raw == "default":
        lights_raw = []
    elif not isinstance(lights_raw, list):
        root.fail(
            lights_raw,
            'must be an array of tables ([[lights]]) or "default" (the default rig)',
            "lights",
        )
    lights = tuple(
        _read_light(_Reader(source, d, f"lights[{i}]"))
        for i, d in enumerate(lights_raw)
    )
    objects_raw = root.raw("objects", [])
    if not isinstance(objects_raw, list):
        root.fail(objects_raw, "must be an array of tables ([[objects]])", "objects")
    objects = tuple(
        _read_object(_Reader(source, d, f"objects[{i}]"), materials)
        for i, d in enumerate(objects_raw)
    )
    total = sum(primitive_triangles(o.mesh.kind, dict(o.mesh.params)) for o in objects)
    check_triangles(total, source, f"{len(objects)} objects' primitives together")
    root.finish()
    scene = Scene(
        camera=camera,
        lights=lights,
        objects=objects,
        shading=shading,
        output=output,
        source=source,
        base_dir=base_dir,
    )
    return _resolve(scene, cam_reader, fit, given, data.get("lights") == "default")


def _resolve(scene: Scene, cam_reader: _Reader, fit, given, default_lights) -> Scene:
    """Fit the camera, add the default rig, warn about a scene without lights."""
    from . import framing

    if fit and scene.objects:
        scene = framing.fit_scene(scene, keep=given - {"eye", "target"})
    _check_camera(cam_reader, scene.camera)
    if default_lights:
        scene = dataclasses.replace(scene, lights=framing.default_lights(scene.camera))
    if scene.objects and not scene.lights:
        warnings.warn(
            NoLightsWarning(
                f"{scene.source}: no lights, so every object renders black "
                "(I = I_a k_a + sum_l I_l (k_d N.L + k_s (R.V)^n) has no term "
                "without a light, ambient included): add [[lights]] or "
                'lights = "default"'
            ),
            stacklevel=3,
        )
    return scene


def load_scene(path: str | Path, size: tuple[int, int] | None = None) -> Scene:
    """Load and validate a scene file (TOML); errors name the file, key and value.
    ``size``: see :func:`scene_from_dict`."""
    path = Path(path)
    try:
        st = path.stat()
        if not stat.S_ISREG(st.st_mode):
            raise SceneError(
                f"{path}: not a regular file (a scene is a TOML text file)"
            )
        if st.st_size > MAX_SCENE_BYTES:
            raise SceneError(
                f"{path}: {st.st_size:,} bytes; scene files are limited to "
                f"{MAX_SCENE_BYTES:,} bytes (put large meshes in a mesh file)"
            )
        raw = path.read_bytes()
    except OSError as exc:
        raise SceneError(
            f"{short_repr(str(path), 80)}: cannot read scene file "
            f"({exc.strerror or exc})"
        ) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise SceneError(
            f"{path}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at line {line}); "
            "scene files are TOML, which is UTF-8"
        ) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{path}: not valid TOML ({exc})") from None
    except RecursionError:
        raise SceneError(
            f"{path}: not valid TOML here (arrays or tables nested too deeply)"
        ) from None
    except ValueError as exc:  # e.g. an integer literal beyond int-to-str limits
        raise SceneError(f"{path}: not valid TOML here ({exc})") from None
    return scene_from_dict(data, source=str(path), base_dir=str(path.parent), size=size)
