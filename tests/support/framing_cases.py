"""Meshes in any unit and anywhere, as files, and the checks a framed first picture must
pass (tests/unit/test_framing.py, tests/gpu/test_framing_gpu.py)."""

from __future__ import annotations

import numpy as np
import pytest

from gpu_shading import framing

SIZE = (96, 96)


FAR = (1e4, -3e3, 5e3)


#: (format, scale, offset). OBJ and OFF are text (float64 round trip); PLY, STL and
#: GLB store float32 positions, whose spacing at 1e4 (~1e-3) is the size of a 1e-3
#: mesh: those files hold the small mesh 1e4 of its sizes away instead.
CASES = [
    ("obj", 1e-3, FAR),
    ("obj", 1e3, FAR),
    ("off", 1e-3, FAR),
    ("ply", 1e3, FAR),
    ("stl", 1e3, FAR),
    ("glb", 1e3, FAR),
    ("ply", 1e-3, (10.0, -3.0, 5.0)),
    ("stl", 1e-3, (10.0, -3.0, 5.0)),
    ("glb", 1e-3, (10.0, -3.0, 5.0)),
]


def make_mesh(scale: float, offset):
    import trimesh

    torus = trimesh.creation.torus(1.0, 0.35, 32, 12)
    box = trimesh.creation.box(extents=(0.6, 0.6, 0.6))
    box.apply_translation((1.9, 0.4, 0.2))
    m = trimesh.util.concatenate([torus, box])
    m.apply_scale(scale)
    m.apply_translation(offset)
    return m


@pytest.fixture(scope="module")
def mesh_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("meshes")
    out = {}
    for fmt, scale, offset in CASES:
        path = folder / f"part_{scale:g}_{offset[0]:g}.{fmt}"
        make_mesh(scale, offset).export(path)
        out[(fmt, scale, offset)] = path
    return out


def case_id(case):
    fmt, scale, offset = case
    return f"{fmt}-{scale:g}-at-{offset[0]:g}"


def frame_checks(result, scene, name):
    """The object fills a sensible part of the frame, inside the border, and is lit."""
    cov = result.gbuffer.coverage
    frac = cov.mean()
    assert 0.15 <= frac <= 0.80, f"{name}: covers {100 * frac:.1f} % of the frame"
    rows, cols = np.nonzero(cov.any(axis=1))[0], np.nonzero(cov.any(axis=0))[0]
    h, w = cov.shape
    assert rows[0] > 0 and cols[0] > 0 and rows[-1] < h - 1 and cols[-1] < w - 1, (
        f"{name}: touches the border (rows {rows[0]}-{rows[-1]}, "
        f"columns {cols[0]}-{cols[-1]})"
    )
    lum = result.linear[cov].mean(axis=1)
    bg = float(np.mean(scene.output.background))
    # Lit: most of the object is brighter than the background and ambient alone,
    # and the key light's highlight shows (k_s I_l adds up to 0.315 on top).
    ambient = framing.AMBIENT_INTENSITY * framing.NEUTRAL.ka[0]
    assert np.median(lum) > 2 * max(bg, ambient), f"{name}: median {np.median(lum)}"
    assert lum.max() > 0.6, f"{name}: no highlight (max {lum.max():.3f})"
