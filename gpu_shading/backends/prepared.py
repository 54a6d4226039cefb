"""Prepared meshes kept across frames: a backend renders the same objects again
without reloading files or recomputing normals -- after a camera, a light or a
material changed (the geometry is keyed on what shapes it; the materials are looked
up for each scene)."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

from ..mesh import DrawData, draw_materials, prepare
from ..scene import FileMaterials, Scene


def _files(scene: Scene) -> tuple:
    """(path, mtime, size) of every mesh file, so an edited file is loaded again."""
    out = []
    for obj in scene.objects:
        if obj.mesh.kind == "file":
            path = Path(scene.base_dir, str(obj.mesh.get("file", "")))
            try:
                st = os.stat(path)
                out.append((str(path), st.st_mtime_ns, st.st_size))
            except (OSError, ValueError):  # ValueError: a NUL byte in the path
                out.append((str(path), None, None))
    return tuple(out)


def geometry_key(scene: Scene) -> tuple:
    """What the prepared geometry depends on: every object but its material values
    (whether it uses a file's own materials splits its vertices by them), the folder
    and the files' identities."""
    objects = tuple(
        (o.mesh, o.transform, o.normals, o.crease_deg, o.weld,
         isinstance(o.material, FileMaterials))
        for o in scene.objects
    )  # fmt: skip
    return (objects, scene.base_dir, _files(scene))


class PreparedMeshes:
    """The :class:`~gpu_shading.mesh.DrawData` of the last ``keep`` geometries, each
    with the materials of the scene asked for (the same object while they stay the
    same, so a backend's per-draw caches hold)."""

    def __init__(self, keep: int = 2):
        self.keep = keep
        self._entries: list[tuple[tuple, DrawData]] = []

    def get(self, scene: Scene, before=None) -> DrawData:
        """The scene's draw data, prepared now unless its geometry is kept;
        ``before``: a check (a callable) run only when it is prepared now."""
        key = geometry_key(scene)
        found = next((i for i, (k, _) in enumerate(self._entries) if k == key), None)
        if found is None:
            if before is not None:
                before()
            draw = prepare(scene)
            self._entries.insert(0, (key, draw))
            del self._entries[self.keep :]
            return draw
        _, draw = self._entries.pop(found)
        materials = draw_materials(scene, draw.slots)
        if materials != draw.materials:
            # Same geometry (its token travels with the copy), new materials.
            draw = dataclasses.replace(draw, materials=materials)
        self._entries.insert(0, (key, draw))
        return draw
