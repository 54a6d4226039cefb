"""Wavefront OBJ: ``v x y z [r g b]``, ``vn``, ``f`` with ``v``, ``v/vt``, ``v//vn`` or
``v/vt/vn`` corners; 1-based indices, negative ones relative to the end of the list so
far; polygons fanned from their first corner; ``mtllib`` and ``usemtl``.

Errors name the line: index 0, a face with fewer than three corners, an index beyond
the vertices defined, a token that is not a number. With ``with_normals`` every
distinct (``v``, ``vn``) pair becomes a vertex, so per-corner file normals survive;
otherwise ``vn`` is ignored and vertices are the ``v`` lines.

Materials: ``mtllib`` names one or more material libraries relative to the OBJ (a
name with spaces: the whole rest of the line when that is a file, else its words);
each is read by :mod:`.mtl`. ``usemtl NAME`` (the rest of the line, spaces included)
gives every face after it that material: one group per name, one object on the GPU
with a material per face. A missing library, or a ``usemtl`` name no library defines,
is a :class:`~gpu_shading.errors.FileFeatureWarning`, and those faces get the
object's default material.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import MeshError, short_repr
from . import FileMaterial, FileMesh, Ignored
from .mtl import INLINE_COMMENT, read_mtl

# ----------------------------------------------------------------------------- OBJ


def _floats(tokens, line_no, line, where):
    try:
        return [float(t) for t in tokens]
    except ValueError:
        raise MeshError(
            f"{where}: line {line_no}: {line.strip()[:80]!r}: not a number"
        ) from None


@dataclass
class _Parsed:
    """What the parse of an OBJ file found, as arrays (both parsers give these):
    positions [n, 3], their line numbers, colours [n, 3] or None, normals [k, 3] and
    their line numbers, every face corner's v and vn index (0-based; vn -1 where none
    or not read), each face's corner count, line and usemtl group (-1: none), the
    usemtl names in order of first use with their first lines, the mtllib lines,
    counts of other statements."""

    pos: np.ndarray
    v_line: np.ndarray
    colors: np.ndarray | None
    vn: np.ndarray
    vn_line: np.ndarray
    corners_v: np.ndarray
    corners_n: np.ndarray
    face_sizes: np.ndarray
    face_line: np.ndarray
    face_group: np.ndarray
    group_names: list
    group_line: dict
    libraries: list
    counts: dict
    every_corner_has_a_normal: bool


def read_obj(
    data: bytes, where: str, with_normals: bool, folder: Path | None = None
) -> FileMesh:
    """Parse an OBJ file (bytes); see the module docstring for what is read.
    ``folder``: where its material libraries are (None: none are read). A large,
    regular file is read by :func:`_parse_fast` (numpy over the whole text); any
    other, and any file that parser finds irregular, by :func:`_parse_lines`, line by
    line, whose errors name the line."""
    parsed = None
    if len(data) >= FAST_FROM:
        parsed = _parse_fast(data, with_normals)
    if parsed is None:
        parsed = _parse_lines(data, where, with_normals)
    return _assemble(parsed, where, with_normals, folder)


def _statement(line: str, line_no: int, st: dict) -> bool:
    """Handle a line that is not ``v``, ``vn`` or ``f`` (``st``: the parse state);
    False when it is one of those after all."""
    tok = line.split()
    if not tok or tok[0].startswith("#"):
        return True
    kw = tok[0]
    if kw == "usemtl":
        name = line.strip()[len("usemtl") :].strip()
        if name not in st["group_of"]:
            st["group_of"][name] = len(st["group_names"])
            st["group_names"].append(name)
            st["group_line"][name] = line_no
        st["current"] = st["group_of"][name]
    elif kw == "mtllib":
        st["libraries"].append((line.strip()[len("mtllib") :].strip(), line_no))
    elif kw in ("v", "vn", "f"):
        return False
    elif kw in st["counts"]:
        st["counts"][kw] += 1
    return True


def _new_state() -> dict:
    return {
        "counts": {"l": 0, "p": 0, "vt": 0, "o": 0},
        "libraries": [],  # (the mtllib line's text, line number)
        "group_names": [],  # usemtl names in order of first use
        "group_of": {},
        "group_line": {},
        "current": -1,
    }


def _parse_lines(data: bytes, where: str, with_normals: bool) -> _Parsed:
    """The line-by-line parser: every file can be read by it, and its errors name
    the line."""
    text = data.decode("latin-1")  # numbers are ASCII; names may be in any encoding
    v, v_line, colors, vn, vn_line = [], [], [], [], []
    corners_v, corners_n, face_sizes, face_line = [], [], [], []
    every_corner_has_a_normal = True
    st = _new_state()
    face_group: list[int] = []
    for line_no, line in enumerate(text.splitlines(), 1):
        line = INLINE_COMMENT.sub("", line)
        if _statement(line, line_no, st):
            continue
        tok = line.split()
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
                every_corner_has_a_normal &= bool(n_tok)
                if with_normals and n_tok:
                    i_n = _obj_index(n_tok, len(vn), "vn", line_no, line, where)
                else:
                    i_n = -1
                corners_v.append(iv)
                corners_n.append(i_n)
            face_sizes.append(len(tok) - 1)
            face_line.append(line_no)
            face_group.append(st["current"])
    col = None
    if any(c is not None for c in colors):
        col = np.array([c if c is not None else [1.0] * 3 for c in colors], np.float64)
    return _Parsed(
        pos=np.array(v, np.float64).reshape(-1, 3),
        v_line=np.array(v_line, np.int64),
        colors=col,
        vn=np.array(vn, np.float64).reshape(-1, 3),
        vn_line=np.array(vn_line, np.int64),
        corners_v=np.array(corners_v, np.int64),
        corners_n=np.array(corners_n, np.int64),
        face_sizes=np.array(face_sizes, np.int64),
        face_line=np.array(face_line, np.int64),
        face_group=np.array(face_group, np.int64),
        group_names=st["group_names"],
        group_line=st["group_line"],
        libraries=st["libraries"],
        counts=st["counts"],
        every_corner_has_a_normal=every_corner_has_a_normal,
    )


#: Files from this size are first tried with :func:`_parse_fast`; smaller ones are
#: parsed line by line, as fast for them (docs/performance.md, "Large meshes").
FAST_FROM = 1 << 13
#: Lines other than v, vn, vt, f and comments the fast parser handles one by one
#: (o, g, s, usemtl, mtllib, ...); a file with more is parsed line by line.
FAST_OTHER_LINES = 50_000

_SPACE = np.zeros(256, bool)
_SPACE[[9, 10, 11, 12, 13, 32]] = True


def _numbers(buf: np.ndarray, mask: np.ndarray, dtype):
    """The numbers in the bytes ``buf[mask]`` (lines of one kind, their keyword
    masked out) and the count on each line, or None when a token is not a number."""
    content = buf[mask]
    sp = _SPACE[content]
    start = ~sp & np.concatenate([[True], sp[:-1]])  # a token's first byte
    # Tokens per line: how many token starts lie before each line's newline.
    tokens = np.flatnonzero(start)
    at_newline = np.searchsorted(tokens, np.flatnonzero(content == 10))
    per_line = np.diff(at_newline, prepend=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            values = np.fromstring(content.tobytes(), dtype=dtype, sep=" ")
        except (ValueError, DeprecationWarning):
            return None
    if len(values) != len(tokens):
        return None
    return values, per_line


def _parse_fast(data: bytes, with_normals: bool) -> _Parsed | None:
    """The whole-text parser for large files: lines classified by their first two
    bytes, the numbers of all ``v``, ``vn`` and ``f`` lines read by one
    ``np.fromstring`` each, the few other statements (usemtl, mtllib, o, ...) one by
    one. None -- and the line parser reads the file -- for anything irregular: a
    statement indented or followed by a comment, relative (negative) or forward
    indices, faces of mixed corner formats, a token that is not a number."""
    if b"\r" in data:
        data = data.replace(b"\r\n", b"\n")
        if b"\r" in data:
            return None
    if not data.endswith(b"\n"):
        data += b"\n"
    buf = np.frombuffer(data, np.uint8)
    ends = np.flatnonzero(buf == 10)
    starts = np.concatenate([[0], ends[:-1] + 1])
    c0 = buf[starts]
    c1 = buf[np.minimum(starts + 1, len(buf) - 1)]
    c1 = np.where(starts + 1 < ends, c1, 10)
    ws1 = _SPACE[c1]
    V, VN, VT, F, OTHER, SKIP = 1, 2, 3, 4, 5, 0
    kind = np.full(len(starts), OTHER, np.uint8)
    kind[(c0 == 118) & ws1] = V
    kind[(c0 == 118) & (c1 == 110)] = VN
    kind[(c0 == 118) & (c1 == 116)] = VT
    kind[(c0 == 102) & ws1] = F
    kind[(c0 == 35) | (starts == ends)] = SKIP  # comments, empty lines
    # A '#' after a statement: the line parser drops it (inline comments).
    hashes = np.flatnonzero(buf == 35)
    if len(hashes):
        line_of = np.searchsorted(starts, hashes, side="right") - 1
        if np.isin(kind[line_of], (V, VN, VT, F)).any():
            return None
    st = _new_state()
    other = np.flatnonzero(kind == OTHER)
    if len(other) > FAST_OTHER_LINES:
        return None
    group_at_line: dict[int, int] = {}
    for i in other.tolist():
        line = data[starts[i] : ends[i]].decode("latin-1")
        line = INLINE_COMMENT.sub("", line)
        if not _statement(line, i + 1, st):
            return None  # an indented v / vn / f
        if st["current"] >= 0 and line.split()[:1] == ["usemtl"]:
            group_at_line[i] = st["current"]
    st["counts"]["vt"] += int((kind == VT).sum())

    def lines_of(k: int, skip: int):
        sel = np.flatnonzero(kind == k)
        per_byte = np.repeat(kind, ends - starts + 1) == k
        for j in range(skip):
            per_byte[starts[sel] + j] = False
        return sel, per_byte

    v_sel, v_mask = lines_of(V, 1)
    got = _numbers(buf, v_mask, np.float64)
    if got is None:
        return None
    v_vals, v_count = got
    del v_mask
    colors = None
    if len(v_sel) and (v_count == 3).all():
        pos = v_vals.reshape(-1, 3)
    else:
        if not np.isin(v_count, (3, 4, 6, 7)).all():
            return None
        off = np.cumsum(v_count) - v_count
        pos = v_vals[off[:, None] + np.arange(3)]
        has = v_count >= 6
        if has.any():
            colors = np.ones((len(v_sel), 3))
            colors[has] = v_vals[(off + v_count)[has, None] - 3 + np.arange(3)]
    vn_sel, vn_mask = lines_of(VN, 2)
    got = _numbers(buf, vn_mask, np.float64)
    if got is None:
        return None
    vn_vals, vn_count = got
    del vn_mask
    if len(vn_sel) and not (vn_count == 3).all():
        return None
    vn = vn_vals.reshape(-1, 3)
    f_sel, f_mask = lines_of(F, 1)
    if not len(f_sel):
        return None  # the line parser says what the file holds instead
    content = buf[f_mask]
    slashes = int((content == 47).sum())
    first = data[starts[f_sel[0]] + 1 : ends[f_sel[0]]].split()
    if not first:
        return None
    first = first[0]
    per_corner = first.count(b"/")
    double = b"//" in first
    if double and per_corner != 2:
        return None
    sp = _SPACE[content]
    n_corners = int((~sp & np.concatenate([[True], sp[:-1]])).sum())
    if slashes != n_corners * per_corner:
        return None
    if double and content.tobytes().count(b"//") != n_corners:
        return None
    work = buf
    if per_corner:  # the slashes separate numbers as spaces do
        work = buf.copy()
        work[buf == 47] = 32
    got = _numbers(work, f_mask, np.int64)
    del f_mask
    if got is None:
        return None
    idx, per_line = got
    nums = 1 + per_corner - (1 if double else 0)  # numbers per corner
    if len(idx) != n_corners * nums or (per_line % nums).any():
        return None
    sizes = per_line // nums
    if (sizes < 3).any():
        return None  # the line parser names the face
    idx = idx.reshape(-1, nums)
    cv = idx[:, 0] - 1
    has_n = per_corner == 2
    # Indices: 1-based, below the count defined so far (the line parser's rule).
    so_far_v = np.cumsum(kind == V)[f_sel]
    if (cv < 0).any() or (cv >= np.repeat(so_far_v, sizes)).any():
        return None
    cn = np.full(len(cv), -1, np.int64)
    if has_n and with_normals:
        cn = idx[:, -1] - 1
        so_far_n = np.cumsum(kind == VN)[f_sel]
        if (cn < 0).any() or (cn >= np.repeat(so_far_n, sizes)).any():
            return None
    # Each face's usemtl group: that of the last usemtl line before it.
    group = np.full(len(starts), -1, np.int64)
    for i, g in group_at_line.items():
        group[i] = g
    marked = np.where(group >= 0, np.arange(len(starts)), -1)
    last = np.maximum.accumulate(marked)
    face_group = np.where(last[f_sel] >= 0, group[np.maximum(last[f_sel], 0)], -1)
    return _Parsed(
        pos=pos,
        v_line=v_sel + 1,
        colors=colors,
        vn=vn,
        vn_line=vn_sel + 1,
        corners_v=cv,
        corners_n=cn,
        face_sizes=sizes.astype(np.int64),
        face_line=f_sel + 1,
        face_group=face_group,
        group_names=st["group_names"],
        group_line=st["group_line"],
        libraries=st["libraries"],
        counts=st["counts"],
        every_corner_has_a_normal=has_n,
    )


def _assemble(
    parsed: _Parsed, where: str, with_normals: bool, folder: Path | None
) -> FileMesh:
    """The mesh from what a parser found: polygons fanned, values checked where a
    face uses them, (v, vn) pairs made vertices, materials read."""
    pos, cv, cn, sizes = (
        parsed.pos,
        parsed.corners_v,
        parsed.corners_n,
        parsed.face_sizes,
    )
    v_line, counts = parsed.v_line, parsed.counts
    # Fan each polygon from its first corner: (c0, c_k, c_k+1).
    start = np.cumsum(sizes) - sizes
    n_tri = np.maximum(sizes - 2, 0)
    if (sizes == 3).all():
        tri_corners = np.arange(3 * len(sizes)).reshape(-1, 3)
    else:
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
    col = parsed.colors
    if col is not None:
        bad = used & ~np.isfinite(col).all(axis=1)
        if bad.any():
            i = int(np.argmax(bad))
            raise MeshError(
                f"{where}: line {v_line[i]}: vertex {i + 1} colour = "
                f"{col[i].tolist()}: not finite"
            )
    normals = None
    n_vn = len(parsed.vn)
    if with_normals and n_vn and (cn >= 0).any():
        nrm = parsed.vn
        used_n = np.zeros(n_vn, bool)
        used_n[cn[cn >= 0]] = True
        bad_n = np.flatnonzero(used_n & ~np.isfinite(nrm).all(axis=1))
        if len(bad_n):
            i = int(bad_n[0])
            raise MeshError(
                f"{where}: line {parsed.vn_line[i]}: normal {i + 1} = "
                f"{nrm[i].tolist()}: not finite"
            )
        missing = cn < 0
        if missing.any():
            c = int(np.argmax(missing))
            line_of_corner = np.repeat(parsed.face_line, sizes)[c]
            raise MeshError(
                f"{where}: line {line_of_corner}: a face corner without a normal "
                "(v//vn) while others have one; normals = 'file' needs them all"
            )
        # One vertex per distinct (v, vn) pair: a sort of one int64 key per corner.
        key = cv * np.int64(n_vn) + cn
        uniq, inv = np.unique(key, return_inverse=True)
        inv = inv.ravel()
        faces = inv[tri_corners]
        normals = nrm[uniq % n_vn]
        if col is not None:
            col = col[uniq // n_vn]
        pos = pos[uniq // n_vn]
    else:
        faces = cv[tri_corners] if len(tri_corners) else np.zeros((0, 3), np.int64)
    n_faces = len(sizes)
    found = f"{len(parsed.pos):,} vertices, {n_faces:,} faces" + "".join(
        f", {n:,} {name}"
        for name, n in (
            ("lines (l)", counts["l"]),
            ("points (p)", counts["p"]),
            ("normals (vn)", n_vn),
        )
        if n
    )
    ignored = Ignored(where.split(" = ")[-1])
    if counts["l"] or counts["p"]:
        ignored.add("lines and points (l, p)")
    # Each triangle of a fanned polygon keeps its polygon's group.
    groups = np.repeat(parsed.face_group, n_tri)
    materials, material_of_group, notes = _materials(
        parsed.libraries, parsed.group_names, parsed.group_line, folder, where, ignored
    )
    face_material = None
    if parsed.group_names:
        face_material = (
            np.array(material_of_group, np.int64)[groups]
            if len(groups)
            else np.zeros(0, np.int64)
        )
        face_material = np.where(groups < 0, -1, face_material)
    notes = [
        f"{counts['o'] or 1} object(s), {n_faces:,} faces, {len(parsed.pos):,} vertices"
        + (", vertex colours (v x y z r g b)" if col is not None else "")
        + (f", {n_vn:,} normals (vn)" if n_vn else ""),
        *notes,
    ]
    return FileMesh(
        pos,
        faces.astype(np.int64, copy=False).reshape(-1, 3),
        normals,
        col,
        found,
        face_material=face_material,
        materials=materials,
        ignored=ignored.lines(),
        notes=tuple(notes),
        has_normals=bool(n_vn) and parsed.every_corner_has_a_normal,
    )


def _libraries(text: str, folder: Path) -> list[Path] | None:
    """The files an ``mtllib`` line names: the whole rest of the line when that is a
    file (a name with spaces), else each of its words; None where none exists."""
    if "\0" in text:
        return [folder / text]  # reading it fails, and says so (never a ValueError)
    whole = folder / text
    if text and whole.is_file():
        return [whole]
    return [folder / w for w in text.split()] or None


def _materials(libraries, group_names, group_line, folder, where, ignored):
    """The file's materials (one per usemtl name a library defines), each group's
    index into them (-1: undefined), and notes for --explain."""
    defined: dict[str, FileMaterial] = {}
    notes = []
    missing = False  # a library is missing: its names are not warned one by one
    if folder is not None:
        for text, line_no in libraries:
            for path in _libraries(text, folder) or []:
                label = path.name
                try:
                    data = path.read_bytes()
                except (OSError, ValueError) as exc:  # ValueError: a NUL byte
                    why = getattr(exc, "strerror", None) or exc
                    ignored.add(
                        f"material library {short_repr(label, 80)}",
                        f"mtllib, line {line_no}",
                        f"cannot be read ({why}); its faces get the default material",
                    )
                    missing = True
                    continue
                found = read_mtl(data, label, ignored)
                notes.append(f"materials: {label}: {len(found)} defined")
                for m in found:
                    defined.setdefault(m.name, m)  # the first library's wins
    elif libraries:
        notes.append("materials: libraries not read (no folder)")
    if folder is not None and group_names and not libraries:
        ignored.add(
            f"usemtl {short_repr(group_names[0], 60)}",
            f"line {group_line[group_names[0]]}",
            f"and {len(group_names) - 1} more name materials, but the file names "
            "no material library (mtllib); their faces get the default material",
        )
        missing = True
    materials, index = [], []
    for name in group_names:
        m = defined.get(name)
        if m is None:
            index.append(-1)
            if folder is not None and not missing:
                ignored.add(
                    f"usemtl {short_repr(name, 60)}",
                    f"line {group_line[name]}",
                    "is defined by no material library; its faces get the default "
                    "material",
                )
            continue
        index.append(len(materials))
        materials.append(m)
    return tuple(materials), index, notes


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
