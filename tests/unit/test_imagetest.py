"""gpu_shading.imagetest: tolerances, baseline files and sidecars, the two
comparisons, the environment, the report folder and its HTML -- without pytest's
plugin machinery and without an adapter (the oracle, or made-up renders)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from gpu_shading import color, compare, imagetest
from gpu_shading.frame import GBuffer, RenderResult
from gpu_shading.imagetest import (
    BASELINE_TOLERANCES,
    ORACLE_TOLERANCES,
    Baseline,
    ImageTestError,
    ReportFolder,
    Tolerance,
)
from gpu_shading.scene import MeshSpec, Object, Output, Scene

from support.tolerances import TOLERANCES as TOL


def _result(image, coverage=None, tri=None, linear=None, backend="test"):
    """A render made up of an 8-bit ``image`` (or of ``linear``), with a G-buffer
    where ``coverage`` is given."""
    if linear is not None:
        linear = np.asarray(linear, np.float64)
        image = color.apply_lut(linear, color.gamma_lut("srgb"))
    image = np.asarray(image, np.uint8)
    H, W = image.shape[:2]
    gb = None
    if coverage is not None:
        tri = np.where(coverage, 0, -1) if tri is None else tri
        gb = GBuffer(
            coverage, np.where(coverage, 0.5, np.inf), tri, np.zeros((H, W, 3))
        )
    return RenderResult(linear=linear, image=image, gbuffer=gb, backend=backend)


def _image(h=6, w=8, value=100):
    return np.full((h, w, 3), value, np.uint8)


# ----------------------------------------------------------------- tolerances


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"atol": -1}, "atol = -1: must be a whole number"),
        ({"atol": 256}, "atol = 256"),
        ({"atol": 1.5}, "atol = 1.5"),
        ({"atol": True}, "atol = True"),
        ({"atol": "1"}, "atol = '1'"),
        ({"fraction": -0.1}, "fraction = -0.1: must be a number in [0, 1]"),
        ({"fraction": 1.5}, "fraction = 1.5"),
        ({"fraction": math.nan}, "fraction = nan"),
        ({"fraction": math.inf}, "fraction = inf"),
        ({"fraction": "0.1"}, "fraction = '0.1'"),
        ({"atol": 4, "max_lsb": 3}, "max_lsb = 3: must be None or a whole number"),
        ({"max_lsb": 300}, "max_lsb = 300"),
    ],
)
def test_bad_tolerances_name_the_value(kwargs, message):
    with pytest.raises(ImageTestError, match=None) as info:
        Tolerance(**kwargs)
    assert message in str(info.value)


def test_tolerance_semantics_match_compare_report_passes():
    """``Tolerance(atol, fraction, max_lsb)`` passes exactly when
    ``CompareReport.passes(ceiling, fraction, atol)`` does, on random differences."""
    rng = np.random.default_rng(7)
    for _ in range(200):
        a = rng.integers(0, 256, (9, 11, 3)).astype(np.uint8)
        b = a.astype(int)
        n = rng.integers(0, 20)
        ys, xs = rng.integers(0, 9, n), rng.integers(0, 11, n)
        b[ys, xs, 0] += rng.integers(-6, 7, n)
        r = compare.compare_images(a, np.clip(b, 0, 255).astype(np.uint8))
        atol = int(rng.integers(0, 4))
        fraction = float(rng.choice([0.0, 0.02, 0.1]))
        max_lsb = rng.choice([None, atol, atol + 2])
        t = Tolerance(atol, fraction, None if max_lsb is None else int(max_lsb))
        assert (not t.problems(r)) == r.passes(t.ceiling, fraction, atol)


def test_tolerance_problems_and_words():
    a = _image(10, 10)
    b = a.copy()
    b[0, 0, 2] = 109  # one pixel 9 levels off: 1 % of 100
    r = compare.compare_images(a, b)
    assert Tolerance().problems(r) == [
        "1 % of 100 pixels differ by more than 0 levels (allowed 0 %)",
        "max 9 levels (allowed 0)",
    ]
    assert Tolerance(0, 0.01).problems(r) == []  # no ceiling: any amount, 1 %
    assert Tolerance(0, 0.01, 8).problems(r) == ["max 9 levels (allowed 8)"]
    assert Tolerance(9).problems(r) == []
    assert Tolerance().describe() == "exact"
    assert Tolerance(2).describe() == "every pixel within 2 levels"
    assert Tolerance(1, 1e-4, 3).describe() == (
        "at most 0.01 % of pixels more than 1 level off, none more than 3"
    )
    assert (
        Tolerance(0, 0.25).describe() == "at most 25 % of pixels more than 0 levels off"
    )


def test_defaults_and_overrides():
    # Exact where the package controls the raster rule; the pipeline's margin.
    assert (
        BASELINE_TOLERANCES["reference"]
        == BASELINE_TOLERANCES["compute"]
        == Tolerance()
    )
    assert BASELINE_TOLERANCES["pipeline"] == ORACLE_TOLERANCES["pipeline"]
    t = imagetest.tolerance_for("pipeline", BASELINE_TOLERANCES, atol=2)
    assert t == Tolerance(2, 1e-3, 3)
    assert imagetest.tolerance_for("compute", ORACLE_TOLERANCES, fraction=0.5) == (
        Tolerance(1, 0.5, 3)
    )
    with pytest.raises(ImageTestError, match="atol = 5 is above the pipeline default"):
        imagetest.tolerance_for("pipeline", ORACLE_TOLERANCES, atol=5)
    assert imagetest.tolerance_for("pipeline", ORACLE_TOLERANCES, atol=5, max_lsb=9)


def test_the_test_suite_reads_the_package_figures():
    """One source of truth: tests/support/tolerances.py takes the oracle figures from
    the package; its names say "over 1 LSB", so the package's atol must be 1."""
    p, c = ORACLE_TOLERANCES["pipeline"], ORACLE_TOLERANCES["compute"]
    assert p.atol == c.atol == 1
    assert (TOL["image_max_lsb"], TOL["image_over_1lsb_fraction"]) == (
        p.max_lsb,
        p.fraction,
    )
    assert (TOL["compute_image_max_lsb"], TOL["compute_over_1lsb_fraction"]) == (
        c.max_lsb,
        c.fraction,
    )
    assert TOL["edge_distance_px"] == imagetest.ORACLE_EDGE_DISTANCE_PX == 1 / 256


# ------------------------------------------------------------- names and files


def test_safe_names():
    assert imagetest.safe_name("test_modes[flat-64x64]") == "test_modes-flat-64x64"
    assert imagetest.safe_name("TestA::test_b[x y/z]") == "TestA.test_b-x_y_z"
    assert imagetest.safe_name("..") == "_"
    long_a, long_b = "t[" + "a" * 300 + "1]", "t[" + "a" * 300 + "2]"
    sa, sb = imagetest.safe_name(long_a), imagetest.safe_name(long_b)
    assert len(sa) == len(sb) == 120 and sa != sb
    assert imagetest.default_name("d/test_x.py::C::test_y[1]") == "C::test_y[1]"
    b = imagetest.baseline_for("/t/test_mod.py", "C::test_y[1]")
    assert b.image.as_posix() == "/t/baseline/test_mod/C.test_y-1.png"
    assert b.sidecar.name == "C.test_y-1.json"
    assert b.gbuffer.name == "C.test_y-1.gbuffer.npz"


def _ball(width=24, height=16) -> Scene:
    return Scene(
        objects=(Object(MeshSpec("icosphere", {"subdivisions": 1})),),
        output=Output(width=width, height=height),
    )


def test_baseline_round_trip_of_an_oracle_render(tmp_path):
    from gpu_shading import render

    scene = _ball()
    result = render(scene, backend="reference", outputs=("image", "gbuffer"))
    env = imagetest.environment("reference")
    assert env["adapter"] is None and env["backend"] == "reference"
    b = Baseline(tmp_path / "baseline" / "m" / "t.png")
    written = b.save(result, env, "sub/test_m.py::t", scene)
    assert written == list(b.files)
    meta = json.loads(b.sidecar.read_text())
    assert meta["test"] == "test_m.py::t" and meta["size"] == [24, 16]
    assert meta["environment"] == env and meta["scene"]["source"] == "<python>"
    stored = b.load()
    np.testing.assert_array_equal(stored.image, result.image)
    np.testing.assert_array_equal(stored.coverage, result.gbuffer.coverage)
    np.testing.assert_array_equal(stored.triangle_id, result.gbuffer.triangle_id)
    assert stored.notes == () and stored.meta == meta
    # The same render again: the same bytes, nothing rewritten.
    stamps = [p.stat().st_mtime_ns for p in b.files]
    assert b.save(result, env, "sub/test_m.py::t", scene) == []
    assert [p.stat().st_mtime_ns for p in b.files] == stamps
    c = imagetest.compare_with_baseline("t", "t", result, b, Tolerance(), env)
    assert c.status == "passed" and c.report.max_abs == 0 and c.message == ""


def test_a_replaced_image_makes_its_sidecar_stale(tmp_path):
    b = Baseline(tmp_path / "x.png")
    b.save(_result(_image()), {"backend": "test"}, "t")
    b.image.write_bytes(imagetest.png_bytes(_image(value=101)))
    stored = b.load()
    assert stored.meta is None and "pixel hash differs" in stored.notes[0]


@pytest.mark.parametrize(
    "which, content, message",
    [
        ("image", b"not a png", "cannot read the baseline image"),
        ("sidecar", b"{not json", "cannot read the baseline's sidecar"),
        ("sidecar", b"[1, 2]", "not a gpu-shading baseline sidecar"),
        ("gbuffer", b"PK garbage", "cannot read the baseline's G-buffer"),
    ],
)
def test_broken_baseline_files_are_named(tmp_path, which, content, message):
    b = Baseline(tmp_path / "x.png")
    cov = np.ones((6, 8), bool)
    b.save(_result(_image(), cov), {"backend": "test"}, "t")
    path = getattr(b, which)
    path.write_bytes(content)
    with pytest.raises(ImageTestError) as info:
        b.load()
    assert str(path) in str(info.value) and message in str(info.value)


# ------------------------------------------------------------------ comparisons


def test_a_failure_names_the_worst_pixel_and_the_fraction(tmp_path):
    b = Baseline(tmp_path / "x.png")
    env = {"backend": "test"}
    cov = np.ones((6, 8), bool)
    b.save(_result(_image(), cov), env, "t")
    got = _image()
    got[2, 5] = (100, 140, 100)  # 40 levels at x=5, y=2
    got[4, 1] = (103, 100, 100)
    c = imagetest.compare_with_baseline(
        "t", "img", _result(got, cov), b, Tolerance(), env
    )
    assert c.status == "failed" and not c.passed
    assert c.worst == imagetest.WorstPixel(5, 2, 40, (100, 140, 100), (100, 100, 100))
    assert c.message.startswith(
        "img: 4.17 % of 48 pixels differ by more than 0 levels (allowed 0 %); "
        "max 40 levels (allowed 0); worst pixel (x=5, y=2): 40 levels off, "
        "render (100, 140, 100), baseline (100, 100, 100)"
    )
    # Within a tolerance that allows it: passes.
    ok = imagetest.compare_with_baseline(
        "t", "img", _result(got, cov), b, Tolerance(3, 0.05), env
    )
    assert ok.status == "passed"


def test_coverage_differences_are_reported_with_the_pixels(tmp_path):
    b = Baseline(tmp_path / "x.png")
    env = {"backend": "test"}
    cov = np.zeros((6, 8), bool)
    cov[1:4, 1:4] = True
    b.save(_result(_image(), cov), env, "t")
    moved = np.roll(cov, 1, axis=1)
    got = _image()
    got[moved & ~cov] = 30
    c = imagetest.compare_with_baseline(
        "t", "t", _result(got, moved), b, Tolerance(), env
    )
    assert c.status == "failed" and c.gbuffer.any
    assert int(c.gbuffer.only_got.sum()) == 3 and int(c.gbuffer.only_want.sum()) == 3
    assert "coverage: 6 pixels covered in one image only" in c.message
    picture = imagetest.coverage_picture(c.gbuffer)
    k = imagetest.MAGNIFIED_PX // 8
    assert picture.shape == (6 * k, 8 * k, 3)
    assert tuple(picture[1 * k, 4 * k]) == (255, 60, 60)  # only in the render
    assert tuple(picture[1 * k, 1 * k]) == (60, 255, 60)  # only in the baseline
    assert tuple(picture[0, 0]) == (0, 0, 0)


def test_size_and_missing(tmp_path):
    b = Baseline(tmp_path / "x.png")
    env = {"backend": "test"}
    c = imagetest.compare_with_baseline(
        "t", "t", _result(_image()), b, Tolerance(), env
    )
    assert c.status == "missing" and str(b.image) in c.message
    b.save(_result(_image(6, 8)), env, "t")
    c = imagetest.compare_with_baseline(
        "t", "t", _result(_image(6, 9)), b, Tolerance(), env
    )
    assert c.status == "failed" and "the render is 9x6, the baseline 8x6" in c.message


def test_the_environment_names_a_failure_not_a_pass(tmp_path):
    b = Baseline(tmp_path / "x.png")
    recorded = dict.fromkeys(imagetest.ENVIRONMENT_FIELDS, "a")
    b.save(_result(_image()), recorded, "t")
    here = {**recorded, "driver": "b"}
    same = imagetest.compare_with_baseline(
        "t", "t", _result(_image()), b, Tolerance(), here
    )
    assert same.status == "passed"
    assert same.env_differences == ["driver: 'a' (baseline) vs 'b' (here)"]
    other = _image()
    other[0, 0] = 0
    c = imagetest.compare_with_baseline("t", "t", _result(other), b, Tolerance(), here)
    assert c.status == "mismatch"
    assert c.message.startswith(
        "t: environment mismatch: the baseline was rendered elsewhere (driver: 'a' "
        "(baseline) vs 'b' (here)) and the images differ: "
    )
    assert imagetest.environment_differences({"backend": "x"}, {"backend": "x"})[0] == (
        "adapter: not recorded (baseline) vs None (here)"
    )


def test_against_the_oracle_edges_excuse_coverage_only_there():
    lin = np.full((8, 8, 3), 0.4)
    cov = np.zeros((8, 8), bool)
    cov[2:6, 2:6] = True
    oracle = _result(None, cov, linear=lin, backend="reference")
    gpu_cov = cov.copy()
    gpu_cov[2, 6] = True  # one pixel more, on the knife edge
    edges = np.zeros((8, 8), bool)
    edges[:, 6] = True
    gpu = _result(None, gpu_cov, linear=lin, backend="compute")
    tol = ORACLE_TOLERANCES["compute"]
    c = imagetest.compare_with_oracle("t", "t", gpu, oracle, edges, tol)
    assert c.status == "passed" and c.report.coverage_mismatch == 1
    c = imagetest.compare_with_oracle("t", "t", gpu, oracle, np.zeros_like(edges), tol)
    assert c.status == "failed"
    assert "1 pixels covered in one image only, off the knife edges" in c.message
    # Shading: one pixel 51 linear8 levels off; the worst pixel in linear8 values.
    bad = lin.copy()
    bad[3, 4] = 0.6
    gpu = _result(None, cov, linear=bad, backend="compute")
    c = imagetest.compare_with_oracle("t", "t", gpu, oracle, edges, tol)
    assert c.status == "failed" and c.message.startswith(
        "t: against the oracle (compute)"
    )
    assert "linear8 levels (allowed 0.01 %)" in c.message
    assert c.worst == imagetest.WorstPixel(4, 3, 51, (153,) * 3, (102,) * 3)


def test_the_difference_picture():
    a = _image(4, 4, 10)
    b = a.copy()
    b[0, 0] += 1  # within atol = 1: grey 32
    b[1, 1] += 2  # over: red, at least 96
    b[2, 2] += 20  # over and saturated
    r = compare.compare_images(b, a)
    pic = imagetest.difference_picture(r, Tolerance(1, 0.5))
    k = imagetest.MAGNIFIED_PX // 4
    assert pic.shape == (4 * k, 4 * k, 3)
    assert tuple(pic[0, 0]) == (32, 32, 32)
    assert tuple(pic[k, k]) == (96, 19, 19)
    assert tuple(pic[2 * k, 2 * k]) == (255, 51, 51)
    assert tuple(pic[3 * k, 3 * k]) == (0, 0, 0)


# ------------------------------------------------------------------ the report


def _comparison(test, status="passed", name=None):
    c = imagetest.ImageComparison(
        test, name or imagetest.default_name(test), "baseline", status,
        _result(_image()), Tolerance(),
    )  # fmt: skip
    c.expected = _image(value=90)
    c.report = compare.compare_images(c.result.image, c.expected)
    c.message = "" if c.passed else f"{c.name}: differs"
    return c


def test_the_report_folder_and_its_html(tmp_path):
    folder = ReportFolder(tmp_path / "r", root=tmp_path)
    folder.add(_comparison("t.py::test_ok"))
    e = folder.add(_comparison("t.py::test_bad[<script>]", "failed"))
    assert set(e.images) == {"render", "baseline", "difference"}
    assert folder.folder_of(e) == tmp_path / "r" / "images" / "t.py.test_bad-_script_"
    folder.add(_comparison("t.py::test_two", "failed", name="front"))
    index = folder.write_summary([("rootdir", "/x")])
    html = index.read_text()
    assert "<script>" not in html and "test_bad[&lt;script&gt;]" in html
    failures = html.split("<h2>Failures</h2>")[1].split("<h2>")[0]
    assert "test_bad" in failures and "test_ok" not in failures and "front" in failures
    listing = json.loads((tmp_path / "r" / "report.json").read_text())
    assert listing["counts"] == {"failed": 2, "passed": 1}
    assert all((tmp_path / "r" / f).is_file() for f in listing["files"])
    assert "images/t.py.test_two/front/diff.png" in listing["files"]


def test_a_new_run_removes_only_what_the_last_one_wrote(tmp_path):
    root = tmp_path / "r"
    first = ReportFolder(root)
    first.add(_comparison("t.py::test_a", "failed"))
    first.write_summary()
    (root / "mine.txt").write_text("kept")
    (root / "images" / "also-mine.png").write_bytes(b"kept")
    (tmp_path / "outside.txt").write_text("kept")
    listing = json.loads((root / "report.json").read_text())
    listing["files"].append("../outside.txt")  # an edited listing reaches nowhere
    (root / "report.json").write_text(json.dumps(listing))
    second = ReportFolder(root)
    second.add(_comparison("t.py::test_b"))
    assert not (root / "images" / "t.py.test_a").exists()
    assert (root / "mine.txt").is_file() and (
        root / "images" / "also-mine.png"
    ).is_file()
    assert (tmp_path / "outside.txt").is_file()
    assert not (root / "index.html").exists()  # until this run writes its own
