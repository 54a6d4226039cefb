"""The WGSL variants of ``scripts/ab`` (timed by ``scripts/wgsl_ab.py``, cited in
docs/performance.md) still apply: every piece a variant replaces is in its file, so a
change to the shaders cannot leave a variant that silently measures nothing."""

from __future__ import annotations

import runpy
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FILES = sorted((ROOT / "scripts" / "ab").glob("*.py"))


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_every_variant_applies(path):
    variants = runpy.run_path(str(path))["VARIANTS"]
    assert variants
    for name, patch in variants.items():
        for file, old, new in patch:
            text = (ROOT / "wgsl" / file).read_text()
            assert old in text, f"{path.name} {name!r}: {file} has no {old[:60]!r}"
            assert new != old
