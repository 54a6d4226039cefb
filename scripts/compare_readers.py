"""Our mesh-file readers against trimesh's on the same files: what each returns of a
glTF file's lights and unlit material, the error for a malformed accessor, and the
time to read a 1.3M-triangle binary PLY (vertex colours) and GLB.

    python scripts/compare_readers.py [--subdivisions 8]

Why gpu_shading/meshfiles/ has readers of its own (docs/decisions.md, "Mesh file
readers"). Prints the CPU model; timings are the best of 3.
"""

from __future__ import annotations

import argparse
import base64
import json
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import trimesh

from gpu_shading.imagetest import cpu_model
from gpu_shading.mesh import forget_files, load_mesh
from gpu_shading.meshfiles.ply import read_ply
from gpu_shading.scene import MeshSpec


def _ours(path: Path):
    forget_files()
    return load_mesh(MeshSpec("file", (("file", str(path)),)), ".", "t", True)


def _best(f, n: int = 3) -> float:
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def _triangle_gltf(folder: Path, count: int = 3) -> Path:
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32).tobytes()
    doc = {
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_lights_punctual", "KHR_materials_unlit"],
        "extensions": {
            "KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 2}]}
        },
        "buffers": [
            {
                "byteLength": len(pos),
                "uri": "data:application/octet-stream;base64,"
                + base64.b64encode(pos).decode(),
            }
        ],
        "bufferViews": [{"buffer": 0, "byteLength": len(pos)}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": count, "type": "VEC3"}
        ],
        "materials": [
            {
                "pbrMetallicRoughness": {"baseColorFactor": [0, 0.5, 1, 1]},
                "extensions": {"KHR_materials_unlit": {}},
            }
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "material": 0}]}],
        "nodes": [
            {"mesh": 0},
            {
                "translation": [0, 0, 5],
                "extensions": {"KHR_lights_punctual": {"light": 0}},
            },
        ],
        "scenes": [{"nodes": [0, 1]}],
    }
    path = folder / f"triangle_{count}.gltf"
    path.write_text(json.dumps(doc))
    return path


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--subdivisions", type=int, default=8)
    args = p.parse_args(argv)
    warnings.simplefilter("ignore")
    print(f"CPU: {cpu_model()}; trimesh {trimesh.__version__}")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        gl = _triangle_gltf(folder)
        scene = trimesh.load(gl)
        geom = next(iter(scene.geometry.values()))
        lights = [
            (type(x).__name__, scene.graph[x.name][0][:3, 3].round(2).tolist())
            for x in scene.lights
        ]
        print(f"glTF lights, trimesh: {lights}")
        m = _ours(gl)
        ours = [(type(x).__name__, x.position) for x in m.lights]
        print(f"glTF lights, ours:    {ours}")
        print(f"KHR_materials_unlit, trimesh: {type(geom.visual.material).__name__}")
        print(f"KHR_materials_unlit, ours:    {m.file_materials[0].material.model}")
        bad = _triangle_gltf(folder, -1)
        for name, f in (
            ("trimesh", lambda: trimesh.load(bad, force="mesh")),
            ("ours", lambda: _ours(bad)),
        ):
            try:
                f()
                print(f"count = -1, {name}: no error")
            except Exception as exc:  # noqa: BLE001 (what each one raises)
                print(f"count = -1, {name}: {type(exc).__name__}: {exc}")
        ico = trimesh.creation.icosphere(args.subdivisions)
        rgb = (np.abs(ico.vertices) * 255).astype(np.uint8)
        ico.visual.vertex_colors = np.c_[rgb, np.full(len(rgb), 255, np.uint8)]
        ply, glb = folder / "big.ply", folder / "big.glb"
        ply.write_bytes(ico.export(file_type="ply"))
        sc = trimesh.Scene()
        sc.add_geometry(ico)
        glb.write_bytes(sc.export(file_type="glb"))
        data = ply.read_bytes()
        print(f"{len(ico.faces):,} triangles, binary PLY with vertex colours and GLB:")
        rows = [
            ("PLY parse: read_ply / trimesh.load(process=False)",
             lambda: read_ply(data, "big.ply"),
             lambda: trimesh.load(ply, process=False)),
            ("PLY load: load_mesh / trimesh.load(force='mesh', process=False)",
             lambda: _ours(ply),
             lambda: trimesh.load(ply, force="mesh", process=False)),
            ("GLB load: load_mesh / trimesh.load(force='mesh', process=False)",
             lambda: _ours(glb),
             lambda: trimesh.load(glb, force="mesh", process=False)),
        ]  # fmt: skip
        for label, a, b in rows:
            ta, tb = _best(a), _best(b)
            print(f"  {label}: {ta * 1e3:.0f} / {tb * 1e3:.0f} ms ({ta / tb:.2f}x)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
