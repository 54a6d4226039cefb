"""What a scene takes from its mesh files, in words: objects, materials (the file's
words and what they became), colours, lights, and what is not simulated.

``gpu-shading render --explain`` prints :func:`file_lines` for the scene rendered,
``gpu-shading info FILE`` the lines of the file's default scene, and
``gpu-shading scene FILE`` writes :func:`spell_out`'s scene, whose every material is
the scene file's own to edit.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from .materials import describe
from .mesh import MeshData, load_mesh
from .scene import FileMaterials, Material, Object, Scene, VertexColors


def _load(scene: Scene, i: int, obj: Object) -> MeshData:
    where = f"{scene.source}: objects[{i}]"
    return load_mesh(obj.mesh, scene.base_dir, where, obj.normals == "file")


def _colours(m: MeshData, materials: list[Material]) -> str:
    kinds = [
        k for k, a in (("vertex", m.colors), ("face", m.face_colors)) if a is not None
    ]
    if not kinds:
        return "none in the file"
    what = " and ".join(kinds) + " colours"
    used = [mt.vertex_colors for mt in materials]
    if all(v == VertexColors.AUTO for v in used):
        return f'{what}: multiply k_a and k_d (vertex_colors = "auto")'
    if not any(v is True or v == VertexColors.AUTO for v in used):
        return f"{what}: not used (vertex_colors = false)"
    return f'{what}: used by the materials with vertex_colors true or "auto"'


def object_lines(scene: Scene, i: int) -> list[str]:
    """The lines on ``scene.objects[i]``'s mesh file (none for other meshes)."""
    obj = scene.objects[i]
    if obj.mesh.kind != "file":
        return []
    m = _load(scene, i, obj)
    name = Path(str(obj.mesh.get("file"))).name
    lines = [f"file:     objects[{i}] {name}: " + "; ".join(m.notes)]
    spec = obj.material
    if isinstance(spec, FileMaterials):
        counts = np.zeros(len(m.file_materials) + 1, np.int64)
        if m.face_material is None:
            counts[-1] = len(m.faces)
        else:
            fmat = np.where(m.face_material < 0, len(m.file_materials), m.face_material)
            counts = np.bincount(fmat, minlength=len(counts))
        for fm, n in zip(m.file_materials, counts, strict=False):
            override = spec.for_name(fm.name)
            became = (
                f"overridden by the scene: {describe(override)}"
                if override is not None
                else describe(fm.material)
            )
            lines.append(
                f"material: {fm.name} ({fm.source}, {n:,} faces): {fm.given}; {became}"
            )
        if counts[-1]:
            lines.append(
                f"material: default ({counts[-1]:,} faces the file gives none): "
                f"{describe(spec.default)}"
            )
        mats = [spec.default] + [
            spec.for_name(fm.name) or fm.material for fm in m.file_materials
        ]
    else:
        if m.file_materials:
            lines.append(
                f"material: the scene's one for every face ({describe(spec)}); the "
                f'file\'s {len(m.file_materials)} are not used (material = "file" '
                "uses them)"
            )
        mats = [spec]
    lines.append("colours:  " + _colours(m, mats))
    if m.lights:
        used = sum(light in scene.lights for light in m.lights)
        lines.append(
            f"lights:   {len(m.lights)} in the file, {used} of them in the scene"
        )
    lines.append(
        "normals:  "
        + (
            "the file's"
            if obj.normals == "file"
            else f"{obj.normals}-weighted averages"
            + (f", split at {obj.crease_deg:g} deg" if obj.crease_deg < 180 else "")
            + ("" if m.has_normals else " (the file has none)")
        )
    )
    lines += [f"ignored:  {line}" for line in m.ignored]
    return lines


def file_lines(scene: Scene) -> list[str]:
    """The lines on every mesh file of ``scene``."""
    out = []
    for i in range(len(scene.objects)):
        out += object_lines(scene, i)
    return out


def spell_out(scene: Scene) -> Scene:
    """``scene`` with every object's file materials written out: each material of
    the file an override by name holding what it became (those the scene already
    overrides stay), so a scene file written from it names every value."""
    objects = []
    for i, obj in enumerate(scene.objects):
        spec = obj.material
        if isinstance(spec, FileMaterials) and obj.mesh.kind == "file":
            m = _load(scene, i, obj)
            by_name = {fm.name: fm.material for fm in m.file_materials}
            by_name.update(dict(spec.by_name))
            obj = dataclasses.replace(
                obj, material=FileMaterials(by_name, spec.default)
            )
        objects.append(obj)
    return dataclasses.replace(scene, objects=tuple(objects))


def map_materials(obj: Object, change) -> Object:
    """``obj`` with ``change(Material) -> Material`` applied to its material, or to
    each of its file materials' overrides and default (spell them out first to reach
    every one)."""
    spec = obj.material
    if isinstance(spec, FileMaterials):
        new = FileMaterials(
            {name: change(m) for name, m in spec.by_name}, change(spec.default)
        )
        return dataclasses.replace(obj, material=new)
    return dataclasses.replace(obj, material=change(spec))


__all__ = ["file_lines", "map_materials", "object_lines", "spell_out"]
