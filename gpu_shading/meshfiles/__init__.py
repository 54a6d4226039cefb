"""Mesh files as their authors made them: geometry, materials, colours and lights.

One reader per format, each returning a :class:`FileMesh`:

* :mod:`.obj` -- Wavefront OBJ with its ``mtllib`` / ``usemtl`` groups, read with
  :mod:`.mtl` (the material library);
* :mod:`.ply` -- PLY, ASCII or binary: faces or triangle strips, vertex and face
  colours, normals;
* :mod:`.gltf` -- glTF 2.0 (``.gltf`` with its buffers, or ``.glb``): every primitive
  of the default scene under its node's world transform, its materials and
  ``KHR_lights_punctual`` lights.

Other formats (STL, OFF, ...) go through trimesh (:func:`gpu_shading.mesh.load_mesh`).

Why readers of our own rather than trimesh's for these four: errors that name the
file, line or JSON path of a bad value (``box.gltf: accessors[2].count = -1``), the
file's materials and lights in one pass with what is ignored named (trimesh drops
glTF lights and ``KHR_materials_unlit``, and needs SciPy for a PLY with face colours),
and speed: a binary PLY's faces of one size are read as one array. The materials are
converted to the lecture's terms by :mod:`gpu_shading.materials`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..scene import Material


@dataclass(frozen=True)
class FileMaterial:
    """A material a file defines: its ``name`` there, the lecture's ``material`` it
    becomes (:mod:`gpu_shading.materials`), where it was defined (``source``:
    ``"cornell_box.mtl line 7"``, ``"materials[0]"``) and what was read
    (``given``: the file's own words, for ``--explain``)."""

    name: str
    material: Material
    source: str = ""
    given: str = ""


@dataclass
class FileMesh:
    """What a reader found.

    positions float64 [n, 3]; faces int64 [m, 3]; normals, colors float64 [n, 3] or
    None (colours in [0, 1]); face_colors float64 [m, 3] or None; face_material int64
    [m] (index into ``materials``, -1 where the file gives none) or None;
    materials: the file's materials; lights: the file's lights as the scene model's
    (in the file's world space); ignored: one line per feature the file uses and the
    renderer does not simulate (each a :class:`~gpu_shading.errors.FileFeatureWarning`
    when the file is loaded); notes: what was taken from the file, for ``--explain``
    and ``gpu-shading info FILE``; found: its contents in words, for the error when
    it yields no faces.
    """

    positions: np.ndarray
    faces: np.ndarray
    normals: np.ndarray | None
    colors: np.ndarray | None
    found: str
    face_colors: np.ndarray | None = None
    face_material: np.ndarray | None = None
    materials: tuple[FileMaterial, ...] = ()
    lights: tuple = ()
    ignored: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()
    #: Whether the file gives a normal for every vertex (or face corner) it uses:
    #: ``normals = "file"`` can then use them.
    has_normals: bool = False


@dataclass
class Ignored:
    """The features a file uses that are not simulated, each named once (the first
    place it was seen), in order. Features of one ``kind`` (the texture maps
    map_Kd, map_Ks, ...) make one line that lists them."""

    where: str
    seen: dict = field(default_factory=dict)

    def add(
        self,
        feature: str,
        detail: str = "",
        outcome: str = "is not simulated; rendered without it",
        kind: str | None = None,
    ) -> None:
        """``feature``: what is not simulated (``"map_Kd"``, ``"opacity (d)"``);
        ``detail``: where it was seen (``"line 12"``); ``outcome``: what happens
        instead; ``kind``: the line it joins (``"textures"``), if any."""
        key = kind or feature
        if key not in self.seen:
            self.seen[key] = (detail, outcome, [])
        variants = self.seen[key][2]
        if kind is not None and feature not in variants:
            variants.append(feature)

    def lines(self) -> tuple[str, ...]:
        out = []
        for key, (detail, then, variants) in self.seen.items():
            what = key
            if variants:
                first = f"; first at {detail}" if detail else ""
                what = f"{key} ({', '.join(variants)}{first})"
            elif detail:
                what = f"{key} ({detail})"
            out.append(f"{self.where}: {what} {then}")
        return tuple(out)


def unit_colors(values: np.ndarray, type_max: float | None) -> np.ndarray:
    """Colours as a file stores them -> float64 in [0, 1]: integers divided by their
    type's maximum (``type_max``: 255 for uchar), floats as they are."""
    c = np.asarray(values, np.float64)
    return c / type_max if type_max else c


__all__ = ["FileMaterial", "FileMesh", "Ignored", "unit_colors"]
