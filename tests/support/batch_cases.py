"""Test support for batches: collections that mix good files with broken ones, and a
worker function that misbehaves on purpose (a crash, a hang) for the items whose name
says so -- run in the batch's spawned worker processes, so it lives in a module."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

from gpu_shading import batch

from support import ROOT


def misbehaving(item: batch.Item, out_dir: str) -> batch.Result:
    """A worker's per-item function: ``crash*`` items kill their process with
    SIGSEGV (as a driver fault would), ``hang*`` items sleep for a minute, the rest
    render as a batch does."""
    stem = Path(item.name).name
    if stem.startswith("crash"):
        os.kill(os.getpid(), signal.SIGSEGV)
    if stem.startswith("hang"):
        time.sleep(60)
    return batch.render_item(batch.worker_renderer(), item, out_dir)


def mixed_folder(folder: Path) -> dict[str, str]:
    """Good files (others' samples, a demo scene, a knot) and broken ones
    (truncated, empty, binary garbage, NaN vertices, a face count beyond memory):
    name -> "ok" or the cause the log must give."""
    folder.mkdir(parents=True, exist_ok=True)
    models = ROOT / "demos" / "models"
    (folder / "good").mkdir(exist_ok=True)
    for src in (models / "gltf" / "Box.gltf", models / "obj" / "cube-vertexcol.obj",
                ROOT / "demos" / "scenes" / "meshes" / "knot.obj",
                ROOT / "demos" / "scenes" / "lowpoly_sphere.toml"):  # fmt: skip
        (folder / "good" / src.name).write_bytes(src.read_bytes())
    (folder / "truncated.ply").write_bytes(b"ply\nformat ascii 1.0\nelement vertex 3\n")
    (folder / "empty.obj").write_bytes(b"")
    (folder / "garbage.glb").write_bytes(bytes(range(256)) * 8)
    (folder / "nan.obj").write_bytes(b"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (folder / "huge.ply").write_bytes(
        b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
        b"property float y\nproperty float z\nelement face 4000000000\n"
        b"property list uchar int vertex_indices\nend_header\n" + bytes(36)
    )
    return {
        "good/Box": "ok",
        "good/cube-vertexcol": "ok",
        "good/knot": "ok",
        "good/lowpoly_sphere": "ok",
        "truncated": "PLY header without 'end_header'",
        "empty": "no triangles to draw",
        "garbage": "garbage.glb",
        "nan": "not finite",
        "huge": "triangles; preparing them needs about",
    }
