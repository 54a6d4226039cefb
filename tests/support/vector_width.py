"""The render sequence of tests/gpu/test_vector_width.py, and its child process.

    python tests/support/vector_width.py   # one line per render, then the hashes

prints ``render <key>`` before each render (so a crash names it) and, last, one JSON
object ``{"scene/backend/mode/interpolation": sha256 of the 8-bit image}``. Run it
with ``LP_NATIVE_VECTOR_WIDTH=128`` or ``256`` (and ``GPU_SHADING_ADAPTER=cpu``).
Kept free of pytest and of the other support modules, so the child starts quickly.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

SCENES = Path(__file__).resolve().parents[2] / "demos" / "scenes"

#: Scenes of different kinds (the first four crashed at 128 bits in issue 30):
#: a low-poly sphere, a grid of materials, several objects, a plane seen at a grazing
#: angle (guard-band clipping), point and spot lights, an orthographic camera, a mesh
#: read from a file.
SEQUENCE_SCENES = (
    "lowpoly_sphere",
    "material_grid",
    "spheres",
    "grazing_plane",
    "light_types",
    "orthographic",
    "knot_file",
)
MODES = ("phong", "gouraud", "flat")
#: The oracle renders this scene only (float64 numpy: ~0.1-0.5 s a frame).
ORACLE_SCENE = "lowpoly_sphere"
#: Scenes also rendered with screen-space interpolation (other varyings files).
SCREEN_SCENES = ("lowpoly_sphere", "grazing_plane")
#: How often each scene's sequence of modes is repeated in one process.
ROUNDS = 2


def sequence() -> list[tuple[str, str, str, str]]:
    """(scene, backend, mode, interpolation) in render order: per scene, the modes
    alternate ROUNDS times over, each on the GPU backends (and the oracle on
    ORACLE_SCENE, in the first round)."""
    out = []
    for scene in SEQUENCE_SCENES:
        interps = (
            ("perspective", "screen") if scene in SCREEN_SCENES else ("perspective",)
        )
        for rnd in range(ROUNDS):
            for mode in MODES:
                for interp in interps:
                    backends = ["pipeline", "compute"]
                    if scene == ORACLE_SCENE and rnd == 0:
                        backends.append("reference")
                    out += [(scene, b, mode, interp) for b in backends]
    return out


def child() -> int:
    """Render :func:`sequence` with one kept renderer per backend; print each key
    before its render (so a crash names it) and the hashes as one JSON line."""
    import gpu_shading

    renderers = {}
    scenes = {}
    hashes = {}
    for scene, backend, mode, interp in sequence():
        key = f"{scene}/{backend}/{mode}/{interp}"
        print("render", key, flush=True)
        if scene not in scenes:
            scenes[scene] = gpu_shading.load_scene(SCENES / f"{scene}.toml")
        if backend not in renderers:
            renderers[backend] = gpu_shading.Renderer(backend)
        r = renderers[backend].render(scenes[scene], shading=mode, interpolation=interp)
        digest = hashlib.sha256(r.image.tobytes()).hexdigest()
        if hashes.setdefault(key, digest) != digest:
            print(f"CHANGED {key}: a later round gave another image", flush=True)
            return 3
    print(json.dumps(hashes, sort_keys=True), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(child())
