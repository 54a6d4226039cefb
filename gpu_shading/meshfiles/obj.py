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


def read_obj(
    data: bytes, where: str, with_normals: bool, folder: Path | None = None
) -> FileMesh:
    """Parse an OBJ file (bytes); see the module docstring for what is read.
    ``folder``: where its material libraries are (None: none are read)."""
    text = data.decode("latin-1")  # numbers are ASCII; names may be in any encoding
    v, v_line, colors, vn, vn_line = [], [], [], [], []
    corners_v, corners_n, face_sizes, face_line = [], [], [], []
    every_corner_has_a_normal = True
    counts = {"l": 0, "p": 0, "vt": 0, "o": 0}
    libraries: list[tuple[str, int]] = []  # (the mtllib line's text, line number)
    group_names: list[str] = []  # usemtl names in order of first use
    group_of: dict[str, int] = {}
    group_line: dict[str, int] = {}
    face_group: list[int] = []
    current = -1
    for line_no, line in enumerate(text.splitlines(), 1):
        line = INLINE_COMMENT.sub("", line)
        tok = line.split()
        if not tok or tok[0].startswith("#"):
            continue
        kw = tok[0]
        if kw == "usemtl":
            name = line.strip()[len("usemtl") :].strip()
            if name not in group_of:
                group_of[name] = len(group_names)
                group_names.append(name)
                group_line[name] = line_no
            current = group_of[name]
        elif kw == "mtllib":
            libraries.append((line.strip()[len("mtllib") :].strip(), line_no))
        elif kw == "v":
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
            face_group.append(current)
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
    ignored = Ignored(where.split(" = ")[-1])
    if counts["l"] or counts["p"]:
        ignored.add("lines and points (l, p)")
    # Each triangle of a fanned polygon keeps its polygon's group.
    groups = np.repeat(np.array(face_group, np.int64), n_tri)
    materials, material_of_group, notes = _materials(
        libraries, group_names, group_line, folder, where, ignored
    )
    face_material = None
    if group_names:
        face_material = (
            np.array(material_of_group, np.int64)[groups]
            if len(groups)
            else np.zeros(0, np.int64)
        )
        face_material = np.where(groups < 0, -1, face_material)
    notes = [
        f"{counts['o'] or 1} object(s), {len(face_sizes):,} faces, {len(v):,} vertices"
        + (", vertex colours (v x y z r g b)" if col is not None else "")
        + (f", {len(vn):,} normals (vn)" if vn else ""),
        *notes,
    ]
    return FileMesh(
        pos,
        faces.astype(np.int64).reshape(-1, 3),
        normals,
        col,
        found,
        face_material=face_material,
        materials=materials,
        ignored=ignored.lines(),
        notes=tuple(notes),
        has_normals=bool(vn) and every_corner_has_a_normal,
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
