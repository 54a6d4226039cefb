"""gpu_shading.animate and ``gpu-shading render --turntable``: frame count and size
read back from the GIF and the MP4, frame k equal to a single render of the same
view, the side-by-side comparison, one kept renderer, the progress bar."""

from __future__ import annotations

import functools
import io
import sys
from pathlib import Path

import numpy as np
import pytest

import gpu_shading
from gpu_shading import animate, cli
from gpu_shading.errors import SceneError

from support.wgsl_compute import requires_gpu

SCENE = (
    Path(__file__).resolve().parents[2] / "demos" / "scenes" / "lowpoly_highlight.toml"
)
#: Small and even (H.264 wants even sizes; odd ones are tested apart).
SIZE = (64, 48)
N = 6


@functools.cache
def _scene():
    return gpu_shading.load_scene(SCENE).with_output(width=SIZE[0], height=SIZE[1])


def test_orbit_keeps_distance_and_height_and_closes_the_loop():
    eye, target, up = (0.0, 1.0, 5.0), (0.0, 0.5, 0.0), (0.0, 1.0, 0.0)
    quarter = animate.orbit_eye(eye, target, up, 90.0)
    np.testing.assert_allclose(quarter, [5.0, 1.0, 0.0], atol=1e-12)
    for k in range(8):
        e = animate.orbit_eye(eye, target, up, 45.0 * k)
        assert np.linalg.norm(e - target) == pytest.approx(
            np.linalg.norm(np.subtract(eye, target))
        )
        assert e[1] == pytest.approx(1.0)  # the height along up is kept
    np.testing.assert_allclose(
        animate.orbit_eye(eye, target, up, 360.0), eye, atol=1e-12
    )
    scene = _scene()
    assert animate.turntable_scene(scene, 0, N).camera.eye == pytest.approx(
        scene.camera.eye
    )
    assert animate.turntable_scene(scene, N, N).camera.eye == pytest.approx(
        scene.camera.eye
    )


def test_reference_turntable_frame_k_is_a_single_render():
    scene = _scene()
    frames = animate.turntable(scene, 3, backend="reference")
    assert frames.shape == (3, SIZE[1], SIZE[0], 3) and frames.dtype == np.uint8
    for k in range(3):
        one = gpu_shading.render(animate.turntable_scene(scene, k, 3)).image
        np.testing.assert_array_equal(frames[k], one)
    assert not np.array_equal(frames[0], frames[1])  # the camera did move


def test_modes_and_sizes_are_checked():
    with pytest.raises(SceneError, match="flat, gouraud, phong"):
        animate.parse_modes("flat,wireframe")
    assert animate.parse_modes(" flat, phong ") == ("flat", "phong")
    with pytest.raises(SceneError, match="turntable"):
        animate.turntable(_scene(), 0)
    with pytest.raises(SceneError, match=r"\.gif or \.mp4"):
        animate.write_animation(np.zeros((1, 2, 2, 3), np.uint8), "spin.avi")
    assert cli.main(["render", str(SCENE), "--turntable", "2", "-o", "x.png"]) == 2


def test_progress_without_tqdm_counts_on_stderr(monkeypatch):
    monkeypatch.setitem(sys.modules, "tqdm", None)  # import tqdm -> ImportError
    out = io.StringIO()
    bar = animate.Progress(3, stream=out)
    for _ in range(3):
        bar.update()
    bar.close()
    assert out.getvalue().endswith("\rframes 3/3\n")
    assert "frames 1/3" in out.getvalue()


def test_progress_callable_sees_every_frame():
    seen = []
    animate.turntable(_scene(), 2, progress=lambda k, n: seen.append((k, n)))
    assert seen == [(1, 2), (2, 2)]


def test_odd_sizes_are_padded_for_mp4():
    frames = np.zeros((2, 5, 7, 3), np.uint8)
    frames[:, -1, :] = 200
    even = animate._even(frames)
    assert even.shape == (2, 6, 8, 3)
    assert np.all(even[:, -1, :7] == 200)  # the last row repeated


# ------------------------------------------------------------------ on the GPU


@pytest.fixture(scope="module")
def kept():
    return gpu_shading.Renderer(backend="compute")


@requires_gpu
def test_compute_turntable_uses_one_kept_renderer(kept):
    scene = _scene()
    kept.render(scene)
    for mode in ("flat", "gouraud", "phong"):
        kept.render(scene, shading=mode)
    compiled = len(kept.compilations())
    frames = animate.turntable(scene, N, renderer=kept, modes="flat,gouraud,phong")
    assert len(kept.compilations()) == compiled  # a moving camera compiles nothing
    assert frames.shape == (N, SIZE[1], 3 * SIZE[0], 3)
    W = SIZE[0]
    for k in (0, N // 2, N - 1):
        view = animate.turntable_scene(scene, k, N)
        for j, mode in enumerate(("flat", "gouraud", "phong")):
            single = gpu_shading.Renderer(backend="compute").render(view, shading=mode)
            np.testing.assert_array_equal(
                frames[k, :, j * W : (j + 1) * W], single.image
            )


@requires_gpu
@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_cli_turntable_writes_frames_that_read_back(tmp_path, capsys, kept, suffix):
    if suffix == ".mp4":
        pytest.importorskip("imageio_ffmpeg")
    out = tmp_path / f"spin{suffix}"
    argv = ["render", str(SCENE), "--turntable", str(N), "--size", "64x48"]
    argv += ["--backend", "compute", "--compare", "gouraud,phong", "-o", str(out)]
    assert cli.main(argv) == 0
    assert f"{N} frames of 128x48" in capsys.readouterr().out
    got = animate.read_animation(out)
    assert got.shape == (N, SIZE[1], 2 * SIZE[0], 3)
    scene = _scene()
    k = 2
    view = animate.turntable_scene(scene, k, N)
    want = np.concatenate(
        [kept.render(view, shading=m).image for m in ("gouraud", "phong")], axis=1
    )
    diff = np.abs(got[k].astype(int) - want)
    if suffix == ".gif":
        # A palette of 256 colours per frame: exact where the frame has fewer.
        assert diff.mean() < 1.0 and diff.max() <= 24, (diff.mean(), diff.max())
    else:
        # H.264 in yuv420p: chroma at half resolution, lossy.
        assert diff.mean() < 3.0, diff.mean()
    # ... and frame k of the file is nearer to view k than to any other view.
    other = animate.turntable_scene(scene, k + 1, N)
    far = np.concatenate(
        [kept.render(other, shading=m).image for m in ("gouraud", "phong")], axis=1
    )
    assert np.abs(got[k].astype(int) - far).mean() > diff.mean()


@requires_gpu
def test_cli_compare_still_png(tmp_path):
    import imageio.v3 as iio

    out = tmp_path / "modes.png"
    argv = ["render", str(SCENE), "--compare", "flat,phong", "--size", "64x48"]
    assert cli.main(argv + ["--backend", "compute", "-o", str(out)]) == 0
    img = iio.imread(out)
    assert img.shape == (48, 128, 3)
    single = gpu_shading.Renderer(backend="compute").render(_scene(), shading="flat")
    np.testing.assert_array_equal(img[:, :64], single.image)


def test_turn_lights_keeps_the_lighting_fixed_relative_to_the_camera():
    scene = _scene()
    for k in range(N):
        view = animate.turntable_scene(scene, k, N, turn_lights=True)
        to_eye = np.subtract(view.camera.eye, view.camera.target)
        for light, original in zip(view.lights, scene.lights, strict=True):
            if light.kind == "directional":
                base_eye = np.subtract(scene.camera.eye, scene.camera.target)
                assert np.dot(light.direction, to_eye) == pytest.approx(
                    np.dot(original.direction, base_eye)
                )
    fixed = animate.turntable_scene(scene, 1, N)
    assert fixed.lights == scene.lights


@requires_gpu
def test_moving_highlight_gouraud_blinks_and_phong_holds():
    """The numbers in demos/moving_highlight.py's docstring: over frames 4-9 of 48,
    Gouraud flares (>= 230) at frames 5 and 9 only, Phong peaks at 239-241 in each."""
    from demos import moving_highlight as mh

    scene = gpu_shading.load_scene(mh.SCENE)
    scene = scene.with_output(width=mh.SIZE[0], height=mh.SIZE[1])
    renderer = gpu_shading.Renderer(backend="compute")
    for k in mh.STRIP:
        view = animate.turntable_scene(scene, k, mh.FRAMES, turn_lights=True)
        gouraud = int(renderer.render(view, shading="gouraud").image.max())
        phong = int(renderer.render(view, shading="phong").image.max())
        assert (gouraud >= 230) == (k in (5, 9)), (k, gouraud)
        assert 239 <= phong <= 241, (k, phong)


def test_moving_highlight_demo_writes_the_gif_and_the_strip(tmp_path, monkeypatch):
    from demos import moving_highlight as mh

    monkeypatch.setattr(mh, "FRAMES", 8)
    monkeypatch.setattr(mh, "SIZE", (32, 24))
    monkeypatch.setattr(mh, "STRIP", range(2, 5))
    gif, strip = mh.render(tmp_path, backend="reference")
    assert animate.read_animation(gif).shape == (8, 24, 96, 3)
    import imageio.v3 as iio

    assert iio.imread(strip).shape == (3 * 24, 3 * 32, 3)  # 3 modes x 3 frames
