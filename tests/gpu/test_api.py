"""The public entry points (gpu_shading/api.py): a kept Renderer for any scene,
outputs read back on demand, one default renderer per backend and process."""

from __future__ import annotations

import numpy as np
import pytest

import gpu_shading
from gpu_shading import api, testing
from gpu_shading.errors import SceneError
from gpu_shading.frame import OUTPUTS, parse_outputs
from gpu_shading.scene.toml import load_scene

GPU_BACKENDS = ["pipeline", "compute"]
BACKENDS = ["reference", *GPU_BACKENDS]
SCENE = "demos/scenes/lowpoly_sphere.toml"


def small(path: str = SCENE, size=(48, 40)):
    return load_scene(path).with_output(width=size[0], height=size[1])


def test_outputs_are_checked_and_always_hold_the_image():
    assert parse_outputs("linear") == {"image", "linear"}
    assert parse_outputs(()) == {"image"}
    assert parse_outputs(OUTPUTS) == set(OUTPUTS)
    with pytest.raises(SceneError, match=r"outputs = 'depth'"):
        parse_outputs(("image", "depth"))
    with pytest.raises(SceneError, match="backend = 'vulkan'"):
        gpu_shading.Renderer("vulkan")
    with pytest.raises(SceneError, match="backend 'compute'"):
        gpu_shading.Renderer("compute", colour="red")


@pytest.mark.parametrize("backend", BACKENDS)
def test_one_renderer_renders_any_scene(gpu, backend):
    """A kept renderer gives, scene after scene, what a fresh one gives."""
    kept = gpu_shading.Renderer(backend)
    scenes = [
        small(),
        small("demos/scenes/spheres.toml", (40, 48)),
        small().with_shading(mode="flat"),
        small(),
    ]
    for scene in scenes:
        got = kept.render(scene, outputs=OUTPUTS)
        fresh = gpu_shading.Renderer(backend).render(scene, outputs=OUTPUTS)
        np.testing.assert_array_equal(got.image, fresh.image)
        np.testing.assert_array_equal(got.linear, fresh.linear)
        np.testing.assert_array_equal(got.gbuffer.coverage, fresh.gbuffer.coverage)


@pytest.mark.parametrize("backend", GPU_BACKENDS)
def test_the_same_scene_again_allocates_nothing(gpu, backend):
    r = gpu_shading.Renderer(backend)
    scene = small()
    r.render(scene)
    before = testing.created(r)
    for _ in range(3):
        r.render(scene)
    assert testing.created(r) == before


def test_compute_reads_back_only_the_image_unless_asked(gpu):
    r = gpu_shading.Renderer("compute")
    only = r.render(small())
    assert only.loaded("linear") is None and only.loaded("gbuffer") is None
    full = r.render(small(), outputs=("linear", "gbuffer"))
    assert full.loaded("linear") is not None and full.loaded("gbuffer") is not None
    np.testing.assert_array_equal(only.image, full.image)


@pytest.mark.parametrize("backend", BACKENDS)
def test_render_fetches_what_was_not_asked_for_on_first_access(gpu, backend):
    scene = small()
    result = gpu_shading.render(scene, backend=backend)
    want = gpu_shading.Renderer(backend).render(scene, outputs=OUTPUTS)
    np.testing.assert_array_equal(result.image, want.image)
    np.testing.assert_array_equal(result.linear, want.linear)
    np.testing.assert_array_equal(result.gbuffer.depth, want.gbuffer.depth)


def test_render_keeps_one_renderer_per_backend_and_options(gpu):
    a = api.default_renderer("compute")
    assert api.default_renderer("compute") is a
    assert api.default_renderer("compute", specialize=False) is not a
    assert api.default_renderer("pipeline") is not a
    gpu_shading.render(small(), backend="compute")
    assert api.default_renderer("compute") is a


def test_an_image_only_output_needs_no_linear_buffers(gpu):
    """What lets the CLI write a 4096 x 4096 PNG on lavapipe (128 MiB bindings): the
    visibility buffer (8 bytes a pixel) fits, the linear colour and barycentrics
    (16 bytes a pixel each) would not, and are neither allocated nor read back."""
    W, H = 40, 32
    limited = gpu.with_limits({"max-storage-buffer-binding-size": 8 * W * H})
    r = gpu_shading.Renderer("compute", gpu=limited)
    scene = small(size=(W, H))
    image = r.render(scene).image
    want = gpu_shading.Renderer("compute").render(scene).image
    np.testing.assert_array_equal(image, want)
    with pytest.raises(SceneError, match=r"output\.size = \[40, 32\].*linear colour"):
        r.render(scene, outputs=("linear",))


@pytest.mark.parametrize("backend", BACKENDS)
def test_warm_makes_ahead_what_the_first_frame_takes(gpu, backend):
    """warm() makes the size's stage or targets before any mesh is prepared (on
    another thread, as the command line does); the frame after it finds them and
    is the frame of a renderer that was not warmed."""
    from concurrent.futures import ThreadPoolExecutor

    scene = small()
    r = gpu_shading.Renderer(backend)
    with ThreadPoolExecutor(1) as pool:
        warming = pool.submit(r.warm, scene)
        r.prepare(scene)
        warming.result()
    made = r.created()
    if backend == "compute":
        assert made.get("buffers", 0) > 0
    if backend == "pipeline":
        assert made.get("textures", 0) >= 2  # colour and depth, at least
    image = r.render(scene).image
    np.testing.assert_array_equal(
        image, gpu_shading.Renderer(backend).render(scene).image
    )
    if backend != "reference":  # a size the device cannot hold: refused as render would
        huge = scene.with_output(width=16384, height=16384)
        with pytest.raises(SceneError, match=r"output\.size = \[16384, 16384\]"):
            gpu_shading.Renderer(backend).warm(huge)


@pytest.mark.parametrize("backend", BACKENDS)
def test_prepare_reads_the_files_once_for_the_renders_after(
    gpu, backend, tmp_path, monkeypatch
):
    import trimesh

    from gpu_shading import mesh

    path = tmp_path / "m.ply"
    path.write_bytes(trimesh.exchange.ply.export_ply(trimesh.creation.icosphere(2)))
    scene = api.effective_scene(path, size=(32, 32))
    r = gpu_shading.Renderer(backend)
    draw = r.prepare(scene)
    assert draw.n_faces == 320
    mesh.forget_files()  # what the command line does after preparing
    reads = []
    real = mesh.read_file
    monkeypatch.setattr(mesh, "read_file", lambda *a: reads.append(a) or real(*a))
    r.render(scene.with_shading(mode="flat"))
    r.render(scene.with_camera(eye=(0.5, 0.5, 4.0)))
    # The oracle's triangle budget is checked when the mesh is prepared: no read.
    assert reads == []


def test_a_changed_mesh_file_is_loaded_again(gpu, tmp_path):
    import trimesh

    mesh = tmp_path / "m.obj"
    trimesh.creation.icosphere(1).export(mesh)
    scene_file = tmp_path / "s.toml"
    scene_file.write_text(
        '[camera]\neye = [0, 0, 4]\n[[lights]]\ntype = "ambient"\n'
        '[[objects]]\nmesh = { file = "m.obj" }\n[output]\nsize = [32, 32]\n'
    )
    r = gpu_shading.Renderer("compute")
    first = r.render(scene_file).image
    assert first.any()
    trimesh.creation.box().export(mesh)
    second = r.render(scene_file).image
    assert not np.array_equal(first, second)


def test_shading_mode_is_one_object():
    from gpu_shading.shading import ShadingMode

    scene = small().with_shading(mode="gouraud")
    mode = scene.shading.mode
    assert mode is ShadingMode.GOURAUD and mode == "gouraud"
    assert mode.per_vertex and not mode.per_face and mode.uses_vertex_normals
    assert [m.index for m in ShadingMode] == [0, 1, 2]
    assert repr(ShadingMode.FLAT) == "'flat'"
    # An unknown name is left as given, for validation to name it.
    toon = scene.with_shading(mode="toon")
    assert toon.shading.mode == "toon"
    with pytest.raises(SceneError, match=r"\.toml: shading\.mode = 'toon': must be"):
        gpu_shading.render(toon, backend="reference")
