"""One validation for every scene, however it was built.

:func:`validate` checks a :class:`~gpu_shading.scene.Scene` field by field -- types,
finiteness, ranges, the float32 reach of the GPU backends, degenerate cameras and
transforms, the triangle budget -- and fills in what a field leaves to a default (a
primitive's parameters). Every render applies it (:class:`gpu_shading.Renderer`), and
the TOML reader (:mod:`gpu_shading.scene.toml`) builds the scene from the file and
hands it to the same function, so a scene written in Python gets the same checks, the
same defaults and the same messages as one read from a file:
``scene.toml: lights[2].cutoff_deg = 95: must be in (0, 90]`` names the file
(``source``, ``<python>`` for a scene built in code), the field's path and its value.

The ``check_*`` functions are the checks themselves, one per kind of value; the
reader uses them for the keys only a file has (``output.size``, ``scale``).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import re
from numbers import Integral, Real
from typing import Any

import numpy as np

from .. import primitives
from ..camera import camera_degeneracy
from ..color import Gamma
from ..enums import Choice
from ..errors import SceneError, short_repr
from ..limits import (
    GPU_MAX,
    GPU_MIN,
    MEMORY_CHECK_FROM,
    check_triangles,
    gpu_range_problem,
)
from ..shading import FlatSample, Interpolation, ShadingMode
from .model import (
    IDENTITY,
    LIGHT_TYPES,
    PRIMITIVES,
    AmbientLight,
    Camera,
    DirectionalLight,
    FileMaterials,
    Light,
    Material,
    MeshSpec,
    NormalWeight,
    Object,
    Output,
    Projection,
    ReflectionModel,
    Scene,
    Shading,
    SpotLight,
    VertexColors,
)

#: Largest output size accepted; the GPU backends also check the device's own
#: ``max-texture-dimension-2d`` before they render.
MAX_SIZE = 16384
#: Keys of an inline mesh (``MeshSpec("triangles", ...)``).
INLINE_KEYS = ("positions", "indices", "normals", "colors")


def shown(value: Any) -> str:
    """A value as a message shows it: numbers as a scene file writes them (``95``,
    ``0.1``, ``1e+39``), sequences as lists, anything else by ``repr`` (cut short)."""
    if isinstance(value, float):
        if value.is_integer() and abs(value) < 1e16:
            return str(int(value))
        return repr(value)
    if isinstance(value, (bool, Choice)):
        return repr(value)
    if isinstance(value, Integral):
        return short_repr(int(value))
    if isinstance(value, (tuple, list)) and len(value) <= 16:
        text = "[" + ", ".join(shown(x) for x in value) + "]"
        return text if len(text) <= 120 else short_repr(value)
    return short_repr(value)


def fail(where: str, value: Any, why: str) -> SceneError:
    """The error for field ``where`` (``source: path``) holding ``value``."""
    return SceneError(f"{where} = {shown(value)}: {why}")


def _is_number(x) -> bool:
    t = type(x)
    if t is float or t is int:  # the usual case, without the ABC check
        return True
    return isinstance(x, Real) and not isinstance(x, bool)


#: The attribute that marks a part (a frozen dataclass) as validated: validating it
#: again returns it at once. Frozen, a part cannot change after the check; a changed
#: copy (``dataclasses.replace``) is a new object, without the mark.
_VALID = "_gpu_shading_validated"


def _known_valid(part) -> bool:
    d = getattr(part, "__dict__", None)
    return d is not None and d.get(_VALID, False)


def _mark(part):
    object.__setattr__(part, _VALID, True)
    return part


def _memoized(check):
    """A part's validator that returns a part it validated before at once, and marks
    what it returns as validated."""

    @functools.wraps(check)
    def run(part, where: str):
        if _known_valid(part):
            return part
        return _mark(check(part, where))

    return run


def _range_text(lo, hi, lo_open, hi_open) -> str:
    left, right = "(" if lo_open else "[", ")" if hi_open else "]"
    lo_s = "-inf" if lo is None else f"{lo:g}"
    hi_s = "inf" if hi is None else f"{hi:g}"
    return f"{left}{lo_s}, {hi_s}{right}"


def as_float(value, where: str, shown_value=None) -> float:
    """``float(value)``; an integer beyond the float64 range is an error, not an
    OverflowError."""
    try:
        return float(value)
    except OverflowError:
        raise fail(
            where,
            value if shown_value is None else shown_value,
            "is beyond the float64 range (|x| < 1.8e308)",
        ) from None


def check_gpu_range(values, where: str, shown_value) -> None:
    """Every component of ``values`` must be representable by the float32 GPU
    backends (:func:`gpu_shading.limits.gpu_range_problem`)."""
    for i, x in enumerate(values):
        if x == 0.0 or GPU_MIN <= abs(x) <= GPU_MAX:
            continue
        why = gpu_range_problem(x)
        if why is not None:
            comp = f"component {i} ({x:g}) is " if len(values) > 1 else "is "
            raise fail(where, shown_value, comp + why)


def check_number(
    value, where: str, lo=None, hi=None, lo_open=False, hi_open=False
) -> float:
    """A finite real number in the range, within the GPU backends' float32 reach."""
    if not _is_number(value):
        raise fail(where, value, "must be a number")
    v = as_float(value, where)
    if not math.isfinite(v):
        raise fail(where, v, "must be finite")
    bad = (lo is not None and (v < lo or (lo_open and v == lo))) or (
        hi is not None and (v > hi or (hi_open and v == hi))
    )
    if bad:
        raise fail(where, value, f"must be in {_range_text(lo, hi, lo_open, hi_open)}")
    check_gpu_range((v,), where, value)
    return v


def check_integer(value, where: str, lo=None, hi=None) -> int:
    if not isinstance(value, Integral) or isinstance(value, bool):
        raise fail(where, value, "must be an integer")
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise fail(where, value, f"must be in [{lo}, {hi}]")
    return v


def check_bool(value, where: str) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise fail(where, value, "must be true or false")
    return bool(value)


def check_choice(value, where: str, enum: type[Choice]):
    """A member of ``enum`` (or its name)."""
    try:
        return enum(value)
    except (ValueError, TypeError):
        options = ", ".join(repr(m.value) for m in enum)
        raise fail(where, value, f"must be one of {options}") from None


def check_vec(
    value, where: str, n: int = 3, lo=None, nonzero=False, grey=False
) -> tuple[float, ...]:
    """``n`` finite real numbers (or, with ``grey``, one for all) within the GPU
    backends' float32 reach; ``lo``: a bound on every component; ``nonzero``: not
    the zero vector."""
    v = value
    if type(v) is tuple and len(v) == n and all(type(x) is float for x in v):
        # The usual case (the model's coercion made it): finite, in range?
        if all(x == 0.0 or GPU_MIN <= abs(x) <= GPU_MAX for x in v):
            if lo is None or min(v) >= lo:
                if not nonzero or any(v):
                    return v
    if grey and _is_number(v):
        v = [v] * n
    if (
        not isinstance(v, (list, tuple, np.ndarray))
        or len(v) != n
        or not all(_is_number(x) for x in v)
    ):
        extra = " (or one number)" if grey else ""
        raise fail(where, value, f"must be a list of {n} numbers{extra}")
    out = tuple(as_float(x, where, value) for x in v)
    if not all(math.isfinite(x) for x in out):
        raise fail(where, value, "must be finite")
    if lo is not None and any(x < lo for x in out):
        raise fail(where, value, f"every component must be >= {lo:g}")
    check_gpu_range(out, where, value)
    # Exactly zero only: after the range check any other vector has a component
    # >= 1e-18 and normalises in float64 and float32 alike (scale-free).
    if nonzero and not any(out):
        raise fail(where, value, "must not be the zero vector")
    return out


def check_type(value, where: str, cls: type, what: str) -> None:
    if not isinstance(value, cls):
        raise SceneError(f"{where}: must be {what}, got {short_repr(value, 80)}")


def _same(a, b) -> bool:
    """Whether validation left a field as it was: the same part (a dataclass), or an
    equal value of the same type (a float stays a float, an int becomes one)."""
    if a is b:
        return True
    if type(a) is not type(b) or dataclasses.is_dataclass(a):
        return False
    if isinstance(a, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return a == b


def _changed(obj, **values):
    """``obj`` with ``values`` where any differs from its own (else ``obj`` itself:
    an unchanged scene stays the same object)."""
    diff = {k: v for k, v in values.items() if not _same(getattr(obj, k), v)}
    return dataclasses.replace(obj, **diff) if diff else obj


# ------------------------------------------------------------------------ the parts


@_memoized
def validate_camera(cam: Camera, where: str) -> Camera:
    """The camera's fields, near < far and a defined look-at frame (``where``: its
    path, ``source: camera``)."""
    check_type(cam, where, Camera, "a Camera")
    w = f"{where}."
    eye = check_vec(cam.eye, w + "eye")
    target = check_vec(cam.target, w + "target")
    up = check_vec(cam.up, w + "up", nonzero=True)
    projection = check_choice(cam.projection, w + "projection", Projection)
    fov = check_number(cam.fov_deg, w + "fov_deg", 0, 180, lo_open=True, hi_open=True)
    height = check_number(cam.height, w + "height", 0, None, lo_open=True)
    near = check_number(cam.near, w + "near", 0, None, lo_open=True)
    far = check_number(cam.far, w + "far", 0, None, lo_open=True)
    if near >= far:
        raise fail(w + "near", cam.near, f"must be < far ({shown(far)})")
    cam = _changed(
        cam, eye=eye, target=target, up=up, projection=projection, fov_deg=fov,
        height=height, near=near, far=far,
    )  # fmt: skip
    problem = camera_degeneracy(cam)
    if problem is not None:
        field, why = problem
        if field == "target":
            why = why.replace("eye", f"eye {shown(cam.eye)}", 1)
        raise fail(w + field, getattr(cam, field), why)
    return cam


@_memoized
def validate_light(light: Light, where: str) -> Light:
    if not isinstance(light, tuple(LIGHT_TYPES.values())):
        raise SceneError(
            f"{where}: must be a light (AmbientLight, DirectionalLight, PointLight or "
            f"SpotLight), got {short_repr(light, 80)}"
        )
    w = f"{where}."
    intensity = check_vec(light.intensity, w + "intensity", lo=0, grey=True)
    if isinstance(light, AmbientLight):
        return _changed(light, intensity=intensity)
    if isinstance(light, DirectionalLight):
        d = check_vec(light.direction, w + "direction", nonzero=True)
        return _changed(light, direction=d, intensity=intensity)
    position = check_vec(light.position, w + "position")
    att = check_vec(light.attenuation, w + "attenuation", lo=0)
    if not isinstance(light, SpotLight):  # a point light
        return _changed(light, position=position, intensity=intensity, attenuation=att)
    return _changed(
        light,
        position=position,
        direction=check_vec(light.direction, w + "direction", nonzero=True),
        cutoff_deg=check_number(light.cutoff_deg, w + "cutoff_deg", 0, 90, True),
        exponent=check_number(light.exponent, w + "exponent", 0),
        intensity=intensity,
        attenuation=att,
    )


def check_vertex_colors(value, where: str):
    """``"auto"`` (the mesh's colours where it has them), true or false."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if value == VertexColors.AUTO:
        return VertexColors.AUTO
    raise fail(where, value, "must be true, false or 'auto'")


def _key(name: str) -> str:
    """A name as a key path shows it: bare where it can be, else quoted."""
    return name if re.fullmatch(r"[A-Za-z0-9_-]+", name) else json.dumps(name)


@_memoized
def validate_file_materials(fm: FileMaterials, where: str) -> FileMaterials:
    """The overrides of a file's materials by name, and the default; ``where``: the
    object's path (``source: objects[i]``), as the scene file names them
    (``objects[i].materials.NAME``)."""
    if not isinstance(fm.by_name, tuple) or not all(
        isinstance(p, tuple) and len(p) == 2 and isinstance(p[0], str)
        for p in fm.by_name
    ):
        raise fail(
            f"{where}.materials", fm.by_name, "must be (file material name, Material)"
        )
    by_name = tuple(
        (name, validate_material(m, f"{where}.materials.{_key(name)}"))
        for name, m in fm.by_name
    )
    default = validate_material(fm.default, f"{where}.default_material")
    if _same(by_name, fm.by_name):
        by_name = fm.by_name
    return _changed(fm, by_name=by_name, default=default)


@_memoized
def validate_material(m: Material, where: str) -> Material:
    check_type(m, where, Material, "a Material")
    w = f"{where}."
    return _changed(
        m,
        ka=check_vec(m.ka, w + "ka", lo=0, grey=True),
        kd=check_vec(m.kd, w + "kd", lo=0, grey=True),
        ks=check_vec(m.ks, w + "ks", lo=0, grey=True),
        shininess=check_number(m.shininess, w + "shininess", 0),
        model=check_choice(m.model, w + "model", ReflectionModel),
        vertex_colors=check_vertex_colors(m.vertex_colors, w + "vertex_colors"),
        roughness=check_number(m.roughness, w + "roughness", 0, 1, lo_open=True),
        metallic=check_number(m.metallic, w + "metallic", 0, 1),
    )


def _freeze(v, depth: int = 0):
    """Arrays and lists to tuples (a scene is hashable); inline mesh data is at most
    2 levels deep, so a deeper nesting is refused before Python's recursion limit."""
    if isinstance(v, np.ndarray):
        v = v.tolist()
    if isinstance(v, (list, tuple)):
        if depth >= 3:
            raise RecursionError
        return tuple(_freeze(x, depth + 1) for x in v)
    return v


@_memoized
def validate_mesh(spec: MeshSpec, where: str) -> MeshSpec:
    """A mesh spec with a known kind and its parameters: a primitive's checked
    against :data:`gpu_shading.primitives.PARAMS` (missing ones filled in) and its
    triangle count against the budget; a file's path; an inline mesh's arrays
    (their contents are checked when the mesh is loaded)."""
    check_type(spec, where, MeshSpec, "a MeshSpec")
    kinds = (*PRIMITIVES, "file", "triangles")
    if spec.kind not in kinds:
        options = ", ".join(map(repr, kinds))
        raise fail(f"{where}.kind", spec.kind, f"must be one of {options}")
    if not isinstance(spec.params, tuple) or not all(
        isinstance(p, tuple) and len(p) == 2 and isinstance(p[0], str)
        for p in spec.params
    ):
        raise fail(f"{where}.params", spec.params, "must be (key, value) pairs")
    params = dict(spec.params)
    known = (
        tuple(primitives.PARAMS[spec.kind])
        if spec.kind in primitives.PARAMS
        else ("file",)
        if spec.kind == "file"
        else INLINE_KEYS
    )
    for k in params:
        if k not in known:
            raise fail(
                f"{where}.{k}", params[k], f"unknown key (known: {', '.join(known)})"
            )
    if spec.kind == "file":
        path = params.get("file")
        if not isinstance(path, str) or not path:
            raise fail(f"{where}.file", path, "must be a file path")
        if "\0" in path:
            raise fail(f"{where}.file", path, "must not contain a NUL byte")
        return spec
    if spec.kind == "triangles":
        frozen = True  # already tuples of tuples (the usual case: no copy)
        for k, v in params.items():
            if not isinstance(v, (list, tuple, np.ndarray)):
                raise fail(f"{where}.{k}", v, "must be a list of rows of numbers")
            try:
                params[k] = _freeze(v)
            except RecursionError:
                raise fail(
                    f"{where}.{k}", "[[[...]]]", "nested too deeply (rows expected)"
                ) from None
            frozen = frozen and isinstance(v, tuple) and params[k] == v
        if "indices" not in params:
            raise SceneError(
                f"{where}.indices: an inline mesh needs 'indices' (triangles, 3 a row)"
            )
        if "positions" not in params:
            raise SceneError(f"{where}.positions: an inline mesh needs 'positions'")
        return spec if frozen else MeshSpec(spec.kind, tuple(sorted(params.items())))
    full = {}
    for k, (default, kind, lo, hi) in primitives.PARAMS[spec.kind].items():
        v, key = params.get(k, default), f"{where}.{k}"
        if kind == "int":
            full[k] = check_integer(v, key, lo, hi)
        elif kind == "num":
            full[k] = check_number(v, key, lo, None, lo_open=True)
        else:
            n = 3 if kind == "vec" else 2
            full[k] = check_vec(v, key, n, lo=1e-12, grey=True)
    n_tri = primitives.triangle_count(spec.kind, full)
    counts = ", ".join(
        f"{k} = {full[k]}"
        for k, s in primitives.PARAMS[spec.kind].items()
        if s[1] == "int"
    )
    check_triangles(n_tri, where, f"{spec.kind} {counts}".strip())
    out = MeshSpec(spec.kind, tuple(sorted(full.items())))
    return spec if out == spec else out


def check_transform(t, where: str) -> tuple:
    """A world_from_model matrix: 4 x 4 finite numbers (row-major) within float32
    reach, with a non-singular 3 x 3 part; as a tuple of float tuples."""
    ok = (
        isinstance(t, (list, tuple))
        and len(t) == 4
        and all(
            isinstance(row, (list, tuple))
            and len(row) == 4
            and all(_is_number(x) for x in row)
            for row in t
        )
    )
    if not ok:
        raise fail(where, t, "must be a 4x4 list of finite numbers (row-major)")
    if t == IDENTITY:
        return IDENTITY
    out = tuple(tuple(as_float(x, where, t) for x in row) for row in t)
    if not all(math.isfinite(x) for row in out for x in row):
        raise fail(where, t, "must be a 4x4 list of finite numbers (row-major)")
    check_gpu_range([x for row in out for x in row], where, t)
    m3 = np.array(out)[:3, :3]
    # Relative test: |det| against the product of the row lengths (Hadamard's
    # bound), so a uniformly tiny or huge scale is not called singular.
    bound = float(np.prod(np.linalg.norm(m3, axis=1)))
    if bound == 0.0 or abs(np.linalg.det(m3)) <= 1e-12 * bound:
        raise fail(where, t, "is singular (its 3x3 part has zero determinant)")
    return out


@_memoized
def validate_object(obj: Object, where: str) -> Object:
    check_type(obj, where, Object, "an Object")
    w = f"{where}."
    normals = check_choice(obj.normals, w + "normals", NormalWeight)
    weld = obj.weld
    if weld is not None:
        if not _is_number(weld):
            raise fail(
                w + "weld", weld, "must be None (off), 0 (equal positions) or a "
                "tolerance >= 0",
            )  # fmt: skip
        weld = check_number(weld, w + "weld", 0)
        if normals == NormalWeight.FILE:
            raise fail(
                w + "weld",
                obj.weld,
                "welding merges vertices before normals are averaged; with "
                "normals = 'file' the file's normals are used as given (drop one)",
            )
    if not isinstance(obj.name, str):
        raise fail(w + "name", obj.name, "must be a string")
    kind = getattr(obj.mesh, "kind", None)
    if isinstance(obj.material, FileMaterials) and kind != "file":
        raise fail(
            w + "material",
            "file",
            f"the file's own materials need a mesh file; this mesh is {kind!r}",
        )
    return _changed(
        obj,
        mesh=validate_mesh(obj.mesh, w + "mesh"),
        material=(
            validate_file_materials(obj.material, where)
            if isinstance(obj.material, FileMaterials)
            else validate_material(obj.material, w + "material")
        ),
        transform=check_transform(obj.transform, w + "transform"),
        normals=normals,
        crease_deg=check_number(obj.crease_deg, w + "crease_deg", 0, 180),
        weld=weld,
    )


@_memoized
def validate_shading(s: Shading, where: str) -> Shading:
    check_type(s, where, Shading, "a Shading")
    w = f"{where}."
    return _changed(
        s,
        mode=check_choice(s.mode, w + "mode", ShadingMode),
        flat_sample=check_choice(s.flat_sample, w + "flat_sample", FlatSample),
        interpolation=check_choice(s.interpolation, w + "interpolation", Interpolation),
        cull_backfaces=check_bool(s.cull_backfaces, w + "cull_backfaces"),
    )


def check_gamma(gamma, where: str):
    """``"srgb"``, ``"none"`` or a positive exponent up to 10."""
    if isinstance(gamma, str):
        try:
            return Gamma(gamma)
        except ValueError:
            pass
    elif _is_number(gamma):
        return check_number(gamma, where, 0, 10, lo_open=True)
    raise fail(where, gamma, "must be 'srgb', 'none' or a positive exponent")


@_memoized
def validate_output(out: Output, where: str) -> Output:
    check_type(out, where, Output, "an Output")
    w = f"{where}."
    return _changed(
        out,
        width=check_integer(out.width, w + "width", 1, MAX_SIZE),
        height=check_integer(out.height, w + "height", 1, MAX_SIZE),
        background=check_vec(out.background, w + "background", lo=0, grey=True),
        gamma=check_gamma(out.gamma, w + "gamma"),
    )


def validate(scene: Scene) -> Scene:
    """``scene`` checked field by field, with the defaults it leaves out filled in
    (the same object when nothing was left out). Raises
    :class:`~gpu_shading.errors.SceneError` naming the source, the field's path and
    its value for the first problem found."""
    check_type(scene, "scene", Scene, "a gpu_shading.Scene")
    if _known_valid(scene):
        return scene
    if not isinstance(scene.source, str):
        raise fail("scene.source", scene.source, "must be a string")
    if not isinstance(scene.base_dir, str):
        raise fail(f"{scene.source}: base_dir", scene.base_dir, "must be a string")
    src = f"{scene.source}: "
    for name in ("lights", "objects"):
        if not isinstance(getattr(scene, name), tuple):
            raise fail(src + name, getattr(scene, name), "must be a tuple (or list)")
    camera = validate_camera(scene.camera, src + "camera")
    lights = tuple(
        validate_light(light, f"{src}lights[{i}]")
        for i, light in enumerate(scene.lights)
    )
    objects = tuple(
        validate_object(obj, f"{src}objects[{i}]")
        for i, obj in enumerate(scene.objects)
    )
    total = sum(
        primitives.triangle_count(o.mesh.kind, dict(o.mesh.params))
        for o in objects
        if o.mesh.kind in primitives.PARAMS
    )
    if total >= MEMORY_CHECK_FROM:
        check_triangles(
            total, scene.source, f"{len(objects)} objects' primitives together"
        )
    shading = validate_shading(scene.shading, src + "shading")
    output = validate_output(scene.output, src + "output")
    if all(a is b for a, b in zip(lights, scene.lights, strict=True)):
        lights = scene.lights
    if all(a is b for a, b in zip(objects, scene.objects, strict=True)):
        objects = scene.objects
    return _mark(
        _changed(
            scene, camera=camera, lights=lights, objects=objects, shading=shading,
            output=output,
        )
    )  # fmt: skip
