"""Hash every demo scene x backend x shading mode x interpolation (the 8-bit image).

    python scripts/render_manifest.py --write docs/manifest.json   # record
    python scripts/render_manifest.py --check docs/manifest.json   # compare

Used to show that a refactoring changes no pixel: record before, check after.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import gpu_shading

SCENES = sorted(Path(__file__).resolve().parents[1].glob("demos/scenes/*.toml"))
BACKENDS = ("reference", "pipeline", "compute")
MODES = ("flat", "gouraud", "phong")
INTERPOLATIONS = ("perspective", "screen")


def manifest() -> dict[str, str]:
    out = {}
    for path in SCENES:
        scene = gpu_shading.load_scene(path)
        for backend in BACKENDS:
            for mode in MODES:
                for interp in INTERPOLATIONS:
                    r = gpu_shading.render(
                        scene, backend=backend, shading=mode, interpolation=interp
                    )
                    key = f"{path.stem}/{backend}/{mode}/{interp}"
                    out[key] = hashlib.sha256(r.image.tobytes()).hexdigest()
                    print(key, out[key][:12], flush=True)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--write", type=Path)
    g.add_argument("--check", type=Path)
    args = ap.parse_args()
    got = manifest()
    if args.write:
        args.write.write_text(json.dumps(got, indent=1, sort_keys=True) + "\n")
        print(f"{len(got)} hashes written to {args.write}")
        return 0
    want = json.loads(args.check.read_text())
    bad = [k for k in sorted(set(want) | set(got)) if want.get(k) != got.get(k)]
    for k in bad:
        print(f"DIFFERS: {k}")
    print(f"{len(got) - len(bad)} of {len(want)} identical")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
