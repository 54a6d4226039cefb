"""Mesh files nobody here wrote: the public samples vendored in ``demos/models/`` (see
its README for sources and licences) and files written by trimesh's exporters (GLB
scenes, PLY with vertex or face colours), plus the scenes the tests render them in."""

from __future__ import annotations

import dataclasses
import json
import struct
from pathlib import Path

import numpy as np
import trimesh
from trimesh.visual import ColorVisuals, TextureVisuals
from trimesh.visual.material import PBRMaterial

from gpu_shading.scene import (
    Scene,
    Shading,
)

from support import ROOT

MODELS = ROOT / "demos" / "models"
CORNELL = MODELS / "obj" / "cornell_box.obj"
CUBE_VERTEX_COLOURS = MODELS / "obj" / "cube-vertexcol.obj"
QUAD_COLOURED = MODELS / "obj" / "quad_colored_merge.obj"
CORNELL_SCENE = MODELS / "cornell_box.toml"
BOX = MODELS / "gltf" / "Box.gltf"
BOX_VERTEX_COLOURS = MODELS / "gltf" / "BoxVertexColors.gltf"


def cornell_scene(size=(96, 96), mode: str = "phong") -> Scene:
    """The demo's Cornell box (``demos/models/cornell_box.toml``): the OBJ + MTL with
    the camera looking in through the open front, at ``size`` in ``mode``."""
    from gpu_shading.scene.toml import load_scene

    return load_scene(CORNELL_SCENE, size=size).with_shading(mode=mode)


def file_scene(path, size=(64, 64), mode="phong", **obj) -> Scene:
    """``path`` alone in its default scene (the file's materials, its framing)."""
    from gpu_shading import framing

    scene = framing.default_scene(path, size=size, shading=Shading(mode=mode))
    if obj:
        o = dataclasses.replace(scene.objects[0], **obj)
        scene = dataclasses.replace(scene, objects=(o,))
    return scene


def _glb_json(data: bytes) -> dict:
    n = struct.unpack("<I", data[12:16])[0]
    return json.loads(data[20 : 20 + n])


def write_trimesh_glb(path: Path) -> Path:
    """A GLB written by trimesh's exporter: four nodes -- a red dielectric box, the
    same box again under a non-uniform scale, a blue metal sphere and the same sphere
    mirrored (x scale -0.6) -- with PBR base colours, metallic and roughness factors.
    trimesh writes the second use of each geometry as a mesh that shares the first
    one's accessors (instancing at the data level)."""
    box = trimesh.creation.box((1.0, 1.0, 1.0))
    box.visual = TextureVisuals(
        material=PBRMaterial(
            baseColorFactor=[200, 30, 30, 255], metallicFactor=0.0, roughnessFactor=0.4
        )
    )
    ball = trimesh.creation.icosphere(2, radius=0.6)
    ball.visual = TextureVisuals(
        material=PBRMaterial(
            baseColorFactor=[40, 90, 220, 255], metallicFactor=1.0, roughnessFactor=0.3
        )
    )
    scene = trimesh.Scene()

    def at(t, s=(1.0, 1.0, 1.0)):
        return trimesh.transformations.translation_matrix(t) @ np.diag([*s, 1.0])

    scene.add_geometry(
        box, geom_name="box", node_name="box", transform=at((-1.4, 0, 0))
    )
    scene.add_geometry(
        box, geom_name="box", node_name="tall", transform=at((0, 0, 0), (0.5, 2, 1))
    )
    scene.add_geometry(
        ball, geom_name="ball", node_name="ball", transform=at((1.4, 0, 0))
    )
    scene.add_geometry(
        ball,
        geom_name="ball",
        node_name="mirrored",
        transform=at((0, 1.6, 0), (-0.6, 0.6, 0.6)),
    )
    data = scene.export(file_type="glb")
    doc = _glb_json(data)
    assert len(doc["nodes"]) == 4 and len(doc["materials"]) == 2, doc  # as written
    path.write_bytes(data)
    return path


def write_vertex_colour_ply(path: Path, subdivisions: int = 3) -> Path:
    """A sphere 'scan' with ``uchar red/green/blue/alpha`` per vertex, written by
    trimesh (binary): the colour of each vertex is its position mapped to [0, 255]."""
    m = trimesh.creation.icosphere(subdivisions)
    rgb = np.round((m.vertices + 1.0) / 2.0 * 255).astype(np.uint8)
    m.visual = ColorVisuals(
        m, vertex_colors=np.c_[rgb, np.full(len(rgb), 255, np.uint8)]
    )
    path.write_bytes(m.export(file_type="ply"))
    return path


def write_face_colour_ply(path: Path, colours, alpha: int = 255) -> Path:
    """A unit box whose 12 faces cycle through ``colours`` (uint8 RGB rows), written
    by trimesh (binary PLY, ``uchar red/green/blue/alpha`` per face)."""
    m = trimesh.creation.box()
    rgb = np.asarray(colours, np.uint8)[np.arange(len(m.faces)) % len(colours)]
    rgba = np.c_[rgb, np.full(len(rgb), alpha, np.uint8)]
    m.visual = ColorVisuals(m, face_colors=rgba)
    path.write_bytes(m.export(file_type="ply"))
    return path
