"""Test meshes written the way real files are: a sphere as PLY triangle strips (the
layout of range scans), and a "teapot-like" mesh whose patches each carry their own
copy of the boundary vertices (3,644 -> 3,241 vertices in the well-known teapot)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh


def strip_sphere(rings: int, segments: int, radius: float = 1.0):
    """A UV sphere as triangle strips: ``(positions float64 [n, 3], strips)``, one
    strip per band between rings plus one per polar cap; the caps alternate with the
    pole, so they contain degenerate (repeated-index) triangles, as joined strips do.
    Counter-clockwise from outside."""
    theta = np.linspace(0, np.pi, rings + 1)[1:-1]  # ring latitudes, poles excluded
    phi = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    ring = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1)
    pos = np.concatenate([ring.reshape(-1, 3), [[0, 0, 1], [0, 0, -1]]]) * radius
    north, south = len(pos) - 2, len(pos) - 1
    idx = np.arange((rings - 1) * segments).reshape(rings - 1, segments)
    strips = []
    for i in range(rings - 2):  # band between ring i (north) and ring i + 1
        a, b = idx[i], idx[i + 1]
        s = np.stack([a, b], 1).ravel()
        strips.append(np.concatenate([s, s[:2]]))  # close the band
    cap_n = [north]
    for j in list(range(segments)) + [0]:
        cap_n += [idx[0][j], north]
    strips.append(np.array(cap_n[1:-1][::-1]))
    cap_s = []
    for j in list(range(segments)) + [0]:
        cap_s += [idx[-1][j], south]
    strips.append(np.array(cap_s[:-1]))
    return pos, strips


def write_strip_ply(path: Path, positions, strips, fmt: str = "ascii") -> Path:
    """Write ``element tristrips 1`` with all strips joined by -1 restarts, in
    ``ascii``, ``binary_little_endian`` or ``binary_big_endian``."""
    joined = np.concatenate([np.append(s, -1) for s in strips])[:-1].astype(np.int32)
    head = (
        f"ply\nformat {fmt} 1.0\ncomment made by tests/meshgen.py\n"
        f"element vertex {len(positions)}\nproperty float x\nproperty float y\n"
        "property float z\nelement tristrips 1\nproperty list int int vertex_indices\n"
        "end_header\n"
    )
    pos = np.asarray(positions, np.float32)
    if fmt == "ascii":
        body = "".join(f"{x} {y} {z}\n" for x, y, z in pos.tolist())
        body += f"{len(joined)} " + " ".join(map(str, joined.tolist())) + "\n"
        Path(path).write_bytes(head.encode() + body.encode())
    else:
        e = "<" if fmt == "binary_little_endian" else ">"
        body = pos.astype(e + "f4").tobytes()
        body += np.array([len(joined)], e + "i4").tobytes()
        body += joined.astype(e + "i4").tobytes()
        Path(path).write_bytes(head.encode() + body)
    return Path(path)


def strips_to_triangles(strips) -> np.ndarray:
    """Reference decoder, one triangle at a time (the format's definition)."""
    out = []
    for s in strips:
        for k in range(len(s) - 2):
            a, b, c = (
                (s[k], s[k + 1], s[k + 2]) if k % 2 == 0 else (s[k + 1], s[k], s[k + 2])
            )
            if len({a, b, c}) == 3:
                out.append((a, b, c))
    return np.array(out, np.int64).reshape(-1, 3)


def canonical(faces: np.ndarray) -> set:
    """Faces as a set of rotation-normalised tuples (orientation kept)."""
    out = set()
    for f in np.asarray(faces).tolist():
        k = f.index(min(f))
        out.add(tuple(f[k:] + f[:k]))
    return out


def patched(positions, faces, n_patches: int = 8):
    """Split a mesh into ``n_patches`` groups of faces (by azimuth of the centroid) and
    give each group its own copy of its vertices, as patch-based models do: the same
    surface, with duplicated vertices along every patch boundary."""
    p = np.asarray(positions)[faces].mean(axis=1)
    group = ((np.arctan2(p[:, 1], p[:, 0]) + np.pi) / (2 * np.pi) * n_patches).astype(
        int
    )
    group = np.minimum(group, n_patches - 1)
    pos_out, faces_out, offset = [], [], 0
    for g in range(n_patches):
        fg = faces[group == g]
        used, inv = np.unique(fg, return_inverse=True)
        pos_out.append(np.asarray(positions)[used])
        faces_out.append(inv.reshape(-1, 3) + offset)
        offset += len(used)
    return np.concatenate(pos_out), np.concatenate(faces_out)


def write_obj(path: Path, positions, faces, normals=None) -> Path:
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in np.asarray(positions).tolist()]
    if normals is not None:
        lines += [f"vn {x!r} {y!r} {z!r}" for x, y, z in np.asarray(normals).tolist()]
        lines += [
            f"f {a + 1}//{a + 1} {b + 1}//{b + 1} {c + 1}//{c + 1}"
            for a, b, c in np.asarray(faces).tolist()
        ]
    else:
        lines += [
            f"f {a + 1} {b + 1} {c + 1}" for a, b, c in np.asarray(faces).tolist()
        ]
    Path(path).write_text("\n".join(lines) + "\n")
    return Path(path)


SCENE_HEAD = (
    '[output]\nsize = [64, 64]\n[[lights]]\ntype = "ambient"\nintensity = 0.2\n'
    '[[lights]]\ntype = "directional"\ndirection = [0.3, 0.5, 1]\n'
    "[camera]\neye = [0, 0, 3.5]\n"
)


def scene_with(tmp_path, mesh_line: str, extra: str = ""):
    from gpu_shading import load_scene

    p = tmp_path / "scene.toml"
    p.write_text(SCENE_HEAD + f"[[objects]]\nmesh = {mesh_line}\n{extra}")
    return load_scene(p)


def teapot_like_scene(tmp_path, weld: str, backend_size=(96, 96)):
    ico = trimesh.creation.icosphere(subdivisions=3)
    P, F = patched(ico.vertices, ico.faces)
    write_obj(tmp_path / "teapot.obj", P, F)
    extra = (f"weld = {weld}\n" if weld else "") + (
        "material = { ks = 0.5, shininess = 40 }\n"
    )
    s = scene_with(tmp_path, '{ file = "teapot.obj" }', extra)
    return s.with_output(width=backend_size[0], height=backend_size[1])
