"""Write ``demos/models/gltf/still_life.glb`` with trimesh's glTF exporter: a still life
of physically based materials for the Cook-Torrance model.

Five nodes: a floor (rough grey dielectric), a red lacquered box (dielectric,
roughness 0.35), a gold sphere (metal, roughness 0.3) and the same sphere again,
smaller and squashed (a second node with a non-uniform scale: instancing), a copper
torus (metal, roughness 0.45). The file is shipped with the demos; run
``python -m demos.make_gltf`` to regenerate it. You should see nothing but the file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh
from trimesh.visual import TextureVisuals
from trimesh.visual.material import PBRMaterial

OUT = Path(__file__).parent / "models" / "gltf" / "still_life.glb"


def _pbr(mesh, rgb, metallic: float, roughness: float, name: str):
    mesh.visual = TextureVisuals(
        material=PBRMaterial(
            name=name,
            baseColorFactor=[*rgb, 255],
            metallicFactor=metallic,
            roughnessFactor=roughness,
        )
    )
    return mesh


def still_life() -> trimesh.Scene:
    T = trimesh.transformations
    floor = _pbr(trimesh.creation.box((6.0, 0.1, 4.0)), (150, 150, 140), 0.0, 0.8,
                 "floor")  # fmt: skip
    box = _pbr(trimesh.creation.box((1.0, 1.0, 1.0)), (180, 25, 20), 0.0, 0.35,
               "red_lacquer")  # fmt: skip
    ball = _pbr(trimesh.creation.icosphere(4, radius=0.55), (255, 200, 90), 1.0, 0.3,
                "gold")  # fmt: skip
    torus = _pbr(trimesh.creation.torus(0.45, 0.16, 48, 24), (240, 140, 100), 1.0,
                 0.45, "copper")  # fmt: skip
    scene = trimesh.Scene()
    scene.add_geometry(floor, geom_name="floor", node_name="floor",
                       transform=T.translation_matrix((0, -0.05, 0)))  # fmt: skip
    scene.add_geometry(
        box,
        geom_name="box",
        node_name="box",
        transform=T.translation_matrix((-1.3, 0.5, 0.2))
        @ T.rotation_matrix(np.radians(25), (0, 1, 0)),
    )
    scene.add_geometry(ball, geom_name="ball", node_name="ball",
                       transform=T.translation_matrix((0.2, 0.55, -0.3)))  # fmt: skip
    scene.add_geometry(
        ball,
        geom_name="ball",
        node_name="small_ball",
        transform=T.translation_matrix((0.55, 0.2, 0.9)) @ np.diag([0.5, 0.36, 0.5, 1]),
    )
    scene.add_geometry(
        torus,
        geom_name="torus",
        node_name="torus",
        transform=T.translation_matrix((1.6, 0.62, 0.1))
        @ T.rotation_matrix(np.radians(-25), (0, 1, 0)),
    )
    return scene


def main() -> None:
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_bytes(still_life().export(file_type="glb"))
    print(OUT)


if __name__ == "__main__":
    main()
