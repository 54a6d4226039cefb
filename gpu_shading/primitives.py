"""The six primitive meshes in numpy: icosphere, UV sphere, torus, box, cylinder and
plane.

The first five are the meshes ``trimesh.creation`` builds (trimesh 4.x-5.x), vertex for
vertex: the same vertex order, the same faces and the same float64 values, by the same
operations in the same order, so that renders stay byte-identical. One deliberate
difference: trimesh judges a revolution's faces (area above 1e-8) and merges its
vertices (to 8 decimals) in absolute units, so a uv_sphere, torus or cylinder below
unit size loses faces (one of radius 1e-3 all of them) and one beyond ~1e11 overflows
the merge; here both are relative to the primitive's size below unit size and beyond
1e10, and trimesh's in between. Importing trimesh is a tenth of a cold CLI render
(docs/performance.md, "Cold start"), so it is imported for mesh files only;
``tests/unit/test_primitives.py`` compares every primitive with trimesh's.

Each function returns ``(positions, faces)``: ``positions: float64 [n_vertices, 3]``,
``faces: int64 [n_faces, 3]``, counter-clockwise seen from outside (outward normals);
:func:`plane` also returns its normals.
"""

from __future__ import annotations

import numpy as np

#: trimesh's ``tol.merge``: faces of a revolution with less area are dropped, and
#: vertices that agree to ``MERGE_DIGITS`` decimals are merged.
MERGE_TOL = 1e-8
MERGE_DIGITS = 8

# trimesh's resources/creation.json: the unit cube's corners and faces, and the
# icosahedron (vertices on the unit sphere, (+-1, +-phi, 0) cyclically, normalised).
_BOX_VERTICES = (
    (0.0, 0.0, 0.0),
    (0.0, 0.0, 1.0),
    (0.0, 1.0, 0.0),
    (0.0, 1.0, 1.0),
    (1.0, 0.0, 0.0),
    (1.0, 0.0, 1.0),
    (1.0, 1.0, 0.0),
    (1.0, 1.0, 1.0),
)
_BOX_FACES = (
    (1, 3, 0),
    (4, 1, 0),
    (0, 3, 2),
    (2, 4, 0),
    (1, 7, 3),
    (5, 1, 4),
    (5, 7, 1),
    (3, 7, 2),
    (6, 4, 2),
    (2, 7, 6),
    (6, 5, 4),
    (7, 5, 6),
)
_A, _B = 0.5257311121191336, 0.85065080835204
_ICOSAHEDRON_VERTICES = (
    (-_A, _B, 0.0),
    (_A, _B, 0.0),
    (-_A, -_B, 0.0),
    (_A, -_B, 0.0),
    (0.0, -_A, _B),
    (0.0, _A, _B),
    (0.0, -_A, -_B),
    (0.0, _A, -_B),
    (_B, 0.0, -_A),
    (_B, 0.0, _A),
    (-_B, 0.0, -_A),
    (-_B, 0.0, _A),
)
_ICOSAHEDRON_FACES = (
    (0, 11, 5),
    (0, 5, 1),
    (0, 1, 7),
    (0, 7, 10),
    (0, 10, 11),
    (1, 5, 9),
    (5, 11, 4),
    (11, 10, 2),
    (10, 7, 6),
    (7, 1, 8),
    (3, 9, 4),
    (3, 4, 2),
    (3, 2, 6),
    (3, 6, 8),
    (3, 8, 9),
    (4, 9, 5),
    (2, 4, 11),
    (6, 2, 10),
    (8, 6, 7),
    (9, 8, 1),
)


def box(extents) -> tuple[np.ndarray, np.ndarray]:
    """An axis-aligned box centred at the origin, edge lengths ``extents`` (3,):
    8 vertices, 12 faces (trimesh.creation.box)."""
    positions = np.array(_BOX_VERTICES, np.float64)
    positions -= 0.5
    positions *= np.asarray(extents, np.float64)
    return positions, np.array(_BOX_FACES, np.int64)


def _subdivide(positions: np.ndarray, faces: np.ndarray):
    """Split every triangle into four at its edge midpoints (trimesh.remesh.subdivide):
    the midpoints are appended in the order of their edges sorted by (larger index,
    smaller index); face ``(a, b, c)`` with midpoints ``ab, bc, ca`` becomes
    ``(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)``."""
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape((-1, 2)), axis=1)
    # trimesh hashes an edge to lo + (hi << 32) (as uint64, both offset by 2**31) and
    # sorts the hashes: the same order as this key.
    key = edges[:, 0] + (edges[:, 1] << 32)
    _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    mid = positions[edges[first]].mean(axis=1)
    mid_idx = inverse.reshape((-1, 3)) + len(positions)
    f = np.column_stack(
        [
            faces[:, 0],
            mid_idx[:, 0],
            mid_idx[:, 2],
            mid_idx[:, 0],
            faces[:, 1],
            mid_idx[:, 1],
            mid_idx[:, 2],
            mid_idx[:, 1],
            faces[:, 2],
            mid_idx[:, 0],
            mid_idx[:, 1],
            mid_idx[:, 2],
        ]
    ).reshape((-1, 3))
    return np.vstack((positions, mid)), f


def _to_radius(positions: np.ndarray, radius: float) -> None:
    """Move every vertex along its direction onto the sphere of ``radius`` (in place,
    with trimesh's arithmetic)."""
    scalar = np.sqrt(np.dot(positions**2, [1, 1, 1]))
    unit = positions / scalar.reshape((-1, 1))
    positions += unit * (radius - scalar).reshape((-1, 1))


def icosphere(subdivisions: int, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """An icosahedron subdivided ``subdivisions`` times, each time projected onto the
    sphere of ``radius``: ``10 * 4**s + 2`` vertices, ``20 * 4**s`` faces
    (trimesh.creation.icosphere)."""
    radius = float(radius)
    positions = np.array(_ICOSAHEDRON_VERTICES, np.float64)
    faces = np.array(_ICOSAHEDRON_FACES, np.int64)
    for _ in range(int(subdivisions)):
        positions, faces = _subdivide(positions, faces)
        _to_radius(positions, radius)
    if int(subdivisions) <= 0:
        _to_radius(positions, radius)
    return positions, faces


def _unique_rows_ordered(keys: np.ndarray):
    """Rows of int64 ``keys`` [n, k] grouped by equality, in order of first
    occurrence: ``(first, inverse)`` with ``keys[first]`` the distinct rows and
    ``keys[first][inverse] == keys`` (trimesh.grouping.unique_rows, keep_order)."""
    order = np.lexsort(keys.T[::-1])  # stable: a group's first row comes first
    sk = keys[order]
    new = np.ones(len(sk), bool)
    new[1:] = (sk[1:] != sk[:-1]).any(axis=1)
    group = np.cumsum(new) - 1
    group_first = order[new]
    rank = np.argsort(group_first, kind="stable")
    new_index = np.empty(len(rank), np.int64)
    new_index[rank] = np.arange(len(rank))
    inverse = np.empty(len(sk), np.int64)
    inverse[order] = new_index[group]
    return group_first[rank], inverse


def _merge_vertices(positions: np.ndarray, faces: np.ndarray, unit: float = 1.0):
    """Merge vertices equal to ``MERGE_DIGITS`` decimals of ``unit`` and drop
    unreferenced ones, keeping first occurrences in order (what ``trimesh.Trimesh(...)``
    does with its default ``process=True``, for ``unit`` 1; without faces, every vertex
    counts as referenced)."""
    referenced = np.zeros(len(positions), bool)
    referenced[faces] = True
    if len(faces) == 0:
        referenced[:] = True
    with np.errstate(invalid="ignore"):
        keys = (positions / unit * (10**MERGE_DIGITS)).round().astype(np.int64)
    first, inv = _unique_rows_ordered(keys[referenced])
    inverse = np.zeros(len(positions), np.int64)
    inverse[referenced] = inv
    keep = np.nonzero(referenced)[0][first]
    return positions[keep], inverse[faces.reshape(-1)].reshape((-1, 3))


def _revolve(linestring, sections: int) -> tuple[np.ndarray, np.ndarray]:
    """Revolve a 2D polyline ``(r, z)`` [per, 2] a full turn about the z axis in
    ``sections`` slices (trimesh.creation.revolve, then merged as trimesh's
    constructor merges): counter-clockwise seen from +z, so a polyline running
    upwards at positive r gives outward faces."""
    linestring = np.asanyarray(linestring, dtype=np.float64)
    # trimesh's tolerances are absolute: from unit size to 1e10 they are used as they
    # are, outside that range relative to the size (module docstring).
    size = float(np.abs(linestring).max())
    unit = size if size < 1.0 or size > 1e10 else 1.0
    theta = np.linspace(0, np.pi * 2.0, sections + 1)
    points = np.column_stack((np.cos(theta), np.sin(theta)))
    per = len(linestring)
    radius, height = linestring[:, 0], linestring[:, 1]
    positions = np.column_stack(
        (
            np.tile(points, (1, per)).reshape((-1, 2))
            * np.tile(radius, len(points)).reshape((-1, 1)),
            np.tile(height, len(points)),
        )
    )
    positions = positions[:-per]  # the last slice repeats the first
    slices = len(theta) - 1
    # Two triangles per segment of the polyline and slice, less those of zero area
    # (where the polyline touches the axis).
    quad = np.array([0, per, 1, 1, per, per + 1])
    single = np.tile(quad, per - 1).reshape((-1, 3))
    single += np.tile(np.arange(per - 1), (2, 1)).T.reshape((-1, 1))
    tri = positions[single]
    v = tri[:, 1:, :] - tri[:, :2, :]
    cross = np.cross(v[:, 0], v[:, 1])
    single = single[np.sqrt((cross**2).sum(axis=1)) / 2.0 > MERGE_TOL * unit * unit]
    offset = np.tile(np.arange(slices) * per, (len(single), 1)).T.reshape((-1, 1))
    stacked = np.tile(single.ravel(), slices).reshape((-1, 3))
    faces = (stacked + offset) % len(positions)
    return _merge_vertices(positions, faces, unit)


def uv_sphere(radius: float, rings: int, segments: int):
    """A latitude-longitude sphere (trimesh.creation.uv_sphere with ``count = [rings
    + 1, segments + 1]``): trimesh rounds both counts up to even and doubles the
    longitudes, so there are ``rings + 1`` (or ``+ 2``) latitude lines and
    ``2 * (segments + 1)`` (or ``+ 2``) slices; one vertex at each pole."""
    count = np.array([rings + 1, segments + 1], dtype=np.int64)
    count += np.mod(count, 2)
    count[1] *= 2
    theta = np.linspace(0.0, np.pi, num=count[0])
    linestring = np.column_stack((np.sin(theta), -np.cos(theta))) * radius
    return _revolve(linestring, count[1])


def torus(
    major_radius: float, minor_radius: float, major_sections: int, minor_sections: int
):
    """A torus about the z axis (trimesh.creation.torus): ``major_sections *
    minor_sections`` vertices and twice as many faces."""
    phi = np.linspace(0, 2 * np.pi, minor_sections + 1, endpoint=True)
    linestring = np.column_stack(
        (minor_radius * np.cos(phi), minor_radius * np.sin(phi))
    ) + [major_radius, 0]
    return _revolve(linestring, major_sections)


def cylinder(radius: float, height: float, sections: int):
    """A capped cylinder along z centred at the origin (trimesh.creation.cylinder):
    ``2 * sections + 2`` vertices (the caps' centres included), ``4 * sections``
    faces."""
    half = abs(float(height)) / 2.0
    return _revolve([[0, -half], [radius, -half], [radius, half], [0, half]], sections)


def plane(size, n: int):
    """A grid of ``n x n`` quads in the z = 0 plane, ``size`` (2,) wide, facing +z:
    ``(positions, faces, normals)``."""
    xs = np.linspace(-size[0] / 2, size[0] / 2, n + 1)
    ys = np.linspace(-size[1] / 2, size[1] / 2, n + 1)
    gx, gy = np.meshgrid(xs, ys)
    pos = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=1)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    v00 = (i * (n + 1) + j).ravel()
    v01, v10, v11 = v00 + 1, v00 + n + 1, v00 + n + 2
    faces = np.concatenate([np.stack([v00, v01, v11], 1), np.stack([v00, v11, v10], 1)])
    return pos, faces.astype(np.int64), np.tile([0.0, 0.0, 1.0], (len(pos), 1))


#: Each primitive's parameters: name -> (default, kind, lowest, highest). ``kind`` is
#: ``int``, ``num`` (a positive number), ``vec`` (three positive numbers, or one) or
#: ``vec2`` (two, or one); ``highest`` bounds the integers (None: no bound). The one
#: table of defaults: scene validation fills them in and checks the ranges, and
#: :func:`build` and :func:`triangle_count` read them for what a spec leaves out.
PARAMS: dict[str, dict[str, tuple]] = {
    "icosphere": {"subdivisions": (2, "int", 0, 8), "radius": (1.0, "num", 0, None)},
    "uv_sphere": {
        "segments": (32, "int", 3, 4096),
        "rings": (16, "int", 2, 4096),
        "radius": (1.0, "num", 0, None),
    },
    "torus": {
        "major_radius": (1.0, "num", 0, None),
        "minor_radius": (0.35, "num", 0, None),
        "major_sections": (48, "int", 3, 8192),
        "minor_sections": (24, "int", 3, 8192),
    },
    "box": {"extents": ((2.0, 2.0, 2.0), "vec", 0, None)},
    "cylinder": {
        "radius": (1.0, "num", 0, None),
        "height": (2.0, "num", 0, None),
        "sections": (16, "int", 3, 8192),
    },
    "plane": {
        "size": ((2.0, 2.0), "vec2", 0, None),
        "subdivisions": (1, "int", 1, 4096),
    },
}


def with_defaults(kind: str, params: dict) -> dict:
    """``params`` of primitive ``kind`` with every missing one at its default."""
    return {k: params.get(k, spec[0]) for k, spec in PARAMS[kind].items()}


def triangle_count(kind: str, params: dict) -> int:
    """Triangles of primitive ``kind`` from its parameters, before building it
    (missing ones at their defaults)."""
    g = with_defaults(kind, params).get
    if kind == "icosphere":
        return 20 * 4 ** int(g("subdivisions"))
    if kind == "uv_sphere":  # trimesh's revolve: exact for even segments, else above
        return 4 * int(g("rings")) * (int(g("segments")) + 2)
    if kind == "torus":
        return 2 * int(g("major_sections")) * int(g("minor_sections"))
    if kind == "cylinder":
        return 4 * int(g("sections"))
    if kind == "plane":
        return 2 * int(g("subdivisions")) ** 2
    return 12  # box


def build(kind: str, params: dict):
    """Primitive ``kind`` from its parameters (missing ones at their defaults):
    ``(positions, faces, normals)``, normals None except for the plane's."""
    g = with_defaults(kind, params).get
    if kind == "icosphere":
        return (*icosphere(g("subdivisions"), g("radius")), None)
    if kind == "uv_sphere":
        return (*uv_sphere(g("radius"), g("rings"), g("segments")), None)
    if kind == "torus":
        p, f = torus(
            g("major_radius"),
            g("minor_radius"),
            g("major_sections"),
            g("minor_sections"),
        )
        return p, f, None
    if kind == "box":
        return (*box(g("extents")), None)
    if kind == "cylinder":
        return (*cylinder(g("radius"), g("height"), g("sections")), None)
    if kind == "plane":
        return plane(g("size"), g("subdivisions"))
    raise ValueError(f"unknown primitive {kind!r}")
