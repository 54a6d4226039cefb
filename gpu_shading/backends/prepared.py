"""Prepared meshes kept across frames: a backend renders the same objects again
without reloading files or recomputing normals."""

from __future__ import annotations

import os
from pathlib import Path

from ..mesh import DrawData, prepare
from ..scene import Scene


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


class PreparedMeshes:
    """The :class:`~gpu_shading.mesh.DrawData` of the last ``keep`` object sets."""

    def __init__(self, keep: int = 2):
        self.keep = keep
        self._entries: list[tuple[tuple, DrawData]] = []

    def get(self, scene: Scene) -> DrawData:
        key = (scene.objects, scene.base_dir, _files(scene))
        for i, (k, draw) in enumerate(self._entries):
            if k == key:
                self._entries.insert(0, self._entries.pop(i))
                return draw
        draw = prepare(scene)
        self._entries.insert(0, (key, draw))
        del self._entries[self.keep :]
        return draw
