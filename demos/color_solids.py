"""The RGB cube and the HSV hexcone as colour solids (lecture 6.1).

Both are meshes whose vertex colours are their colour coordinates, rendered by this
project's renderer with Gouraud shading under an ambient light of 1 on a material
with ``ka = 1, kd = ks = 0``, so every pixel shows the interpolated vertex colour
(output gamma "none": the coordinates are the stored RGB values, as in the lecture's
figures).

``color_solids_rgb_cube.png``: the unit cube, R along x, G along y (up), B along z.
Left, seen from beyond the white corner: the faces R = 1, G = 1 and B = 1 meet in
white at the centre. Right, from beyond black: the faces R = 0, G = 0, B = 0.

``color_solids_hsv_hexcone.png``: Smith's hexcone, V along the axis (black at the
apex, V = 1 at the top), S the relative distance from the axis to the hexagon's
edge, H running along the edge (red, yellow, green, cyan, blue, magenta at the
corners, counter-clockwise seen from above). Left, from above: the V = 1 hexagon,
white in the middle, the saturated hues around it. Right, from above and to the
side: the top and the sides darkening to black at the apex.

In both solids RGB is a linear function of the position within each piece (the
cube; each of the hexcone's six 60-degree sectors), so triangles that do not cross
a sector boundary reproduce it exactly under (perspective-correct) Gouraud
interpolation; ``tests/integration/test_demos_perception.py`` checks that pixel by
pixel.
"""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import numpy as np

import gpu_shading
from gpu_shading import color
from gpu_shading.scene import (
    AmbientLight,
    Camera,
    Material,
    MeshSpec,
    Object,
    Output,
    Scene,
    Shading,
)

SIZE = 384
BACKGROUND = (0.16, 0.16, 0.17)

#: Hexagon corner k (hue 60 k degrees) at this angle in the xz-plane, counted from +x
#: towards -z (counter-clockwise seen from above, +y).
CORNER_ANGLES_DEG = np.arange(6) * 60.0


def _triangles(positions, indices, colors) -> MeshSpec:
    def rows(a):
        return tuple(tuple(float(x) for x in r) for r in np.asarray(a))

    params = {
        "positions": rows(positions),
        "indices": tuple(tuple(int(i) for i in r) for r in np.asarray(indices)),
        "colors": rows(colors),
    }
    return MeshSpec("triangles", tuple(sorted(params.items())))


def rgb_cube() -> MeshSpec:
    """The unit cube with vertex colour = position: 8 vertices, 12 triangles wound
    counter-clockwise seen from outside."""
    corners = np.array(
        [[(i >> 2) & 1, (i >> 1) & 1, i & 1] for i in range(8)], dtype=np.float64
    )
    # Each face as a quad (a, b, c, d) counter-clockwise from outside.
    quads = [
        (0, 1, 3, 2),  # x = 0
        (4, 6, 7, 5),  # x = 1
        (0, 4, 5, 1),  # y = 0
        (2, 3, 7, 6),  # y = 1
        (0, 2, 6, 4),  # z = 0
        (1, 5, 7, 3),  # z = 1
    ]
    tris = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    return _triangles(corners, tris, corners)


def hexcone_position(hsv) -> np.ndarray:
    """Smith's hexcone: (H degrees, S, V) ``[..., 3]`` -> position ``[..., 3]``.

    The point lies at height y = V, at ``V S`` of the way from the axis to the
    hexagon's edge, where the edge point sits a fraction ``f = H / 60 - k`` from
    corner ``k = floor(H / 60)`` to corner ``k + 1``.
    """
    hsv = np.asarray(hsv, np.float64)
    H, S, V = (np.mod(hsv[..., 0], 360.0), hsv[..., 1], hsv[..., 2])
    k = np.floor(H / 60.0)
    f = H / 60.0 - k
    c0, c1 = _corner(k), _corner(k + 1)
    edge = (1.0 - f)[..., None] * c0 + f[..., None] * c1
    xz = (V * S)[..., None] * edge
    return np.stack([xz[..., 0], V, xz[..., 1]], axis=-1)


def hexcone_hsv(position) -> np.ndarray:
    """The inverse of :func:`hexcone_position` inside the hexcone: position
    ``[..., 3]`` -> (H degrees, S, V) ``[..., 3]``; H = 0 on the axis, S = 0 at V = 0.
    """
    p = np.asarray(position, np.float64)
    V = p[..., 1]
    xz = np.stack([p[..., 0], p[..., 2]], axis=-1)
    angle = np.mod(np.degrees(np.arctan2(-xz[..., 1], xz[..., 0])), 360.0)
    k = np.minimum(np.floor(angle / 60.0), 5.0)
    c0, c1 = _corner(k), _corner(k + 1)
    # xz = a c0 + b c1 with a, b >= 0 in the sector: solve the 2x2 system.
    det = c0[..., 0] * c1[..., 1] - c0[..., 1] * c1[..., 0]
    a = (xz[..., 0] * c1[..., 1] - xz[..., 1] * c1[..., 0]) / det
    b = (c0[..., 0] * xz[..., 1] - c0[..., 1] * xz[..., 0]) / det
    with np.errstate(divide="ignore", invalid="ignore"):
        VS = a + b
        S = np.where(V > 0, VS / np.where(V > 0, V, 1.0), 0.0)
        f = np.where(VS > 0, b / np.where(VS > 0, VS, 1.0), 0.0)
    H = np.where(VS > 0, 60.0 * (k + f), 0.0)
    return np.stack([np.mod(H, 360.0), S, V], axis=-1)


def _corner(k) -> np.ndarray:
    """Hexagon corner(s) ``k`` (mod 6) in (x, z): float64 [..., 2]."""
    a = np.radians(60.0 * np.mod(np.asarray(k, np.float64), 6.0))
    return np.stack([np.cos(a), -np.sin(a)], axis=-1)


def hsv_hexcone() -> MeshSpec:
    """The hexcone: apex (V = 0), the top's centre (white) and the six corners
    (S = V = 1, H = 0, 60, ..., 300); six top and six side triangles, one per
    sector, wound counter-clockwise from outside. Vertex colours are
    ``hsv_to_rgb`` of each vertex's (H, S, V)."""
    hsv = np.concatenate(
        [
            [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
            np.stack([CORNER_ANGLES_DEG, np.ones(6), np.ones(6)], axis=1),
        ]
    )
    apex, centre = 0, 1
    k = np.arange(6)
    c, c_next = 2 + k, 2 + (k + 1) % 6
    top = np.stack([np.full(6, centre), c, c_next], axis=1)
    sides = np.stack([np.full(6, apex), c_next, c], axis=1)
    return _triangles(
        hexcone_position(hsv), np.concatenate([top, sides]), color.hsv_to_rgb(hsv)
    )


def solid_scene(mesh: MeshSpec, eye, target, up=(0.0, 1.0, 0.0), fov_deg=32.0):
    """A colour solid under ambient light 1 with ``ka = 1, kd = ks = 0`` and vertex
    colours, Gouraud-shaded, output gamma "none"."""
    return Scene(
        camera=Camera(eye=eye, target=target, up=up, fov_deg=fov_deg),
        lights=(AmbientLight((1.0, 1.0, 1.0)),),
        objects=(
            Object(
                mesh=mesh,
                material=Material(ka=1.0, kd=0.0, ks=0.0, vertex_colors=True),
            ),
        ),
        shading=Shading(mode="gouraud"),
        output=Output(width=SIZE, height=SIZE, background=BACKGROUND, gamma="none"),
        source="<color_solids>",
    )


def scenes() -> dict[str, list[Scene]]:
    """The two views of each solid, by output file stem."""
    centre = (0.5, 0.5, 0.5)
    d = 4.0 / np.linalg.norm([1.0, 0.9, 1.1])
    cube = rgb_cube()
    hexcone = hsv_hexcone()
    return {
        "color_solids_rgb_cube": [
            solid_scene(cube, tuple(0.5 + d * np.array([1.0, 0.9, 1.1])), centre),
            solid_scene(cube, tuple(0.5 - d * np.array([1.0, 0.9, 1.1])), centre),
        ],
        "color_solids_hsv_hexcone": [
            solid_scene(hexcone, (0.0, 5.0, 0.0), (0.0, 0.5, 0.0), up=(0, 0, -1)),
            solid_scene(hexcone, (1.4, 2.3, 4.0), (0.0, 0.62, 0.0)),
        ],
    }


def render(out_dir="out", backend: str = "reference") -> list[Path]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for stem, views in scenes().items():
        images = [gpu_shading.render(s, backend=backend).image for s in views]
        gap = np.full((SIZE, 6, 3), 255, np.uint8)
        path = out / f"{stem}.png"
        iio.imwrite(path, np.concatenate([images[0], gap, images[1]], axis=1))
        paths.append(path)
    return paths


if __name__ == "__main__":
    for p in render():
        print(p)
