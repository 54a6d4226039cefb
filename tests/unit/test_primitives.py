"""The numpy primitives against trimesh.creation's, vertex for vertex, and the promise
they exist for: rendering a primitive scene never imports trimesh."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh.creation as tc

from gpu_shading import primitives

ROOT = Path(__file__).resolve().parents[2]


def same_mesh(mine, theirs) -> None:
    """Equal faces and bit-equal vertices: the primitives repeat trimesh's float64
    operations in its order, so there is no round-off to allow for (a difference of
    one ulp would already change some renders)."""
    positions, faces = mine
    assert positions.dtype == np.float64 and faces.dtype == np.int64
    np.testing.assert_array_equal(faces, np.asarray(theirs.faces))
    np.testing.assert_allclose(positions, np.asarray(theirs.vertices), rtol=0, atol=0)


def scaled_unit_mesh(mine, unit, factor: float) -> None:
    """A revolution below unit size (or beyond 1e10): the faces of the same
    primitive at unit size and its vertices scaled (trimesh's absolute tolerances
    would drop faces or overflow here; primitives' are relative to the size)."""
    positions, faces = mine
    np.testing.assert_array_equal(faces, unit[1])
    np.testing.assert_allclose(positions, unit[0] * factor, rtol=1e-12,
                               atol=1e-12 * factor)  # fmt: skip


def signed_volume(positions, faces) -> float:
    p = positions[faces]
    return float(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6)


# Edge values are the bounds gpu_shading.scene's validation allows (counts) and radii
# from tiny to large; below unit size trimesh's 1e-8 area threshold drops some or all
# of a revolution's triangles (holes, or an empty mesh at 1e-3), where primitives
# keeps them: there the revolutions are the unit-size ones, scaled.
@pytest.mark.parametrize("subdivisions", [0, 1, 2, 3, 5])
@pytest.mark.parametrize("radius", [1.0, 0.37, 1e-3, 2.5e4])
def test_icosphere(subdivisions, radius):
    same_mesh(
        primitives.icosphere(subdivisions, radius),
        tc.icosphere(subdivisions=subdivisions, radius=radius),
    )


@pytest.mark.slow
def test_icosphere_largest():  # subdivisions = 8: 1.3 M faces, ~3 s for both
    same_mesh(primitives.icosphere(8, 1.0), tc.icosphere(subdivisions=8, radius=1.0))


@pytest.mark.parametrize(
    "segments, rings",
    [(3, 2), (4, 3), (32, 16), (33, 17), (7, 40), (4096, 2), (3, 4096)],
)
@pytest.mark.parametrize("radius", [1.0, 0.05, 1e-3, 3e4])
def test_uv_sphere(segments, rings, radius):
    mine = primitives.uv_sphere(radius, rings, segments)
    if radius < 1.0:
        scaled_unit_mesh(mine, primitives.uv_sphere(1.0, rings, segments), radius)
        return
    same_mesh(mine, tc.uv_sphere(radius=radius, count=[rings + 1, segments + 1]))


def test_small_and_huge_revolutions_keep_their_faces():
    """trimesh's uv_sphere of radius 1e-3 has no faces (every one is under its 1e-8
    area threshold) and one of radius 1e12 overflows its vertex merge; these have
    the unit sphere's faces."""
    assert len(tc.uv_sphere(radius=1e-3, count=[17, 33]).faces) == 0
    unit = primitives.uv_sphere(1.0, 16, 32)
    for radius in (1e-3, 1e-9, 1e12):
        scaled_unit_mesh(primitives.uv_sphere(radius, 16, 32), unit, radius)
    scaled_unit_mesh(
        primitives.torus(1e-4, 3.5e-5, 48, 24),
        primitives.torus(1.0, 0.35, 48, 24),
        1e-4,
    )


@pytest.mark.parametrize(
    "major_sections, minor_sections",
    [(3, 3), (4, 5), (48, 24), (97, 25), (8192, 3), (3, 8192)],
)
@pytest.mark.parametrize("major_radius, minor_radius", [(1.0, 0.35), (0.2, 1.0)])
def test_torus(major_sections, minor_sections, major_radius, minor_radius):
    same_mesh(
        primitives.torus(major_radius, minor_radius, major_sections, minor_sections),
        tc.torus(
            major_radius=major_radius,
            minor_radius=minor_radius,
            major_sections=major_sections,
            minor_sections=minor_sections,
        ),
    )


@pytest.mark.parametrize("sections", [3, 16, 17, 8192])
@pytest.mark.parametrize("radius, height", [(1.0, 2.0), (0.3, 7.0), (1e-3, 1e-5)])
def test_cylinder(sections, radius, height):
    mine = primitives.cylinder(radius, height, sections)
    if max(radius, height / 2) < 1.0:
        unit = primitives.cylinder(1.0, height / radius, sections)
        scaled_unit_mesh(mine, unit, radius)
        return
    same_mesh(mine, tc.cylinder(radius=radius, height=height, sections=sections))


@pytest.mark.parametrize(
    "extents", [(2.0, 2.0, 2.0), (1.0, 2.0, 3.0), (1e-12, 1e-12, 1e-12), (0.3, 7, 1e6)]
)
def test_box(extents):
    same_mesh(primitives.box(extents), tc.box(extents=extents))


@pytest.mark.parametrize(
    "mesh",
    [
        primitives.icosphere(1, 1.0),
        primitives.uv_sphere(1.0, 4, 5),
        primitives.torus(1.0, 0.3, 8, 6),
        primitives.cylinder(1.0, 2.0, 7),
        primitives.box((1.0, 2.0, 3.0)),
        primitives.plane((2.0, 3.0), 2)[:2],
    ],
    ids=["icosphere", "uv_sphere", "torus", "cylinder", "box", "plane"],
)
def test_faces_wind_counter_clockwise_seen_from_outside(mesh):
    positions, faces = mesh
    if np.ptp(positions[:, 2]) == 0:  # the plane faces +z
        p = positions[faces]
        assert (np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2] > 0).all()
    else:  # closed: outward faces enclose a positive volume
        assert signed_volume(positions, faces) > 0


KINDS = ("icosphere", "uv_sphere", "torus", "box", "cylinder", "plane")


def test_rendering_a_primitive_scene_does_not_import_trimesh(tmp_path):
    # A fresh process: the CLI's modules, then the demo scene and a scene of every
    # primitive (defaults filled in by validation) through prepare, which is all a
    # render does with meshes before the GPU.
    every = tmp_path / "every.toml"
    every.write_text(
        "".join(f'[[objects]]\nmesh = {{ primitive = "{k}" }}\n' for k in KINDS)
    )
    code = f"""
import sys
import gpu_shading.cli
from gpu_shading import load_scene
from gpu_shading.mesh import prepare
for path in ({str(ROOT / "demos/scenes/lowpoly_sphere.toml")!r}, {str(every)!r}):
    assert prepare(load_scene(path)).n_faces > 0
print(sorted(m for m in sys.modules if m.split(".")[0] in ("trimesh", "scipy")))
"""
    r = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert r.stdout.strip() == "[]", r.stdout
