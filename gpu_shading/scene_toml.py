"""A :class:`~gpu_shading.scene.Scene` written back as a commented TOML scene file.

Every field is spelled out (nothing is left to a default that could change), floats
are written with ``repr`` (the shortest text that parses back to the same float64), so
:func:`~gpu_shading.scene.load_scene` of the file gives the same scene again:
``canonical(load_scene(path)) == canonical(scene)``, and so the same image. Mesh file
paths are rewritten relative to the folder the file is written to.
"""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path

from .scene import Material, Object, Scene

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")
_IDENTITY = tuple(tuple(1.0 if i == j else 0.0 for j in range(4)) for i in range(4))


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
        return json.dumps(v, ensure_ascii=False)  # a valid TOML basic string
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


def _material_lines(name: str, m: Material) -> list[str]:
    return [
        f"[materials.{_key(name)}]",
        _line("ka", m.ka, "ambient reflection k_a (per channel)"),
        _line("kd", m.kd, "diffuse reflection k_d"),
        _line("ks", m.ks, "specular reflection k_s"),
        _line("shininess", float(m.shininess), "Phong exponent n"),
        _line("model", m.model, '"phong": (R.V)^n, "blinn": (N.H)^n'),
        _line("vertex_colors", m.vertex_colors, "multiply k_a, k_d by vertex colours"),
        "",
    ]


def _material_names(scene: Scene) -> list[str]:
    """A name per object: identical materials share one, named after the first
    object that uses it (its ``name`` when that is a usable key)."""
    names: dict[Material, str] = {}
    out = []
    for i, obj in enumerate(scene.objects):
        if obj.material not in names:
            base = obj.name if obj.name and _BARE_KEY.match(obj.name) else f"m{i}"
            name = base
            while name in names.values():
                name = f"{base}_{len(names)}"
            names[obj.material] = name
        out.append(names[obj.material])
    return out


def scene_to_toml(
    scene: Scene, out_dir: str | Path = ".", header: tuple[str, ...] = ()
) -> str:
    """The scene as TOML text, with a comment on every key.

    ``out_dir``: the folder the text will be saved in (relative mesh paths are
    rewritten against it); ``header``: comment lines to put first (without ``#``).
    """
    from .framing import describe_light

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
        lines += [f"# {describe_light(light, cam)}", "[[lights]]"]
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
            lines += _material_lines(name, obj.material)
            written.add(name)
    for obj, name in zip(scene.objects, names, strict=True):
        inline, table = _mesh_lines(obj, scene.base_dir, out_dir)
        lines.append("[[objects]]")
        if obj.name:
            lines.append(_line("name", obj.name))
        if inline:
            lines.append(inline)
        lines.append(_line("material", name))
        transform = tuple(tuple(float(x) for x in row) for row in obj.transform)
        if transform != _IDENTITY:
            lines.append("# world_from_model, row-major")
            lines.append(_line("transform", transform))
        lines.append(_line("normals", obj.normals, "uniform | area | angle | file"))
        lines.append(_line("crease_deg", float(obj.crease_deg), "180: no creases"))
        if table:
            lines += ["", "[objects.mesh]"] + table
        lines.append("")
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
    import dataclasses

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
