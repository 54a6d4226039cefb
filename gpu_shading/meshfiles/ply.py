"""PLY (Stanford polygon files), ASCII or binary (either byte order).

Read from ``element vertex``: ``x y z`` (required), ``nx ny nz``, a colour
(``red green blue``, ``r g b`` or ``diffuse_red ...``; integers divided by their type's
maximum, so a ``uchar`` 255 is 1) and its ``alpha`` (opacity: not simulated, one
warning where it is below the maximum). From ``element face``: the index list
(vertex_indices or vertex_index), polygons fanned from their first corner, and a
face colour (the same names). From ``element tristrips``: strips of vertex indices in
which ``-1`` restarts a strip; triangle ``k`` of a strip ``s`` is ``(s[k], s[k+1],
s[k+2])`` for even ``k`` and ``(s[k+1], s[k], s[k+2])`` for odd ``k``, so every triangle
keeps the strip's orientation, and triangles with a repeated index (the joins) are
dropped (trimesh reads such files as point clouds). Other elements are skipped.

Speed: an element of scalars is one structured array; an element whose lists all have
the length of its first record's (every face a triangle, say) is one structured array
too, its lengths checked at once; only elements of mixed lengths are read record by
record. Errors name the file and the element: a truncated body, an unknown type, a
header without ``end_header``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ..errors import MeshError
from ..limits import check_triangles
from . import FileMesh, Ignored, unit_colors

_PLY_TYPES = {
    "char": "i1",
    "int8": "i1",
    "uchar": "u1",
    "uint8": "u1",
    "short": "i2",
    "int16": "i2",
    "ushort": "u2",
    "uint16": "u2",
    "int": "i4",
    "int32": "i4",
    "uint": "u4",
    "uint32": "u4",
    "float": "f4",
    "float32": "f4",
    "double": "f8",
    "float64": "f8",
}

#: The names a colour's channels go by, in order of preference.
COLOUR_NAMES = (
    ("red", "green", "blue"),
    ("r", "g", "b"),
    ("diffuse_red", "diffuse_green", "diffuse_blue"),
)
ALPHA_NAMES = ("alpha", "a", "diffuse_alpha")


@dataclass
class PlyElement:
    name: str
    count: int
    #: (name, type) for scalars, (name, (count_type, item_type)) for lists
    props: list


@dataclass
class Ragged:
    """A list property: ``counts`` int64 [records] and every list's items, flat;
    ``size``: the one length of every list where the reader knows it."""

    counts: np.ndarray
    values: np.ndarray
    size: int | None = None

    def fixed(self) -> int | None:
        """The one length every list has, or None."""
        if self.size is not None and len(self.counts):
            return self.size
        if len(self.counts) and (self.counts == self.counts[0]).all():
            return int(self.counts[0])
        return None


def ply_header(data: bytes, where: str):
    """``(format, elements, body_offset)`` of a PLY file, or None if it is not one."""
    if not data.startswith(b"ply"):
        return None
    end = re.search(rb"end_header[ \t]*\r?\n", data[:65536])
    if end is None:
        raise MeshError(f"{where}: PLY header without 'end_header'")
    fmt, elements = None, []
    for raw in data[: end.start()].decode("latin-1").splitlines()[1:]:
        tok = raw.split()
        if not tok or tok[0] in ("comment", "obj_info"):
            continue
        if tok[0] == "format" and len(tok) >= 2:
            fmt = tok[1]
        elif tok[0] == "element" and len(tok) == 3 and tok[2].isdigit():
            elements.append(PlyElement(tok[1], int(tok[2]), []))
        elif tok[0] == "property" and elements:
            if len(tok) == 5 and tok[1] == "list":
                if tok[2] not in _PLY_TYPES or tok[3] not in _PLY_TYPES:
                    raise MeshError(f"{where}: PLY header: unknown type in {raw!r}")
                elements[-1].props.append((tok[4], (tok[2], tok[3])))
            elif len(tok) == 3 and tok[1] in _PLY_TYPES:
                elements[-1].props.append((tok[2], tok[1]))
            else:
                raise MeshError(f"{where}: PLY header: cannot read {raw!r}")
        else:
            raise MeshError(f"{where}: PLY header: cannot read {raw!r}")
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise MeshError(f"{where}: PLY header: unknown format {fmt!r}")
    return fmt, elements, end.end()


def describe_ply(elements) -> str:
    counts = {e.name: e.count for e in elements}
    return (
        f"{counts.get('vertex', 0):,} vertices, {counts.get('face', 0):,} faces; "
        f"elements: {', '.join(e.name for e in elements) or 'none'}"
    )


def _truncated(where, e) -> MeshError:
    return MeshError(f"{where}: PLY element {e.name!r} is truncated")


# ------------------------------------------------------------------------- binary


def _binary_element(
    e: PlyElement, body: bytes | memoryview, pos: int, order: str, where: str
):
    """``({property: array or Ragged}, next position)`` of one binary element."""
    lists = [(n, t) for n, t in e.props if not isinstance(t, str)]
    if not lists:
        dt = np.dtype([(f"p{i}", order + _PLY_TYPES[t]) for i, (_, t) in
                       enumerate(e.props)])  # fmt: skip
        n = dt.itemsize * e.count
        if pos + n > len(body):
            raise _truncated(where, e)
        arr = np.frombuffer(body, dt, e.count, pos)
        return {name: arr[f"p{i}"] for i, (name, _) in enumerate(e.props)}, pos + n
    if e.count == 0:
        return {n: (np.zeros(0) if isinstance(t, str) else
                    Ragged(np.zeros(0, np.int64), np.zeros(0, np.int64)))
                for n, t in e.props}, pos  # fmt: skip
    # The first record's list lengths: if every record has the same, the element is
    # one structured array.
    lengths, p = [], pos
    for _, t in e.props:
        if isinstance(t, str):
            p += np.dtype(_PLY_TYPES[t]).itemsize
        else:
            ct, it = np.dtype(order + _PLY_TYPES[t[0]]), np.dtype(_PLY_TYPES[t[1]])
            if p + ct.itemsize > len(body):
                raise _truncated(where, e)
            k = int(np.frombuffer(body, ct, 1, p)[0])
            lengths.append(k)
            p += ct.itemsize + k * it.itemsize
    fields, li = [], 0
    for i, (_, t) in enumerate(e.props):
        if isinstance(t, str):
            fields.append((f"p{i}", order + _PLY_TYPES[t]))
        else:
            fields.append((f"c{i}", order + _PLY_TYPES[t[0]]))
            fields.append((f"p{i}", order + _PLY_TYPES[t[1]], (lengths[li],)))
            li += 1
    dt = np.dtype(fields)
    if pos + dt.itemsize * e.count <= len(body):
        arr = np.frombuffer(body, dt, e.count, pos)
        same = all(
            (arr[f"c{i}"] == lengths[j]).all()
            for j, i in enumerate(i for i, (_, t) in enumerate(e.props)
                                  if not isinstance(t, str))
        )  # fmt: skip
        if same:
            out = {}
            for i, (name, t) in enumerate(e.props):
                a = arr[f"p{i}"]
                if isinstance(t, str):
                    out[name] = a
                else:
                    # Straight into int64 rows: a.reshape copied the strided
                    # items first (4.4M triangles: 115 -> 35 ms with the counts).
                    k = a.shape[1] if a.ndim == 2 else 1
                    values = np.empty((e.count, k), np.int64)
                    values[:] = a.reshape(e.count, k)
                    counts = np.broadcast_to(np.int64(k), (e.count,))
                    out[name] = Ragged(counts, values.reshape(-1), k)
            return out, pos + dt.itemsize * e.count
    # Mixed lengths: record by record.
    cols: dict = {name: [] for name, _ in e.props}
    counts: dict = {name: [] for name, t in e.props if not isinstance(t, str)}
    for _ in range(e.count):
        for name, t in e.props:
            if isinstance(t, str):
                d = np.dtype(order + _PLY_TYPES[t])
                if pos + d.itemsize > len(body):
                    raise _truncated(where, e)
                cols[name].append(np.frombuffer(body, d, 1, pos)[0])
                pos += d.itemsize
            else:
                ct = np.dtype(order + _PLY_TYPES[t[0]])
                it = np.dtype(order + _PLY_TYPES[t[1]])
                if pos + ct.itemsize > len(body):
                    raise _truncated(where, e)
                k = int(np.frombuffer(body, ct, 1, pos)[0])
                pos += ct.itemsize
                if k < 0 or pos + k * it.itemsize > len(body):
                    raise _truncated(where, e)
                cols[name].append(np.frombuffer(body, it, k, pos))
                counts[name].append(k)
                pos += k * it.itemsize
    out = {}
    for name, t in e.props:
        if isinstance(t, str):
            out[name] = np.array(cols[name])
        else:
            flat = np.concatenate(cols[name]) if cols[name] else np.zeros(0)
            out[name] = Ragged(np.array(counts[name], np.int64), flat.astype(np.int64))
    return out, pos


# -------------------------------------------------------------------------- ASCII


def _ascii_element(e: PlyElement, tokens: list, pos: int, where: str):
    """``({property: array or Ragged}, next token)`` of one ASCII element."""
    lists = [i for i, (_, t) in enumerate(e.props) if not isinstance(t, str)]
    if e.count == 0:
        return _binary_element(e, b"", 0, "<", where)[0], pos
    # The first record's width, assuming every list has its first record's length.
    width, lengths, p = 0, {}, pos
    try:
        for i, (_, t) in enumerate(e.props):
            if isinstance(t, str):
                width += 1
                p += 1
            else:
                k = int(tokens[p])
                lengths[i] = k
                width += 1 + k
                p += 1 + k
    except (IndexError, ValueError):
        msg = f"{where}: PLY element {e.name!r} is truncated or not numbers"
        raise MeshError(msg) from None
    n = width * e.count
    block = tokens[pos : pos + n]
    if len(block) == n:
        try:
            arr = np.array(block, np.float64).reshape(e.count, width)
        except ValueError:
            arr = None
        if arr is not None:
            out, col, ok = {}, 0, True
            for i, (name, t) in enumerate(e.props):
                if isinstance(t, str):
                    out[name] = arr[:, col]
                    col += 1
                else:
                    k = lengths[i]
                    ok &= bool((arr[:, col] == k).all())
                    vals = arr[:, col + 1 : col + 1 + k]
                    out[name] = Ragged(
                        np.full(e.count, k, np.int64), vals.reshape(-1).astype(np.int64)
                    )
                    col += 1 + k
            if ok or not lists:
                return out, pos + n
    # Mixed lengths: record by record.
    cols: dict = {name: [] for name, _ in e.props}
    counts: dict = {name: [] for name, t in e.props if not isinstance(t, str)}
    try:
        for _ in range(e.count):
            for name, t in e.props:
                if isinstance(t, str):
                    cols[name].append(float(tokens[pos]))
                    pos += 1
                else:
                    k = int(tokens[pos])
                    if k < 0:
                        raise ValueError
                    items = np.array(tokens[pos + 1 : pos + 1 + k], np.int64)
                    if len(items) != k:
                        raise IndexError
                    cols[name].append(items)
                    counts[name].append(k)
                    pos += 1 + k
    except (IndexError, ValueError):
        raise MeshError(
            f"{where}: PLY element {e.name!r} is truncated or not numbers"
        ) from None
    out = {}
    for name, t in e.props:
        if isinstance(t, str):
            out[name] = np.array(cols[name], np.float64)
        else:
            flat = np.concatenate(cols[name]) if cols[name] else np.zeros(0, np.int64)
            out[name] = Ragged(np.array(counts[name], np.int64), flat)
    return out, pos


def read_body(fmt, elements, body: bytes | memoryview, where: str) -> dict:
    """Every element as ``{property: array}`` (a list property: :class:`Ragged`)."""
    out = {}
    if fmt == "ascii":
        tokens = body.split()
        pos = 0
        for e in elements:
            out[e.name], pos = _ascii_element(e, tokens, pos, where)
        return out
    order = "<" if fmt == "binary_little_endian" else ">"
    pos = 0
    for e in elements:
        out[e.name], pos = _binary_element(e, body, pos, order, where)
    return out


# ------------------------------------------------------------------------ faces


def decode_strips(strip: np.ndarray) -> np.ndarray:
    """Triangles int64 [m, 3] of a strip index list with -1 restarts (module doc)."""
    s = np.asarray(strip, np.int64).ravel()
    restart = s < 0
    # Each index's strip number and the position of that strip's first index; a
    # restart marker counts into the next strip, where it gets k < 0.
    strip_id = np.cumsum(restart)
    first = np.concatenate([[0], np.nonzero(restart)[0] + 1])
    k = np.arange(len(s)) - first[strip_id] - 2  # triangle number ending here
    ends = np.nonzero(~restart & (k >= 0))[0]
    a, b, c = s[ends - 2], s[ends - 1], s[ends]
    odd = (k[ends] % 2) == 1
    tri = np.stack([np.where(odd, b, a), np.where(odd, a, b), c], axis=1)
    keep = (
        (tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])
    )
    return tri[keep].reshape(-1, 3)


def fan(lists: Ragged) -> tuple[np.ndarray, np.ndarray]:
    """Polygons fanned from their first corner: (triangles int64 [t, 3], the polygon
    of each triangle int64 [t]). Polygons of fewer than 3 corners give none."""
    counts = lists.counts
    k = lists.fixed()
    if k is not None and k >= 3:  # one polygon size: no index arithmetic per corner
        v = lists.values.reshape(-1, k)
        if k == 3:
            return v, np.arange(len(v))
        tri = np.stack(
            [np.repeat(v[:, :1], k - 2, 1), v[:, 1:-1], v[:, 2:]], axis=2
        ).reshape(-1, 3)
        return tri, np.repeat(np.arange(len(v)), k - 2)
    start = np.cumsum(counts) - counts
    n_tri = np.maximum(counts - 2, 0)
    poly = np.repeat(np.arange(len(counts)), n_tri)
    first = start[poly]
    k = np.arange(int(n_tri.sum())) - np.repeat(np.cumsum(n_tri) - n_tri, n_tri)
    v = lists.values
    tri = np.stack([v[first], v[first + k + 1], v[first + k + 2]], axis=1)
    return tri.reshape(-1, 3), poly


def _scalar(el: dict, name: str, what: str, where: str) -> np.ndarray:
    """Property ``name`` of element ``what``, refused where the header makes it a
    list (a coordinate, normal or colour is one number a record)."""
    v = el[name]
    if isinstance(v, Ragged):
        raise MeshError(
            f"{where}: PLY {what} property {name!r} is a list; it must be one "
            "number per record"
        )
    return v


def _colour(el: dict, e: PlyElement | None, what: str, ignored: Ignored, where: str):
    """A colour of an element (float64 [count, 3] in [0, 1]) or None; its alpha below
    the maximum is named in ``ignored``."""
    if e is None:
        return None
    types = dict(e.props)
    for names in COLOUR_NAMES:
        if all(n in el for n in names):
            values = [_scalar(el, n, what, where) for n in names]
            t = np.dtype(_PLY_TYPES[types[names[0]]])
            top = float(np.iinfo(t).max) if t.kind in "iu" else None
            c = np.stack([unit_colors(v, top) for v in values], axis=1)
            for a in ALPHA_NAMES:
                if a in el:
                    alpha = _scalar(el, a, what, where)
                    at = np.dtype(_PLY_TYPES[types[a]])
                    amax = float(np.iinfo(at).max) if at.kind in "iu" else 1.0
                    if (np.asarray(alpha, np.float64) < amax).any():
                        ignored.add(f"opacity ({what} {a})")
            return c
    return None


def _columns(el: dict, names, what: str, where: str) -> np.ndarray:
    """Properties of an element as the columns of float64 [count, len(names)] rows,
    each cast as it is copied in (np.stack of float64 copies took 3x as long)."""
    cols = [_scalar(el, n, what, where) for n in names]
    out = np.empty((len(cols[0]), len(cols)))
    for k, c in enumerate(cols):
        out[:, k] = c
    return out


def read_ply(data: bytes, where: str) -> FileMesh:
    """Read a PLY file (bytes); see the module docstring for what is read."""
    head = ply_header(data, where)
    if head is None:
        raise MeshError(f"{where}: not a PLY file (no 'ply' line)")
    fmt, elements, offset = head
    # A face count beyond what the machine can prepare is refused from the header,
    # before the body is read (a polygon makes at least one triangle).
    faces_declared = sum(e.count for e in elements if e.name == "face")
    check_triangles(faces_declared, where, "the file's header")
    # A binary body is read in place: slicing the bytes copied the file.
    body = data[offset:] if fmt == "ascii" else memoryview(data)[offset:]
    els = read_body(fmt, elements, body, where)
    by_name = {e.name: e for e in elements}
    vert = els.get("vertex", {})
    if not all(k in vert for k in "xyz"):
        raise MeshError(f"{where}: PLY vertex element without x, y, z")
    pos = _columns(vert, "xyz", "vertex", where)
    normals = None
    if all(k in vert for k in ("nx", "ny", "nz")):
        normals = _columns(vert, ("nx", "ny", "nz"), "vertex", where)
    ignored = Ignored(where.split(" = ")[-1])
    colors = _colour(vert, by_name.get("vertex"), "vertex", ignored, where)
    tris, face_colors = [], None
    if "tristrips" in els:
        for name, t in by_name["tristrips"].props:
            if not isinstance(t, str):
                r = els["tristrips"][name]
                ends = np.cumsum(r.counts)
                for a, b in zip(ends - r.counts, ends, strict=True):
                    tris.append(decode_strips(r.values[a:b]))
                break
    if "face" in els:
        face = els["face"]
        lists = next(
            (face[n] for n, t in by_name["face"].props if not isinstance(t, str)),
            None,
        )
        if lists is not None:
            t, poly = fan(lists)
            tris.insert(0, t)
            fc = _colour(face, by_name["face"], "face", ignored, where)
            if fc is not None:
                face_colors = fc[poly]
                if tris[1:]:  # strips too: their triangles get no face colour
                    extra = sum(len(x) for x in tris[1:])
                    face_colors = np.concatenate([face_colors, np.ones((extra, 3))])
    faces = (
        (tris[0] if len(tris) == 1 else np.concatenate(tris))
        if tris
        else (np.zeros((0, 3), np.int64))
    )
    what = [f"{len(pos):,} vertices", f"{len(faces):,} triangles"]
    if colors is not None:
        what.append("vertex colours")
    if face_colors is not None:
        what.append("face colours")
    if normals is not None:
        what.append("normals")
    return FileMesh(
        pos,
        faces.astype(np.int64, copy=False).reshape(-1, 3),
        normals,
        colors,
        describe_ply(elements),
        face_colors=face_colors,
        ignored=ignored.lines(),
        notes=(f"PLY ({fmt}): " + ", ".join(what),),
        has_normals=normals is not None,
    )
