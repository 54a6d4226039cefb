"""Readers for the mesh files whose details trimesh loses: OBJ and PLY triangle strips.

* **OBJ** (Wavefront): ``v x y z [r g b]``, ``vn``, ``f`` with ``v``, ``v/vt``,
  ``v//vn`` or ``v/vt/vn`` corners; 1-based indices, negative ones relative to the
  end of the list so far; polygons fanned from their first corner. Errors name the
  line: index 0, a face with fewer than three corners, an index beyond the vertices
  defined, a token that is not a number. With ``with_normals`` every distinct
  (``v``, ``vn``) pair becomes a vertex, so per-corner file normals survive;
  otherwise ``vn`` is ignored and vertices are the ``v`` lines.
* **PLY** with ``element tristrips``: strips are lists of vertex indices in which
  ``-1`` restarts a strip. Triangle ``k`` of a strip ``s`` is ``(s[k], s[k+1],
  s[k+2])`` for even ``k`` and ``(s[k+1], s[k], s[k+2])`` for odd ``k``, so every
  triangle keeps the strip's orientation; triangles with a repeated index (the
  joins between strips) are dropped. trimesh reads such files as point clouds.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from .errors import MeshError


@dataclass
class FileMesh:
    """What a reader found. positions float64 [n, 3]; faces int64 [m, 3];
    normals, colors float64 [n, 3] or None; ``found``: a description of the file's
    contents for the error when it yields no faces."""

    positions: np.ndarray
    faces: np.ndarray
    normals: np.ndarray | None
    colors: np.ndarray | None
    found: str


# ----------------------------------------------------------------------------- OBJ


def _floats(tokens, line_no, line, where):
    try:
        return [float(t) for t in tokens]
    except ValueError:
        raise MeshError(
            f"{where}: line {line_no}: {line.strip()[:80]!r}: not a number"
        ) from None


def read_obj(data: bytes, where: str, with_normals: bool) -> FileMesh:
    """Parse an OBJ file (bytes); see the module docstring for what is read."""
    text = data.decode("latin-1")  # numbers are ASCII; names may be in any encoding
    v, v_line, colors, vn, vn_line = [], [], [], [], []
    corners_v, corners_n, face_sizes, face_line = [], [], [], []
    counts = {"l": 0, "p": 0, "vt": 0}
    for line_no, line in enumerate(text.splitlines(), 1):
        tok = line.split()
        if not tok or tok[0].startswith("#"):
            continue
        kw = tok[0]
        if kw == "v":
            nums = _floats(tok[1:], line_no, line, where)
            if len(nums) not in (3, 4, 6, 7):
                raise MeshError(
                    f"{where}: line {line_no}: {line.strip()[:80]!r}: a vertex needs "
                    "x y z [w] or x y z r g b"
                )
            v.append(nums[:3])
            v_line.append(line_no)
            colors.append(nums[-3:] if len(nums) >= 6 else None)
        elif kw == "vn":
            nums = _floats(tok[1:], line_no, line, where)
            if len(nums) != 3:
                raise MeshError(
                    f"{where}: line {line_no}: {line.strip()[:80]!r}: a normal needs "
                    "three numbers"
                )
            vn.append(nums)
            vn_line.append(line_no)
        elif kw == "f":
            if len(tok) < 4:
                raise MeshError(
                    f"{where}: line {line_no}: {line.strip()[:80]!r}: a face needs at "
                    f"least 3 vertices, got {len(tok) - 1}"
                )
            for t in tok[1:]:
                parts = t.split("/")
                iv = _obj_index(parts[0], len(v), "v", line_no, line, where)
                n_tok = parts[2] if len(parts) >= 3 else ""
                if with_normals and n_tok:
                    i_n = _obj_index(n_tok, len(vn), "vn", line_no, line, where)
                else:
                    i_n = -1
                corners_v.append(iv)
                corners_n.append(i_n)
            face_sizes.append(len(tok) - 1)
            face_line.append(line_no)
        elif kw in counts:
            counts[kw] += 1
    pos = np.array(v, np.float64).reshape(-1, 3)
    cv = np.array(corners_v, np.int64)
    cn = np.array(corners_n, np.int64)
    sizes = np.array(face_sizes, np.int64)
    # Fan each polygon from its first corner: (c0, c_k, c_k+1).
    start = np.cumsum(sizes) - sizes
    n_tri = np.maximum(sizes - 2, 0)
    first = np.repeat(start, n_tri)
    k = np.arange(int(n_tri.sum())) - np.repeat(np.cumsum(n_tri) - n_tri, n_tri)
    tri_corners = np.stack([first, first + k + 1, first + k + 2], axis=1)

    # Non-finite coordinates are an error where a face uses them (unused vertices are
    # accepted and never drawn).
    used = np.zeros(len(pos), bool)
    used[cv] = True
    bad = used & ~np.isfinite(pos).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise MeshError(
            f"{where}: line {v_line[i]}: vertex {i + 1} = {pos[i].tolist()}: not "
            "finite (used by a face)"
        )
    col = None
    if any(c is not None for c in colors):
        col = np.array([c if c is not None else [1.0] * 3 for c in colors], np.float64)
        bad = used & ~np.isfinite(col).all(axis=1)
        if bad.any():
            i = int(np.argmax(bad))
            raise MeshError(
                f"{where}: line {v_line[i]}: vertex {i + 1} colour = "
                f"{col[i].tolist()}: not finite"
            )
    normals = None
    if with_normals and len(vn) and (cn >= 0).any():
        nrm = np.array(vn, np.float64)
        used_n = np.unique(cn[cn >= 0])
        bad_n = used_n[~np.isfinite(nrm[used_n]).all(axis=1)]
        if len(bad_n):
            i = int(bad_n[0])
            raise MeshError(
                f"{where}: line {vn_line[i]}: normal {i + 1} = {nrm[i].tolist()}: not "
                "finite"
            )
        missing = cn < 0
        if missing.any():
            c = int(np.argmax(missing))
            line_of_corner = np.repeat(np.array(face_line), sizes)[c]
            raise MeshError(
                f"{where}: line {line_of_corner}: a face corner without a normal "
                "(v//vn) while others have one; normals = 'file' needs them all"
            )
        # One vertex per distinct (v, vn) pair.
        pairs = np.stack([cv, cn], axis=1)
        uniq, inv = np.unique(pairs, axis=0, return_inverse=True)
        inv = inv.ravel()
        faces = inv[tri_corners]
        normals = nrm[uniq[:, 1]]
        if col is not None:
            col = col[uniq[:, 0]]
        pos = pos[uniq[:, 0]]
    else:
        faces = cv[tri_corners] if len(tri_corners) else np.zeros((0, 3), np.int64)
    found = f"{len(v):,} vertices, {len(face_sizes):,} faces" + "".join(
        f", {n:,} {name}"
        for name, n in (
            ("lines (l)", counts["l"]),
            ("points (p)", counts["p"]),
            ("normals (vn)", len(vn)),
        )
        if n
    )
    return FileMesh(pos, faces.astype(np.int64).reshape(-1, 3), normals, col, found)


def _obj_index(tok, n, what, line_no, line, where) -> int:
    """A 1-based (or negative, relative) OBJ index as a 0-based one."""
    try:
        i = int(tok)
    except ValueError:
        raise MeshError(
            f"{where}: line {line_no}: {line.strip()[:80]!r}: {tok!r} is not an index"
        ) from None
    if i == 0:
        raise MeshError(
            f"{where}: line {line_no}: {line.strip()[:80]!r}: index 0 (OBJ indices "
            "start at 1; negative ones count back from the last)"
        )
    j = i - 1 if i > 0 else n + i
    if not 0 <= j < n:
        raise MeshError(
            f"{where}: line {line_no}: {line.strip()[:80]!r}: {what} index {i} is out "
            f"of range ({n} defined so far)"
        )
    return j


# ----------------------------------------------------------------------------- PLY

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


@dataclass
class PlyElement:
    name: str
    count: int
    #: (name, type) for scalars, (name, (count_type, item_type)) for lists
    props: list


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


def _read_ply_body(fmt, elements, body: bytes, where: str) -> dict:
    """Every element as {property: array} (lists: a list of int arrays)."""
    out = {}
    if fmt == "ascii":
        tokens = body.split()
        pos = 0
        for e in elements:
            cols: dict = {name: [] for name, _ in e.props}
            scalar_only = all(isinstance(t, str) for _, t in e.props)
            if scalar_only:
                n = len(e.props) * e.count
                block = tokens[pos : pos + n]
                if len(block) < n:
                    raise MeshError(f"{where}: PLY element {e.name!r} is truncated")
                try:
                    arr = np.array(block, np.float64).reshape(e.count, len(e.props))
                except ValueError:
                    raise MeshError(
                        f"{where}: PLY element {e.name!r}: a value is not a number"
                    ) from None
                pos += n
                out[e.name] = {name: arr[:, i] for i, (name, _) in enumerate(e.props)}
                continue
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
                            cols[name].append(
                                np.array(tokens[pos + 1 : pos + 1 + k], np.int64)
                            )
                            if len(cols[name][-1]) != k:
                                raise IndexError
                            pos += 1 + k
            except (IndexError, ValueError):
                raise MeshError(
                    f"{where}: PLY element {e.name!r} is truncated or not numbers"
                ) from None
            out[e.name] = cols
        return out
    order = "<" if fmt == "binary_little_endian" else ">"
    pos = 0
    for e in elements:
        scalar_only = all(isinstance(t, str) for _, t in e.props)
        if scalar_only:
            dt = np.dtype(
                [(f"p{i}", order + _PLY_TYPES[t]) for i, (_, t) in enumerate(e.props)]
            )
            n = dt.itemsize * e.count
            if pos + n > len(body):
                raise MeshError(f"{where}: PLY element {e.name!r} is truncated")
            arr = np.frombuffer(body, dt, e.count, pos)
            pos += n
            out[e.name] = {
                name: arr[f"p{i}"].astype(np.float64)
                for i, (name, _) in enumerate(e.props)
            }
            continue
        cols = {name: [] for name, _ in e.props}
        for _ in range(e.count):
            for name, t in e.props:
                if isinstance(t, str):
                    dt = np.dtype(order + _PLY_TYPES[t])
                    if pos + dt.itemsize > len(body):
                        raise MeshError(f"{where}: PLY element {e.name!r} is truncated")
                    cols[name].append(float(np.frombuffer(body, dt, 1, pos)[0]))
                    pos += dt.itemsize
                else:
                    ct = np.dtype(order + _PLY_TYPES[t[0]])
                    it = np.dtype(order + _PLY_TYPES[t[1]])
                    if pos + ct.itemsize > len(body):
                        raise MeshError(f"{where}: PLY element {e.name!r} is truncated")
                    k = int(np.frombuffer(body, ct, 1, pos)[0])
                    pos += ct.itemsize
                    if k < 0 or pos + k * it.itemsize > len(body):
                        raise MeshError(f"{where}: PLY element {e.name!r} is truncated")
                    cols[name].append(np.frombuffer(body, it, k, pos).astype(np.int64))
                    pos += k * it.itemsize
        out[e.name] = cols
    return out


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


def read_ply_strips(data: bytes, where: str) -> FileMesh | None:
    """Read a PLY file that has triangle strips; None for any other PLY (trimesh
    reads those)."""
    head = ply_header(data, where)
    if head is None:
        return None
    fmt, elements, offset = head
    if not any(e.name == "tristrips" for e in elements):
        return None
    els = _read_ply_body(fmt, elements, data[offset:], where)
    vert = els.get("vertex", {})
    if not all(k in vert for k in "xyz"):
        raise MeshError(f"{where}: PLY vertex element without x, y, z")
    pos = np.stack([np.asarray(vert[k], np.float64) for k in "xyz"], axis=1)
    normals = None
    if all(k in vert for k in ("nx", "ny", "nz")):
        normals = np.stack(
            [np.asarray(vert[k], np.float64) for k in ("nx", "ny", "nz")], 1
        )
    colors = None
    if all(k in vert for k in ("red", "green", "blue")):
        colors = np.stack(
            [np.asarray(vert[k], np.float64) for k in ("red", "green", "blue")], 1
        )
        colors = colors / 255.0
    tris = []
    for e in elements:
        if e.name == "tristrips":
            lists = next(
                (els[e.name][n] for n, t in e.props if not isinstance(t, str)), []
            )
            for strip in lists:
                tris.append(decode_strips(strip))
        elif e.name == "face":
            lists = next(
                (els[e.name][n] for n, t in e.props if not isinstance(t, str)), []
            )
            for poly in lists:
                if len(poly) >= 3:
                    k = np.arange(1, len(poly) - 1)
                    tris.append(
                        np.stack([np.full(len(k), poly[0]), poly[k], poly[k + 1]], 1)
                    )
    faces = np.concatenate(tris) if tris else np.zeros((0, 3), np.int64)
    return FileMesh(
        pos, faces.astype(np.int64), normals, colors, describe_ply(elements)
    )
