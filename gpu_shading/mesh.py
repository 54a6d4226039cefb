"""Meshes: loading (mesh files, inline triangles, primitives), vertex normals, crease
splitting, and the world-space draw data every backend renders.

Vertex normals (lecture 6.4) are weighted averages of the adjacent face normals,
normalised: ``N_v = normalize(sum_f w_f N_f)`` with ``w_f`` = 1 (``uniform``), the face
area (``area``) or the face's interior angle at the vertex (``angle``). With a crease
angle below 180 degrees, a corner only averages the faces whose normals lie within that
angle of its own face's normal, and vertices are split where corners disagree, so
feature lines keep distinct normals on either side.
"""

from __future__ import annotations

import dataclasses
import stat
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import meshfiles, primitives
from .errors import FileFeatureWarning, MeshError, short_repr
from .limits import GPU_MAX, check_clip_precision, check_triangles
from .meshfiles.gltf import read_gltf
from .meshfiles.obj import read_obj
from .meshfiles.ply import read_ply
from .scene import FileMaterials, Material, MeshSpec, Object, Scene, VertexColors

#: A normal shorter than this is treated as undefined (zero).
NORMAL_EPS = 1e-20
#: Corner pairs per chunk of crease splitting (bounds its memory to ~100 MB).
PAIR_CHUNK = 1 << 21
#: Corner pairs crease splitting may examine (under a minute on a 2-core machine
#: (docs/performance.md, "Figures behind the code")); the vertices whose faces all lie
#: within half the crease angle of each other need none.
MAX_CREASE_PAIRS = 50_000_000


@dataclass(frozen=True)
class MeshData:
    """Model-space triangles, and what a mesh file says about them.

    positions: float64 [n_vertices, 3]; faces: int64 [n_faces, 3];
    normals, colors: float64 [n_vertices, 3] or None; face_colors: float64
    [n_faces, 3] or None (colours in [0, 1]); face_material: int64 [n_faces] or None,
    an index into ``file_materials`` (-1: the file gives that face none);
    file_materials: the file's :class:`~gpu_shading.meshfiles.FileMaterial` s;
    lights: the file's lights (its world space); has_normals: the file gives a
    normal at every corner; notes and ignored: what was taken from the file and what
    is not simulated, in words (``--explain``, ``gpu-shading info``).
    """

    positions: np.ndarray
    faces: np.ndarray
    normals: np.ndarray | None = None
    colors: np.ndarray | None = None
    face_colors: np.ndarray | None = None
    face_material: np.ndarray | None = None
    file_materials: tuple = ()
    lights: tuple = ()
    has_normals: bool = False
    notes: tuple[str, ...] = ()
    ignored: tuple[str, ...] = ()
    _cache: dict = field(default_factory=dict, compare=False, repr=False)

    def face_geometry(self) -> tuple[np.ndarray, np.ndarray]:
        """(unit face normals float64 [M, 3], face areas float64 [M]) in model
        space, computed once per loaded mesh and shared by the normals, the
        inside-out check and the draw data: each is a gather of every face's three
        vertices, the costliest pass over a large mesh (its vertices are far apart in
        memory). The areas, not the cross products, are kept: a third of the memory
        (the cross product is ``2 area N``)."""
        if "faces" not in self._cache:
            self._cache["faces"] = face_geometry(self.positions, self.faces)
        return self._cache["faces"]

    def used_columns(self) -> np.ndarray:
        """The positions of the vertices a face uses, by component: float64
        [3, n_used], contiguous, in vertex order
        (framing, the inside-out check's box). Sums over points run 10x as fast on
        planes as on [n, 3] rows (docs/performance.md, "Figures behind the code").
        Not kept: framing needs it once."""
        used = np.zeros(len(self.positions), bool)
        used[self.faces.ravel()] = True  # a mask, not np.unique: no sort
        planes = np.ascontiguousarray(self.positions.T)
        # np.compress keeps the planes contiguous (a[:, mask] is column-major: its
        # sums over points then run at a thirtieth of the speed).
        return planes if used.all() else np.compress(used, planes, axis=1)

    @property
    def has_colors(self) -> bool:
        """Whether the mesh has vertex or face colours (``vertex_colors = "auto"``
        uses them)."""
        return self.colors is not None or self.face_colors is not None


@dataclass(frozen=True)
class DrawData:
    """All objects of a scene in world space, concatenated. Shared input of every
    backend (the oracle in float64; the GPU backends cast to float32).

    positions: float64 [N, 3]; normals: float64 [N, 3] (unit, or zero where undefined);
    colors: float64 [N, 3] (vertex colours, ones when the mesh has none);
    vertex_material: int32 [N]; faces: int64 [M, 3] (global vertex indices);
    face_material: int32 [M]; face_normals: float64 [M, 3] (unit geometric normals from
    the winding, zero for degenerate faces; kept by :func:`prepare` for a shading per
    face, else computed on first use: 107 MB at 4.4M triangles that a smooth render's
    peak does without); materials: every material a face uses,
    object by object (a file's own included), with ``vertex_colors`` resolved to a
    bool; a vertex belongs to one material (vertices shared by faces of several are
    split), so per-vertex (Gouraud) shading knows which to use.

    slots: per object, the material slots its faces index (what
    :func:`draw_materials` turns into ``materials`` for a scene whose materials
    changed, without preparing the mesh again); geometry: a token shared by every
    copy of this draw that differs only in ``materials`` (the GPU backends key their
    geometry buffers on it).
    """

    positions: np.ndarray
    normals: np.ndarray
    colors: np.ndarray
    vertex_material: np.ndarray
    faces: np.ndarray
    face_material: np.ndarray
    materials: tuple[Material, ...]
    slots: tuple = ()
    geometry: object = field(default_factory=object, compare=False, repr=False)
    # Arrays derived from the geometry ("face_normals": as prepare kept them, else
    # computed on first use); copies made by dataclasses.replace share it.
    _cache: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def n_faces(self) -> int:
        return int(self.faces.shape[0])

    @property
    def face_normals(self) -> np.ndarray:
        """Unit geometric face normals, float64 [M, 3] (:func:`face_geometry`)."""
        if "face_normals" not in self._cache:
            self._cache["face_normals"] = face_geometry(self.positions, self.faces)[0]
        return self._cache["face_normals"]


def _row_norms(v: np.ndarray) -> np.ndarray:
    """Lengths of [..., 3] rows: the bits of ``np.linalg.norm(v, axis=-1)`` (the
    squares summed in order), four times as fast on [n, 3] rows."""
    return np.sqrt(_dot(v, v))


def _normalize_rows(v: np.ndarray) -> np.ndarray:
    """[..., 3] rows made unit; zero where a row's length is at most NORMAL_EPS."""
    n = _row_norms(v)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = v / n[..., None]
    out[~(n > NORMAL_EPS)] = 0.0
    return out


def _rows(a: np.ndarray, index: np.ndarray) -> np.ndarray:
    """``a[index]`` for an [n, k] array: ``np.take`` copies whole rows, 3x as fast
    as fancy indexing for 1.1M [n, 3] rows (docs/performance.md, "Figures behind the
    code"); the same values."""
    return np.take(a, index, axis=0)


def row_box(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(the smallest, the largest value of each column) of [n, k] rows, n > 0: the
    values of ``p.min(axis=0)``, ``p.max(axis=0)``, which run row by row over k
    values at a time (44 ms for 650k [n, 3] rows); here over blocks of 16 rows seen
    as one row of 16 k values (4 ms), then the rows left over."""
    n, k = p.shape
    whole = n - n % 16
    lo, hi = (
        p[whole:].min(axis=0, initial=np.inf),
        p[whole:].max(axis=0, initial=-np.inf),
    )
    if whole:
        blocks = np.ascontiguousarray(p[:whole]).reshape(-1, 16 * k)
        lo = np.minimum(lo, blocks.min(axis=0).reshape(16, k).min(axis=0))
        hi = np.maximum(hi, blocks.max(axis=0).reshape(16, k).max(axis=0))
    return lo, hi


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` of [n, 3] rows by components: the same products and differences,
    so the same bits, without its axis shuffling (docs/performance.md, "Figures
    behind the code")."""
    out = np.empty(a.shape, np.result_type(a, b))
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def face_normals(positions: np.ndarray, faces: np.ndarray):
    """Unit face normals ``float64 [M, 3]`` (zero for degenerate faces) and the
    unnormalised cross products (length = twice the area)."""
    if len(faces) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3))
    p0, p1, p2 = (_rows(positions, faces[:, k]) for k in range(3))
    cross = _cross(p1 - p0, p2 - p0)
    return _normalize_rows(cross), cross


def face_areas(cross: np.ndarray) -> np.ndarray:
    """Face areas float64 [M] from the cross products of their edges."""
    return _row_norms(cross) * 0.5


FACE_BLOCK = 1 << 16
"""Faces per block in the passes that gather every face's vertices
(:func:`face_geometry`, the crease test, the signed volume): a block's temporaries
(1.5 MB each) are reused from the allocator where the whole mesh's would be new
memory, touched page by page -- twice as fast at 4.4M triangles, the same bits
(docs/performance.md, "Figures behind the code")."""


def face_geometry(positions: np.ndarray, faces: np.ndarray):
    """(unit face normals float64 [M, 3], face areas float64 [M]): the bits of
    :func:`face_normals` and :func:`face_areas` (every step works row by row),
    computed :data:`FACE_BLOCK` faces at a time."""
    m = len(faces)
    fn, area = np.empty((m, 3)), np.empty(m)
    for s in range(0, m, FACE_BLOCK):
        e = s + FACE_BLOCK
        fn[s:e], cross = face_normals(positions, faces[s:e])
        area[s:e] = face_areas(cross)
    return fn, area


def _corner_angles(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Interior angle of each face at each of its corners: float64 [M, 3]."""
    p = _rows(positions, faces)
    out = np.zeros(faces.shape)
    for k in range(3):
        a = _normalize_rows(p[:, (k + 1) % 3] - p[:, k])
        b = _normalize_rows(p[:, (k + 2) % 3] - p[:, k])
        out[:, k] = np.arccos(np.clip(np.sum(a * b, axis=1), -1.0, 1.0))
    return out


def _vertex_sums(corner_vertex, fn, face_w, corner_w, n_v):
    """Per-vertex sums of each corner's face normal (``fn`` [M, 3], a face per three
    corners) times its weight -- its face's (``face_w`` [M]), its own (``corner_w``
    [3M]), or 1 where both are None -- in corner order, as ``np.add.at`` forms them
    (so the same bits), one component at a time (no [3M, 3] array). A face's weight
    multiplies its normal once, before the three corners repeat the product: the
    same product per corner as repeating both (docs/performance.md, "Figures behind
    the code")."""
    out = np.empty((n_v, 3))
    for k in range(3):
        w = np.repeat(fn[:, k] if face_w is None else fn[:, k] * face_w, 3)
        if corner_w is not None:
            w *= corner_w
        out[:, k] = np.bincount(corner_vertex, w, minlength=n_v)
    return out


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row dot products of [..., 3] arrays, by components (the same bits on every
    CPU: no reduction whose order depends on its vector width)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def _crease_sums(f: np.ndarray, w: np.ndarray | None, cos_crease: float) -> np.ndarray:
    """Per corner of ``n`` vertices of degree ``d`` (``f``: the corners' face normals
    by component, [3, n, d], corners ascending; ``w``: their weights [n, d] or None
    for 1): the sum over the vertex's corners g, ascending, of ``N_g w_g`` where N_g
    lies within the crease of the corner's own normal (itself always), term by term
    from 0; by component, [3, n, d] (contiguous planes: 3x as fast as [n, d, 3]
    rows)."""
    acc = np.zeros(f.shape)
    lim = cos_crease - 1e-12
    for g in range(f.shape[2]):
        fg = f[:, :, g, None]  # [3, n, 1]
        keep = _dot3(f, fg) >= lim  # [n, d]: corner c against g
        keep[:, g] = True
        wg = keep if w is None else keep * w[:, g, None]
        for k in range(3):
            acc[k] += fg[k] * wg
    return acc


def _dot3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """:func:`_dot` of arrays by component ([3, ...]): the same products and sums."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def vertex_normals(
    positions: np.ndarray,
    faces: np.ndarray,
    weighting: str = "area",
    crease_deg: float = 180.0,
    where: str = "mesh",
    geometry: tuple | None = None,
):
    """Vertex normals by weighted averaging, with optional crease splitting.

    Returns ``(positions, faces, normals, source_vertex)``: when a crease splits
    vertices, new vertices are appended and ``source_vertex`` (int64 [n_out]) maps each
    output vertex to its input vertex (use it to carry colours along).
    A vertex whose adjacent normals cancel takes its corner's face normal.

    Corner c is corner ``c % 3`` of face ``c // 3``; arrays per corner are kept to
    what the crease test needs, so memory stays near that of the mesh itself.
    ``geometry``: (unit face normals, face areas) of these positions and faces, if
    at hand (:meth:`MeshData.face_geometry`).
    """
    n_v = len(positions)
    if geometry is None:
        geometry = face_geometry(positions, faces)
    fn, area = geometry
    face_w = area if weighting == "area" else None  # else 1, or the corner's angle
    corner_w = (
        _corner_angles(positions, faces).ravel() if weighting == "angle" else None
    )
    corner_vertex = faces.ravel()
    vnorm = _normalize_rows(_vertex_sums(corner_vertex, fn, face_w, corner_w, n_v))

    if crease_deg >= 180.0 or len(faces) == 0:
        normals = vnorm
        # Adjacent normals cancelled (or only degenerate faces): use a face normal.
        bad = _dot(normals, normals) == 0
        if bad.any():
            fallback = np.zeros((n_v, 3))
            first = np.full(n_v, -1)
            first[corner_vertex[::-1]] = np.arange(len(corner_vertex))[::-1]
            fallback[bad] = fn[first[bad] // 3]  # the vertex's first corner's face
            normals[bad] = fallback[bad]
        return positions, faces, normals, np.arange(n_v)

    # Per-corner averaging: corner c = (face f, vertex v) sums the faces g around v
    # whose normal is within the crease angle of N_f.
    #
    # Fast path: where every face normal around a vertex lies within half the crease
    # angle of one direction (the vertex's own normal is taken: any direction would
    # do, this one is at hand), any two lie within the crease angle, so each corner
    # there sums all of the vertex's faces -- the plain vertex sum, formed in the
    # same order (ascending corner) and so bit-identical -- and the vertex stays one
    # vertex. Only the other ("slow") vertices are split, their corners paired and
    # merged (a cylinder cap's centre, degree = sections, would otherwise need
    # degree^2 pairs; a smooth scan has few). Which vertices take the fast path
    # changes the time, never the result.
    cos_crease = np.cos(np.radians(crease_deg))
    cos_half = np.cos(np.radians(crease_deg / 2.0))
    far = np.empty(faces.shape, bool)  # a corner's face beyond half the angle
    for s in range(0, len(faces), FACE_BLOCK):  # a block's gathers at a time
        e = s + FACE_BLOCK
        for k in range(3):
            n_k = _rows(vnorm, faces[s:e, k])
            far[s:e, k] = ~(_dot(fn[s:e], n_k) >= cos_half + 1e-12)
    degree = np.bincount(corner_vertex, minlength=n_v)
    slow_v = np.zeros(n_v, bool)  # a vertex with a far corner
    slow_v[corner_vertex[far.ravel()]] = True
    del far
    # Only the slow vertices' corners are split: a vertex whose sum vanishes is slow
    # (no corner's face lies near a zero direction), and its corners take their
    # faces' normals below, as the per-corner rule gives them.
    slow_c = np.flatnonzero(slow_v[corner_vertex])  # their corners, ascending
    sv = corner_vertex[slow_c]
    perm = np.argsort(sv, kind="stable")
    order = slow_c[perm]  # grouped by vertex, ascending corners within a vertex
    del slow_c
    sv = sv[perm]
    del perm
    d_slow = degree[sv]  # per corner in that order: its vertex's degree
    n_pairs = int(d_slow.sum())
    if n_pairs > MAX_CREASE_PAIRS:
        v = int(sv[np.argmax(d_slow)])
        raise MeshError(
            f"{where}: crease splitting at crease_deg = {crease_deg:g} needs "
            f"{n_pairs:,} face pairs (vertex {v} joins {int(d_slow.max()):,} "
            f"faces); the limit is {MAX_CREASE_PAIRS:,} "
            "(gpu_shading.mesh.MAX_CREASE_PAIRS): use crease_deg = 180 or a "
            "coarser mesh"
        )
    order_f = order // 3  # the corners' faces
    fo = np.ascontiguousarray(_rows(fn, order_f).T)  # [3, corners], vertex order
    if corner_w is not None:
        wo = corner_w[order]
    else:
        wo = None if face_w is None else face_w[order_f]
    del order_f
    # The slow vertices taken by degree d as [vertices, d] tables of their corners
    # (ascending), in chunks of whole vertices that bound memory; a table per
    # degree, not a pair list: no index arithmetic per pair (docs/performance.md,
    # "Figures behind the code"). Per vertex: its corners' normals
    # (:func:`_crease_sums`, normalised; one that vanishes takes its face's normal),
    # merged where they agree to ~1e-9 -- integer keys, sorted per vertex with a
    # stable lexsort: the same groups, order and first corners as np.unique(axis=0)
    # on the float rows -- into the vertex's output vertices, in key order, each
    # with the normal of its first corner.
    first_o = np.flatnonzero(np.r_[True, sv[1:] != sv[:-1]]) if len(sv) else sv
    slow_list = sv[first_o]  # the slow vertices, ascending
    deg_o = d_slow[first_o]  # and their degrees
    del d_slow
    rank_o = np.empty(len(order), np.int64)  # per corner: its output vertex's rank
    n_groups = np.empty(len(first_o), np.int64)  # per slow vertex: output vertices
    group_rows, group_normals = [], []  # (slow vertex index, rank), normal
    for d in np.flatnonzero(np.bincount(deg_o)).tolist() if len(deg_o) else []:
        which = np.flatnonzero(deg_o == d)
        rows = max(1, PAIR_CHUNK // (d * d))
        for r0 in range(0, len(which), rows):
            sel = which[r0 : r0 + rows]
            idx = first_o[sel, None] + np.arange(d)  # [n, d] into order
            w = None if wo is None else wo[idx]
            acc = _crease_sums(fo[:, idx], w, cos_crease)  # [3, n, d]
            length = np.sqrt(_dot3(acc, acc))
            with np.errstate(invalid="ignore", divide="ignore"):
                acc /= length
            bad = ~(length > NORMAL_EPS)  # vanished: the corner's face normal
            if bad.any():
                acc[:, bad] = fn[order[idx][bad] // 3].T
            q = np.round(acc * 1e9).astype(np.int64)
            s = np.lexsort((q[2], q[1], q[0]), axis=-1)
            new = np.zeros(s.shape, bool)  # a sorted corner starts a group
            new[:, 0] = True
            for k in range(3):
                qs = np.take_along_axis(q[k], s, axis=1)
                new[:, 1:] |= qs[:, 1:] != qs[:, :-1]
            g_sorted = np.cumsum(new, axis=1) - 1
            rank = np.empty_like(s)
            np.put_along_axis(rank, s, g_sorted, axis=1)
            rank_o[idx] = rank
            n_groups[sel] = g_sorted[:, -1] + 1
            r, j = np.nonzero(new)  # row-major: by vertex, then by rank
            group_rows.append((sel[r], g_sorted[r, j]))
            group_normals.append(acc[:, r, s[r, j]].T)
    # Output vertices in vertex order, a split vertex's in key order.
    groups = (degree > 0).astype(np.int64)
    groups[slow_list] = n_groups
    out_start = np.cumsum(groups) - groups
    corner_out = out_start[corner_vertex]  # fast corners: their vertex's only one
    corner_out[order] += rank_o
    source_vertex = np.repeat(np.arange(n_v), groups)
    normals = _rows(vnorm, source_vertex)
    for (g_v, g_rank), g_n in zip(group_rows, group_normals, strict=True):
        normals[out_start[slow_list[g_v]] + g_rank] = g_n
    return (
        _rows(positions, source_vertex),
        corner_out.reshape(-1, 3),
        normals,
        source_vertex,
    )


# ------------------------------------------------------------------------ loading


def _primitive(spec: MeshSpec) -> MeshData:
    """A primitive built in numpy (:mod:`.primitives`: trimesh's meshes, without
    importing trimesh); parameters the spec leaves out take their defaults."""
    try:
        p, f, n = primitives.build(spec.kind, dict(spec.params))
    except ValueError:  # not a primitive: validation names the kind
        raise MeshError(f"unknown primitive {spec.kind!r}") from None
    return MeshData(p, f, n)


#: Largest mesh file read (bytes).
MAX_MESH_BYTES = 2 << 30


def _mesh_path(spec: MeshSpec, base_dir: str, where: str) -> Path:
    """The mesh file's path, checked to be a readable regular file."""
    raw = spec.get("file")
    path = Path(raw)
    if not path.is_absolute():
        path = Path(base_dir) / path
    shown = short_repr(str(path), 100)
    try:
        st = path.stat()
    except FileNotFoundError:
        raise MeshError(f"{where}.mesh.file = {shown}: no such file") from None
    except (OSError, ValueError) as exc:  # name too long, NUL byte, not a directory
        why = getattr(exc, "strerror", None) or str(exc)
        raise MeshError(
            f"{where}.mesh.file = {shown}: cannot open it ({why})"
        ) from None
    if not stat.S_ISREG(st.st_mode):
        raise MeshError(f"{where}.mesh.file = {shown}: not a regular file")
    if st.st_size > MAX_MESH_BYTES:
        raise MeshError(
            f"{where}.mesh.file = {shown}: {st.st_size:,} bytes; mesh files are "
            f"limited to {MAX_MESH_BYTES:,} bytes"
        )
    return path


#: Files read recently: (path, size, mtime, with_normals) -> MeshData. Framing, the
#: feature key and the backends each load a scene's meshes; a file is read once (and
#: its ignored features warned once) while it is unchanged.
_FILE_CACHE: dict = {}
#: Files kept in :data:`_FILE_CACHE`.
FILE_CACHE_SIZE = 4
#: (file, warning) pairs already warned: a file read again (with and without its
#: normals, or after it left the cache) does not warn again while unchanged.
_WARNED: set = set()


def _load_file(
    spec: MeshSpec, base_dir: str, where: str, with_normals: bool = False
) -> MeshData:
    """Read a mesh file: OBJ (+ MTL), PLY and glTF / GLB with :mod:`.meshfiles`, the
    rest with trimesh. A file that yields no faces, or only zero-area ones, is an
    error naming what was found. Every feature the file uses that is not simulated
    warns once (:class:`~gpu_shading.errors.FileFeatureWarning`)."""
    path = _mesh_path(spec, base_dir, where)
    label = f"{where}.mesh.file = {short_repr(str(path), 100)}"
    st = path.stat()
    key = (str(path.resolve()), st.st_size, st.st_mtime_ns, with_normals)
    if key in _FILE_CACHE:
        _FILE_CACHE[key] = _FILE_CACHE.pop(key)  # most recently used last
        return _FILE_CACHE[key]
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise MeshError(f"{label}: cannot read it ({exc.strerror or exc})") from None
    fm = read_file(path, data, label, with_normals)
    check_triangles(len(fm.faces), label, "the file")
    if len(fm.faces) == 0:
        raise MeshError(f"{label}: {fm.found}: no triangles to draw")
    m = MeshData(
        fm.positions,
        fm.faces,
        fm.normals,
        fm.colors,
        face_colors=fm.face_colors,
        face_material=fm.face_material,
        file_materials=fm.materials,
        lights=fm.lights,
        has_normals=fm.has_normals,
        notes=fm.notes,
        ignored=fm.ignored,
    )
    _check_faces(m, label)
    if not _some_face_has_area(m.positions, m.faces):
        raise MeshError(
            f"{label}: {fm.found}: every face has zero area (e.g. faces[0] = "
            f"{m.faces[0].tolist()}), nothing to draw"
        )
    for line in fm.ignored:
        if (key[:3], line) not in _WARNED:
            _WARNED.add((key[:3], line))
            warnings.warn(FileFeatureWarning(line), stacklevel=2)
    for a in (m.positions, m.faces, m.normals, m.colors, m.face_colors):
        if a is not None:
            a.setflags(write=False)  # shared by every load of the file
    _FILE_CACHE[key] = m
    while len(_FILE_CACHE) > FILE_CACHE_SIZE:
        del _FILE_CACHE[next(iter(_FILE_CACHE))]
    return m


def _some_face_has_area(positions: np.ndarray, faces: np.ndarray) -> bool:
    """Whether any face has a non-zero area (a coordinate that is not finite counted
    as 0): the first few thousand faces settle it for any real mesh; the others are
    looked at, a block at a time, only when those are all flat. Only the faces'
    corners are gathered (a finite copy of every position took 0.2 s at 4.4M)."""
    ends = [*range(4096, len(faces), FACE_BLOCK), len(faces)]
    for s, e in zip([0, *ends[:-1]], ends, strict=True):
        p = np.take(positions, faces[s:e], axis=0)  # [n, 3 corners, 3]
        p = np.where(np.isfinite(p), p, 0.0)
        cross = _cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        if (np.abs(cross) > 0).any():
            return True
    return False


def forget_files() -> None:
    """Forget the files read so far: the next load reads (and warns) again."""
    _FILE_CACHE.clear()
    _WARNED.clear()


def read_file(
    path: Path, data: bytes, label: str, with_normals: bool = False
) -> meshfiles.FileMesh:
    """A mesh file's contents (``data``) by its format: the suffix, or the magic
    bytes of PLY and GLB; ``label`` starts every error message."""
    suffix = path.suffix.lower()
    if suffix == ".obj":
        return read_obj(data, label, with_normals, path.parent)
    if suffix == ".ply" or data.startswith(b"ply"):
        return read_ply(data, label)
    if suffix in (".gltf", ".glb") or data.startswith(b"glTF"):
        return read_gltf(data, label, path.parent)
    return _trimesh_file(path, label)


def _trimesh_file(path: Path, label: str) -> meshfiles.FileMesh:
    """STL, OFF and the other formats trimesh reads: geometry, vertex normals and
    vertex colours."""
    import trimesh

    try:
        m = trimesh.load(str(path), force="mesh", process=False)
        pos = np.asarray(m.vertices, np.float64).reshape(-1, 3)
        faces = np.asarray(getattr(m, "faces", np.zeros((0, 3))), np.int64)
        faces = faces.reshape(-1, 3)
        normals = None
        if (
            "vertex_normals" in m._cache
            or getattr(m, "_vertex_normals", None) is not None
        ):
            normals = np.asarray(m.vertex_normals, np.float64)
        colors = None
        vis = getattr(m, "visual", None)
        if vis is not None and getattr(vis, "kind", None) == "vertex":
            colors = np.asarray(vis.vertex_colors, np.float64)[:, :3] / 255.0
    except MeshError:
        raise
    except Exception as exc:
        raise MeshError(
            f"{label}: trimesh cannot load it ({type(exc).__name__}: "
            f"{short_repr(str(exc), 160)})"
        ) from None
    found = f"{len(pos):,} vertices, {len(faces):,} faces"
    return meshfiles.FileMesh(
        pos,
        faces,
        normals,
        colors,
        found,
        notes=(f"{path.suffix.lstrip('.').upper() or 'mesh'} (trimesh): {found}",),
        has_normals=normals is not None,
    )


def _inline(spec: MeshSpec, where: str) -> MeshData:
    def arr(key, cols, dtype):
        raw = spec.get(key)
        if raw is None:
            return None
        try:
            a = np.array(raw, dtype=dtype)
        except (ValueError, TypeError, OverflowError):
            raise MeshError(
                f"{where}.mesh.{key}: must be a list of [{cols} numbers] rows"
            ) from None
        if a.size == 0:
            return a.reshape(0, cols)
        if a.ndim == 1 and a.size % cols == 0:
            a = a.reshape(-1, cols)
        if a.ndim != 2 or a.shape[1] != cols:
            raise MeshError(
                f"{where}.mesh.{key}: must have {cols} values per row, got "
                f"shape {a.shape}"
            )
        return a

    pos = arr("positions", 3, np.float64)
    idx = arr("indices", 3, np.float64)
    if idx is not None:
        # inf == round(inf): finiteness first, so no NaN or inf reaches the int cast.
        bad = ~np.isfinite(idx) | (idx != np.round(idx))
        if bad.any():
            i = int(np.argwhere(bad)[0][0])
            raise MeshError(
                f"{where}.mesh.indices[{i}] = {idx[i].tolist()}: not integers"
            )
    return MeshData(
        pos if pos is not None else np.zeros((0, 3)),
        (idx if idx is not None else np.zeros((0, 3))).astype(np.int64),
        arr("normals", 3, np.float64),
        arr("colors", 3, np.float64),
    )


def load_mesh(
    spec: MeshSpec,
    base_dir: str = ".",
    where: str = "mesh",
    with_normals: bool = False,
) -> MeshData:
    """Load an object's mesh and validate it (names the first bad index).

    ``with_normals``: the object uses the file's normals (``normals = "file"``); OBJ
    files then get one vertex per distinct (position, normal) pair.
    """
    if spec.kind == "file":
        m = _load_file(spec, base_dir, where, with_normals)
    elif spec.kind == "triangles":
        m = _inline(spec, where)
    else:
        m = _primitive(spec)
    if "cleaned" not in m._cache:  # a file read once is validated once
        m._cache["cleaned"] = _cleaned(m, where)
    cleaned = m._cache["cleaned"]
    return dataclasses.replace(m, **cleaned) if cleaned else m


def _check_faces(m: MeshData, where: str) -> None:
    n = len(m.positions)
    # Two reductions first: the masks below only where an index is out of range.
    if len(m.faces) and (m.faces.min() < 0 or m.faces.max() >= n):
        out = (m.faces < 0) | (m.faces >= n)
        f = int(np.argmax(out.any(axis=1)))
        raise MeshError(
            f"{where}: faces[{f}] = {m.faces[f].tolist()}: index out of "
            f"range for {n} vertices"
        )


def _cleaned(m: MeshData, where: str) -> dict:
    """Reject out-of-range indices, mis-sized attributes and NaN/Inf where a face
    uses it; returns the arrays to replace, by name: unused non-finite values
    replaced (positions by 0, normals by 0 = undefined, colours by 1), so no backend
    ever sees a NaN (:func:`load_mesh` applies them).

    Vertices that no face references are accepted whatever they hold: they are never
    drawn. Every other non-finite value names its first index.
    """
    n = len(m.positions)
    _check_faces(m, where)
    used = None  # which vertices a face uses: found only if a value is not finite
    cleaned = {}
    for name, fill in (("positions", 0.0), ("normals", 0.0), ("colors", 1.0)):
        a = getattr(m, name)
        if a is None:
            continue
        if len(a) != n:
            raise MeshError(f"{where}: {name} has {len(a)} rows for {n} vertices")
        finite = np.isfinite(a).all(axis=1)
        if finite.all():
            continue
        if used is None:
            used = np.zeros(n, bool)
            used[m.faces.ravel()] = True
        bad = used & ~finite
        if bad.any():
            i = int(np.argmax(bad))
            raise MeshError(f"{where}: {name}[{i}] = {a[i].tolist()}: not finite")
        cleaned[name] = np.where(used[:, None], a, fill)
    n_f = len(m.faces)
    if m.face_colors is not None:
        if len(m.face_colors) != n_f:
            raise MeshError(
                f"{where}: face_colors has {len(m.face_colors)} rows for {n_f} faces"
            )
        bad = ~np.isfinite(m.face_colors).all(axis=1)
        if bad.any():
            i = int(np.argmax(bad))
            raise MeshError(
                f"{where}: face_colors[{i}] = {m.face_colors[i].tolist()}: not finite"
            )
    if m.face_material is not None:
        k = len(m.file_materials)
        fmat = m.face_material
        if len(fmat) != n_f or (n_f and (fmat.min() < -1 or fmat.max() >= k)):
            raise MeshError(
                f"{where}: face_material must give each of the {n_f} faces an index "
                f"into its {k} materials, or -1"
            )
    return cleaned


def weld_vertices(positions: np.ndarray, faces: np.ndarray, tol: float = 0.0):
    """Merge duplicated vertices: ``(positions, faces, source_vertex)``.

    ``tol = 0``: vertices with equal coordinates merge (``-0.0 == 0.0``). ``tol > 0``:
    vertices closer than ``tol / 2`` in every coordinate always merge, and merging is
    transitive (a chain of close vertices becomes one). Each coordinate is cut into
    cells of size ``tol`` on two grids offset by ``tol / 2``; two values less than
    ``tol / 2`` apart share a cell on at least one of them, so the 8 combinations of
    the three axes' grids find every such pair. Labels (the smallest vertex index of
    a group) are propagated until no group changes. ``source_vertex`` int64 [n_out]
    maps each output vertex to the input vertex it keeps (positions, colours).
    """
    p = np.asarray(positions, np.float64) + 0.0  # -0.0 -> 0.0
    n = len(p)
    if n == 0:
        return p, faces, np.arange(0)
    if tol > 0 and np.max(np.abs(p)) / tol >= 2.0**52:
        tol = 0.0  # below the coordinates' float64 spacing: only equal ones can merge
    if tol <= 0:
        _, first, inv = np.unique(p, axis=0, return_index=True, return_inverse=True)
        label = first[inv.ravel()]
    else:
        cells = [
            np.floor(p / tol).astype(np.int64),
            np.floor(p / tol + 0.5).astype(np.int64),
        ]
        label = np.arange(n)
        changed = True
        while changed:
            changed = False
            for combo in range(8):
                key = np.stack([cells[(combo >> a) & 1][:, a] for a in range(3)], 1)
                _, inv = np.unique(key, axis=0, return_inverse=True)
                inv = inv.ravel()
                low = np.full(inv.max() + 1, n, np.int64)
                np.minimum.at(low, inv, label)
                new = np.minimum(label, low[inv])
                new = new[new]  # follow one level of relabelling
                if (new != label).any():
                    label, changed = new, True
    source_vertex, new_index = np.unique(label, return_inverse=True)
    return p[source_vertex], new_index.ravel()[faces], source_vertex


def _object_normals(m: MeshData, obj: Object, where: str = "mesh"):
    """Normals for one object; returns (positions, faces, normals, colours or None,
    whether the faces are the mesh's own, so its face geometry applies)."""
    colors = m.colors
    if obj.normals == "file":
        if m.normals is None:
            raise MeshError(
                f"{where}: normals = 'file' but the mesh has no vertex normals "
                "(OBJ 'vn', PLY nx/ny/nz, or an inline 'normals' list); use 'area', "
                "'angle' or 'uniform' to compute them"
            )
        n = _normalize_rows(m.normals)
        zero = _dot(n, n) == 0
        if zero.any():  # zero-length input normals: fall back to the computed ones
            _, _, computed, _ = vertex_normals(
                m.positions, m.faces, "area", geometry=m.face_geometry()
            )
            n[zero] = computed[zero]
        return m.positions, m.faces, n, colors, True
    positions, faces = m.positions, m.faces
    geometry = m.face_geometry()
    if obj.weld is not None:
        positions, faces, kept = weld_vertices(positions, faces, obj.weld)
        colors = None if colors is None else colors[kept]
        geometry = None
    pos, faces, n, src = vertex_normals(
        positions, faces, obj.normals, obj.crease_deg, where, geometry
    )
    return pos, faces, n, None if colors is None else colors[src], geometry is not None


def _check_world_range(pw: np.ndarray, faces: np.ndarray, where: str) -> None:
    """World-space coordinates must stay within float32 reach of the GPU backends
    (:data:`gpu_shading.limits.GPU_MAX`; squared distances must not overflow)."""
    if len(faces) == 0:
        return
    with np.errstate(over="ignore", invalid="ignore"):
        big = ~(np.abs(pw) <= GPU_MAX).all(axis=1)
    if not big.any():
        return
    # Only vertices a face uses count. A mask rather than np.setdiff1d: np.unique
    # without return_index imports numpy.ma, a visible part of a cold CLI render.
    used = np.zeros(len(pw), bool)
    used[faces.ravel()] = True
    big &= used
    if big.any():
        i = int(np.argmax(big))
        raise MeshError(
            f"{where}: vertex {i} at {pw[i].tolist()} (world space, after the "
            f"transform): beyond the float32 range the GPU backends compute in "
            f"(|x| <= {GPU_MAX:g})"
        )


def resolve_vertex_colors(m: Material, has_colors: bool) -> Material:
    """``m`` with ``vertex_colors = "auto"`` decided: whether the mesh has colours."""
    if m.vertex_colors == VertexColors.AUTO:
        return dataclasses.replace(m, vertex_colors=has_colors)
    return m


def object_materials(obj: Object, m: MeshData) -> tuple[list[Material], np.ndarray]:
    """The materials an object's faces use, and each face's index into them
    (int64 [n_faces]): its one :class:`~gpu_shading.scene.Material`, or with
    :class:`~gpu_shading.scene.FileMaterials` each face's file material (or its
    override by name; the default where the file gives none). Only the materials
    some face uses are listed, in the file's order, the default last."""
    slots, local = material_slots(obj, m)
    return slot_materials(obj, slots), local


def material_slots(obj: Object, m: MeshData) -> tuple[tuple, np.ndarray]:
    """The slots an object's faces index and each face's slot (int64 [n_faces]). A
    slot is what decides a material without its values: ``(None, has_colors)`` for
    the object's one material, ``(name, has_colors, material)`` for the file's
    ``name`` (with what the file's material became), ``("", has_colors)`` for the
    default of a file's faces. Slots depend on the mesh and on whether the object
    uses the file's materials, never on material values."""
    n_f = len(m.faces)
    if not isinstance(obj.material, FileMaterials):
        return ((None, m.has_colors),), np.zeros(n_f, np.int64)
    names = [fm.name for fm in m.file_materials]
    if m.face_material is None:
        raw = np.full(n_f, len(names), np.int64)
    else:
        raw = np.where(m.face_material < 0, len(names), m.face_material)
    # np.unique(raw, return_inverse=True) by counting: raw holds small indices, and
    # sorting a face per element took 21.5 ms at 1.1M faces against 1.5 ms
    # (docs/performance.md, "Figures behind the code").
    present = np.bincount(raw, minlength=len(names) + 1) > 0
    used = np.flatnonzero(present)
    local = (np.cumsum(present) - 1)[raw]
    by_index = {i: fm for i, fm in enumerate(m.file_materials)}
    slots = tuple(
        (by_index[int(j)].name, m.has_colors, by_index[int(j)].material)
        if int(j) in by_index
        else ("", m.has_colors, None)
        for j in used
    )
    return slots, local.ravel().astype(np.int64)


def slot_materials(obj: Object, slots: tuple) -> list[Material]:
    """The materials of an object's slots (:func:`material_slots`), from its
    material now: its one, or each file material's override, file material or
    default; ``vertex_colors = "auto"`` decided by whether the mesh has colours."""
    spec = obj.material
    out = []
    for slot in slots:
        name, has_colors = slot[0], slot[1]
        if name is None:  # the object's one material
            m = spec
        elif name == "":  # faces the file gives no material
            m = spec.default
        else:
            m = spec.for_name(name) or slot[2]
        out.append(resolve_vertex_colors(m, has_colors))
    return out


def draw_materials(scene: Scene, slots: tuple) -> tuple[Material, ...]:
    """``DrawData.materials`` for ``scene`` from a draw's ``slots`` (one entry per
    object): the scene's materials now, on the geometry prepared before."""
    return tuple(
        m
        for obj, obj_slots in zip(scene.objects, slots, strict=True)
        for m in slot_materials(obj, obj_slots)
    )


def _split_by_material(p, n, c, f, local, n_mats):
    """Vertices shared by faces of different materials, split: one vertex per
    (vertex, material) pair, so that each vertex has one material. Returns the new
    positions, normals, colours, faces and each vertex's material."""
    if n_mats == 1:
        return p, n, c, f, np.zeros(len(p), np.int64)
    key = f.ravel() * n_mats + np.repeat(local, 3)
    uniq, inv = np.unique(key, return_inverse=True)
    src = uniq // n_mats
    c = None if c is None else c[src]
    return p[src], n[src], c, inv.reshape(-1, 3), uniq % n_mats


def _face_coloured(p, n, c, f, face_colors):
    """Every face with vertices of its own, coloured by its face colour (times the
    vertex colours): a flat colour per face whatever the shading mode."""
    corners = f.ravel()
    fc = np.repeat(face_colors, 3, axis=0)
    c = fc if c is None else c[corners] * fc
    return p[corners], n[corners], c, np.arange(len(corners)).reshape(-1, 3)


def scene_triangles(scene: Scene) -> int:
    """The triangles the scene's objects make, before any is prepared: primitives
    counted from their parameters, inline meshes from their indices, mesh files read
    (once: the read is kept for the render)."""
    total = 0
    for i, obj in enumerate(scene.objects):
        spec = obj.mesh
        if spec.kind == "file":
            where = f"{scene.source}: objects[{i}]"
            total += len(
                load_mesh(spec, scene.base_dir, where, obj.normals == "file").faces
            )
        elif spec.kind == "triangles":
            total += len(spec.get("indices") or ())
        else:
            total += primitives.triangle_count(spec.kind, dict(spec.params))
    return total


def _one(parts: list, empty: np.ndarray) -> np.ndarray:
    """The parts joined: the one part itself (no copy) when there is one."""
    if not parts:
        return empty
    return parts[0] if len(parts) == 1 else np.concatenate(parts)


def prepare(scene: Scene) -> DrawData:
    """Load every object, compute its normals, give each face its material and move
    it to world space.

    Arrays that do not change are not copied: an object placed with the identity
    transform keeps its mesh's positions and face normals, one object's arrays are
    the draw data's, and a scene without colours gets a broadcast of ones."""
    pos_l, nrm_l, col_l, vmat_l, face_l, fmat_l, fn_l = [], [], [], [], [], [], []
    materials: list[Material] = []
    slots: list[tuple] = []
    offset = 0
    any_colors = False
    for i, obj in enumerate(scene.objects):
        where = f"{scene.source}: objects[{i}]"
        m = load_mesh(obj.mesh, scene.base_dir, where, obj.normals == "file")
        p, f, n, c, own_faces = _object_normals(m, obj, where)
        obj_slots, local = material_slots(obj, m)
        mats = slot_materials(obj, obj_slots)
        slots.append(obj_slots)
        if m.face_colors is not None:
            p, n, c, f = _face_coloured(p, n, c, f, m.face_colors)
        p, n, c, f, vm = _split_by_material(p, n, c, f, local, len(mats))
        world_from_model = obj.world_from_model()
        identity = np.array_equal(world_from_model, np.eye(4))
        if identity:
            pw, nw = p, n  # unit normals already, positions as they are
        else:
            pw = p @ world_from_model[:3, :3].T + world_from_model[:3, 3]
            # Normals transform with the inverse transpose (non-uniform scale).
            normal_from_model = np.linalg.inv(world_from_model[:3, :3]).T
            nw = _normalize_rows(n @ normal_from_model.T)
        _check_world_range(pw, f, where)
        check_clip_precision(pw, f, scene.camera, where)
        if np.linalg.det(world_from_model[:3, :3]) < 0:  # a mirror flips the winding
            f = f[:, [0, 2, 1]]
        # Splitting and de-indexing keep each face's positions: its normal too.
        fn_l.append(m.face_geometry()[0] if identity and own_faces else None)
        pos_l.append(pw)
        nrm_l.append(nw)
        any_colors |= c is not None
        col_l.append(c)
        vmat_l.append((vm + len(materials)).astype(np.int32))
        face_l.append(f + offset if offset else f)
        fmat_l.append((local + len(materials)).astype(np.int32))
        materials.extend(mats)
        offset += len(pw)
    positions = _one(pos_l, np.zeros((0, 3)))
    faces = _one(face_l, np.zeros((0, 3), np.int64)).astype(np.int64, copy=False)
    # Face normals where the shading reads them per face; else computed if a later
    # use asks (DrawData.face_normals), the file mesh's freed with the file.
    fn = None
    if scene.shading.mode.per_face:
        if fn_l and all(x is not None for x in fn_l):
            fn = _one(fn_l, np.zeros((0, 3)))
        else:
            fn, _ = face_geometry(positions, faces)
    if any_colors:
        colors = np.clip(
            _one(
                [
                    np.ones_like(p) if c is None else c
                    for p, c in zip(pos_l, col_l, strict=True)
                ],
                np.zeros((0, 3)),
            ),
            0.0,
            1.0,
        )
    else:  # ones, without the memory: a read-only broadcast
        colors = np.broadcast_to(np.ones(3), positions.shape)
    return DrawData(
        positions=positions,
        normals=_one(nrm_l, np.zeros((0, 3))),
        colors=colors,
        vertex_material=_one(vmat_l, np.zeros(0, np.int32)),
        faces=faces,
        face_material=_one(fmat_l, np.zeros(0, np.int32)),
        materials=tuple(materials),
        slots=tuple(slots),
        _cache={} if fn is None else {"face_normals": fn},
    )
