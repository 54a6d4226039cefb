"""Shaders built from the feature key (gpu_shading.features) against the general path.

For every demo scene (globbed) and both GPU backends the specialised image equals the
general one bit for bit -- linear float32, the 8-bit image and coverage. Bit-identity is
expected, not just tolerated: both paths sum the same lights in the same order
(features.shader_lights), and every term the key leaves out is one the general path
evaluates to an exact 0 or an exact 1 (k_s spec with k_s = 0, k_a I_a with I_a = 0,
f_att = 1 for attenuation (1, 0, 0), the identity LUT of gamma "none"); x + 0, x * 1
and fma(a, b, 0) are exact in float32. Each scene runs as given and "stripped" (k_s = 0,
no attenuation, an extra zero ambient light, gamma none), in every shading mode, so
every left-out term is exercised, with perspective-correct and screen-space
interpolation.

Then: a scene without spot lights has no spot code in its shader (where the composed
WGSL calls spot code, and the override values the backends actually passed), changing
a light's colour reuses the cached pipelines, changing the kinds recompiles, the
general path compiles once per pipeline shape, and the CLI and bench wiring.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import re
from pathlib import Path

import numpy as np
import pytest

from gpu_shading import features, testing
from gpu_shading.backends import compute, pipeline
from gpu_shading.backends.compute.bindings import TABLE_SIZE
from gpu_shading.backends.compute.programs import shade_pipeline
from gpu_shading.gpu import packing
from gpu_shading.gpu.cache import device_cache
from gpu_shading.gpu.resources import U
from gpu_shading.gpu.shaders import load
from gpu_shading.mesh import prepare
from gpu_shading.scene import (
    AmbientLight,
    Camera,
    DirectionalLight,
    Material,
    MeshSpec,
    Object,
    Output,
    PointLight,
    Scene,
    Shading,
    SpotLight,
    make_transform,
)
from gpu_shading.scene.toml import load_scene

from support.wgsl_compute import requires_gpu

pytestmark = requires_gpu

SCENES = Path(__file__).resolve().parents[2] / "demos" / "scenes"
SCENE_FILES = sorted(SCENES.glob("*.toml"))
#: Small: 2 variants x 3 modes x 2 interpolations x 2 backends x 2 paths per scene.
SIZE = (64, 48)
MODES = ("flat", "gouraud", "phong")
INTERPOLATIONS = ("perspective", "screen")


@pytest.fixture(scope="module")
def renderer():
    return pipeline.Backend()


def stripped(scene: Scene) -> Scene:
    """The scene without specular terms, attenuation or gamma, plus an ambient light
    of zero intensity: the terms a specialised shader leaves out."""
    objects = tuple(
        dataclasses.replace(o, material=dataclasses.replace(o.material, ks=0.0))
        for o in scene.objects
    )
    lights = tuple(
        dataclasses.replace(li, attenuation=features.NO_ATTENUATION)
        if li.kind in ("point", "spot")
        else li
        for li in scene.lights
    ) + (AmbientLight(intensity=0.0),)
    return dataclasses.replace(scene, objects=objects, lights=lights).with_output(
        gamma="none"
    )


def _render(backend: str, renderer, scene, draw, specialize: bool):
    if backend == "pipeline":
        return renderer.render(scene, draw=draw, specialize=specialize)
    return testing.ComputeProbe(scene, draw, specialize=specialize).render()


def _assert_bit_identical(name: str, a, b) -> None:
    bits_a, bits_b = a.linear.view(np.uint32), b.linear.view(np.uint32)
    differ = np.count_nonzero(bits_a != bits_b)
    assert differ == 0, (
        f"{name}: {differ} linear values differ between the specialised and the "
        f"general shader (max {np.abs(a.linear - b.linear).max():.3g})"
    )
    np.testing.assert_array_equal(a.image, b.image, err_msg=name)
    np.testing.assert_array_equal(a.gbuffer.coverage, b.gbuffer.coverage, name)


@pytest.mark.parametrize("backend", ["pipeline", "compute"])
@pytest.mark.parametrize("path", SCENE_FILES, ids=[p.stem for p in SCENE_FILES])
def test_specialised_equals_general(renderer, backend, path):
    base = load_scene(path).with_output(width=SIZE[0], height=SIZE[1])
    for variant, scene0 in (("as-given", base), ("stripped", stripped(base))):
        draw = prepare(scene0)  # its materials: the key reads the scene's
        for mode, interpolation in itertools.product(MODES, INTERPOLATIONS):
            scene = scene0.with_shading(mode=mode, interpolation=interpolation)
            key = features.feature_key(scene)
            assert key != features.general_key(scene) and not key.general
            if variant == "stripped":
                assert not key.specular and not key.attenuation
                assert not key.needs_gamma_pass
            spec = _render(backend, renderer, scene, draw, True)
            general = _render(backend, renderer, scene, draw, False)
            assert spec.gbuffer.coverage.any(), f"{path.stem}: nothing drawn"
            _assert_bit_identical(
                f"{backend}-{path.stem}-{variant}-{mode}", spec, general
            )


def _two_objects(kd_right) -> Scene:
    ball = MeshSpec("icosphere", (("radius", 0.6), ("subdivisions", 2)))
    return Scene(
        camera=Camera(eye=(0.0, 0.0, 4.0), fov_deg=40.0),
        lights=(AmbientLight(0.1), PointLight((2.0, 2.0, 3.0))),
        objects=(
            Object(
                ball,
                Material(kd=(0.7, 0.2, 0.2), ks=0.3),
                transform=make_transform(translate=(-0.7, 0.0, 0.0)),
            ),
            Object(
                ball,
                Material(kd=kd_right, ks=0.3),
                transform=make_transform(translate=(0.7, 0.0, 0.0)),
            ),
        ),
        output=Output(width=SIZE[0], height=SIZE[1]),
    )


@pytest.mark.parametrize("backend", ["pipeline", "compute"])
def test_one_material_reads_entry_0_only_when_all_are_equal(renderer, backend):
    """Two objects with equal materials: ONE_MATERIAL on, the same bits as the
    general path (which reads each face's index); with different materials it is off
    and the two objects keep their own colours."""
    for kd, one in (((0.7, 0.2, 0.2), True), ((0.2, 0.2, 0.7), False)):
        for mode in MODES:
            scene = _two_objects(kd).with_shading(mode=mode)
            assert features.feature_key(scene).one_material == one
            draw = prepare(scene)
            spec = _render(backend, renderer, scene, draw, True)
            general = _render(backend, renderer, scene, draw, False)
            _assert_bit_identical(f"{backend}-{mode}-one={one}", spec, general)
            left, right = spec.linear[:, : SIZE[0] // 2], spec.linear[:, SIZE[0] // 2 :]
            lit = (left.sum(-1) > 0).any() and (right.sum(-1) > 0).any()
            assert lit, f"{backend}-{mode}: an object is missing"
            blue = right[..., 2].max() > right[..., 0].max()
            assert blue == (not one), f"{backend}-{mode}: the right object's colour"


# ------------------------------------------------------------------ what is compiled


def _code(text: str) -> str:
    """WGSL without comments (same length, so indices stay valid)."""
    return re.sub(r"//[^\n]*", lambda m: " " * len(m.group()), text)


def _enclosing_headers(code: str, index: int) -> list[str]:
    """The headers (``for (...)``, ``if (...)``, ``fn name(...) -> T``) of the blocks
    that enclose ``code[index]``, innermost last."""
    opened = []
    for i, ch in enumerate(code[:index]):
        if ch == "{":
            opened.append(i)
        elif ch == "}":
            opened.pop()
    headers = []
    for brace in opened:
        depth, i = 0, brace - 1
        while i >= 0:  # back to the previous statement boundary outside parentheses
            ch = code[i]
            if ch == ")":
                depth += 1
            elif ch == "(":
                depth -= 1
            elif depth == 0 and ch in ";{}":
                break
            i -= 1
        headers.append(" ".join(code[i + 1 : brace].split()))
    return headers


def _calls(code: str, name: str) -> list[int]:
    return [m.start() for m in re.finditer(rf"(?<!fn )\b{name}\(", code)]


def assert_spot_code_only_behind(code: str) -> None:
    """Every call of the spot code sits in the N_SPOT loop or in light_contribution,
    and light_contribution is only called behind ``if (GENERAL)``: with N_SPOT = 0
    and GENERAL = false no spot code remains."""
    spot_calls = _calls(code, "spot_contribution")
    assert spot_calls, "the module has spot code at all"
    for at in spot_calls:
        headers = _enclosing_headers(code, at)
        in_loop = any(re.match(r"for \(.*< N_SPOT;", h) for h in headers)
        in_dispatch = any(h.startswith("fn light_contribution(") for h in headers)
        assert in_loop or in_dispatch, headers
    for at in _calls(code, "spot_factor"):
        assert any(
            h.startswith("fn spot_contribution(") for h in _enclosing_headers(code, at)
        )
    dispatch_calls = _calls(code, "light_contribution")
    assert dispatch_calls
    for at in dispatch_calls:
        assert "if (GENERAL)" in _enclosing_headers(code, at)


def _no_spot_scene(mode="phong") -> Scene:
    return Scene(
        camera=Camera(eye=(0.0, 0.0, 4.0), fov_deg=35.0),
        lights=(AmbientLight(0.1), DirectionalLight(), PointLight((2.0, 2.0, 3.0))),
        objects=(
            Object(
                MeshSpec("icosphere", (("radius", 1.0), ("subdivisions", 2))),
                Material(ks=0.3),
            ),
        ),
        shading=Shading(mode=mode),
        output=Output(width=48, height=40),
    )


@pytest.mark.parametrize("mode", MODES)
def test_no_spot_code_without_spot_lights_pipeline(renderer, mode):
    scene = _no_spot_scene(mode)
    renderer.render(scene)
    made = renderer.compilations(scene)
    pipes = [c for c in made if c.kind == "pipeline"]
    assert len(pipes) == 1
    c = pipes[0].constants
    assert c["N_SPOT"] == 0 and c["GENERAL"] == 0 and c["N_POINT"] == 1
    varyings = pipes[0].key[1]
    code = _code(load(pipeline.shader_file(varyings, renderer.triangle_id)))
    assert_spot_code_only_behind(code)
    # The general pipeline of the same shape keeps it (GENERAL = 1).
    renderer.render(scene, specialize=False)
    (g,) = [c for c in renderer.compilations(scene, False) if c.kind == "pipeline"]
    assert g.constants["GENERAL"] == 1


@pytest.mark.parametrize("mode", MODES)
def test_no_spot_code_without_spot_lights_compute(gpu, mode):
    scene = _no_spot_scene(mode)
    r = testing.ComputeProbe(scene)
    # Shading pipelines are made on first use: one frame with the extras, one without.
    r.render()
    r.render(linear=False, gbuffer=False)
    shade = [c for c in r.compilations() if c.key[0] == "shade"]
    pipes = [c for c in shade if c.kind == "pipeline"]
    f = r.frame
    used = {shade_pipeline(f.key, e, f.clips, f.quads, f.reuse) for e in (False, True)}
    # No face clipped, an unsplit mesh: shaded by quads.
    assert used == {"shade_quads_unclipped", "shade_quads_extras_unclipped"}
    assert {c.label for c in pipes} >= used
    assert ("light_vertices" in {c.label for c in pipes}) == (mode == "gouraud")
    for c in pipes:
        assert c.constants["N_SPOT"] == 0 and c.constants["GENERAL"] == 0
        assert c.constants["N_DIRECTIONAL"] == 1
    code = _code(load(compute.programs.shade_entry(r.stage.wide)))
    assert_spot_code_only_behind(code)


def test_a_spot_light_the_key_does_not_count_is_not_evaluated(gpu):
    """Behind the constants: the no-spot shader, handed a light buffer that does hold
    a spot light, renders as if it were not there; the general shader lights it."""
    scene = _no_spot_scene()
    spot = SpotLight((0.0, 0.0, 3.0), (0.0, 0.0, -1.0), 30.0, 1.0, (1.0, 1.0, 1.0))
    with_spot = dataclasses.replace(scene, lights=scene.lights + (spot,))
    plain = testing.ComputeProbe(scene).render()
    r = testing.ComputeProbe(scene)
    origin = np.asarray(scene.camera.eye)
    lights = features.shader_lights(with_spot.lights, features.general_key(with_spot))
    assert [li.kind for li in lights][-1] == "spot"
    table = packing.pad_rows(packing.pack_lights(lights, origin), TABLE_SIZE)
    r.inputs[14] = r.res.buffer_with(table, U.UNIFORM)
    r.frame._groups = {}  # bind the new light buffer
    np.testing.assert_array_equal(r.render().linear, plain.linear)
    lit = testing.ComputeProbe(with_spot, specialize=False).render()
    assert (lit.linear > plain.linear + 0.05).any()


# ------------------------------------------------------------------ the cache


def _recoloured(scene: Scene) -> Scene:
    lights = tuple(
        dataclasses.replace(li, intensity=tuple(0.5 * v for v in li.intensity))
        for li in scene.lights
    )
    return dataclasses.replace(scene, lights=lights)


def _moved(scene: Scene) -> Scene:
    lights = tuple(
        dataclasses.replace(li, position=(0.0, 3.0, 1.0)) if li.kind == "point" else li
        for li in scene.lights
    )
    return dataclasses.replace(scene, lights=lights)


def _kinds_changed(scene: Scene) -> Scene:
    spot = SpotLight((0.0, 0.0, 3.0), (0.0, 0.0, -1.0), 30.0, 1.0, (1.0, 1.0, 1.0))
    lights = tuple(li for li in scene.lights if li.kind != "directional") + (spot,)
    return dataclasses.replace(scene, lights=lights)


def test_light_colour_reuses_the_pipeline_kinds_recompile_pipeline():
    r = pipeline.Backend()
    scene = _no_spot_scene()
    first = r.render(scene)
    n = r.cache.count()
    assert n == 1
    again = r.render(_recoloured(scene))
    r.render(_moved(scene))
    assert r.cache.count() == n, "a light's colour or position recompiled"
    assert not np.array_equal(first.linear, again.linear)  # the new colour is used
    r.render(_kinds_changed(scene))
    assert r.cache.count() == n + 1
    last = r.cache.compilations[-1].constants
    assert last["N_SPOT"] == 1 and last["N_DIRECTIONAL"] == 0
    r.render(_kinds_changed(_recoloured(scene)))
    assert r.cache.count() == n + 1


def test_light_colour_reuses_the_pipeline_kinds_recompile_compute(gpu):
    cache = device_cache(gpu.device)
    scene = _no_spot_scene("gouraud")
    first = testing.ComputeProbe(scene).render()
    n = cache.count("compute")
    again = testing.ComputeProbe(_recoloured(scene)).render()
    testing.ComputeProbe(_moved(scene)).render()
    assert cache.count("compute") == n, "a light's colour or position recompiled"
    assert not np.array_equal(first.linear, again.linear)
    changed = testing.ComputeProbe(_kinds_changed(scene))
    changed.render()
    changed.render(linear=False, gbuffer=False)  # shade is made on first use
    made = cache.compilations[-3:]
    # shade, shade_extras, light_vertices (the gather passes are the same for all)
    assert cache.count("compute") == n + 3
    f = changed.frame
    shades = {
        shade_pipeline(f.key, e, f.clips, f.quads, f.reuse) for e in (False, True)
    }
    assert {c.label for c in made} == shades | {"light_vertices"}
    assert all(c.constants["N_SPOT"] == 1 for c in made)


def test_general_path_compiles_once_per_shape(gpu):
    r = pipeline.Backend()
    scenes = [
        _no_spot_scene(),
        _kinds_changed(_no_spot_scene()),
        stripped(_no_spot_scene()),
    ]
    for s in scenes:
        r.render(s, specialize=False)
    assert r.cache.count() == 1
    cache = device_cache(gpu.device)
    testing.ComputeProbe(scenes[0], specialize=False).render()
    n = cache.count("compute")
    for s in scenes[1:]:
        testing.ComputeProbe(s, specialize=False).render()
    assert cache.count("compute") == n


def test_compute_creates_only_the_inputs_the_key_reads(gpu):
    """Flat shading without vertex colours or gamma: no normals, vertex colours,
    vertex materials or LUT, and the lit colours per face, not per vertex; the
    general path binds them."""
    scene = stripped(_no_spot_scene("flat"))
    r = testing.ComputeProbe(scene)
    n = len(r.draw.positions)
    inputs = r.bound_inputs()
    for binding in (8, 9, 10, 12):  # normals, colors, vertex and face materials
        assert inputs[binding].size == 16, binding
    assert inputs[16] is r.backend.uniform_placeholder  # no LUT
    assert inputs[11].size >= 16 * r.draw.n_faces  # face normals
    assert inputs[15].size == 16 * r.draw.n_faces  # lit once per face (light_faces)
    g = testing.ComputeProbe(scene, specialize=False).bound_inputs()
    assert g[9].size >= 16 * n and g[16].size >= 4 * 768
    assert g[12].size >= 4 * r.draw.n_faces  # the general path reads the index
    assert "light_vertices" not in r.pipelines


# ------------------------------------------------------------------ CLI and bench


def test_cli_explain_lists_features_and_compiled_pipelines(tmp_path, capsys):
    from gpu_shading.cli import main

    scene = SCENES / "lowpoly_sphere.toml"
    png = str(tmp_path / "a.png")
    args = ["render", str(scene), "-o", png, "--size", "40x30", "--explain"]
    assert main([*args, "--backend", "compute", "--shading", "flat"]) == 0
    out = capsys.readouterr().out
    assert "features: FeatureKey(shading='flat'" in out
    assert "left out:" in out and "spot cones" in out
    assert re.search(r"pipeline +compute +shade\w* +[\d.]+ ms .*N_SPOT=0", out)
    assert "pipelines:" in out and "compiled now" in out
    assert main([*args, "--backend", "pipeline", "--no-specialize"]) == 0
    out = capsys.readouterr().out
    assert "general=True" in out and "left out: nothing" in out
    assert re.search(r"pipeline +pipeline +pipeline-phong-\S+-general +[\d.]+ ms", out)
    assert main(["render", str(scene), "-o", png, "--no-specialize"]) == 0  # auto: GPU
    assert "backend compute (auto)" in capsys.readouterr().out
    no = ["render", str(scene), "-o", png, "--no-specialize", "--backend", "reference"]
    assert main(no) == 2
    assert "--backend pipeline or --backend compute" in capsys.readouterr().err


def test_bench_specialization_table(gpu, capsys, tmp_path):
    from benchmarks import bench

    out = tmp_path / "rows.json"
    argv = ["--specialization", "one_directional", "--size", "48"]
    argv += ["--frames", "1", "--warmup", "0", "--json", str(out)]
    assert bench.main(argv) == 0
    text = capsys.readouterr().out
    assert "one_directional  compute" in text and "one_directional  pipeline" in text
    rows = json.loads(out.read_text())
    assert [r["backend"] for r in rows] == ["compute", "pipeline"]
    assert all(r["frame_ms"] > 0 and r["frame_general_ms"] > 0 for r in rows)
    with pytest.raises(SystemExit):
        bench.main(["--specialization", "nonsense"])
