"""Mesh loading, vertex normals (weighted averaging) and crease splitting."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from gpu_shading import MeshError
from gpu_shading.mesh import load_mesh, prepare, vertex_normals
from gpu_shading.scene import MeshSpec, Object, Scene, make_transform

from support.meshgen import scene_with, teapot_like_scene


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


def test_prepare_refuses_used_vertices_beyond_float32_reach_only():
    # Vertex 3 lies beyond gpu_shading.limits.GPU_MAX but no face uses it: accepted.
    far = spec(
        "triangles",
        positions=((0, 0, 0), (1, 0, 0), (0, 1, 0), (1e19, 0, 0)),
        indices=((0, 1, 2),),
    )
    assert prepare(Scene(objects=(Object(mesh=far),))).n_faces == 1
    used = spec("triangles", positions=far.get("positions"), indices=((0, 1, 3),))
    with pytest.raises(MeshError, match=r"vertex 3 at \[1e\+19, 0.0, 0.0\]"):
        prepare(Scene(objects=(Object(mesh=used),)))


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


# ---------------------------------------------------------- real-world mesh files


def test_tristrips_decode_as_the_format_defines():
    from gpu_shading.meshfiles.ply import decode_strips

    from support.meshgen import canonical, strip_sphere, strips_to_triangles

    pos, strips = strip_sphere(7, 9)
    joined = np.concatenate([np.append(s, -1) for s in strips])[:-1]
    faces = decode_strips(joined)
    assert canonical(faces) == canonical(strips_to_triangles(strips))
    assert len(faces) == 2 * 9 * (7 - 2) + 2 * 9  # bands + caps, degenerates dropped
    # Alternating winding keeps one orientation: every face points outwards.
    p = pos[faces]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert (np.sum(n * p.mean(axis=1), axis=1) > 0).all()
    # A restart marker starts a new strip: no triangle spans it.
    np.testing.assert_array_equal(
        decode_strips([0, 1, 2, -1, 3, 4, 5]), [[0, 1, 2], [3, 4, 5]]
    )
    np.testing.assert_array_equal(decode_strips([0, 1, 2, 3]), [[0, 1, 2], [2, 1, 3]])
    assert decode_strips([-1, 0, 1, -1, -1]).shape == (0, 3)


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian", "binary_big_endian"])
def test_ply_tristrips_load_as_triangles(tmp_path, fmt):
    from support.meshgen import (
        canonical,
        strip_sphere,
        strips_to_triangles,
        write_strip_ply,
    )

    pos, strips = strip_sphere(6, 10)
    path = write_strip_ply(tmp_path / "scan.ply", pos, strips, fmt)
    # trimesh alone sees a point cloud: the reason this reader exists.
    assert len(getattr(trimesh.load(str(path), process=False), "faces", [])) == 0
    m = load_mesh(spec("file", file="scan.ply"), base_dir=str(tmp_path))
    assert canonical(m.faces) == canonical(strips_to_triangles(strips))
    np.testing.assert_allclose(m.positions, pos, atol=1e-7)


def test_files_without_faces_name_what_was_found(tmp_path):
    (tmp_path / "v.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\n")
    with pytest.raises(MeshError, match=r"v\.obj.*3 vertices, 0 faces, 1 lines"):
        load_mesh(spec("file", file="v.obj"), str(tmp_path), "s.toml: objects[0]")
    pts = trimesh.PointCloud(np.random.default_rng(0).random((5, 3)))
    pts.export(tmp_path / "pts.ply")
    with pytest.raises(MeshError, match=r"5 vertices, 0 faces; elements: vertex"):
        load_mesh(spec("file", file="pts.ply"), str(tmp_path))
    from support.meshgen import write_strip_ply

    write_strip_ply(tmp_path / "empty.ply", np.zeros((4, 3)), [np.array([0, 1])])
    with pytest.raises(
        MeshError, match=r"4 vertices, 0 faces; elements: vertex, tristrips"
    ):
        load_mesh(spec("file", file="empty.ply"), str(tmp_path))
    (tmp_path / "z.stl").write_bytes(b"\0" * 80 + np.uint32(0).tobytes())
    with pytest.raises(MeshError, match=r"z\.stl"):
        load_mesh(spec("file", file="z.stl"), str(tmp_path))
    (tmp_path / "deg.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 1 1\nf 1 1 1\n")
    with pytest.raises(MeshError, match=r"2 faces: every face has zero area"):
        load_mesh(spec("file", file="deg.obj"), str(tmp_path))


@pytest.mark.parametrize(
    "body, match",
    [
        ("f 0 1 2", r"line 4: 'f 0 1 2': index 0 \(OBJ indices start at 1"),
        ("f 1 2", r"line 4: 'f 1 2': a face needs at least 3 vertices, got 2"),
        ("f 1 2 9", r"line 4: 'f 1 2 9': v index 9 is out of range \(3 defined"),
        ("f 1 2 -4", r"line 4: 'f 1 2 -4': v index -4 is out of range"),
        ("f 1 2 x", r"line 4: 'f 1 2 x': 'x' is not an index"),
        ("v 1 2\nf 1 2 3", r"line 4: 'v 1 2': a vertex needs"),
        ("v 1 2 y\nf 1 2 3", r"line 4: 'v 1 2 y': not a number"),
        ("v nan 0 0\nf 1 2 4", r"line 4: vertex 4 = \[nan, 0.0, 0.0\]: not finite"),
        ("v 0 0 0 nan 1 1\nf 1 2 4", r"line 4: vertex 4 colour .*not finite"),
    ],
)
def test_obj_errors_name_the_line(tmp_path, body, match):
    (tmp_path / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n" + body + "\n")
    with pytest.raises(MeshError, match=match):
        load_mesh(spec("file", file="m.obj"), str(tmp_path))


def test_obj_polygons_negative_indices_and_unused_nan_vertices(tmp_path):
    (tmp_path / "q.obj").write_text(
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv nan nan nan\nf -5 -4 -3 -2\n"
    )
    m = load_mesh(spec("file", file="q.obj"), str(tmp_path))
    np.testing.assert_array_equal(m.faces, [[0, 1, 2], [0, 2, 3]])
    # The unused NaN vertex is accepted and zeroed (never drawn, never NaN on a GPU).
    assert np.isfinite(m.positions).all()


def test_normals_file_uses_obj_vn_and_refuses_files_without(tmp_path):
    from support.meshgen import write_obj

    ico = trimesh.creation.icosphere(subdivisions=2)
    # File normals deliberately unlike the computed ones: tilted towards +x.
    tilted = ico.vertex_normals + [0.8, 0.0, 0.0]
    write_obj(tmp_path / "n.obj", ico.vertices, ico.faces, tilted)
    line = '{ file = "n.obj" }'
    a = prepare(scene_with(tmp_path, line, 'normals = "file"\n'))
    want = tilted / np.linalg.norm(tilted, axis=1, keepdims=True)
    np.testing.assert_allclose(a.normals, want, atol=1e-12)
    b = prepare(scene_with(tmp_path, line, 'normals = "area"\n'))
    assert np.abs(a.normals - b.normals).max() > 0.3
    from gpu_shading.backends import reference

    s_file = scene_with(tmp_path, line, 'normals = "file"\n')
    s_area = scene_with(tmp_path, line, 'normals = "area"\n')
    assert (reference.render(s_file).image != reference.render(s_area).image).any()
    write_obj(tmp_path / "plain.obj", ico.vertices, ico.faces)
    with pytest.raises(MeshError, match=r"objects\[0\]: normals = 'file' but the mesh"):
        prepare(scene_with(tmp_path, '{ file = "plain.obj" }', 'normals = "file"\n'))
    (tmp_path / "nan.obj").write_text(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn nan 0 1\nf 1//1 2//2 3//1\n"
    )
    with pytest.raises(MeshError, match=r"line 5: normal 2 = \[nan, 0.0, 1.0\]"):
        prepare(scene_with(tmp_path, '{ file = "nan.obj" }', 'normals = "file"\n'))
    # Without normals = "file" the vn lines are not read, so their NaN is not used.
    prepare(scene_with(tmp_path, '{ file = "nan.obj" }'))


def test_weld_merges_patch_duplicates_and_keeps_creases():
    from gpu_shading.mesh import weld_vertices

    from support.meshgen import patched

    ico = trimesh.creation.icosphere(subdivisions=3)
    P, F = patched(ico.vertices, ico.faces)
    assert len(P) > len(ico.vertices)
    wp, wf, _ = weld_vertices(P, F)
    assert len(wp) == len(ico.vertices)
    # Within a tolerance: copies jittered by +-2e-7 differ by < tol / 2 per axis.
    J = P + np.random.default_rng(1).uniform(-2e-7, 2e-7, P.shape)
    tp, tf, _ = weld_vertices(J, F, 1e-6)
    assert len(tp) == len(ico.vertices)
    assert len(weld_vertices(J, F)[0]) == len(P)  # exact welding merges none of them
    # Crease splitting still applies after welding: a patched cylinder welded and
    # creased at 45 degrees has the normals of the original one.
    cyl = trimesh.creation.cylinder(radius=1, height=2, sections=16)
    cp, cf = patched(cyl.vertices, cyl.faces, 4)
    wp, wf, _ = weld_vertices(cp, cf)
    _, _, n_w, _ = vertex_normals(wp, wf, "area", 45)
    _, _, n_o, _ = vertex_normals(
        np.asarray(cyl.vertices), np.asarray(cyl.faces), "area", 45
    )
    assert canonical_normals(n_w) == canonical_normals(n_o)


def canonical_normals(n):
    return {tuple(np.round(v, 9)) for v in n.tolist()}


def test_welding_removes_the_seams(tmp_path):
    from gpu_shading.backends import reference

    ico = trimesh.creation.icosphere(subdivisions=3)
    from support.meshgen import write_obj

    write_obj(tmp_path / "one.obj", ico.vertices, ico.faces)
    merged = reference.render(
        scene_with(
            tmp_path,
            '{ file = "one.obj" }',
            "material = { ks = 0.5, shininess = 40 }\n",
        ).with_output(width=96, height=96)
    ).image.astype(int)
    seams = reference.render(teapot_like_scene(tmp_path, "")).image.astype(int)
    welded = reference.render(teapot_like_scene(tmp_path, "true")).image.astype(int)
    tol = reference.render(teapot_like_scene(tmp_path, "1e-6")).image.astype(int)
    assert np.abs(seams - merged).max() > 20  # the seams
    assert np.abs(welded - merged).max() <= 1  # summation order only
    assert np.abs(tol - merged).max() <= 1


def test_weld_and_file_normals_conflict(tmp_path):
    from gpu_shading import SceneError

    with pytest.raises(SceneError, match=r"objects\[0\]\.weld = 0: welding merges"):
        scene_with(tmp_path, '{ primitive = "box" }', 'weld = true\nnormals = "file"\n')
    with pytest.raises(SceneError, match=r"objects\[0\]\.weld = 'x': must be true"):
        scene_with(tmp_path, '{ primitive = "box" }', 'weld = "x"\n')


def test_crease_splitting_of_high_degree_vertices_is_fast_or_refused(monkeypatch):
    import time

    import gpu_shading.mesh as mesh_mod

    # A cap centre joins 8,192 coplanar faces: the fast path, not 67M pairs.
    cyl = trimesh.creation.cylinder(radius=1, height=1, sections=8192)
    t0 = time.perf_counter()
    P, F, N, _ = vertex_normals(
        np.asarray(cyl.vertices), np.asarray(cyl.faces), "area", 45
    )
    assert time.perf_counter() - t0 < 5
    caps = np.abs(np.abs(N[:, 2]) - 1) < 1e-9
    assert caps.sum() >= 2 * 8192  # rims split from the side, caps flat
    # Where the fast path does not apply, the pair count is bounded up front.
    monkeypatch.setattr(mesh_mod, "MAX_CREASE_PAIRS", 1000)
    ico = trimesh.creation.icosphere(subdivisions=2)
    noisy = ico.vertices + np.random.default_rng(0).normal(0, 0.05, ico.vertices.shape)
    with pytest.raises(MeshError, match=r"o\[0\]: crease splitting .* face pairs"):
        vertex_normals(noisy, np.asarray(ico.faces), "area", 10, where="o[0]")


def test_inline_indices_that_are_not_finite_integers():
    for bad in (float("inf"), float("nan"), 1.5):
        tri = spec(
            "triangles",
            positions=((0, 0, 0), (1, 0, 0), (0, 1, 0)),
            indices=((0, 1, bad),),
        )
        with pytest.raises(MeshError, match=r"indices\[0\] = .*: not integers"):
            load_mesh(tri)


def _corner_rule(P, F, weighting, crease_deg):
    """vertex_normals' documented rule, one corner at a time in plain Python: each
    corner (face f, vertex v) sums w_g N_g over v's corners g, ascending, whose face
    normal lies within the crease of N_f; a vanishing sum takes N_f; a vertex's corners
    whose normals agree to 1e-9 share an output vertex (in key order, with the normal
    of its first corner); unreferenced vertices are dropped."""
    eps = 1e-20

    def unit(x):
        n = np.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2])
        return x / n if n > eps else np.zeros(3)

    def dot(a, b):
        return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

    cross = [np.cross(P[b] - P[a], P[c] - P[a]) for a, b, c in F]
    fn = [unit(x) for x in cross]
    w = [np.sqrt(dot(x, x)) * 0.5 if weighting == "area" else 1.0 for x in cross]
    cos = np.cos(np.radians(crease_deg))
    corners = {}  # vertex -> its corners, ascending
    for c, v in enumerate(F.ravel()):
        corners.setdefault(int(v), []).append(c)
    out_p, out_n, out_f = [], [], np.empty(F.size, np.int64)
    for v in sorted(corners):
        normals = {}
        for c in corners[v]:
            acc = np.zeros(3)
            for g in corners[v]:
                if g == c or dot(fn[g // 3], fn[c // 3]) >= cos - 1e-12:
                    acc = acc + fn[g // 3] * w[g // 3]
            n = unit(acc)
            normals[c] = fn[c // 3] if dot(n, n) == 0 else n
        keys = {
            c: tuple(np.round(x * 1e9).astype(np.int64)) for c, x in normals.items()
        }
        for key in sorted(set(keys.values())):
            first = min(c for c in keys if keys[c] == key)
            for c in keys:
                if keys[c] == key:
                    out_f[c] = len(out_p)
            out_p.append(P[v])
            out_n.append(normals[first])
    return np.array(out_p), out_f.reshape(-1, 3), np.array(out_n)


@pytest.mark.parametrize("weighting", ["area", "uniform"])
@pytest.mark.parametrize("crease_deg", [1.0, 30.0, 60.0, 120.0])
def test_crease_normals_are_the_corner_rule_bit_for_bit(weighting, crease_deg):
    # Noisy shapes with every kind of vertex: smooth ones (the fast path), split ones,
    # a degenerate face, a cancelling pair and an unreferenced vertex.
    rng = np.random.default_rng(7)
    ico = trimesh.creation.icosphere(subdivisions=1)
    P = ico.vertices + rng.normal(0, 0.08, ico.vertices.shape)
    cyl = trimesh.creation.cylinder(radius=1, height=1, sections=12)
    P = np.vstack([P, cyl.vertices + 3.0, [[9.0, 9, 9]]])
    n_ico = len(ico.vertices)
    F = np.vstack(
        [ico.faces, cyl.faces + n_ico, [[0, 0, 1]], [[2, 3, 4], [2, 4, 3]]]
    ).astype(np.int64)
    P2, F2, N2, src = vertex_normals(P, F, weighting, crease_deg)
    P1, F1, N1 = _corner_rule(P, F, weighting, crease_deg)
    assert P2.tobytes() == P1.tobytes() and (P2 == P[src]).all()
    assert (F2 == F1).all()
    assert N2.tobytes() == N1.tobytes()


def test_a_file_read_once_is_validated_once(tmp_path, monkeypatch):
    import gpu_shading.mesh as mesh_mod

    path = tmp_path / "box.ply"
    path.write_bytes(trimesh.exchange.ply.export_ply(trimesh.creation.box()))
    mesh_mod.forget_files()
    calls = []
    real = mesh_mod._cleaned
    monkeypatch.setattr(
        mesh_mod, "_cleaned", lambda m, where: calls.append(where) or real(m, where)
    )
    first = load_mesh(spec("file", file="box.ply"), str(tmp_path), "a")
    again = load_mesh(spec("file", file="box.ply"), str(tmp_path), "b")
    assert again is first and calls == ["a"]
    # An inline mesh is new each time: validated each time, its errors named.
    bad = MeshSpec(
        "triangles", (("indices", ((0, 1, 5),)), ("positions", [[0, 0, 0]] * 3))
    )
    for where in ("x", "y"):
        with pytest.raises(MeshError, match=rf"{where}: faces\[0\] = \[0, 1, 5\]"):
            load_mesh(bad, ".", where)


def test_blocked_face_passes_are_the_whole_mesh_passes_bit_for_bit(monkeypatch):
    # Face geometry, the crease test and the signed volume go a block of faces at a
    # time (their temporaries a block's, not the mesh's); a block of 7 faces here
    # splits every pass, with a ragged last block.
    import gpu_shading.diagnose as diagnose
    import gpu_shading.mesh as mesh_mod

    rng = np.random.default_rng(11)
    ico = trimesh.creation.icosphere(subdivisions=2)
    P = ico.vertices * 1e-2 + rng.normal(0, 3e-4, ico.vertices.shape) + 7e2
    F = np.asarray(ico.faces, np.int64)[rng.permutation(len(ico.faces))]
    fn, cross = mesh_mod.face_normals(P, F)
    whole = [fn, mesh_mod.face_areas(cross)]
    c = 0.5 * (P.min(axis=0) + P.max(axis=0))
    p0 = P[F[:, 0]] - c
    volume = float((p0[:, 0] * cross[:, 0] + p0[:, 1] * cross[:, 1]
                    + p0[:, 2] * cross[:, 2]).sum() / 6.0)  # fmt: skip
    unblocked = [x.tobytes() for x in vertex_normals(P, F, "area", 30.0)]
    monkeypatch.setattr(mesh_mod, "FACE_BLOCK", 7)
    monkeypatch.setattr(diagnose, "FACE_BLOCK", 7)
    blocked = mesh_mod.face_geometry(P, F)
    assert [x.tobytes() for x in blocked] == [x.tobytes() for x in whole]
    assert diagnose._volume(P, F, blocked, c) == volume > 0
    assert [x.tobytes() for x in vertex_normals(P, F, "area", 30.0)] == unblocked


def test_used_columns_are_contiguous_planes_of_the_used_vertices():
    # Sums over points run on contiguous [3, n] planes (a[:, mask] would give a
    # column-major array).
    P = np.arange(30.0).reshape(10, 3)
    for faces in ([[0, 1, 2], [2, 3, 9]], [[0, 1, 2], [3, 4, 5], [6, 7, 8], [9, 0, 1]]):
        spec = MeshSpec("triangles", (("indices", faces), ("positions", P.tolist())))
        u = load_mesh(spec).used_columns()
        used = np.unique(faces)
        assert u.flags.c_contiguous and u.shape == (3, len(used))
        assert (u == P[used].T).all()


@pytest.mark.parametrize("n", [1, 15, 16, 17, 1000])
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_row_box_is_min_and_max(n, dtype):
    from gpu_shading.mesh import row_box

    rng = np.random.default_rng(n)
    for k in (3, 4):
        p = rng.normal(size=(n, k)).astype(dtype)
        lo, hi = row_box(p)
        assert lo.dtype == dtype and hi.dtype == dtype
        assert np.array_equal(lo, p.min(axis=0)) and np.array_equal(hi, p.max(axis=0))


def test_some_face_has_area_looks_past_the_first_block():
    from gpu_shading.mesh import _some_face_has_area

    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [np.nan, 0, 0], [np.inf, 1, 0]])
    flat = np.tile([0, 1, 1], (5000, 1))
    assert not _some_face_has_area(p, flat)
    assert _some_face_has_area(p, np.vstack([flat, [[0, 1, 2]]]))
    # A coordinate that is not finite counts as 0: (nan, 0, 0) is the origin,
    # (inf, 1, 0) is (0, 1, 0).
    assert not _some_face_has_area(p, np.vstack([flat, [[0, 1, 3]]]))
    assert _some_face_has_area(p, np.vstack([flat, [[0, 1, 4]]]))
