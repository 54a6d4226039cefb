"""Mesh files as their authors made them: OBJ + MTL, PLY and glTF read with their
materials, colours, transforms and lights; what is not simulated warns once; bad
values name the file and the line or JSON path. Files from other tools: the public
samples in demos/models/ and files written by trimesh's exporters."""

from __future__ import annotations

import base64
import dataclasses
import json
import subprocess
import sys
import warnings

import numpy as np
import pytest

from gpu_shading import lighting, materials, mesh
from gpu_shading.errors import FileFeatureWarning, MeshError, SceneError
from gpu_shading.mesh import forget_files, load_mesh, object_materials, prepare
from gpu_shading.scene import (
    DirectionalLight,
    FileMaterials,
    Material,
    MeshSpec,
    Object,
    PointLight,
    Scene,
    SpotLight,
)

from support.filecases import (
    BOX,
    BOX_VERTEX_COLOURS,
    CORNELL,
    CUBE_VERTEX_COLOURS,
    QUAD_COLOURED,
    cornell_scene,
    write_face_colour_ply,
    write_trimesh_glb,
    write_vertex_colour_ply,
)


@pytest.fixture(autouse=True)
def _fresh_files():
    """Each test reads its files (and sees their warnings) afresh."""
    forget_files()
    yield
    forget_files()


def _load(path, with_normals=False):
    return load_mesh(MeshSpec("file", (("file", str(path)),)), ".", "t", with_normals)


def _loaded_with_warnings(path, with_normals=False):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        m = _load(path, with_normals)
    return m, [str(w.message) for w in caught if w.category is FileFeatureWarning]


# ------------------------------------------------------------------ MTL conventions


def test_mtl_illumination_models_map_to_the_lecture_terms():
    """illum 0: colour, no lighting (unlit); 1: no specular; 2: Blinn-Phong with
    n = Ns; Ka absent -> Kd; Ns absent -> 32; Pr/Pm -> Cook-Torrance."""
    m, _ = materials.from_mtl({"Kd": (0.2, 0.4, 0.6), "illum": 0})
    assert m.model == "unlit" and m.kd == (0.2, 0.4, 0.6)
    m, _ = materials.from_mtl({"Kd": (1, 0, 0), "Ks": (1, 1, 1), "illum": 1})
    assert m.ks == (0.0, 0.0, 0.0) and m.ka == (1.0, 0.0, 0.0)
    m, _ = materials.from_mtl({"Ka": (0.1,) * 3, "Kd": (0.5,) * 3, "Ks": (0.3,) * 3})
    assert (m.model, m.shininess, m.ka, m.ks) == ("blinn", 32.0, (0.1,) * 3, (0.3,) * 3)
    m, _ = materials.from_mtl({"Kd": (0.8, 0.7, 0.1), "Pr": 0.0, "Pm": 1.0})
    assert m.model == "cook_torrance" and m.metallic == 1.0
    assert m.roughness == materials.MIN_ROUGHNESS and m.ka == (0.0, 0.0, 0.0)


def test_mtl_ns_is_the_blinn_exponent_of_the_mtl_formula():
    """The MTL specification's illum 2: color = Ka Ia + Kd sum (N.L_j) I_j + Ks sum
    (N.H_j)^Ns I_j. A material read from MTL gives exactly that sum through
    lighting.shade (so Ns is used on N.H, unconverted); a Phong (R.V)^n material with
    the same n would give a different, narrower highlight."""
    keys = {"Ka": (0.1, 0.1, 0.1), "Kd": (0.5, 0.3, 0.2), "Ks": (0.4,) * 3, "Ns": 50}
    m, _ = materials.from_mtl(keys)
    rng = np.random.default_rng(3)
    N = lighting.safe_normalize(rng.normal(size=(200, 3)) + [0, 0, 3])
    V = lighting.safe_normalize(rng.normal(size=(200, 3)) * 0.3 + [0, 0, 1])
    Ldir = lighting.safe_normalize(np.array([0.3, 0.5, 1.0]))
    I_l, I_a = 0.8, 0.3
    from gpu_shading.scene import AmbientLight

    lights = (AmbientLight(intensity=I_a), DirectionalLight(Ldir, I_l))
    got = lighting.shade(
        np.zeros((200, 3)),
        N,
        V,
        lighting.MaterialArrays.table((m,)).take(np.zeros(200, int)),
        lights,
    )
    H = lighting.safe_normalize(Ldir + V)
    NL = np.clip(N @ Ldir, 0, None)
    NH = np.clip(np.sum(N * H, axis=1), 0, None)
    spec = np.where(NL > 0, NH**50, 0.0)
    want = (
        np.array(keys["Ka"]) * I_a
        + np.array(keys["Kd"]) * (NL * I_l)[:, None]
        + np.array(keys["Ks"]) * (spec * I_l)[:, None]
    )
    np.testing.assert_allclose(got, np.clip(want, 0, 1), atol=1e-12)
    phong = lighting.shade(
        np.zeros((200, 3)),
        N,
        V,
        lighting.MaterialArrays.table((dataclasses.replace(m, model="phong"),)).take(
            np.zeros(200, int)
        ),
        lights,
    )
    assert np.abs(phong - got).max() > 0.05


# ------------------------------------------------------------------------ OBJ + MTL


def test_cornell_box_reads_its_two_libraries_and_groups():
    """tobj's Cornell box (two mtllib lines, inline comments, texture names with
    spaces): one group per usemtl name, the walls red and green, the light Ka 20."""
    m, warned = _loaded_with_warnings(CORNELL)
    names = [fm.name for fm in m.file_materials]
    assert sorted(names) == ["blue", "green", "light", "red", "white"]
    by_name = {fm.name: fm for fm in m.file_materials}
    assert by_name["red"].material.kd == (1.0, 0.0, 0.0)
    assert by_name["green"].material.kd == (0.0, 1.0, 0.0)
    assert by_name["light"].material.ka == (20.0, 20.0, 20.0)
    assert by_name["red"].source == "cornell_box.mtl line 7"
    assert by_name["blue"].source == "cornell_box2.mtl line 1"
    counts = np.bincount(m.face_material, minlength=len(names))
    assert counts[names.index("red")] == 2 and counts[names.index("green")] == 2
    assert counts[names.index("white")] == 30 and len(m.faces) == 36
    # Each feature not simulated: one line, naming the file; textures are one line.
    assert len(warned) == len(set(warned)) == 3, warned
    textures = [w for w in warned if "textures" in w]
    assert len(textures) == 1 and "map_Kd" in textures[0] and "map_NS" in textures[0]
    assert any("opacity (d)" in w and "cornell_box2.mtl line 13" in w for w in warned)
    assert any("emission (Ke)" in w for w in warned)
    assert all("cornell_box.obj" in w for w in warned)


def test_each_ignored_feature_warns_once_per_file(tmp_path):
    obj = tmp_path / "m.obj"
    obj.write_text("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n")
    (tmp_path / "m.mtl").write_text(
        "newmtl a\nKd 1 0 0\nmap_Kd a.png\nmap_Kd b.png\nd 0.5\nnewmtl b\nd 0.2\n"
        "map_Ks c.png\n"
    )
    _, warned = _loaded_with_warnings(obj)
    assert len(warned) == 2, warned  # textures (map_Kd, map_Ks) and opacity (d)
    # Loaded again (a second render, framing, the feature key): no new warning.
    _, again = _loaded_with_warnings(obj)
    _, with_normals = _loaded_with_warnings(obj, with_normals=True)
    assert again == with_normals == []


def test_missing_mtl_warns_and_renders_with_the_default_material():
    """tinyobjloader's cube-vertexcol.obj names cube.mtl, which is not there: one
    warning, its faces get the object's default material, its colours are kept."""
    m, warned = _loaded_with_warnings(CUBE_VERTEX_COLOURS)
    assert len(warned) == 1 and "cube.mtl" in warned[0] and "line 1" in warned[0]
    assert "default material" in warned[0]
    assert m.file_materials == () and (m.face_material == -1).all()
    assert m.colors is not None and m.colors.max() == 1.0
    obj = Object(
        mesh=MeshSpec("file", (("file", str(CUBE_VERTEX_COLOURS)),)),
        material=FileMaterials(default=Material(kd=0.7)),
    )
    mats, local = object_materials(obj, m)
    assert mats == [Material(kd=0.7, vertex_colors=True)] and (local == 0).all()


def test_usemtl_without_any_library_warns_once(tmp_path):
    p = tmp_path / "nolib.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\nusemtl b\nf 1 3 2\n")
    _, warned = _loaded_with_warnings(p)
    assert len(warned) == 1 and "no material library" in warned[0], warned


@pytest.mark.parametrize(
    "mtl, where",
    [
        ("newmtl a\nKd 1 x 0\n", "bad.mtl: line 2: 'Kd 1 x 0': not a number"),
        ("newmtl a\nKd 1 0\n", "bad.mtl: line 2: 'Kd 1 0': Kd needs r g b"),
        ("newmtl a\nNs -4\n", "bad.mtl: line 2: 'Ns -4': Ns must not be negative"),
        ("newmtl a\nillum 12\n", "bad.mtl: line 2: 'illum 12': illum must be an"),
        ("Kd 1 1 1\n", "bad.mtl: line 1: 'Kd 1 1 1': Kd before any newmtl"),
        ("newmtl a\nKd 1e39 0 0\n", "bad.mtl: line 2: 'Kd 1e39 0 0': Kd 1e+39 is"),
        ("newmtl a\nPr 2\n", "bad.mtl: line 2: 'Pr 2': Pr must be in [0, 1]"),
        ("newmtl\n", "bad.mtl: line 1: 'newmtl': newmtl needs a name"),
    ],
)
def test_malformed_mtl_names_the_file_and_line(tmp_path, mtl, where):
    (tmp_path / "bad.mtl").write_text(mtl)
    p = tmp_path / "m.obj"
    p.write_text("mtllib bad.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n")
    with pytest.raises(MeshError) as e:
        _load(p)
    assert where in str(e.value)


def test_obj_vertex_colours_and_an_mtllib_with_a_nul_byte(tmp_path):
    m = _load(QUAD_COLOURED, with_normals=True)
    assert m.colors is not None and m.has_normals and len(m.faces) == 2
    p = tmp_path / "n.obj"
    p.write_bytes(b"mtllib a\x00b.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    _, warned = _loaded_with_warnings(p)
    assert len(warned) == 1 and "cannot be read" in warned[0], warned


def test_a_mesh_path_with_a_nul_byte_is_a_clear_error(tmp_path):
    from gpu_shading.scene.validate import validate

    scene = Scene(objects=(Object(mesh=MeshSpec("file", (("file", "a\0b.obj"),))),))
    with pytest.raises(SceneError, match="NUL byte"):
        validate(scene)
    with pytest.raises(MeshError, match="cannot open it"):
        mesh._mesh_path(MeshSpec("file", (("file", "a\0b.obj"),)), ".", "t")


# ----------------------------------------------------------------------------- PLY


def test_ply_vertex_colours_written_by_trimesh(tmp_path):
    """uchar red/green/blue/alpha per vertex, as trimesh (and most scanners) write
    them: divided by 255; an opaque alpha is no warning."""
    p = write_vertex_colour_ply(tmp_path / "scan.ply")
    m, warned = _loaded_with_warnings(p)
    assert warned == []
    want = np.round((m.positions + 1.0) / 2.0 * 255) / 255
    np.testing.assert_allclose(m.colors, want, atol=1e-6)


@pytest.mark.parametrize(
    "props, row, name",
    [
        (["list uchar float x", "float y", "float z"], "1 {x} {y} 0", "'x'"),
        (
            ["float x", "float y", "float z", "list uchar uchar red", "uchar green",
             "uchar blue"],
            "{x} {y} 0 1 255 0 0",
            "'red'",
        ),
    ],
)  # fmt: skip
@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian"])
def test_ply_list_where_a_number_belongs_is_named(tmp_path, props, row, name, fmt):
    """A coordinate or colour declared as a list property is refused by name, in
    both encodings (it was an internal error: a list has no single value)."""
    rows = [row.format(x=x, y=y) for x, y in ((0, 0), (1, 0), (0, 1))]
    head = ["ply", f"format {fmt} 1.0", "element vertex 3"]
    head += [f"property {p}" for p in props]
    head += ["element face 1", "property list uchar int vertex_indices", "end_header"]
    text = "\n".join(head) + "\n"
    if fmt == "ascii":
        data = (text + "\n".join([*rows, "3 0 1 2"]) + "\n").encode()
    else:
        # Binary records, built per property type (list: a uchar count first).
        kinds = {"float": "<f4", "uchar": "u1", "int": "<i4"}
        body = b""
        for r in rows:
            vals = iter(r.split())
            for p in props:
                parts = p.split()
                if parts[0] == "list":
                    n = int(next(vals))
                    body += np.uint8(n).tobytes()
                    for _ in range(n):
                        body += np.array(float(next(vals)), kinds[parts[2]]).tobytes()
                else:
                    body += np.array(float(next(vals)), kinds[parts[0]]).tobytes()
        body += np.uint8(3).tobytes() + np.array([0, 1, 2], "<i4").tobytes()
        data = text.encode() + body
    path = tmp_path / "list.ply"
    path.write_bytes(data)
    with pytest.raises(MeshError, match=rf"PLY vertex property {name} is a list"):
        load_mesh(MeshSpec("file", (("file", str(path)),)))


def test_ply_face_colours_need_no_scipy(tmp_path):
    """A PLY with per-face colours (trimesh cannot load it without SciPy) reads in a
    fresh interpreter, and SciPy is never imported."""
    p = write_face_colour_ply(tmp_path / "faces.ply", [[255, 0, 0], [0, 200, 0]], 128)
    code = (
        "import sys, warnings; warnings.simplefilter('ignore');"
        "from gpu_shading.mesh import load_mesh;"
        "from gpu_shading.scene import MeshSpec;"
        f"m = load_mesh(MeshSpec('file', (('file', {str(p)!r}),)));"
        "print(m.face_colors[:2].tolist(), 'scipy' in sys.modules)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == "[[1.0, 0.0, 0.0], [0.0, 0.7843137254901961, 0.0]] False"
    _, warned = _loaded_with_warnings(p)
    assert len(warned) == 1 and "opacity (face alpha)" in warned[0], warned


def test_face_colours_become_a_flat_colour_per_face(tmp_path):
    p = write_face_colour_ply(tmp_path / "faces.ply", [[255, 0, 0], [0, 200, 0]])
    scene = Scene(
        objects=(
            Object(
                mesh=MeshSpec("file", (("file", str(p)),)), material=FileMaterials()
            ),
        ),
        source="t",
    )
    draw = prepare(scene)
    assert draw.n_faces == 12 and len(draw.positions) == 36  # a vertex per corner
    c = draw.colors[draw.faces]
    assert (c == c[:, :1]).all()  # one colour over each face
    np.testing.assert_array_equal(c[0::2, 0], [[1.0, 0.0, 0.0]] * 6)
    assert draw.materials[0].vertex_colors is True  # "auto": the file has colours


# ---------------------------------------------------------------------------- glTF


def test_khronos_box_base_colour_and_node_transform():
    """Box.gltf: baseColorFactor (0.8, 0, 0) -> Cook-Torrance with metallic and
    roughness 1 (glTF's defaults); the parent node's matrix (a quarter turn about x)
    is applied to positions and normals."""
    m = _load(BOX, with_normals=True)
    (fm,) = m.file_materials
    assert fm.material.model == "cook_torrance"
    assert fm.material.kd == pytest.approx((0.8, 0.0, 0.0))
    assert (fm.material.metallic, fm.material.roughness) == (1.0, 1.0)
    assert (m.face_material == 0).all() and m.has_normals
    # The mesh's +z face normal (0, 0, 1) becomes (0, -1, 0) under the parent matrix
    # (column-major: x -> x, y -> z, z -> -y), at y = -0.5.
    down = np.isclose(m.normals, [0.0, -1.0, 0.0]).all(axis=1)
    assert down.sum() == 4 and np.allclose(m.positions[down][:, 1], -0.5)
    p = m.positions[m.faces]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert (np.sum(n * p.mean(axis=1), axis=1) > 0).all()  # wound outwards


def test_khronos_vertex_colours():
    m = _load(BOX_VERTEX_COLOURS, with_normals=True)
    # The colour of each vertex is its position (the sample's README).
    np.testing.assert_allclose(m.colors, m.positions, atol=1e-7)
    assert m.file_materials == ()


def test_trimesh_glb_nodes_instancing_scale_and_mirror(tmp_path):
    p = write_trimesh_glb(tmp_path / "scene.glb")
    m, warned = _loaded_with_warnings(p, with_normals=True)
    assert warned == []
    assert [fm.material.model for fm in m.file_materials] == ["cook_torrance"] * 2
    red, blue = (fm.material for fm in m.file_materials)
    assert red.kd == pytest.approx((200 / 255, 30 / 255, 30 / 255))
    assert (red.metallic, red.roughness, blue.metallic, blue.roughness) == (
        0.0,
        pytest.approx(0.4),
        1.0,
        pytest.approx(0.3),
    )
    assert red.ka == pytest.approx(red.kd) and blue.ka == (0.0, 0.0, 0.0)
    assert len(m.faces) == 2 * 12 + 2 * 320
    # The tall box: x in [-0.25, 0.25], y in [-1, 1] (scale 0.5, 2, 1).
    tall = m.positions[m.faces[12:24].ravel()]
    np.testing.assert_allclose(tall.min(0), [-0.25, -1.0, -0.5])
    # The mirrored ball (x scale -0.6): its winding is flipped back, so every face
    # still points outwards from its centre.
    ball = m.faces[24 + 320 :]
    p = m.positions[ball]
    centre = np.array([0.0, 1.6, 0.0])
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert (np.sum(n * (p.mean(axis=1) - centre), axis=1) > 0).all()


def _gltf(tmp_path, doc: dict, name="t.gltf"):
    p = tmp_path / name
    p.write_text(json.dumps(doc))
    return p


def _triangle_doc(**extra):
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32).tobytes()
    doc = {
        "asset": {"version": "2.0"},
        "buffers": [
            {
                "byteLength": len(pos),
                "uri": "data:application/octet-stream;base64,"
                + base64.b64encode(pos).decode(),
            }
        ],
        "bufferViews": [{"buffer": 0, "byteLength": len(pos)}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
    }
    doc.update(extra)
    return doc


@pytest.mark.parametrize(
    "change, where",
    [
        (lambda d: d["accessors"][0].update(count=-1), "accessors[0].count = -1"),
        (
            lambda d: d["accessors"][0].update(count=30),
            "accessors[0]",
        ),
        (
            lambda d: d["meshes"][0]["primitives"][0].update(material=4),
            "meshes[0].primitives[0].material = 4",
        ),
        (lambda d: d["nodes"][0].update(children=[0]), "nodes[0]"),
        (lambda d: d["nodes"][0].update(scale=[1, 1]), "nodes[0].scale"),
        (
            lambda d: d.update(extensionsRequired=["KHR_draco_mesh_compression"]),
            "extensionsRequired",
        ),
        (lambda d: d["asset"].update(version="1.0"), "asset.version = '1.0'"),
        (
            lambda d: d["buffers"][0].update(uri="data:application/x;base64,@@"),
            "buffers[0].uri",
        ),
        (
            lambda d: d["buffers"][0].update(uri="gone.bin"),
            "buffers[0].uri = 'gone.bin'",
        ),
    ],
)
def test_malformed_gltf_names_the_json_path(tmp_path, change, where):
    doc = _triangle_doc()
    change(doc)
    with pytest.raises(MeshError) as e:
        _load(_gltf(tmp_path, doc))
    msg = str(e.value)
    assert "t.gltf" in msg and where in msg, msg


def test_gltf_not_json_and_glb_truncated(tmp_path):
    p = tmp_path / "bad.gltf"
    p.write_text('{"asset": ')
    with pytest.raises(MeshError, match="bad.gltf"):
        _load(p)
    glb = write_trimesh_glb(tmp_path / "s.glb").read_bytes()
    (tmp_path / "cut.glb").write_bytes(glb[: len(glb) // 2])
    with pytest.raises(MeshError, match="cut.glb"):
        _load(tmp_path / "cut.glb")


def test_gltf_ignored_features_warn_once_and_unlit_reads(tmp_path):
    doc = _triangle_doc(
        materials=[
            {
                "pbrMetallicRoughness": {
                    "baseColorFactor": [0, 0.5, 1, 0.5],
                    "baseColorTexture": {"index": 0},
                },
                "alphaMode": "BLEND",
                "normalTexture": {"index": 0},
                "extensions": {"KHR_materials_unlit": {}},
            }
        ],
        animations=[{"channels": [], "samplers": []}],
    )
    doc["meshes"][0]["primitives"][0]["material"] = 0
    m, warned = _loaded_with_warnings(_gltf(tmp_path, doc))
    assert m.file_materials[0].material.model == "unlit"
    assert m.file_materials[0].material.kd == (0.0, 0.5, 1.0)
    assert len(warned) == len(set(warned)) == 4, warned  # textures, alpha x2, anim.
    assert sum("textures" in w for w in warned) == 1


def test_gltf_lights_become_the_lecture_lights(tmp_path):
    doc = _triangle_doc(
        extensionsUsed=["KHR_lights_punctual"],
        extensions={
            "KHR_lights_punctual": {
                "lights": [
                    {"type": "point", "color": [1, 0.5, 0.5], "intensity": 2},
                    {"type": "directional", "intensity": 0.5},
                    {
                        "type": "spot",
                        "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.6},
                    },
                ]
            }
        },
    )
    doc["nodes"] += [
        {"translation": [0, 0, 5], "extensions": {"KHR_lights_punctual": {"light": 0}}},
        {"extensions": {"KHR_lights_punctual": {"light": 1}}},
        {"translation": [0, 3, 0], "extensions": {"KHR_lights_punctual": {"light": 2}},
         "rotation": [-0.7071067811865476, 0, 0, 0.7071067811865476]},
    ]  # fmt: skip
    doc["scenes"][0]["nodes"] = [0, 1, 2, 3]
    m = _load(_gltf(tmp_path, doc))
    point, sun, spot = m.lights
    assert isinstance(point, PointLight) and point.position == (0.0, 0.0, 5.0)
    assert point.intensity == (2.0, 1.0, 1.0)
    assert isinstance(sun, DirectionalLight)
    assert sun.direction == pytest.approx((0.0, 0.0, 1.0))  # towards the light: +z
    assert isinstance(spot, SpotLight) and spot.cutoff_deg == pytest.approx(
        np.degrees(0.6)
    )
    # Rotated -90 degrees about x, the spot's -z axis points down.
    assert spot.direction == pytest.approx((0.0, -1.0, 0.0), abs=1e-12)


# ------------------------------------------------------------- materials per face


def test_per_face_materials_split_shared_vertices_and_overrides_apply():
    """One object, many usemtl groups: per-face materials in one draw; a vertex
    shared by faces of different materials is split, so Gouraud shading knows its
    material; an override by name replaces the file's material."""
    red = Material(kd=(0.9, 0.1, 0.1), model="unlit")
    scene = cornell_scene()
    obj = scene.objects[0]
    obj = dataclasses.replace(obj, material=FileMaterials({"red": red}))
    scene = dataclasses.replace(scene, objects=(obj,))
    draw = prepare(scene)
    assert draw.n_faces == 36
    fm = draw.face_material
    vm = draw.vertex_material
    assert (vm[draw.faces] == fm[:, None]).all()  # each face's vertices are its own
    used = {draw.materials[i] for i in np.unique(fm)}
    assert Material(kd=(0.9, 0.1, 0.1), model="unlit", vertex_colors=False) in used
    assert all(m.vertex_colors is False for m in draw.materials)  # no colours: auto


def test_material_file_needs_a_mesh_file():
    from gpu_shading.scene.validate import validate

    scene = Scene(
        objects=(Object(mesh=MeshSpec("icosphere"), material=FileMaterials()),)
    )
    with pytest.raises(SceneError, match="need a mesh file"):
        validate(scene)


def test_a_gltf_file_alone_is_lit_by_its_own_lights(tmp_path):
    from gpu_shading import framing
    from gpu_shading.scene import AmbientLight

    doc = _triangle_doc(
        extensions={
            "KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 3}]}
        }
    )
    doc["nodes"].append(
        {"translation": [0, 0, 4], "extensions": {"KHR_lights_punctual": {"light": 0}}}
    )
    doc["scenes"][0]["nodes"] = [0, 1]
    scene = framing.default_scene(_gltf(tmp_path, doc), size=(32, 32))
    ambient, point = scene.lights
    assert ambient == AmbientLight(intensity=framing.AMBIENT_INTENSITY)
    assert point.position == (0.0, 0.0, 4.0) and point.intensity == (3.0, 3.0, 3.0)


# ------------------------------------------------------------ the fast OBJ parser


_OBJ_CASES = {
    "polygons, usemtl, colours, w, CRLF": "\r\n".join(
        [
            "# test", "mtllib a.mtl", "o thing", "v 0 0 0 1 0 0", "v 1 0 0 0 1 0",
            "v 1 1 0", "v 0 1 0 1.0", "v 0 0 1 0.5 0.5 0.5", "vn 0 0 1", "vt 0 0",
            "usemtl red", "f 1 2 3 4", "g x", "usemtl blue", "f 1 2 5", "s 1",
            "usemtl red", "f 2 3 5", "l 1 2", "f 1 3 5 2 4",
        ]
    ) + "\r\n",
    "v//vn": "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn 0 1 0\n"
    "f 1//1 2//2 3//1\nf 1//2 3//1 2//2",
    "v/vt/vn": "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 1\nvn 0 0 1\n"
    "f 1/1/1 2/2/1 3/1/1\nf 3/2/1 2/1/1 1/2/1\n",
    "v/vt": "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\n"
    "f 1/1 2/1 3/1\nf 2/1 4/1 3/1\n",
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(_OBJ_CASES))
@pytest.mark.parametrize("with_normals", [False, True])
def test_the_fast_obj_parser_reads_what_the_line_parser_reads(name, with_normals):
    from gpu_shading.meshfiles import obj as reader

    data = _OBJ_CASES[name].encode()
    fast = reader._parse_fast(data, with_normals)
    lines = reader._parse_lines(data, "t", with_normals)
    assert fast is not None
    for key in lines.__dataclass_fields__:
        a, b = getattr(lines, key), getattr(fast, key)
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(a, b, err_msg=key)
        else:
            assert a == b, key


@pytest.mark.parametrize(
    "text",
    [
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n",  # relative indices
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3 # a comment\n",  # a comment after
        "v 0 0 0\nv 1 0 0\n  v 0 1 0\nf 1 2 3\n",  # an indented statement
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1//1 2//1 3//1\nvn 0 0 1\n",  # mixed
        "v 0 0 x\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",  # not a number
        "v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n",  # a forward index
    ],
)
def test_an_irregular_obj_goes_to_the_line_parser(text):
    from gpu_shading.meshfiles import obj as reader

    assert reader._parse_fast(text.encode(), True) is None


def test_large_obj_files_read_alike_either_way(tmp_path, monkeypatch):
    """Files written by other tools (tinyobjloader's, trimesh's exporter) and the demo
    meshes: read_obj gives the same mesh through the fast parser as line by line."""
    import trimesh

    from gpu_shading.meshfiles import obj as reader

    from support import ROOT

    m = trimesh.creation.icosphere(2)
    (tmp_path / "t.obj").write_text(
        trimesh.exchange.obj.export_obj(m, include_normals=True)
    )
    paths = [
        CUBE_VERTEX_COLOURS,
        QUAD_COLOURED,
        *sorted((ROOT / "demos" / "scenes" / "meshes").glob("*.obj")),
        tmp_path / "t.obj",
    ]
    for path in paths:
        data = path.read_bytes()
        for with_normals in (False, True):
            monkeypatch.setattr(reader, "FAST_FROM", 1 << 40)
            slow = reader.read_obj(data, "t", with_normals, path.parent)
            monkeypatch.setattr(reader, "FAST_FROM", 0)
            assert reader._parse_fast(data, with_normals) is not None, path
            fast = reader.read_obj(data, "t", with_normals, path.parent)
            for key in ("positions", "faces", "normals", "colors", "face_material"):
                a, b = getattr(slow, key), getattr(fast, key)
                assert (a is None) == (b is None), (path, key)
                if a is not None:
                    np.testing.assert_array_equal(a, b, err_msg=f"{path} {key}")
            assert slow.notes == fast.notes and slow.ignored == fast.ignored
