"""Write ``demos/scenes/meshes/knot.obj``: a tube around a trefoil knot.

The file is shipped with the demos (so the file-mesh scene works without running this);
run ``python -m demos.make_knot`` to regenerate it. You should see nothing but the file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def knot_mesh(n_along: int = 180, n_around: int = 12, tube: float = 0.28):
    """Positions float64 [n_along * n_around, 3] and faces int64 [2 n, 3]."""
    t = np.linspace(0, 2 * np.pi, n_along, endpoint=False)
    c = (
        np.stack(
            [
                np.sin(t) + 2 * np.sin(2 * t),
                np.cos(t) - 2 * np.cos(2 * t),
                -np.sin(3 * t),
            ],
            1,
        )
        * 0.45
    )
    d = np.roll(c, -1, 0) - np.roll(c, 1, 0)
    T = d / np.linalg.norm(d, axis=1, keepdims=True)
    ref = np.array([0.0, 0.0, 1.0])
    Nv = np.cross(T, ref)
    Nv /= np.linalg.norm(Nv, axis=1, keepdims=True)
    B = np.cross(T, Nv)
    a = np.linspace(0, 2 * np.pi, n_around, endpoint=False)
    ring = (
        np.cos(a)[None, :, None] * Nv[:, None] + np.sin(a)[None, :, None] * B[:, None]
    )
    pos = (c[:, None] + tube * ring).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n_along), np.arange(n_around), indexing="ij")
    v00 = i * n_around + j
    v10 = ((i + 1) % n_along) * n_around + j
    v01 = i * n_around + (j + 1) % n_around
    v11 = ((i + 1) % n_along) * n_around + (j + 1) % n_around
    faces = np.concatenate(
        [
            np.stack([v00, v10, v11], -1).reshape(-1, 3),
            np.stack([v00, v11, v01], -1).reshape(-1, 3),
        ]
    )
    return pos, faces


def write_obj(
    path: Path,
    pos: np.ndarray,
    faces: np.ndarray,
    header: str = "trefoil knot tube, written by demos/make_knot.py",
    digits: int = 6,
) -> None:
    """A plain OBJ: one comment line, ``v`` lines with ``digits`` decimals, 1-based
    ``f`` lines (the demo meshes' writer, shared by make_vase)."""
    lines = [f"# {header}"]
    lines += [f"v {x:.{digits}f} {y:.{digits}f} {z:.{digits}f}" for x, y, z in pos]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")


def render(out_dir=None) -> Path:
    path = Path(__file__).parent / "scenes" / "meshes" / "knot.obj"
    write_obj(path, *knot_mesh())
    return path


if __name__ == "__main__":
    print(render())
