"""Seeded generators of bad scene files and bad mesh files
(tests/integration/test_fuzz.py).

Scenes are mutations of the demo scenes in demos/scenes/: either of a parsed value
(replaced by a hostile one, deleted, or joined by an unknown key; the key path is
recorded so the test can ask that the error names it) or of the text (bytes flipped,
lines cut or repeated, non-UTF-8 bytes, deep nesting, a truncated file). Meshes are
mutations of small OBJ, PLY (ascii, binary, triangle strips) and STL files: indices
out of range or 0, NaN and Inf, faces removed or collapsed, element counts changed,
bytes flipped, truncation. Every case is a function of its seed alone.
"""

from __future__ import annotations

import json
import math
import random
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
DEMO_SCENES = sorted((ROOT / "demos" / "scenes").glob("*.toml"))

HOSTILE = [
    10**400,
    -(10**400),
    2**63,
    1e308,
    -1e308,
    1e39,
    1e19,
    1e-19,
    1e-39,
    1e-300,
    -1e-300,
    5e-324,
    0,
    -0.0,
    -1,
    math.nan,
    math.inf,
    -math.inf,
    "",
    "x" * 300,
    "caf\u00e9 \u2603",
    True,
    False,
    [],
    [1],
    [1, 2, 3, 4],
    [0, 0, 0],
    [[1, 2, 3]],
    ["a", "b", "c"],
    [1e300, 1e300, 1e300],
    [1e-300, 0, 0],
    {},
    {"x": 1},
    [[[[[[1]]]]]],
    4096,
    100000,
    16385,
    [100000, 100000],
    [8192, 8192],
    [0, 0],
    [1, 1],
]

#: Parameters that make a lot of work, tried on primitives.
BIG_PARAMS = [
    ("subdivisions", 9),
    ("subdivisions", 8),
    ("segments", 4096),
    ("rings", 4096),
    ("major_sections", 8192),
    ("minor_sections", 8192),
    ("sections", 8192),
]


@dataclass
class Case:
    name: str
    path: Path
    #: The key path that was mutated (value mutations), or None (text mutations).
    key: str | None
    #: What was done, for the report.
    what: str = ""


# ----------------------------------------------------------------- TOML writer


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v) if abs(v) < 10**4000 else "1" + "0" * 4000
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string for these characters
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return (
            "{ "
            + ", ".join(f"{_key(k)} = {_toml_value(x)}" for k, x in v.items())
            + " }"
        )
    raise TypeError(type(v))


def _key(k: str) -> str:
    return (
        k
        if k.replace("_", "").replace("-", "").isalnum() and k.isascii()
        else json.dumps(k)
    )


def to_toml(doc: dict) -> str:
    """Every top-level key as ``key = <inline value>`` (valid TOML)."""
    return "".join(f"{_key(k)} = {_toml_value(v)}\n" for k, v in doc.items())


# ------------------------------------------------------------ scene mutations


def _paths(node, prefix=""):
    """Every (path, parent, key) in a parsed document."""
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for k, v in items:
        path = (
            f"{prefix}[{k}]"
            if isinstance(node, list)
            else (f"{prefix}.{k}" if prefix else k)
        )
        yield path, node, k
        if isinstance(v, (dict, list)) and not (
            isinstance(v, list) and v and not isinstance(v[0], dict)
        ):
            yield from _paths(v, path)


def mutate_scene(seed: int, folder: Path, mesh_files: list[Path]) -> Case:
    rng = random.Random(seed)
    base = DEMO_SCENES[seed % len(DEMO_SCENES)]
    text = base.read_text(encoding="utf-8")
    path = folder / f"scene_{seed}.toml"
    kind = rng.random()
    if kind < 0.7:
        doc = tomllib.loads(text)
        # Relative mesh paths of the demo scenes keep working from the fuzz folder.
        for o in doc.get("objects", []):
            f = o.get("mesh", {}).get("file")
            if isinstance(f, str):
                o["mesh"]["file"] = str(base.parent / f)
        paths = list(_paths(doc))
        key, parent, k = rng.choice(paths)
        what = key
        r = rng.random()
        if r < 0.55:
            parent[k] = rng.choice(HOSTILE)
            what = f"{key} = {str(parent[k])[:40]}"
        elif r < 0.65:
            del parent[k]
            what = f"del {key}"
            key = None  # a deletion may be fine, or be reported under its parent
        elif r < 0.72:
            if isinstance(parent, dict):
                parent["colour_typo"] = 1
                what = f"{key}: unknown key added"
                key = (
                    (key.rsplit(".", 1)[0] + ".colour_typo")
                    if "." in key
                    else "colour_typo"
                )
            else:
                parent[k] = rng.choice(HOSTILE)
        elif r < 0.85 and doc.get("objects"):
            i = rng.randrange(len(doc["objects"]))
            o = doc["objects"][i]
            o["mesh"] = {
                "file": str(
                    rng.choice(
                        mesh_files
                        + [
                            Path("/dev/zero"),
                            folder,
                            folder / ("n" * 300 + ".obj"),
                            folder / "missing.ply",
                        ]
                    )
                )
            }
            if rng.random() < 0.3:
                o["normals"] = "file"
            elif rng.random() < 0.3:
                o["weld"] = rng.choice([True, 1e-3, -1, "yes"])
            key = f"objects[{i}]"
            what = f"{key}.mesh = {Path(o['mesh']['file']).name[:40]}"
        elif doc.get("objects"):
            i = rng.randrange(len(doc["objects"]))
            prim = rng.choice(["icosphere", "uv_sphere", "torus", "cylinder", "plane"])
            p, v = rng.choice(BIG_PARAMS)
            doc["objects"][i]["mesh"] = {"primitive": prim, p: v}
            key = f"objects[{i}]"
            what = f"{key}.mesh = {prim} {p} = {v}"
        else:
            parent[k] = rng.choice(HOSTILE)
        try:
            path.write_text(to_toml(doc), encoding="utf-8")
        except (TypeError, UnicodeEncodeError):
            path.write_text(text, encoding="utf-8")
            key = None
        return Case(
            f"scene-value-{seed}", path, key.split(".")[0] if key else None, what
        )
    data = bytearray(text.encode())
    r = rng.random()
    if r < 0.25:
        for _ in range(rng.randint(1, 8)):
            data[rng.randrange(len(data))] = rng.randrange(256)
    elif r < 0.4:
        data = data[: rng.randrange(len(data))]
    elif r < 0.55:
        lines = data.split(b"\n")
        i = rng.randrange(len(lines))
        lines.insert(i, lines[rng.randrange(len(lines))])
        if rng.random() < 0.5:
            del lines[rng.randrange(len(lines))]
        data = bytearray(b"\n".join(lines))
    elif r < 0.65:
        data += b"\nx = " + b"[" * rng.choice([50, 500, 5000]) + b"]" * 10
    elif r < 0.75:
        data = bytearray(rng.randbytes(rng.randint(0, 4096)))
    elif r < 0.85:
        data = bytearray(text.encode("utf-8").replace(b"a", b"\xe4", 3))
    else:
        data += f"\n[output]\nsize = [{rng.choice([1, 5000, 20000])}, 2]\n".encode()
    path.write_bytes(bytes(data))
    return Case(f"scene-text-{seed}", path, None)


# ------------------------------------------------------------- mesh mutations


def base_meshes(folder: Path) -> list[Path]:
    """Small valid mesh files in every format the loader reads."""
    import trimesh

    from support.meshgen import strip_sphere, write_strip_ply

    folder.mkdir(parents=True, exist_ok=True)
    ico = trimesh.creation.icosphere(subdivisions=1)
    out = []
    lines = [f"v {x} {y} {z}" for x, y, z in ico.vertices.tolist()]
    lines += [f"vn {x} {y} {z}" for x, y, z in ico.vertices.tolist()]  # unit sphere
    lines += [f"f {a}//{a} {b}//{b} {c}//{c}" for a, b, c in (ico.faces + 1).tolist()]
    (folder / "base.obj").write_text("\n".join(lines) + "\n")
    out.append(folder / "base.obj")
    for name, enc in (("base_ascii.ply", "ascii"), ("base_bin.ply", None)):
        data = trimesh.exchange.ply.export_ply(ico, encoding=enc or "binary")
        (folder / name).write_bytes(data)
        out.append(folder / name)
    for name, ascii_ in (("base_ascii.stl", True), ("base_bin.stl", False)):
        data = (
            trimesh.exchange.stl.export_stl_ascii(ico)
            if ascii_
            else (trimesh.exchange.stl.export_stl(ico))
        )
        (folder / name).write_bytes(data.encode() if isinstance(data, str) else data)
        out.append(folder / name)
    pos, strips = strip_sphere(5, 8)
    out.append(write_strip_ply(folder / "base_strips.ply", pos, strips, "ascii"))
    out.append(
        write_strip_ply(folder / "base_strips_be.ply", pos, strips, "binary_big_endian")
    )
    return out


def _mutate_text_mesh(rng: random.Random, text: str) -> str:
    lines = text.split("\n")
    r = rng.random()
    face_lines = [
        i
        for i, line in enumerate(lines)
        if line.startswith("f ")
        or (line[:1].isdigit() and len(line.split()) == 4 and line.split()[0] == "3")
    ]
    vert_lines = [i for i, line in enumerate(lines) if line.startswith("v ")]
    if r < 0.15 and face_lines:
        i = rng.choice(face_lines)
        tok = lines[i].split()
        j = rng.randrange(1, len(tok))
        tok[j] = rng.choice(["0", "-999", "99999", "2147483648", "x", "1/2/3/4", "nan"])
        lines[i] = " ".join(tok)
    elif r < 0.25 and face_lines:
        i = rng.choice(face_lines)
        lines[i] = " ".join(lines[i].split()[: rng.choice([1, 2, 3])])
    elif r < 0.35 and vert_lines:
        i = rng.choice(vert_lines)
        tok = lines[i].split()
        tok[rng.randrange(1, len(tok))] = rng.choice(
            ["nan", "inf", "-inf", "1e400", "1e39", "q"]
        )
        lines[i] = " ".join(tok)
    elif r < 0.45:
        lines = [line for line in lines if not line.startswith("f ")]
    elif r < 0.55 and face_lines:
        for i in face_lines:
            lines[i] = "f 1 1 1" if lines[i].startswith("f") else "3 0 0 0"
    elif r < 0.65:
        lines = lines[: rng.randrange(len(lines))]
    elif r < 0.75:
        lines.insert(
            rng.randrange(len(lines)),
            rng.choice(["vn nan 0 1", "f 1", "v 1 2", "l 1 2"]),
        )
    elif r < 0.85:
        # PLY element counts that disagree with the body.
        counts = [0, 1, 9, 10**6, 2**31]
        lines = [
            f"element {line.split()[1]} {rng.choice(counts)}"
            if line.startswith("element ") and len(line.split()) == 3
            else line
            for line in lines
        ]
    else:
        k = rng.randrange(len(lines))
        lines[k] = lines[k][::-1]
    return "\n".join(lines)


def mutate_mesh(seed: int, folder: Path, bases: list[Path]) -> Path:
    rng = random.Random(10_000 + seed)
    base = bases[seed % len(bases)]
    data = base.read_bytes()
    out = folder / f"mesh_{seed}{base.suffix}"
    binary = b"\0" in data[:4096] or b"binary" in data[:200]
    r = rng.random()
    if not binary and r < 0.7:
        out.write_text(
            _mutate_text_mesh(rng, data.decode("latin-1")), encoding="latin-1"
        )
        return out
    buf = bytearray(data)
    r = rng.random()
    if r < 0.3:
        for _ in range(rng.randint(1, 16)):
            buf[rng.randrange(len(buf))] = rng.randrange(256)
    elif r < 0.5:
        buf = buf[: rng.randrange(len(buf))]
    elif r < 0.6:
        buf = bytearray()
    elif r < 0.7:
        buf = bytearray(rng.randbytes(rng.randint(1, 2048)))
    elif r < 0.8 and base.suffix == ".stl" and binary:
        buf[80:84] = np.uint32(rng.choice([0, 1, 2**31, 2**32 - 1])).tobytes()
    elif r < 0.9 and data.startswith(b"ply"):
        head_end = buf.find(b"end_header")
        head = bytes(buf[:head_end]).replace(
            b"element vertex",
            b"element vertex 1" if rng.random() < 0.5 else b"element vertex 9",
        )
        buf = bytearray(head) + buf[head_end:]
    else:
        buf += rng.randbytes(rng.randint(1, 64))
    out.write_bytes(bytes(buf))
    return out


def mesh_scene(seed: int, folder: Path, mesh: Path) -> Case:
    """A small lit scene showing ``mesh``."""
    rng = random.Random(20_000 + seed)
    extra = rng.choice(
        [
            "",
            'normals = "file"\n',
            "weld = true\n",
            "weld = 1e-4\n",
            "crease_deg = 30\n",
            "material = { vertex_colors = true }\n",
        ]
    )
    text = (
        "[output]\nsize = [24, 24]\n[camera]\neye = [0, 0, 4]\n"
        '[[lights]]\ntype = "directional"\n'
        f"[[objects]]\nmesh = {{ file = {json.dumps(str(mesh))} }}\n{extra}"
    )
    path = folder / f"mesh_scene_{seed}.toml"
    path.write_text(text, encoding="utf-8")
    return Case(f"mesh-{seed}-{mesh.name}", path, "objects[0]")
