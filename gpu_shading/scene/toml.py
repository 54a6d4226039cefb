"""Scene files: TOML read into a :class:`~gpu_shading.scene.Scene`, and written back.

Reading (:func:`load_scene`, :func:`scene_from_dict`) checks what only a file has --
tables, unknown keys, ``output.size``, ``scale`` / ``translate`` / ``rotate_deg``,
materials by name, ``weld = true`` -- builds the scene and hands it to
:func:`~gpu_shading.scene.validate.validate`, the checks every scene gets however it was
built; errors name the file, the key path and the value, for example
``scene.toml: lights[2].cutoff_deg = 95: must be in (0, 90]``. A camera without ``eye``
and ``target`` (or with ``fit = true``) is framed on the objects, and
``lights = "default"`` gives the default rig (:mod:`gpu_shading.framing`).

Writing (:func:`scene_to_toml`, :func:`write_scene`) spells out every field (nothing is
left to a default that could change) with a comment on each key; floats are written
with ``repr`` (the shortest text that parses back to the same float64), so reading the
file gives the same scene again: ``canonical(load_scene(path)) == canonical(scene)``,
and so the same image. Mesh file paths are rewritten relative to the folder the file is
written to.

:func:`load_scene_or_mesh` is what a command line takes: a scene file, or a mesh file
in its :func:`~gpu_shading.framing.default_scene`.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import stat
import tomllib
import warnings
from pathlib import Path
from typing import Any

from .. import framing, primitives
from ..errors import NoLightsWarning, SceneError, short_repr
from ..mesh import load_mesh, object_materials
from .model import (
    IDENTITY,
    LIGHT_TYPES,
    PRIMITIVES,
    Camera,
    FileMaterials,
    Material,
    MeshSpec,
    Object,
    Output,
    ReflectionModel,
    Scene,
    Shading,
    make_transform,
)
from .validate import (
    INLINE_KEYS,
    MAX_SIZE,
    check_bool,
    check_vec,
    validate,
    validate_camera,
    validate_material,
)

#: Largest scene file read (bytes): a scene is a few kB; inline meshes may be larger.
MAX_SCENE_BYTES = 64 << 20

# --------------------------------------------------------------------------- reading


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

    def where(self, k: str | None = None) -> str:
        """``source: path.k`` for messages (``source: path`` without ``k``)."""
        return f"{self.source}: {self.key(k) if k is not None else self.path}"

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

    def fields(self, cls, names=None) -> dict:
        """The values the table gives for the dataclass fields ``names`` (default:
        all of ``cls``'s), as written: the model coerces them, validation checks."""
        names = names or [f.name for f in dataclasses.fields(cls)]
        self.used.update(names)
        return {k: self.data[k] for k in names if k in self.data}

    def choice(self, k, options):
        v = self.raw(k)
        if v not in options:
            self.fail(v, f"must be one of {', '.join(map(repr, options))}", k)
        return v

    def finish(self):
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            k = unknown[0]
            self.fail(
                self.data[k], f"unknown key (known: {', '.join(sorted(self.used))})", k
            )


def _read_camera(r: _Reader) -> tuple[Camera, bool, frozenset[str]]:
    """The camera as written, whether to frame it on the objects, and the keys the
    file gave (a fit keeps those). ``fit = true``, or leaving out both ``eye`` and
    ``target``, asks for the fit (:mod:`gpu_shading.framing`)."""
    fit = check_bool(r.raw("fit"), r.where("fit")) if r.has("fit") else None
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
    cam = Camera(**r.fields(Camera))
    r.finish()
    return cam, fit, given


def _read_light(r: _Reader):
    cls = LIGHT_TYPES[r.choice("type", tuple(LIGHT_TYPES))]
    light = cls(**r.fields(cls))
    r.finish()
    return light


def _read_material(r: _Reader) -> Material:
    m = Material(**r.fields(Material))
    r.finish()
    return m


def _read_mesh(r: _Reader) -> MeshSpec:
    if r.has("primitive"):
        kind = r.choice("primitive", PRIMITIVES)
        params = r.fields(None, list(primitives.PARAMS[kind]))
    elif r.has("file"):
        kind, params = "file", r.fields(None, ["file"])
    elif r.has("positions"):
        kind, params = "triangles", r.fields(None, list(INLINE_KEYS))
        for key, v in params.items():
            if not isinstance(v, list):
                r.fail(v, "must be a list", key)
    else:
        r.fail(r.data, "needs one of 'primitive', 'file' or 'positions'")
    r.finish()
    return MeshSpec(kind=kind, params=tuple(sorted(params.items())))


#: ``material = "file"``: the mesh file's own materials (no [materials] name).
FILE_MATERIAL = "file"


def _material_ref(r: _Reader, key: str, materials: dict[str, Material]) -> Material:
    """A material given by name (a [materials] table) or as a table of its own."""
    raw = r.raw(key, None)
    if isinstance(raw, str):
        if raw not in materials:
            r.fail(
                raw,
                f"no such material (defined: {', '.join(materials) or 'none'})",
                key,
            )
        return materials[raw]
    return _read_material(r.sub(key))


def _read_file_materials(r: _Reader, materials: dict[str, Material]) -> FileMaterials:
    """``material = "file"``: the file's materials, overridden by name in the
    object's ``[objects.materials]`` table (``NAME = "a [materials] name"`` or a
    table), faces without one getting ``default_material`` (the default
    :class:`~gpu_shading.scene.Material` when absent)."""
    default = Material()
    if r.has("default_material"):
        default = _material_ref(r, "default_material", materials)
    overrides = {}
    sub = r.sub("materials")
    for name in list(sub.data):
        overrides[name] = _material_ref(sub, name, materials)
    sub.finish()
    return FileMaterials(overrides, default)


def _read_object(r: _Reader, materials: dict[str, Material]) -> Object:
    if not r.has("mesh"):
        r.fail(None, "missing", "mesh")
    mesh = _read_mesh(r.sub("mesh"))
    mat_raw = r.raw("material", None)
    if mat_raw == FILE_MATERIAL:
        material = _read_file_materials(r, materials)
    else:
        for key in ("default_material", "materials"):
            if r.has(key):
                r.fail(
                    r.data[key],
                    'only with material = "file" (the mesh file\'s own materials)',
                    key,
                )
        material = (
            Material() if mat_raw is None else _material_ref(r, "material", materials)
        )
    if r.has("transform"):
        transform = r.raw("transform")
    else:
        scale = check_vec(r.raw("scale", 1.0), r.where("scale"), grey=True)
        if any(s == 0.0 for s in scale):
            r.fail(list(scale), "must be non-zero in every component", "scale")
        transform = make_transform(
            check_vec(r.raw("translate", (0.0, 0.0, 0.0)), r.where("translate")),
            check_vec(r.raw("rotate_deg", (0.0, 0.0, 0.0)), r.where("rotate_deg")),
            scale,
        )
    weld_raw = r.raw("weld", False)
    if weld_raw is False:
        weld = None
    elif weld_raw is True:
        weld = 0.0
    elif isinstance(weld_raw, (int, float)):
        weld = weld_raw
    else:
        r.fail(weld_raw, "must be true, false or a tolerance (a number >= 0)", "weld")
    obj = Object(
        mesh=mesh,
        material=material,
        transform=transform,
        weld=weld,
        **r.fields(Object, ["normals", "crease_deg", "name"]),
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
    out = Output(width=w, height=h, **r.fields(Output, ["background", "gamma"]))
    r.finish()
    return out


def _read_shading(r: _Reader) -> Shading:
    s = Shading(**r.fields(Shading))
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
    :class:`~gpu_shading.errors.NoLightsWarning`, as the image will be black.
    """
    root = _Reader(source, data, "")
    camera, fit, given = _read_camera(root.sub("camera"))
    shading = _read_shading(root.sub("shading"))
    output = _read_output(root.sub("output"))
    if size is not None:
        output = dataclasses.replace(output, width=size[0], height=size[1])
    materials = {}
    mats = root.sub("materials")
    for name in list(mats.data):
        mats.used.add(name)
        if name == FILE_MATERIAL:
            mats.fail(
                mats.data[name],
                'the name "file" is reserved: material = "file" means the mesh '
                "file's own materials",
                name,
            )
        materials[name] = validate_material(
            _read_material(mats.sub(name)), mats.where(name)
        )
    lights_raw = root.raw("lights", [])
    default_lights = lights_raw == "default"
    if default_lights:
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
    root.finish()
    scene = validate(
        Scene(
            camera=camera,
            lights=lights,
            objects=objects,
            shading=shading,
            output=output,
            source=source,
            base_dir=base_dir,
        )
    )
    return _resolve(scene, fit, given, default_lights)


def _resolve(scene: Scene, fit, given, default_lights) -> Scene:
    """Fit the camera, add the default rig, warn about a scene without lights."""
    if fit and scene.objects:
        scene = framing.fit_scene(scene, keep=given - {"eye", "target"})
        validate_camera(scene.camera, f"{scene.source}: camera")
    if default_lights:
        scene = dataclasses.replace(scene, lights=framing.default_lights(scene.camera))
    if scene.objects and not scene.lights and not _all_unlit(scene):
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


def _all_unlit(scene: Scene) -> bool:
    """Whether every face of every object is unlit (no light needed to see it); a
    file's own materials are read from the file."""
    for i, obj in enumerate(scene.objects):
        if isinstance(obj.material, Material):
            mats = [obj.material]
        else:
            where = f"{scene.source}: objects[{i}]"
            m = load_mesh(obj.mesh, scene.base_dir, where, obj.normals == "file")
            mats = object_materials(obj, m)[0]
        if any(mt.model != ReflectionModel.UNLIT for mt in mats):
            return False
    return True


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
    except (OSError, ValueError) as exc:  # ValueError: a NUL byte in the path
        why = getattr(exc, "strerror", None) or exc
        raise SceneError(
            f"{short_repr(str(path), 80)}: cannot read scene file ({why})"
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


def load_scene_or_mesh(path: str | Path, size: tuple[int, int] | None = None) -> Scene:
    """A scene file, or a mesh file (:data:`~gpu_shading.framing.MESH_SUFFIXES`) in
    its :func:`~gpu_shading.framing.default_scene`: what a command line takes.
    ``size``: (width, height) before any fit (default: the scene's, 512 x 512 for a
    mesh)."""
    if framing.is_mesh_path(path):
        return framing.default_scene(path, size=size or (512, 512))
    return load_scene(path, size=size)


# --------------------------------------------------------------------------- writing

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _value(v) -> str:
    """One TOML value: bool, int, float (repr, round-trips exactly), str, array."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"{v!r}: a scene file holds finite numbers only")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(str(v), ensure_ascii=False)  # a valid TOML basic string
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if hasattr(v, "item"):  # a numpy scalar
        return _value(v.item())
    raise TypeError(f"{v!r}: no TOML form")


def _key(k: str) -> str:
    return k if _BARE_KEY.match(k) else json.dumps(k)


def _line(key: str, value, comment: str = "") -> str:
    text = f"{_key(key)} = {_value(value)}"
    if comment:
        text = f"{text:<34}  # {comment}"
    return text


def _mesh_lines(obj: Object, base_dir: str, out_dir: str) -> tuple[str | None, list]:
    """(an inline ``mesh = {...}`` line, or None and the lines of [objects.mesh])."""
    spec = obj.mesh
    params = dict(spec.params)
    if spec.kind == "file":
        path = params["file"]
        if not os.path.isabs(path):
            full = os.path.abspath(os.path.join(base_dir, path))
            rel = os.path.relpath(full, os.path.abspath(out_dir))
            # Relative when the mesh sits beside or below the file, so the two can
            # move together; absolute when it is elsewhere.
            path = full if rel.split(os.sep)[0] == os.pardir else rel
        return f"mesh = {{ file = {_value(Path(path).as_posix())} }}", []
    if spec.kind == "triangles":
        lines = []
        for k, rows in params.items():
            lines.append(f"{_key(k)} = [")
            lines += [f"  {_value(row)}," for row in rows]
            lines.append("]")
        return None, lines
    items = [f"primitive = {_value(spec.kind)}"]
    items += [f"{_key(k)} = {_value(v)}" for k, v in params.items()]
    return "mesh = { " + ", ".join(items) + " }", []


def _material_lines(header: str, m: Material) -> list[str]:
    """A material's table: ``header`` (``[materials.NAME]``) and every field."""
    return [
        header,
        _line("ka", m.ka, "ambient reflection k_a (per channel)"),
        _line("kd", m.kd, "diffuse reflection k_d"),
        _line("ks", m.ks, "specular reflection k_s (cook_torrance: F0)"),
        _line("shininess", float(m.shininess), "Phong exponent n"),
        _line(
            "model",
            m.model,
            '"phong" (R.V)^n, "blinn" (N.H)^n, "cook_torrance" or "unlit"',
        ),
        _line(
            "vertex_colors",
            m.vertex_colors,
            '"auto": the mesh\'s colours multiply k_a, k_d',
        ),
        _line("roughness", float(m.roughness), "cook_torrance: GGX roughness"),
        _line("metallic", float(m.metallic), "cook_torrance: 0 dielectric .. 1 metal"),
        "",
    ]


def _own_material(obj: Object) -> Material:
    """The object's material ([materials] table): its one, or its file materials'
    default."""
    m = obj.material
    return m.default if isinstance(m, FileMaterials) else m


def _material_names(scene: Scene) -> list[str]:
    """A name per object: identical materials share one, named after the first
    object that uses it (its ``name`` when that is a usable key)."""
    names: dict[Material, str] = {}
    out = []
    for i, obj in enumerate(scene.objects):
        own = _own_material(obj)
        if own not in names:
            base = obj.name if obj.name and _BARE_KEY.match(obj.name) else f"m{i}"
            name = base
            while name in names.values() or name == FILE_MATERIAL:
                name = f"{base}_{len(names)}"
            names[own] = name
        out.append(names[own])
    return out


def scene_to_toml(
    scene: Scene, out_dir: str | Path = ".", header: tuple[str, ...] = ()
) -> str:
    """The scene as TOML text, with a comment on every key.

    ``out_dir``: the folder the text will be saved in (relative mesh paths are
    rewritten against it); ``header``: comment lines to put first (without ``#``).
    """
    out_dir = str(out_dir)
    cam, out, sh = scene.camera, scene.output, scene.shading
    lines = [f"# {h}" if h else "#" for h in header]
    lines += [
        "# Every key is spelled out, so this file loads back to exactly this scene.",
        "",
    ]
    if not scene.lights:
        lines += [
            "# No lights: the objects render black (the lighting sum has no terms).",
            'lights = []  # or lights = "default": ambient + key + fill',
            "",
        ]
    gamma = out.gamma if isinstance(out.gamma, str) else float(out.gamma)
    lines += [
        "[output]",
        _line("size", [out.width, out.height], "[width, height] in pixels"),
        _line("background", out.background, "linear RGB"),
        _line("gamma", gamma, '"srgb", "none" or an exponent such as 2.2'),
        "",
        "[camera]",
        "# fit = true in place of eye and target frames the camera on the objects.",
        _line("eye", cam.eye),
        _line("target", cam.target),
        _line("up", cam.up),
        _line("projection", cam.projection, '"perspective" or "orthographic"'),
        _line("fov_deg", float(cam.fov_deg), "vertical field of view (perspective)"),
        _line("height", float(cam.height), "view height (orthographic)"),
        _line("near", float(cam.near), "near and far clipping distances"),
        _line("far", float(cam.far)),
        "",
        "[shading]",
        _line("mode", sh.mode, "flat | gouraud | phong"),
        _line("flat_sample", sh.flat_sample, '"centroid" or "first_vertex"'),
        _line("interpolation", sh.interpolation, '"perspective" or "screen"'),
        _line("cull_backfaces", sh.cull_backfaces),
        "",
    ]
    if scene.lights:
        lines += [
            "# Lights (lecture 6.2, 6.3): I = I_a k_a + sum_l I_l (k_d N.L + k_s "
            "(R.V)^n)",
            "",
        ]
    for light in scene.lights:
        lines += [f"# {framing.describe_light(light, cam)}", "[[lights]]"]
        lines.append(_line("type", light.kind))
        if light.kind == "directional":
            lines.append(_line("direction", light.direction, "towards the light"))
        if light.kind in ("point", "spot"):
            lines.append(_line("position", light.position))
        if light.kind == "spot":
            lines += [
                _line("direction", light.direction, "the spot axis, from the light"),
                _line("cutoff_deg", float(light.cutoff_deg)),
                _line("exponent", float(light.exponent), "cos(angle)^exponent"),
            ]
        lines.append(_line("intensity", light.intensity, "I (per channel)"))
        if light.kind in ("point", "spot"):
            lines.append(
                _line("attenuation", light.attenuation, "1 / (c0 + c1 d + c2 d^2)")
            )
        lines.append("")
    names = _material_names(scene)
    written = set()
    for obj, name in zip(scene.objects, names, strict=True):
        if name not in written:
            lines += _material_lines(f"[materials.{_key(name)}]", _own_material(obj))
            written.add(name)
    for obj, name in zip(scene.objects, names, strict=True):
        inline, table = _mesh_lines(obj, scene.base_dir, out_dir)
        lines.append("[[objects]]")
        if obj.name:
            lines.append(_line("name", obj.name))
        if inline:
            lines.append(inline)
        file_mats = obj.material if isinstance(obj.material, FileMaterials) else None
        if file_mats is not None:
            lines.append(_line("material", FILE_MATERIAL, "the mesh file's own"))
            lines.append(_line("default_material", name, "faces the file gives none"))
        else:
            lines.append(_line("material", name))
        transform = tuple(tuple(float(x) for x in row) for row in obj.transform)
        if transform != IDENTITY:
            lines.append("# world_from_model, row-major")
            lines.append(_line("transform", transform))
        lines.append(_line("normals", obj.normals, "uniform | area | angle | file"))
        lines.append(_line("crease_deg", float(obj.crease_deg), "180: no creases"))
        if obj.weld is not None:
            weld = float(obj.weld) if obj.weld else True
            lines.append(_line("weld", weld, "merge duplicated vertices first"))
        if table:
            lines += ["", "[objects.mesh]"] + table
        lines.append("")
        for file_name, m in file_mats.by_name if file_mats else ():
            lines += _material_lines(f"[objects.materials.{_key(file_name)}]", m)
    return "\n".join(lines)


def write_scene(scene: Scene, path: str | Path, header: tuple[str, ...] = ()) -> Path:
    """Write :func:`scene_to_toml` to ``path`` (its folder is created); returns it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(scene_to_toml(scene, path.parent, header), encoding="utf-8")
    return path


def canonical(scene: Scene) -> Scene:
    """``scene`` without where it came from: mesh file paths made absolute,
    ``source`` and ``base_dir`` cleared. Two scenes that render the same picture from
    the same files have equal canonical forms."""
    objects = []
    for obj in scene.objects:
        if obj.mesh.kind == "file":
            params = dict(obj.mesh.params)
            params["file"] = os.path.abspath(
                os.path.join(scene.base_dir, params["file"])
            )
            mesh = dataclasses.replace(obj.mesh, params=tuple(sorted(params.items())))
            obj = dataclasses.replace(obj, mesh=mesh)
        transform = tuple(tuple(float(x) for x in row) for row in obj.transform)
        objects.append(dataclasses.replace(obj, transform=transform))
    return dataclasses.replace(scene, objects=tuple(objects), source="", base_dir="")
