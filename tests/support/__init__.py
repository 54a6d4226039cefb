"""Shared test harnesses: verification-only code the renderer never imports."""

from pathlib import Path

#: The repository's root (demos, scenes, benchmarks).
ROOT = Path(__file__).resolve().parents[2]
