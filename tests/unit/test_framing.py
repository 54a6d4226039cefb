"""A mesh file alone gives a good picture: framed, lit, and like the oracle on the GPU.

The meshes are made here (a torus with a box beside it, so the bounding sphere is not
centred on the mesh's centroid), scaled to 1e-3 and 1e3 units, moved far from the
origin and written in every format the command line takes.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest

from gpu_shading import framing, render
from gpu_shading.backends import reference
from gpu_shading.cli import main
from gpu_shading.errors import NoLightsWarning, SceneError
from gpu_shading.scene import Camera, DirectionalLight
from gpu_shading.scene.toml import load_scene

from support.framing_cases import (
    CASES,
    FAR,
    SIZE,
    case_id,
    frame_checks,
)


@pytest.mark.parametrize("case", CASES, ids=[case_id(c) for c in CASES])
def test_mesh_alone_framed_and_lit_on_the_oracle(mesh_files, case):
    scene = framing.default_scene(mesh_files[case], size=SIZE)
    frame_checks(reference.render(scene), scene, case_id(case))


# ------------------------------------------------------------------ the pieces


def test_bounding_sphere_contains_every_point_and_is_tight():
    rng = np.random.default_rng(7)
    p = rng.normal(size=(2000, 3))
    p = 3.0 * p / np.linalg.norm(p, axis=1, keepdims=True) + (5.0, -2.0, 1e3)
    s = framing.bounding_sphere(p)
    d = np.linalg.norm(p - s.center, axis=1)
    assert d.max() <= s.radius * (1 + 1e-12)
    assert s.radius < 3.0 * 1.05  # points on a sphere of radius 3
    one = framing.bounding_sphere(np.array([[1e4, 0.0, 0.0]]))
    assert one.center == (1e4, 0.0, 0.0) and 0 < one.radius <= 1e-5
    assert framing.bounding_sphere(np.zeros((0, 3))) is None


def _ritter_rows(p):
    """The sphere :func:`framing.bounding_sphere` documents, on [N, 3] rows."""
    box_c = 0.5 * (p.min(axis=0) + p.max(axis=0))
    box_r = float(np.sqrt(((p - box_c) ** 2).sum(axis=1).max()))
    a = p[np.argmax(((p - p[0]) ** 2).sum(axis=1))]
    b = p[np.argmax(((p - a) ** 2).sum(axis=1))]
    c, r = 0.5 * (a + b), 0.5 * float(np.linalg.norm(b - a))
    for _ in range(64):
        d2 = ((p - c) ** 2).sum(axis=1)
        far = int(np.argmax(d2))
        d = math.sqrt(d2[far])
        if d <= r * (1.0 + 1e-12):
            break
        r_new = 0.5 * (r + d)
        c = c + (d - r_new) / d * (p[far] - c)
        r = r_new
    r = max(r, float(np.sqrt(((p - c) ** 2).sum(axis=1).max())))
    return (tuple(c), r) if r < box_r else (tuple(box_c), box_r)


def test_bounding_sphere_by_planes_is_the_rows_sphere_bit_for_bit():
    # The sphere is found on [3, N] planes: the same squares, summed in the same
    # order, as on rows.
    rng = np.random.default_rng(3)
    for k in range(40):
        n = int(rng.integers(2, 5000))
        p = rng.normal(size=(n, 3)) * rng.uniform(1e-3, 1e4, 3) + rng.normal(size=3)
        s = framing.bounding_sphere(p)
        c, r = _ritter_rows(p)
        assert (s.center, s.radius) == (c, r), k


def test_world_points_are_the_used_vertices_moved():
    from gpu_shading.scene import MeshSpec, Object, Scene, make_transform

    p = [[-0.0, 1, 2], [3, 4, 5], [6, 7, 8], [9, 9, 9], [1, 0, 0]]
    spec = MeshSpec(
        "triangles", (("indices", ((0, 1, 2), (1, 4, 2))), ("positions", p))
    )
    t = make_transform(translate=(1, 2, 3), rotate_deg=(10, 20, 30), scale=(2, 1, 1))
    scene = Scene(objects=(Object(mesh=spec), Object(mesh=spec, transform=t)))
    w = framing.world_points(scene)
    used = np.array(p)[[0, 1, 2, 4]]  # vertex 3 is used by no face
    m = np.array(t)
    assert w.shape == (8, 3)
    assert w[:4].tobytes() == (used + 0.0).tobytes()  # -0.0 as 0.0, as x @ I gives
    assert w[4:].tobytes() == (used @ m[:3, :3].T + m[:3, 3]).tobytes()


def test_bounding_sphere_of_a_long_thin_box_uses_its_box():
    # Ritter's sphere can be larger than the box's: the smaller one is kept.
    p = np.array([[x, y, 0.0] for x in (0.0, 10.0) for y in (0.0, 1.0)])
    s = framing.bounding_sphere(p)
    assert s.radius == pytest.approx(math.hypot(5.0, 0.5))


@pytest.mark.parametrize("size", [(96, 96), (160, 60), (60, 160)])
@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_fit_puts_the_sphere_inside_the_frame(size, projection):
    """Project points of the bounding sphere's surface: all inside the image, and the
    silhouette fills FILL of the half-frame in the tighter direction."""
    from gpu_shading import camera as cam_mod

    sphere = framing.Sphere((1e4, -3e3, 5e3), 2e-3)
    cam = framing.fit_camera(Camera(projection=projection), sphere, *size)
    rng = np.random.default_rng(1)
    u = rng.normal(size=(20000, 3))
    p = sphere.center + sphere.radius * u / np.linalg.norm(u, axis=1, keepdims=True)
    m = cam_mod.clip_from_world(cam, *size)
    clip = np.c_[p, np.ones(len(p))] @ m.T
    ndc = clip[:, :3] / clip[:, 3:]
    assert np.abs(ndc[:, :2]).max() <= framing.FILL * 1.0001
    assert np.abs(ndc[:, :2]).max() >= framing.FILL * 0.97
    assert (ndc[:, 2] > 0).all() and (ndc[:, 2] < 1).all()  # inside near and far
    view = np.subtract(cam.eye, cam.target)
    assert view[1] > 0 and view[0] > 0 and view[2] > 0  # above, right, in front


def test_fit_respects_up_for_z_up_meshes():
    cam = framing.fit_camera(Camera(up=(0, 0, 1)), framing.Sphere((0, 0, 0), 1), 64, 64)
    view = np.subtract(cam.eye, cam.target)
    assert view[2] > 0 and view[1] < 0  # above (z) and in front (-y)


def test_default_rig_is_relative_to_the_view():
    cam = Camera(eye=(0, 0, 5), target=(0, 0, 0))
    ambient, key, fill = framing.default_lights(cam)
    assert ambient.intensity == (framing.AMBIENT_INTENSITY,) * 3
    assert isinstance(key, DirectionalLight) and isinstance(fill, DirectionalLight)
    k = np.asarray(key.direction)
    assert k[0] < 0 and k[1] > 0 and k[2] > 0  # upper left, in front
    assert fill.direction[0] > 0 and fill.intensity[0] < key.intensity[0]
    assert "key light" in framing.describe_light(key, cam)
    assert "40 deg to the left" in framing.describe_light(key, cam)
    m = framing.NEUTRAL
    assert not m.energy_excess() and m.ks[0] > 0


# ------------------------------------------------------------------ scene files


def _scene_file(tmp_path, text, mesh):
    p = tmp_path / "s.toml"
    p.write_text(text.replace("MESH", mesh.as_posix()))
    return p


def test_scene_file_fit_and_default_lights_match_the_mesh_alone(mesh_files, tmp_path):
    mesh = mesh_files[("obj", 1e3, FAR)]
    alone = framing.default_scene(mesh, size=(80, 60))
    text = """
        lights = "default"
        [output]
        size = [80, 60]
        background = [0.02, 0.02, 0.025]
        [camera]
        FIT
        fov_deg = 35
        [[objects]]
        name = "NAME"
        mesh = { file = "MESH" }
        material = "file"
        default_material = { ka = KA, kd = KD, ks = KS, shininess = SHINY }
        crease_deg = 30
    """.replace("NAME", mesh.stem)
    m = framing.NEUTRAL
    for key, value in (
        ("KA", m.ka),
        ("KD", m.kd),
        ("KS", m.ks),
        ("SHINY", m.shininess),
    ):
        text = text.replace(key, repr(value[0] if isinstance(value, tuple) else value))
    for fit in ("fit = true", ""):
        s = load_scene(_scene_file(tmp_path, text.replace("FIT", fit), mesh))
        assert s.camera == alone.camera and s.lights == alone.lights
        assert s.objects[0] == dataclasses.replace(
            alone.objects[0], mesh=s.objects[0].mesh
        )
    np.testing.assert_array_equal(
        reference.render(s).image, render(alone, backend="reference").image
    )


def test_fit_keeps_what_the_file_gives_and_refuses_an_eye(mesh_files, tmp_path):
    mesh = mesh_files[("obj", 1e3, FAR)]
    body = '[[lights]]\ntype = "ambient"\n[[objects]]\nmesh = { file = "MESH" }\n'
    s = load_scene(_scene_file(tmp_path, "[camera]\nfar = 1e6\n" + body, mesh))
    assert s.camera.far == 1e6 and s.camera.near < 1e6
    assert np.linalg.norm(np.subtract(s.camera.target, FAR)) < 2e3
    with pytest.raises(SceneError, match=r"camera\.eye = .*fit = true places"):
        load_scene(
            _scene_file(
                tmp_path, "[camera]\nfit = true\neye = [0, 0, 5]\n" + body, mesh
            )
        )
    with pytest.raises(SceneError, match=r"camera\.fit = 'yes': must be true or false"):
        load_scene(_scene_file(tmp_path, '[camera]\nfit = "yes"\n' + body, mesh))
    # fit = false keeps the old defaults: eye (0, 0, 4) looking at the origin.
    s = load_scene(_scene_file(tmp_path, "[camera]\nfit = false\n" + body, mesh))
    assert s.camera == Camera()
    # Only the eye given: not fitted (the target stays the origin, as before).
    s = load_scene(_scene_file(tmp_path, "[camera]\neye = [1, 2, 3]\n" + body, mesh))
    assert s.camera.target == (0.0, 0.0, 0.0)


def test_lights_must_be_tables_or_default(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('lights = "studio"\n')
    with pytest.raises(SceneError, match=r'lights = .studio.: .*or "default"'):
        load_scene(p)


def test_no_lights_warns_once_and_explains(tmp_path, capsys):
    p = tmp_path / "dark.toml"
    p.write_text(
        '[output]\nsize = [32, 32]\n[[objects]]\nmesh = { primitive = "box" }\n'
    )
    with pytest.warns(NoLightsWarning, match=r"dark\.toml: no lights.*renders black"):
        load_scene(p)
    assert main(["render", str(p), "-o", str(tmp_path / "d.png")]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("warning: ")
    assert 'lights = "default"' in err[0]
    # No objects, nothing to light: no warning.
    p.write_text("[output]\nsize = [8, 8]\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error", NoLightsWarning)
        load_scene(p)


def test_fitted_camera_follows_size_given_on_the_command_line(mesh_files, tmp_path):
    """A fit depends on the aspect ratio: --size is applied before it."""
    mesh = mesh_files[("obj", 1e3, FAR)]
    text = 'lights = "default"\n[camera]\nfov_deg = 35\n'
    text += '[[objects]]\nmesh = { file = "MESH" }\n'
    p = _scene_file(tmp_path, text, mesh)
    tall = load_scene(p, size=(50, 200))
    assert tall.output.width == 50
    assert tall.camera == framing.default_scene(mesh, size=(50, 200)).camera
    assert tall.camera != load_scene(p).camera  # farther: the width is tighter


def test_render_takes_a_mesh_path(mesh_files):
    path = mesh_files[("off", 1e-3, FAR)]
    result = render(path, size=(64, 40))
    assert result.image.shape == (40, 64, 3)
    expected = reference.render(framing.default_scene(path, size=(64, 40)))
    np.testing.assert_array_equal(result.image, expected.image)


def test_mesh_files_are_told_from_scene_files_by_suffix():
    for name in ("cow.obj", "COW.OBJ", "a.ply", "a.stl", "a.off", "a.glb", "a.gltf"):
        assert framing.is_mesh_path(name), name
    for name in ("scene.toml", "cow.obj.toml", "noext"):
        assert not framing.is_mesh_path(name), name
