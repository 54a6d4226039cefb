"""gpu_shading.backends.pipeline against the float64 oracle, pixel by pixel.

The big matrix renders every demo scene (globbed, so scenes added later join in) in
every shading mode and interpolation at a small size; the named cases check effects
the lecture is about: Gouraud losing a highlight that Phong keeps, perspective-correct
vs screen-space interpolation on a grazing plane.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest

import gpu_shading
from gpu_shading import color, compare, lighting, testing
from gpu_shading.backends import pipeline, reference
from gpu_shading.errors import SceneError
from gpu_shading.frame import RenderResult
from gpu_shading.gpu.shaders import declared_includes, load, wgsl_source
from gpu_shading.mesh import prepare
from gpu_shading.scene import (
    AmbientLight,
    Camera,
    DirectionalLight,
    MeshSpec,
    Object,
    Scene,
    Shading,
    make_transform,
)
from gpu_shading.scene.toml import load_scene

from support.imagecheck import check_against_oracle
from support.tolerances import TOLERANCES as TOL
from support.wgsl_compute import requires_gpu

pytestmark = requires_gpu

SCENES = Path(__file__).resolve().parents[2] / "demos" / "scenes"
SCENE_FILES = sorted(SCENES.glob("*.toml"))
#: The matrix's image size: small, so 6 renders per scene stay fast on 2 cores.
MATRIX_SIZE = (160, 120)


@pytest.fixture(scope="module")
def renderer():
    return pipeline.Backend()


@functools.cache
def _scene_and_draw(path: Path, size: tuple[int, int] | None):
    scene = load_scene(path)
    if size is not None:
        scene = scene.with_output(width=size[0], height=size[1])
    return scene, prepare(scene)


def _render_both(renderer, scene, draw):
    return renderer.render(scene, draw=draw), reference.render(scene, draw)


def _check(name, renderer, scene, draw):
    result, oracle = _render_both(renderer, scene, draw)
    edges = compare.oracle_edge_mask(scene, draw, TOL["edge_distance_px"])
    report = check_against_oracle(name, result, oracle, edges)
    return result, oracle, report


def test_the_matrix_covers_every_demo_scene():
    assert SCENE_FILES, f"no scenes in {SCENES}"
    assert "spheres.toml" in {p.name for p in SCENE_FILES}


@pytest.mark.parametrize("interpolation", ["perspective", "screen"])
@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
@pytest.mark.parametrize("path", SCENE_FILES, ids=[p.stem for p in SCENE_FILES])
def test_matches_oracle(renderer, path, mode, interpolation):
    base, draw = _scene_and_draw(path, MATRIX_SIZE)
    scene = base.with_shading(mode=mode, interpolation=interpolation)
    result, oracle, report = _check(
        f"{path.stem}-{mode}-{interpolation}", renderer, scene, draw
    )
    assert report.compared > 0.02 * MATRIX_SIZE[0] * MATRIX_SIZE[1]  # not empty
    assert result.linear.shape == (MATRIX_SIZE[1], MATRIX_SIZE[0], 3)
    # The 8-bit image is the oracle's LUT applied to the GPU's linear readback.
    lut = color.gamma_lut(scene.output.gamma)
    np.testing.assert_array_equal(result.image, color.apply_lut(result.linear, lut))
    # Depth agrees where both rasterised the same triangle (float32 z_ndc).
    same = (result.gbuffer.triangle_id == oracle.gbuffer.triangle_id) & (
        oracle.gbuffer.coverage
    )
    dz = np.abs(result.gbuffer.depth[same] - oracle.gbuffer.depth[same])
    assert np.percentile(dz, 99) <= TOL["depth_p99_abs"]
    assert dz.max() <= TOL["depth_max_abs"]
    # The triangle id comes from primitive-index, which lavapipe has.
    if renderer.triangle_id:
        assert report.triangle_mismatch is not None


def test_odd_size_readback_333x217(renderer):
    """333 px * 16 bytes = 5328 bytes per row, not a multiple of 256: the padded rows
    must be unpadded, or the image shears and nothing matches."""
    scene, draw = _scene_and_draw(SCENES / "spheres.toml", (333, 217))
    result, _, report = _check("spheres-333x217", renderer, scene, draw)
    assert result.image.shape == (217, 333, 3)
    assert report.coverage_mismatch_off_edge == 0 and report.compared > 10_000


def test_same_scene_again_allocates_nothing(renderer):
    fresh = pipeline.Backend()
    scene, draw = _scene_and_draw(SCENES / "spheres.toml", MATRIX_SIZE)
    modes = [("flat", "perspective"), ("gouraud", "screen"), ("phong", "perspective")]
    for mode, interp in modes:
        fresh.render(scene.with_shading(mode=mode, interpolation=interp), draw=draw)
    first = sum(testing.created(fresh).values())
    assert first > 0
    for mode, interp in modes:
        fresh.render(scene.with_shading(mode=mode, interpolation=interp), draw=draw)
    fresh.render(scene, draw=prepare(scene))  # new DrawData, same sizes: buffers reused
    fresh.render(scene)  # prepared (and cached) by the renderer
    assert sum(testing.created(fresh).values()) == first


@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
def test_a_draw_in_parts_is_the_draw_in_one(renderer, mode, monkeypatch):
    """On a software adapter a large mesh is drawn in parts of DRAW_PART triangles,
    each finished before the next (llvmpipe's binned scenes stay small). With parts
    of 97 triangles the knot's frame is the one-draw frame to the bit: image,
    coverage, depth and triangle ids (the ties of equal depth go the same way), the
    indexed draws and flat's de-indexed one alike; the timed passes sum over parts."""
    assert renderer.gpu.is_software
    scene, draw = _scene_and_draw(SCENES / "knot_file.toml", MATRIX_SIZE)
    scene = scene.with_shading(mode=mode)
    one = renderer.render(scene, draw=draw)
    monkeypatch.setattr(pipeline, "DRAW_PART", 97)
    assert len(renderer._draw_parts(3 * draw.n_faces)) > 10
    parts = renderer.render(scene, draw=draw)
    assert np.array_equal(one.image, parts.image)
    assert np.array_equal(one.linear, parts.linear)
    for name in ("coverage", "depth", "triangle_id"):
        assert np.array_equal(getattr(one.gbuffer, name), getattr(parts.gbuffer, name))
    timed = pipeline.Backend(timestamps=True)
    if timed.timestamps:
        out = timed.render(scene, draw=draw)
        assert out.timings["render_pass"] > 0.0
        assert len(timed.timer.names) == len(timed._draw_parts(3 * draw.n_faces))


def test_size_beyond_the_device_limit_names_output_size(renderer):
    limit = renderer.gpu.limits["max-texture-dimension-2d"]
    scene, _ = _scene_and_draw(SCENES / "spheres.toml", None)
    big = scene.with_output(width=limit + 1, height=8)
    with pytest.raises(SceneError, match=r"output\.size = \[\d+, 8\]"):
        renderer.render(big)


def _plane_scene(rotate_y: float, cull: bool) -> Scene:
    return Scene(
        camera=Camera(eye=(0.0, 0.0, 3.0)),
        lights=(AmbientLight(intensity=(0.3,) * 3), DirectionalLight()),
        objects=(
            Object(
                mesh=MeshSpec("plane", (("size", (1.5, 1.5)), ("subdivisions", 2))),
                transform=make_transform(rotate_deg=(0.0, rotate_y, 0.0)),
            ),
        ),
        shading=Shading(mode="phong", cull_backfaces=cull),
    ).with_output(width=64, height=48)


@pytest.mark.parametrize("rotate_y", [0.0, 180.0])
@pytest.mark.parametrize("cull", [False, True])
def test_backface_culling(renderer, rotate_y, cull):
    """The plane faces the camera (+z) unrotated and away from it when turned 180
    degrees; only the back-facing, culled one disappears, in both backends."""
    scene = _plane_scene(rotate_y, cull)
    draw = prepare(scene)
    result, oracle, report = _check(f"cull-{rotate_y}-{cull}", renderer, scene, draw)
    visible = not (cull and rotate_y == 180.0)
    assert oracle.gbuffer.coverage.any() == visible
    assert result.gbuffer.coverage.any() == visible
    assert report.coverage_mismatch_off_edge == 0


def test_nothing_in_view_is_background(renderer):
    """An object behind the camera: no coverage, the background everywhere."""
    scene = _plane_scene(0.0, False).with_output(background=(0.2, 0.4, 0.6))
    scene = scene.with_camera(eye=(0.0, 0.0, -3.0), target=(0.0, 0.0, -6.0))
    result = renderer.render(scene)
    oracle = reference.render(scene)
    assert not result.gbuffer.coverage.any() and not oracle.gbuffer.coverage.any()
    np.testing.assert_array_equal(result.image, oracle.image)
    assert (result.gbuffer.triangle_id == -1).all()


def test_api_render_uses_this_backend():
    scene, _ = _scene_and_draw(SCENES / "spheres.toml", (64, 48))
    result = gpu_shading.render(scene, backend="pipeline")
    assert result.backend == "pipeline" and result.image.shape == (48, 64, 3)
    assert result.gbuffer.coverage.sum() > 100


# ----------------------------------------------------------------- named effects


def _peak(result: RenderResult) -> float:
    """Largest linear red value over the covered pixels (the scene is grey)."""
    return float(result.linear[..., 0][result.gbuffer.coverage].max())


def _analytic_peak(scene: Scene) -> tuple[float, np.ndarray]:
    """Peak intensity of the *exact* sphere under the scene's directional light and
    orthographic viewer, from lighting.shade, with the normal where it occurs.

    With V and L constant, the intensity depends on N only, and both the diffuse and
    the specular term are largest for N in the plane of L and V: a dense search along
    that great circle, N(phi) = cos(phi) V + sin(phi) U, finds the maximum.
    """
    V = np.asarray(scene.camera.eye, float) - scene.camera.target
    V /= np.linalg.norm(V)
    light = next(li for li in scene.lights if li.kind == "directional")
    L = lighting.safe_normalize(np.asarray(light.direction))
    U = lighting.safe_normalize(L - np.dot(L, V) * V)
    phi = np.linspace(0.0, np.pi / 2, 200_001)
    N = np.cos(phi)[:, None] * V + np.sin(phi)[:, None] * U
    mats = lighting.MaterialArrays.table(tuple(o.material for o in scene.objects))
    idx = np.zeros(len(phi), np.int64)
    I = lighting.shade(N, N, np.broadcast_to(V, N.shape), mats.take(idx), scene.lights)
    k = int(np.argmax(I[:, 0]))
    return float(I[k, 0]), N[k]


def test_gouraud_loses_the_highlight_phong_keeps_it(renderer):
    scene, draw = _scene_and_draw(SCENES / "lowpoly_highlight.toml", None)
    analytic, n_peak = _analytic_peak(scene)
    # Precondition: the highlight's normal is far from every vertex normal, i.e. it
    # falls between vertices (on face 63's centre, ~20 degrees from its corners).
    nearest = np.degrees(np.arccos(np.max(draw.normals @ n_peak)))
    assert nearest > 15.0, f"the highlight lies {nearest:.1f} deg from a vertex"

    phong, phong_ref, _ = _check(
        "highlight-phong", renderer, scene.with_shading(mode="phong"), draw
    )
    gouraud, gouraud_ref, _ = _check(
        "highlight-gouraud", renderer, scene.with_shading(mode="gouraud"), draw
    )
    p, g = _peak(phong), _peak(gouraud)
    ks = scene.objects[0].material.ks[0]
    # Phong keeps it: the measured peak is the oracle's and the exact sphere's.
    assert abs(p - _peak(phong_ref)) <= TOL["phong_peak_vs_oracle_abs"]
    assert abs(p - analytic) <= TOL["phong_peak_vs_analytic_abs"], (p, analytic)
    # Gouraud loses it: most of the specular height k_s I_l is gone.
    assert abs(g - _peak(gouraud_ref)) <= TOL["phong_peak_vs_oracle_abs"]
    assert p - g >= TOL["gouraud_highlight_loss_min"] * ks, (p, g)


def test_perspective_vs_screen_interpolation_on_a_grazing_plane(renderer):
    scene, draw = _scene_and_draw(SCENES / "grazing_plane.toml", None)
    runs = {}
    for interp in ("perspective", "screen"):
        s = scene.with_shading(interpolation=interp)
        runs[interp] = _check(f"grazing-{interp}", renderer, s, draw)[:2]
    (pg, po), (sg, so) = runs["perspective"], runs["screen"]
    # Pixels where all four renders agree on the triangle.
    ids = [r.gbuffer.triangle_id for r in (pg, po, sg, so)]
    same = (ids[0] >= 0) & (ids[0] == ids[1]) & (ids[0] == ids[2]) & (ids[0] == ids[3])

    def levels(r):
        return color.quantize(r.linear).astype(np.int32)[same]

    d_gpu = levels(pg) - levels(sg)
    d_ref = levels(po) - levels(so)
    # The effect is large in both ...
    assert np.abs(d_ref).max() >= TOL["interp_effect_min_lsb"]
    assert np.abs(d_gpu).max() >= TOL["interp_effect_min_lsb"]
    # ... and the pipeline measures the oracle's difference.
    assert np.abs(d_gpu - d_ref).mean() <= TOL["interp_diff_mean_lsb"]
    assert np.abs(d_gpu - d_ref).max() <= 2 * 1  # each side within 1 LSB: see matrix


# ----------------------------------------------------------------- shader variants


@pytest.mark.parametrize("triangle_id", [False, True])
@pytest.mark.parametrize("varyings", ["perspective", "screen", "screen-linear"])
def test_every_composition_compiles(renderer, varyings, triangle_id):
    if triangle_id and not renderer.triangle_id:
        pytest.skip("the device has no primitive-index feature")
    entry = pipeline.shader_file(varyings, triangle_id)
    files, todo = set(), [entry]
    while todo:  # the entry and every file it may include
        name = todo.pop()
        if name not in files:
            files.add(name)
            todo += [a for alts in declared_includes(wgsl_source(name)) for a in alts]
    for name in files:
        assert wgsl_source(name).startswith("// Provides"), name
    module = renderer.device.create_shader_module(code=load(entry))
    assert not [m for m in module.get_compilation_info() if m.type == "error"]


@pytest.mark.parametrize("mode", ["gouraud", "phong"])
def test_linear_varyings_match_where_nothing_is_clipped(mode):
    """``@interpolate(linear)`` (opt-in) gives the oracle's screen-space image where
    lavapipe's clipper stays out of the way: spheres well inside the view."""
    linear = pipeline.Backend(screen_varyings="linear")
    base, draw = _scene_and_draw(SCENES / "spheres.toml", MATRIX_SIZE)
    scene = base.with_shading(mode=mode, interpolation="screen")
    _check(f"spheres-{mode}-screen-linear", linear, scene, draw)
    with pytest.raises(ValueError, match="screen_varyings"):
        pipeline.Backend(screen_varyings="noperspective")


def test_gouraud_vs_phong_demo_writes_three_panels(tmp_path):
    import imageio.v3 as iio

    from demos import gouraud_vs_phong

    path = gouraud_vs_phong.render(tmp_path, backend="pipeline")
    img = iio.imread(path)
    W = 320
    assert img.shape == (240, 3 * W + 8, 3)
    gouraud, phong = img[:, :W], img[:, W + 4 : 2 * W + 4]
    assert int(phong.max()) - int(gouraud.max()) > 40  # the highlight is in Phong only
