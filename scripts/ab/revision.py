"""The compute shaders of another git revision against the working tree's.

    AB_REVISION=1f5f0d2 python scripts/wgsl_ab.py dense scripts/ab/revision.py

The variant replaces every file of ``wgsl/compute`` that differs at that revision
(``HEAD`` by default) by its text there, so its passes are timed against the working
tree's, interleaved in one process. It measures shaders alone: the host side is the
working tree's, so it only works where the two revisions bind the same buffers of the
same sizes (docs/performance.md quotes it for 1f5f0d2 against the sixth round, whose
per-vertex buffer took the binding and the size of the clip-space positions). An
override constant the working tree's host sets but the old WGSL lacks is declared at
the end of the old file."""

import os
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
REV = os.environ.get("AB_REVISION", "HEAD")
#: Overrides the host sets that older raster modules lack (name: declaration).
_OVERRIDES = {"RECORD_ALL": "override RECORD_ALL: bool = false;"}


def _old(path: str) -> str | None:
    r = subprocess.run(
        ["git", "-C", str(ROOT), "show", f"{REV}:wgsl/{path}"],
        capture_output=True,
        text=True,
    )
    return r.stdout if r.returncode == 0 else None


def _patch() -> list[tuple[str, str, str]]:
    patch = []
    for f in sorted((ROOT / "wgsl" / "compute").glob("*.wgsl")):
        path = f"compute/{f.name}"
        cur, old = f.read_text(), _old(path)
        if old is None or old == cur:
            continue
        if path == "compute/raster.wgsl":
            old += "".join(
                f"\n{decl}\n"
                for name, decl in _OVERRIDES.items()
                if f"override {name}" in cur and f"override {name}" not in old
            )
        patch.append((path, cur, old))
    return patch


VARIANTS = {REV: _patch()}
#: Every file of the revision is replaced, whichever this adapter's modules load.
OPTIONAL_FILES = frozenset(f for f, _, _ in VARIANTS[REV])
