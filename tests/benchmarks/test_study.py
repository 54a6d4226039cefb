"""The accuracy-vs-time study (benchmarks/), its timing helpers
(studies/timing.py) and the peers (studies/peers.py), on tiny configurations.

The full study is `python -m benchmarks --study` (minutes); here the machinery runs on
32-64 px images with few frames, so the numbers are not meaningful, the shapes are.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from benchmarks import (
    design,
    metrics,
    peers,
    precision,
    runners,
    scenes,
    study,
    sweeps,
    targets,
    timing,
)
from gpu_shading.mesh import prepare

#: A configuration that exercises every slice in seconds.
TINY = design.QUICK.replace(
    name="tiny",
    size=48,
    subdivisions=(1, 3),
    reference_subdivisions=(1, 3),
    reference_modes=("phong",),
    torus_size=32,
    torus_sections=((8, 4), (32, 16)),
    torus_modes=("phong",),
    interpolation_subdivisions=(1,),
    model_subdivisions=(2,),
    resolutions=(32, 48),
    resolution_subdivisions=(3,),
    spp_size=24,
    spp=(1, 4),
    spp_subdivisions=(3,),
    precision_size=24,
    precision_offsets=(0.0, 1e6),
    peer_subdivisions=(2,),
    peer_reference=(2,),
    scaling_subdivisions=(1, 2),
    scaling_resolutions=(32, 64),
    frames=2,
    warmup=1,
    peers=(),
)


def _gpu_or_none():
    from gpu_shading.errors import DeviceError
    from gpu_shading.gpu.device import get_gpu

    try:
        return get_gpu()
    except DeviceError:
        return None


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    backends = ("reference",) + (design.GPU_BACKENDS if _gpu_or_none() else ())
    results = study.run_study(TINY.replace(backends=backends), out, progress=False)
    return results, out


def test_tiny_study_writes_json_with_every_field(tiny_run):
    results, out = tiny_run
    data = json.loads((out / "study.json").read_text())
    assert data["study"] == "tiny"
    m = data["machine"]
    for key in ("cpu", "cores", "platform", "python", "versions", "load_average"):
        assert key in m
    assert data["points"], "no points measured"
    slices = {s for p in data["points"] for s in p["slices"]}
    assert {"tessellation", "torus", "model", "resolution", "supersampling"} <= slices
    for p in data["points"]:
        assert "error" not in p, p
        for key in ("backend", "mode", "triangles", "size", "spp", "precision"):
            assert key in p
        t = p["time"]
        assert len(t["frames_ms"]) == TINY.frames and t["median_ms"] > 0
        assert t["median_ms"] == pytest.approx(np.median(t["frames_ms"]), rel=1e-3)
        sh = p["shading"]
        for key in ("rmse", "max", "p99", "delta_e_mean", "delta_e_p99", "pixels"):
            assert math.isfinite(sh[key]), (key, p)
        assert sh["pixels"] > 0
        assert 0 <= sh["rmse"] <= sh["max"] and sh["p99"] <= sh["max"] + 1e-9
        cv = p["coverage"]
        assert cv["truth_samples"] == TINY.truth_samples**2
        assert cv["area_error_px"] >= 0 and 0 <= cv["max"] <= 1
    assert {t["id"] for t in data["targets"]} == {
        "compute_vs_pipeline",
        "vs_pygfx",
        "compute_vs_pyvista",
        "standard_vs_floor",
        "linear_1m3_5m2",
    }
    for t in data["targets"]:
        assert t["met"] in (True, False, None)
        if t["met"] is None:
            assert t["note"].startswith("not measured")


def test_tiny_study_gpu_slices(tiny_run):
    results, _ = tiny_run
    if "pipeline" not in {p["backend"] for p in results["points"]}:
        pytest.skip("no wgpu adapter")
    assert results["floor"]["median_ms"] > 0
    variants = {r["variant"] for r in results["precision"]}
    assert {"f32-world", "f32-camera"} <= variants
    sc = results["scaling"]
    assert {r["triangles"] for r in sc["triangles"]} == {80, 320}
    for r in sc["triangles"] + sc["resolution"]:
        assert "error" not in r, r
        assert r["peak_rss_bytes"] > 0
    pipe = [r for r in sc["triangles"] if r["backend"] == "pipeline"]
    assert all(r["gpu_bytes"] > 0 for r in pipe)
    assert "triangles_all" in sc["exponents"]["pipeline"]
    # The peers slice times each backend before and after the peers.
    t = results["peers"]["scenes"][0]["backends"]["pipeline"]
    assert t["runs"] == 2 and len(t["frames_ms"]) == 2 * TINY.frames
    assert t["min_ms"] <= t["p25_ms"] <= t["median_ms"] <= t["p75_ms"]
    assert results["peers"]["scenes"][0]["floor"]["median_ms"] > 0
    # Peers: none configured, so the ratios against them are "not measured".
    by = {t["id"]: t for t in results["targets"]}
    assert by["vs_pygfx"]["met"] is None


def test_tiny_study_markdown_and_plot(tiny_run):
    results, out = tiny_run
    md = (out / "study.md").read_text()
    assert md.startswith("# Accuracy vs time (tiny run)")
    for heading in ("## Targets", "## Answers", "## tessellation", "## scaling"):
        assert heading in md
    # One table row per tessellation point.
    n_tess = sum("tessellation" in p["slices"] for p in results["points"])
    section = md.split("## tessellation")[1].split("## ")[0]
    assert section.count("\n| ") - 1 == n_tess  # minus the header row
    pytest.importorskip("matplotlib")
    for name in ("pareto.png", "scaling.png"):
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_report_rebuilds_from_json(tiny_run, tmp_path):
    _, out = tiny_run
    assert (
        study.main(["--report", str(out / "study.json"), "--out", str(tmp_path)]) == 0
    )
    md = (tmp_path / "study.md").read_text()
    assert md == (out / "study.md").read_text()
    data = json.loads((tmp_path / "study.json").read_text())
    assert data["targets"] == json.loads((out / "study.json").read_text())["targets"]


@pytest.mark.parametrize("backend", ["reference", "pipeline"])
def test_phong_error_falls_with_tessellation(backend):
    if backend == "pipeline" and _gpu_or_none() is None:
        pytest.skip("no wgpu adapter")
    made, absent = runners.make_runners((backend,))
    runner = made[backend]
    cfg = TINY.replace(frames=1, warmup=0)
    truth, draws = metrics.Truth(), study._Draws()
    de, rmse, cov = [], [], []
    for s in (0, 1, 2, 3, 4):
        rec = study.measure_point(
            design.Point("sphere", s, "phong", backend, 64), runner, draws, truth, cfg
        )
        assert "error" not in rec, rec
        de.append(rec["shading"]["delta_e_mean"])
        rmse.append(rec["shading"]["rmse"])
        cov.append(rec["coverage"]["area_error_px"])
    assert all(a > b for a, b in zip(de, de[1:], strict=False)), de
    assert all(a > b for a, b in zip(rmse, rmse[1:], strict=False)), rmse
    assert all(a > b for a, b in zip(cov, cov[1:], strict=False)), cov


def test_supersampling_lowers_silhouette_error():
    runner = runners.make_runners(("reference",))[0]["reference"]
    cfg = TINY.replace(frames=1, warmup=0)
    truth, draws = metrics.Truth(), study._Draws()
    errs = []
    for spp in (1, 4, 16):
        rec = study.measure_point(
            design.Point("sphere", 5, "phong", "reference", 32, spp=spp),
            runner,
            draws,
            truth,
            cfg,
        )
        errs.append(rec["coverage"]["area_error_px"])
    assert errs[0] > errs[1] > errs[2], errs


# ----------------------------------------------------------------- growth exponent


@pytest.mark.parametrize("k", [0.5, 1.0, 1.07, 2.0])
def test_growth_exponent_of_a_power_law(k):
    n = np.array([1e3, 4e3, 1.6e4, 6.4e4, 2.6e5, 1e6, 5e6])
    assert timing.growth_exponent(n, 3.7 * n**k) == pytest.approx(k, abs=1e-12)


def test_growth_exponent_with_noise_and_offset():
    rng = np.random.default_rng(7)
    n = np.geomspace(1e3, 5e6, 12)
    t = 2e-6 * n * rng.lognormal(0.0, 0.03, n.size)
    assert timing.growth_exponent(n, t) == pytest.approx(1.0, abs=0.03)
    # A fixed cost flattens the curve: the exponent drops below 1.
    assert timing.growth_exponent(n, 0.05 + 2e-6 * n) < 0.9


def test_time_interleaved_calls_in_turn():
    calls = []
    fns = {"a": lambda: calls.append("a"), "b": lambda: calls.append("b")}
    t = timing.time_interleaved(fns, frames=3, warmup=1)
    assert calls == ["a", "b"] * 4
    assert t["a"].shape == t["b"].shape == (3,) and (t["a"] >= 0).all()


def test_growth_exponent_rejects_bad_input():
    with pytest.raises(ValueError, match="positive"):
        timing.growth_exponent([1, 2], [0, 1])
    with pytest.raises(ValueError, match="distinct"):
        timing.growth_exponent([3, 3], [1, 2])
    with pytest.raises(ValueError, match="equal length"):
        timing.growth_exponent([1, 2, 3], [1, 2])
    with pytest.raises(ValueError, match="finite"):
        timing.growth_exponent([1, np.nan], [1, 2])


def test_scaling_exponents_and_linearity_target():
    tri = [1_310_720, 5_242_880]
    rows = [
        {"backend": "pipeline", "triangles": n, "size": 512,
         "time": {"median_ms": 1e-4 * n}}
        for n in tri
    ] + [
        {"backend": "compute", "triangles": n, "size": 512,
         "time": {"median_ms": 1e-4 * n * (1.5 if n > 2e6 else 1.0)}}
        for n in tri
    ]  # fmt: skip
    failed = {"backend": "reference", "triangles": 5_242_880, "size": 512}
    failed["error"] = "MemoryError: out of memory"
    sc = {"triangles": rows + [failed], "resolution": [], "floor": []}
    e = sweeps.scaling_exponents(sc)
    assert e["pipeline"]["triangles_last_two"] == pytest.approx(1.0)
    assert e["compute"]["triangles_last_two"] > 1.2
    results = {
        "scaling": sc,
        "peers": {"scenes": []},
        "floor": None,
        "machine": {"backends_absent": {}},
    }
    by = {t["id"]: t for t in targets.targets(results)}
    lin = by["linear_1m3_5m2"]
    assert lin["per_scene"]["pipeline"] == pytest.approx(1.0)
    assert lin["per_scene"]["compute"] == pytest.approx(1.5)
    assert lin["met"] is False and "compute: 1.50x of linear" in lin["note"]
    assert "reference failed at 5,242,880 triangles: MemoryError" in lin["note"]
    cvp = by["compute_vs_pipeline"]
    assert cvp["per_scene"]["1310720"] == pytest.approx(1.0)
    assert cvp["ratio"] == pytest.approx(1 / 1.5)  # the worst scene: 5.2M
    assert cvp["met"] is False and "missed by 4.50x at 5,242,880" in cvp["note"]


# ----------------------------------------------------------------- peers


def test_missing_peer_is_a_reason_not_an_exception(monkeypatch, tmp_path):
    real = peers.importlib.util.find_spec
    monkeypatch.setattr(
        peers.importlib.util,
        "find_spec",
        lambda name, *a: None if name == "pygfx" else real(name, *a),
    )
    rec = peers.run_peer("pygfx", tmp_path / "unused.npz")
    assert rec["ok"] is False and "not installed" in rec["reason"]
    with pytest.raises(ValueError, match="must be one of"):
        peers.missing("blender")


def test_failing_peer_is_a_reason_not_a_crash(monkeypatch, tmp_path):
    # Pretend the peer is installed; the child then fails on a missing scene file.
    monkeypatch.setattr(peers, "missing", lambda peer: None)
    rec = peers.run_peer("pyvista", tmp_path / "no-such-scene.npz", timeout_s=60)
    assert rec["ok"] is False
    assert "without a result" in rec["reason"] or "Error" in rec["reason"]


def test_absent_peers_make_the_targets_not_measured():
    scenes = [
        {
            "subdivisions": 6,
            "triangles": 81920,
            "backends": {"pipeline": {"median_ms": 20.0}},
            "peers": {
                "pygfx": {"ok": False, "reason": "pygfx is not installed"},
                "pyvista": {"ok": True, "median_ms": 40.0},
            },
        }
    ]
    results = {
        "scaling": {"triangles": []},
        "peers": {"scenes": scenes},
        "floor": {"median_ms": 1.0},
        "machine": {"backends_absent": {"compute": "not in this installation"}},
    }
    by = {t["id"]: t for t in targets.targets(results)}
    assert by["vs_pygfx"]["met"] is None
    assert "pygfx is not installed" in by["vs_pygfx"]["note"]
    assert by["compute_vs_pyvista"]["met"] is None
    assert "not in this installation" in by["compute_vs_pyvista"]["note"]
    floor = by["standard_vs_floor"]
    assert floor["ratio"] == pytest.approx(20.0) and floor["met"] is False


def test_peer_scene_file_round_trips(tmp_path):
    scene = scenes.sphere_scene(1, 32)
    draw = prepare(scene)
    path = peers.write_scene(tmp_path / "s.npz", scene, draw)
    d = np.load(path)
    assert d["faces"].shape == (80, 3) and d["faces"].dtype == np.uint32
    assert d["positions"].shape == d["normals"].shape == (42, 3)
    assert d["size"].tolist() == [32, 32] and float(d["shininess"]) == 40.0


@pytest.mark.slow
@pytest.mark.parametrize("peer", list(peers.PEERS))
def test_peer_renders_the_standard_scene(peer, tmp_path):
    if peers.missing(peer):
        pytest.skip(peers.missing(peer))
    scene = scenes.sphere_scene(scenes.STANDARD_SUBDIVISIONS, 128)
    path = peers.write_scene(tmp_path / "s.npz", scene, prepare(scene))
    rec = peers.run_peer(peer, path, frames=3, warmup=1)
    assert rec["ok"], rec.get("reason")
    assert rec["image_shape"][:2] == [128, 128]
    assert 0.3 < rec["covered_fraction"] < 0.9  # the sphere, not an empty frame


# ----------------------------------------------------------------- GPU helpers


def test_empty_frame_and_pass_timer(gpu):
    ef = timing.EmptyFrame(gpu, 40, 24)
    img = ef()
    assert img.shape == (24, 40, 4) and not img.any()
    if gpu.has("timestamp-query"):
        assert ef.pass_seconds["clear"] >= 0.0
    t = timing.time_frames(ef, frames=3, warmup=1)
    assert t.shape == (3,) and (t > 0).all()
    with pytest.raises(ValueError):
        timing.time_frames(ef, frames=0)


def test_precision_kernel_f32_vs_f64(gpu):
    recs = precision.precision_study(gpu, 32, (0.0, 1e6), repeats=2)
    by = {(r["offset"], r["variant"]): r for r in recs}
    # At the origin float32 lighting is far below one 8-bit level.
    assert by[(0.0, "f32-world")]["max_levels"] < 0.05
    # A million units out, world-space float32 loses whole levels; camera-relative
    # float32 does not.
    assert by[(1e6, "f32-world")]["max_levels"] > 1.0
    assert by[(1e6, "f32-camera")]["max_levels"] < 0.05
    if gpu.has("shader-f64"):
        assert by[(1e6, "f64-world")]["max_levels"] < 1e-6
    lines = precision.precision_summary(recs)
    assert any("f32 in world coordinates" in s for s in lines)


def test_cli_refuses_fewer_than_ten_frames(capsys):
    assert study.main(["--frames", "5", "--out", "unused"]) == 2
    assert "must be >= 10" in capsys.readouterr().err


def test_precision_wgsl_files_compile(gpu):
    from gpu_shading.gpu.shaders import load, wgsl_source

    root = str(precision.WGSL)
    gpu.device.create_shader_module(code=wgsl_source("real_f32.wgsl", root))
    gpu.device.create_shader_module(code=load("precision_f32.wgsl", root=root))
    if gpu.has("shader-f64"):
        gpu.device.create_shader_module(code=load("precision_f64.wgsl", root=root))


def test_bench_dispatches_study(capsys):
    from benchmarks import bench

    assert bench.main(["--study", "--frames", "5", "--out", "unused"]) == 2
    assert "must be >= 10" in capsys.readouterr().err


def test_box_filter_and_interior_mask():
    a = np.arange(16, dtype=float).reshape(4, 4)
    assert metrics.box_filter(a, 2).tolist() == [[2.5, 4.5], [10.5, 12.5]]
    rgb = np.ones((4, 6, 3))
    assert metrics.box_filter(rgb, 2).shape == (2, 3, 3)
    cov = np.ones((5, 5))
    cov[0, 0] = 0.5
    m = metrics.interior_mask(cov)
    assert not m[0].any() and not m[:, 0].any()  # borders: no full 3x3 neighbourhood
    assert not m[1, 1]  # touches the partial pixel
    assert m[2, 2] and m[3, 3]


def test_coverage_and_shading_errors_known_values():
    truth = np.zeros((4, 4))
    truth[1:3, 1:3] = 1.0
    truth[1, 1] = 0.25
    render = (truth > 0).astype(float)
    e = metrics.coverage_errors(render, truth)
    assert e["area_error_px"] == pytest.approx(0.75)
    assert e["band_pixels"] == 1 and e["max"] == pytest.approx(0.75)
    assert metrics.coverage_errors(truth, truth)["area_error_px"] == 0.0
    lin = np.full((2, 2, 3), 0.5)
    ref = lin.copy()
    ref[0, 0, 0] += 2 / 255
    mask = np.ones((2, 2), bool)
    s = metrics.shading_errors(lin, ref, mask)
    assert s["max"] == pytest.approx(2.0)
    assert s["rmse"] == pytest.approx(math.sqrt(4 / 12))
    assert s["delta_e_mean"] > 0
    assert metrics.shading_errors(lin, lin, mask)["delta_e_max"] == 0.0
    assert metrics.shading_errors(lin, ref, ~mask) == {"pixels": 0}
