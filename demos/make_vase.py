"""Write ``demos/scenes/meshes/vase.obj``: a vase turned on a lathe.

A profile (radius against height) is revolved about the vertical axis: the outside
swells to a belly, narrows to a neck and flares at the lip, then the profile turns over
the rim and runs down the inside to a floor, so the mesh is closed and wound outwards
(its signed volume is positive). It is the first picture of docs/scene-format.md,
``gpu-shading render demos/scenes/meshes/vase.obj -o vase.png``; the file is shipped,
run ``python -m demos.make_vase`` to regenerate it. You should see nothing but the file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from demos.make_knot import write_obj

#: (height, outer radius) the outside passes through, bottom to lip.
OUTLINE = [
    (0.0, 0.42),
    (0.3, 0.7),
    (0.75, 0.86),
    (1.25, 0.6),
    (1.65, 0.34),
    (2.0, 0.46),
]
WALL = 0.05


def vase_mesh(n_profile: int = 48, sections: int = 64):
    """Positions float64 [n_vertices, 3] and faces int64 [n_faces, 3], y up."""
    import trimesh

    h, r = np.array(OUTLINE).T
    z = np.linspace(0.0, h[-1], n_profile)
    outer = np.polyval(np.polyfit(h, r, 5), z)
    inner_z = z[z >= 0.12][::-1]
    inner = np.polyval(np.polyfit(h, r, 5), inner_z) - WALL
    # Counter-clockwise in the (radius, height) plane: out along the bottom, up the
    # outside, over the rim, down the inside, back to the axis over the floor.
    profile = np.concatenate(
        [
            [[0.0, 0.0]],
            np.stack([outer, z], 1),
            np.stack([inner, inner_z], 1),
            [[0.0, inner_z[-1]]],
        ]
    )
    m = trimesh.creation.revolve(profile[::-1], sections=sections)
    m.merge_vertices()
    if m.volume < 0:
        m.invert()
    pos = np.asarray(m.vertices)[:, [0, 2, 1]] * [1.0, 1.0, -1.0]  # z up -> y up
    return pos, np.asarray(m.faces)


def render(out_dir=None) -> Path:
    path = Path(__file__).parent / "scenes" / "meshes" / "vase.obj"
    pos, faces = vase_mesh()
    write_obj(path, pos, faces, "a lathe-turned vase, written by demos/make_vase.py", 5)
    return path


if __name__ == "__main__":
    print(render())
