"""Mesh loading, vertex normals (weighted averaging) and crease splitting."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from gpu_shading import MeshError
from gpu_shading.mesh import load_mesh, prepare, vertex_normals
from gpu_shading.scene import MeshSpec, Object, Scene, make_transform


def spec(kind, **p):
    return MeshSpec(kind, tuple(sorted(p.items())))


def test_weightings_differ_as_the_formulas_say():
    # Vertex 0 joins a large face (area 2, angle 90 deg) in z=0 and a small face
    # (area 0.5, angle 90 deg) in x=0.
    P = np.array([[0, 0, 0], [2, 0, 0], [0, 2, 0], [0, 0, 1], [0, 1, 0.0]])
    F = np.array([[0, 1, 2], [0, 4, 3]])
    _, _, nu, _ = vertex_normals(P, F, "uniform")
    _, _, na, _ = vertex_normals(P, F, "area")
    _, _, ng, _ = vertex_normals(P, F, "angle")
    n1, n2 = np.array([0, 0, 1.0]), np.array([1.0, 0, 0])
    np.testing.assert_allclose(nu[0], (n1 + n2) / np.sqrt(2))
    a = 2 * n1 + 0.5 * n2
    np.testing.assert_allclose(na[0], a / np.linalg.norm(a))
    np.testing.assert_allclose(ng[0], (n1 + n2) / np.sqrt(2))  # both angles 90 deg


def test_crease_splits_a_cylinder_rim_but_not_its_side():
    m = load_mesh(spec("cylinder", radius=1.0, height=2.0, sections=16))
    P, F, N, src = vertex_normals(m.positions, m.faces, "area", crease_deg=45)
    assert len(P) > len(m.positions)  # the rims were split
    side = np.abs(N[:, 2]) < 1e-9
    cap = np.abs(np.abs(N[:, 2]) - 1) < 1e-9
    assert (side | cap).all()  # every normal is either radial or axial, nothing between
    radial = np.linalg.norm(P[side][:, :2], axis=1)
    # Side normals stay close to radial (the quads' diagonals make them asymmetric).
    cos = np.sum(N[side][:, :2] * P[side][:, :2], axis=1) / radial
    assert cos.min() > 0.99
    # Without crease splitting the rim normals are blended.
    _, _, N2, _ = vertex_normals(m.positions, m.faces, "area")
    assert (np.abs(N2[:, 2]) > 0.1).any() and (np.abs(N2[:, 2]) < 0.99).any()


def test_cancelling_face_normals_fall_back_to_a_face_normal():
    # Two coincident triangles with opposite winding: normals cancel at every vertex.
    P = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.0]])
    F = np.array([[0, 1, 2], [0, 2, 1]])
    _, _, N, _ = vertex_normals(P, F, "area")
    np.testing.assert_allclose(np.linalg.norm(N, axis=1), 1.0)


def test_file_mesh_round_trip(tmp_path):
    box = trimesh.creation.box(extents=(1, 2, 3))
    path = tmp_path / "box.ply"
    box.export(path)
    m = load_mesh(spec("file", file="box.ply"), base_dir=str(tmp_path))
    assert m.faces.shape == (12, 3)
    np.testing.assert_allclose(np.ptp(m.positions, axis=0), [1, 2, 3])


def test_missing_file_and_bad_inline_data_name_the_problem(tmp_path):
    with pytest.raises(MeshError, match="no such file"):
        load_mesh(spec("file", file="nope.obj"), base_dir=str(tmp_path), where="o[0]")
    tri = spec(
        "triangles",
        positions=((0, 0, 0), (1, 0, 0), (0, float("nan"), 0)),
        indices=((0, 1, 2),),
    )
    with pytest.raises(MeshError, match=r"positions\[2\].*not finite"):
        load_mesh(tri)
    tri = spec(
        "triangles",
        positions=((0, 0, 0), (1, 0, 0), (0, 1, 0)),
        indices=((0, 1, 2), (0, 1, 3)),
    )
    with pytest.raises(
        MeshError, match=r"faces\[1\] = \[0, 1, 3\]: index out of range"
    ):
        load_mesh(tri)


def test_prepare_transforms_positions_and_normals_to_world():
    t = make_transform(translate=(1, 2, 3), scale=(2, 1, 1))
    obj = Object(mesh=spec("icosphere", subdivisions=1, radius=1.0), transform=t)
    d = prepare(Scene(objects=(obj, obj)))
    assert d.faces.shape[0] == 2 * 80 and d.faces.max() == len(d.positions) - 1
    np.testing.assert_allclose(d.positions[:, 0].max(), 3.0, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(d.normals, axis=1), 1.0)
    # Normals of a scaled sphere follow the inverse transpose: ellipsoid gradient.
    q = d.positions - [1, 2, 3]
    grad = q / np.array([4.0, 1.0, 1.0])
    grad /= np.linalg.norm(grad, axis=1, keepdims=True)
    assert np.mean(np.sum(grad * d.normals, 1)) > 0.99
    assert (d.face_material[:80] == 0).all() and (d.face_material[80:] == 1).all()


@pytest.mark.parametrize(
    "kind, params, faces",
    [
        ("icosphere", {"subdivisions": 2, "radius": 1.0}, 320),
        ("box", {"extents": (1.0, 1.0, 1.0)}, 12),
        ("plane", {"size": (2.0, 2.0), "subdivisions": 3}, 18),
        (
            "torus",
            {
                "major_radius": 1.0,
                "minor_radius": 0.3,
                "major_sections": 8,
                "minor_sections": 6,
            },
            96,
        ),
        ("uv_sphere", {"segments": 8, "rings": 4, "radius": 1.0}, None),
        ("cylinder", {"radius": 1.0, "height": 1.0, "sections": 8}, None),
    ],
)
def test_primitives(kind, params, faces):
    m = load_mesh(spec(kind, **params))
    assert np.isfinite(m.positions).all() and len(m.faces) > 0
    if faces is not None:
        assert len(m.faces) == faces


@pytest.mark.parametrize("suffix", ["obj", "ply", "stl", "off", "glb"])
def test_every_trimesh_format_loads_the_same_triangles(tmp_path, suffix):
    src = trimesh.creation.icosphere(subdivisions=1)
    path = tmp_path / f"ico.{suffix}"
    src.export(path)
    m = load_mesh(spec("file", file=path.name), base_dir=str(tmp_path))
    assert m.faces.shape == (80, 3)
    # Same surface: every loaded vertex lies on the unit sphere, and the area matches.
    np.testing.assert_allclose(np.linalg.norm(m.positions, axis=1), 1.0, atol=1e-6)
    p = m.positions[m.faces]
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    assert area.sum() == pytest.approx(src.area, rel=1e-6)
