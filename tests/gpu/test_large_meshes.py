"""Meshes as large as the machine holds: the GPU backends take what the oracle's own
budget refuses, the refusal names the limit and suggests them, and at 4.4M triangles
(`make bench`) the compute backend's triangle ids are the oracle's on every covered
pixel -- the chunked path where users meet it."""

from __future__ import annotations

import numpy as np
import pytest

from gpu_shading import limits, render
from gpu_shading.backends import reference
from gpu_shading.errors import SceneError
from gpu_shading.mesh import prepare
from gpu_shading.scene import Camera, MeshSpec, Object, Output, Scene

from support.meshgen import scene_with


def _sphere(subdivisions: int, size=(48, 48)) -> Scene:
    from gpu_shading.framing import default_lights

    cam = Camera(eye=(0.0, 0.0, 3.5), fov_deg=40.0)
    return Scene(
        camera=cam,
        lights=default_lights(cam),
        objects=(
            Object(mesh=MeshSpec("icosphere", (("subdivisions", subdivisions),))),
        ),
        output=Output(width=size[0], height=size[1]),
        source="sphere",
    )


def test_gpu_backends_take_what_the_oracle_refuses(gpu, monkeypatch):
    """Past the oracle's triangle budget (made small here: 1,000), the reference
    backend refuses before preparing, naming the limit and the GPU backends; both GPU
    backends render the same scene."""
    monkeypatch.setattr(limits, "MAX_REFERENCE_TRIANGLES", 1000)
    scene = _sphere(3)  # 1,280 triangles
    with pytest.raises(SceneError) as e:
        render(scene, backend="reference")
    msg = str(e.value)
    assert "1,280 triangles; the reference backend (the float64 oracle) renders at " \
        "most 1,000" in msg and "--backend compute" in msg  # fmt: skip
    for backend in ("pipeline", "compute"):
        r = render(scene, backend=backend, outputs=("image", "gbuffer"))
        assert r.gbuffer.coverage.sum() > 500


def test_memory_refusal_names_both_figures(tmp_path, monkeypatch):
    """A mesh file whose preparation needs more memory than there is: refused as
    soon as its face count is known, with the need and what is available."""
    monkeypatch.setattr(limits, "available_memory", lambda: 1 << 10)  # 1 KiB
    monkeypatch.setattr(limits, "MEMORY_CHECK_FROM", 100)
    from support.meshgen import write_obj

    pos = np.random.default_rng(0).normal(size=(300, 3))
    faces = np.arange(900).reshape(-1, 3) % 300
    write_obj(tmp_path / "m.obj", pos, faces)
    scene = scene_with(tmp_path, '{ file = "m.obj" }')
    from gpu_shading.mesh import forget_files

    forget_files()
    with pytest.raises(SceneError) as e:
        prepare(scene)
    msg = str(e.value)
    assert "m.obj" in msg and "makes 300 triangles; preparing them needs about" in msg
    assert "GiB are available" in msg


@pytest.mark.slow
def test_compute_matches_the_oracle_triangle_for_triangle_at_4_4m(
    gpu, tmp_path, monkeypatch
):
    """4.4M triangles (the large benchmark's 4.4M mesh, from its PLY file) at 64 x 64:
    on every pixel both cover, the compute backend's triangle id is the oracle's, and
    they cover the same pixels. The oracle's budget is raised for this one check."""
    from benchmarks.large import mesh_file

    from support.filecases import file_scene

    monkeypatch.setattr(limits, "MAX_REFERENCE_TRIANGLES", 5_000_000)
    path = mesh_file(tmp_path, "4.4M")
    scene = file_scene(path, (64, 64))
    draw = prepare(scene)
    assert draw.n_faces == 4_423_680
    oracle = reference.render(scene, draw)
    r = render(scene, backend="compute", outputs=("image", "gbuffer"))
    a, b = r.gbuffer, oracle.gbuffer
    assert b.coverage.sum() > 1000
    np.testing.assert_array_equal(a.coverage, b.coverage)
    both = a.coverage & b.coverage
    np.testing.assert_array_equal(a.triangle_id[both], b.triangle_id[both])


@pytest.mark.parametrize("backend", ["compute", "pipeline", "reference"])
def test_camera_light_and_material_changes_keep_the_prepared_mesh(
    gpu, monkeypatch, backend
):
    """A kept renderer prepares a mesh once: a new camera, a new light or a new
    material (values, not whether the file's are used) reuse it, and the GPU
    backends make no new geometry buffers for them."""
    import dataclasses

    from gpu_shading import Renderer
    from gpu_shading.backends import prepared
    from gpu_shading.scene import Material, PointLight
    from gpu_shading.scene.validate import validate

    calls = []
    real = prepared.prepare
    monkeypatch.setattr(prepared, "prepare", lambda s: calls.append(1) or real(s))
    scene = validate(_sphere(3))  # as a render sees it (primitive defaults filled)
    r = Renderer(backend)
    first = r.render(scene).image
    impl = r._impl
    geometry = impl._meshes.get(scene).geometry
    inputs = set(getattr(impl, "_mesh_inputs", {}))
    obj = scene.objects[0]
    variants = [
        scene.with_camera(eye=(1.0, 0.5, 3.2)),
        dataclasses.replace(scene, lights=(*scene.lights, PointLight((2, 2, 2)))),
        dataclasses.replace(
            scene,
            objects=(dataclasses.replace(obj, material=Material(kd=(0.8, 0.1, 0.1))),),
        ),
    ]
    images = [r.render(v).image for v in variants]
    assert len(calls) == 1
    assert all((im != first).any() for im in images)  # each change shows
    assert all(impl._meshes.get(v).geometry is geometry for v in variants)
    if backend == "compute":  # the per-mesh shading inputs: the same ones
        assert set(impl._mesh_inputs) == inputs
    if backend == "pipeline":  # the vertex and index buffers: the same ones
        assert impl._geometry_key_ref is geometry
    # The new material renders as a fresh renderer renders it.
    again = Renderer(backend).render(variants[2]).image
    np.testing.assert_array_equal(images[2], again)
