"""The pytest plugin (gpu_shading/pytest_plugin.py) end to end: the example suite in
examples/image-tests run through it by pytester -- baselines generated, passing,
failing on a changed scene with its report, updated -- bad input, an environment
mismatch, a suite that does not use it; and a three-test suite of its own in a fresh
virtualenv outside the repository, through the installed wheel's entry point.

The inner runs are in-process (pytester's ``runpytest``): they share this process's
device and compiled pipelines, so a run of the example suite costs about a second.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

import gpu_shading
from gpu_shading import imagetest
from gpu_shading.frame import png_bytes

from support import ROOT
from support.wheel import build_wheel, install_in_fresh_venv

pytest_plugins = ["pytester"]

EXAMPLE = ROOT / "examples" / "image-tests"
#: The example suite's tests that compare with a stored baseline (and pass), the
#: one against the oracle, and the two deliberately failing comparisons (xfail).
STORED, ORACLE, XFAIL = 7, 1, 2


@pytest.fixture(autouse=True, scope="module")
def _imported_before_the_inner_runs():
    """Render once on every backend (and write and read a PNG) before any inner run.
    pytester removes the modules an in-process run imported when it ends; wgpu
    (whose logger setup asserts on a second import), the backends and the PNG
    plugins must be imported once, by this process, and stay."""
    scene = gpu_shading.Scene(
        objects=(gpu_shading.Object(gpu_shading.MeshSpec("box")),),
        output=gpu_shading.Output(width=8, height=8),
    )
    for backend in ("reference", "pipeline", "compute"):
        r = gpu_shading.render(scene, backend=backend, outputs=gpu_shading.OUTPUTS)
        iio.imread(png_bytes(r.image), extension=".png")
        imagetest.environment(backend)


def _example(pytester, baselines: bool) -> Path:
    """The example suite copied into pytester's folder (with or without its committed
    baselines)."""
    skip = ["__pycache__", "gpu-shading-report"] + ([] if baselines else ["baseline"])
    shutil.copytree(
        EXAMPLE, pytester.path, dirs_exist_ok=True, ignore=shutil.ignore_patterns(*skip)
    )
    return pytester.path


def _run(pytester, *args):
    return pytester.runpytest("-p", "no:cacheprovider", *args)


def _files(folder: Path) -> dict[str, str]:
    """name -> sha256 of every file below ``folder``."""
    return {
        p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def _report(folder: Path) -> dict:
    return json.loads((folder / "gpu-shading-report" / "report.json").read_text())


def _entry(report: dict, test_suffix: str) -> dict:
    (e,) = [e for e in report["entries"] if e["test"].endswith(test_suffix)]
    return e


# --------------------------------------------------------------- the example suite


def test_the_example_suite_passes_on_its_committed_baselines(pytester):
    """The baselines in the repository hold here. They were recorded on lavapipe on
    one CPU (their sidecars say which); lavapipe's images do not depend on the CPU
    vendor, so a run on another CPU checks that property too. A different driver is
    an environment mismatch: skipped here, not failed."""
    folder = _example(pytester, baselines=True)
    result = _run(pytester, "--gpu-shading-mismatch=skip")
    outcomes = result.parseoutcomes()
    assert outcomes.get("failed", 0) == 0, result.stdout.str()
    assert outcomes.get("xfailed") == XFAIL
    skipped = outcomes.get("skipped", 0)
    assert outcomes.get("passed", 0) + skipped == STORED + ORACLE
    if skipped:
        assert "environment mismatch" in result.stdout.str()
    # The deliberately failing comparisons: their report is written and names them.
    report = _report(folder)
    html = (folder / "gpu-shading-report" / "index.html").read_text()
    failures = html.split("<h2>Failures</h2>")[1].split("<h2>")[0]
    gouraud = _entry(report, "::test_gouraud_loses_the_highlight")
    assert gouraud["status"] == "failed" and gouraud["outcome"] == "xfailed"
    assert "test_gouraud_loses_the_highlight" in failures
    assert "test_the_pipeline_is_not_exact_against_the_oracle" in failures
    assert set(gouraud["images"]) == {"render", "baseline", "difference"}
    # The lost highlight: the worst pixel lies where the Phong baseline is brightest
    # (the highlight), and shows bright red in the difference picture.
    shown = folder / "gpu-shading-report"
    base = iio.imread(shown / gouraud["images"]["baseline"])
    diff = iio.imread(shown / gouraud["images"]["difference"])
    hy, hx = np.unravel_index(np.argmax(base.sum(-1)), base.shape[:2])
    m = re.search(
        r"worst pixel \(x=(\d+), y=(\d+)\): (\d+) levels off", gouraud["message"]
    )
    x, y, worst = int(m[1]), int(m[2]), int(m[3])
    assert abs(x - hx) <= 3 and abs(y - hy) <= 3 and worst > 32, gouraud["message"]
    k = diff.shape[0] // base.shape[0]
    assert k == 2 and tuple(diff[k * y, k * x]) == (255, 51, 51)
    oracle = _entry(report, "::test_the_pipeline_is_not_exact_against_the_oracle")
    assert oracle["kind"] == "oracle" and oracle["outcome"] == "xfailed"
    assert "linear8 levels (allowed 0.1 %)" in oracle["message"]
    # Every comparison is in the summary with its render.
    assert len(report["entries"]) == STORED + 1 + ORACLE + XFAIL  # test_two_views: 2
    for e in report["entries"]:
        assert (folder / "gpu-shading-report" / e["images"]["render"]).is_file()
        assert e["images"]["render"] in html


@pytest.mark.parametrize("backend", ["reference", "pipeline", "compute"])
def test_manifest_renders_are_bit_identical_on_this_cpu(backend):
    """Cross-machine determinism, the property exact baselines rest on: a slice of
    the project's manifest (docs/manifest.json, hashes of 8-bit images recorded on an
    Intel Xeon) renders to the same bits here, whatever this CPU is."""
    manifest = json.loads((ROOT / "docs" / "manifest.json").read_text())
    scene = gpu_shading.load_scene(ROOT / "demos" / "scenes" / "lowpoly_sphere.toml")
    differ = []
    for mode, interp in (("phong", "perspective"), ("gouraud", "screen")):
        key = f"lowpoly_sphere/{backend}/{mode}/{interp}"
        r = gpu_shading.render(
            scene, backend=backend, shading=mode, interpolation=interp
        )
        if hashlib.sha256(r.image.tobytes()).hexdigest() != manifest[key]:
            differ.append(key)
    assert not differ, (
        f"{differ} differ from docs/manifest.json on {imagetest.cpu_model()}: a "
        "change of the renders (re-record with scripts/render_manifest.py --write "
        "docs/manifest.json) or of the determinism docs/image-tests.md describes"
    )


def test_generate_pass_fail_on_a_change_update_pass(pytester):
    folder = _example(pytester, baselines=False)
    baseline = folder / "baseline" / "test_images"
    # No baselines: each stored comparison fails and says how to write them.
    result = _run(pytester)
    result.assert_outcomes(failed=STORED, passed=ORACLE, xfailed=XFAIL)
    result.stdout.fnmatch_lines(["*no baseline*--gpu-shading-generate to write it*"])
    # Generate: written, passing.
    result = _run(pytester, "--gpu-shading-generate")
    result.assert_outcomes(passed=STORED + ORACLE, xfailed=XFAIL)
    names = sorted(p.name for p in baseline.glob("*.png"))
    assert len(names) == STORED + 1  # test_two_views writes two
    for png in baseline.glob("*.png"):
        side = json.loads(png.with_suffix(".json").read_text())
        assert set(side["environment"]) == set(imagetest.ENVIRONMENT_FIELDS)
        assert side["size"] == [96, 96] and png.with_suffix(".gbuffer.npz").is_file()
    sphere = json.loads((baseline / "test_sphere.json").read_text())
    assert sphere["environment"]["backend"] == "compute"
    assert sphere["environment"]["gpu_shading"] == gpu_shading.__version__
    assert sphere["scene"]["source"] == "../../scenes/sphere.toml"
    _run(pytester).assert_outcomes(passed=STORED + ORACLE, xfailed=XFAIL)
    before = _files(baseline)
    # A changed scene: the light moves, the two tests of the sphere file fail.
    toml = folder / "scenes" / "sphere.toml"
    toml.write_text(toml.read_text().replace("[0.45, 0.6, 1.0]", "[-0.6, 0.3, 1.0]"))
    result = _run(pytester)
    result.assert_outcomes(failed=2, passed=STORED + ORACLE - 2, xfailed=XFAIL)
    out = result.stdout.str()
    assert re.search(r"test_sphere: [\d.]+ % of 9216 pixels differ by more than 0", out)
    assert re.search(r"worst pixel \(x=\d+, y=\d+\): \d+ levels off, render \(", out)
    assert "If the change is intended: --gpu-shading-update-failed" in out
    report = _report(folder)
    entry = _entry(report, "::test_sphere")
    assert entry["status"] == "failed" and entry["outcome"] == "failed"
    images = folder / "gpu-shading-report" / Path(entry["images"]["render"]).parent
    assert {p.name for p in images.iterdir()} == {
        "result.png",
        "baseline.png",
        "diff.png",
    }  # the light moved: coverage is the same, so no coverage picture
    html = (folder / "gpu-shading-report" / "index.html").read_text()
    failures = html.split("<h2>Failures</h2>")[1].split("<h2>")[0]
    assert "test_images.py::test_sphere</a>" in failures
    assert "test_sphere_on_the_oracle" in failures and "test_torus" not in failures
    # Update only the failing ones; then everything passes again.
    result = _run(pytester, "--gpu-shading-update-failed")
    result.assert_outcomes(passed=STORED + ORACLE, xfailed=XFAIL)
    result.stdout.fnmatch_lines(["updated: baseline/test_images/test_sphere.png"])
    after = _files(baseline)
    changed = {k for k in before if before[k] != after[k]}
    assert {"test_sphere.png", "test_sphere_on_the_oracle.png"} <= changed
    assert {k.split(".")[0] for k in changed} == {
        "test_sphere",
        "test_sphere_on_the_oracle",
    }
    _run(pytester).assert_outcomes(passed=STORED + ORACLE, xfailed=XFAIL)
    # The report of the last run replaced the earlier one's images.
    assert not (images / "baseline.png").exists()


def test_generate_all_rewrites_nothing_that_is_unchanged(pytester):
    folder = _example(pytester, baselines=False)
    _run(pytester, "--gpu-shading-generate").assert_outcomes(
        passed=STORED + ORACLE, xfailed=XFAIL
    )
    before = _files(folder / "baseline")
    stamps = {p: p.stat().st_mtime_ns for p in (folder / "baseline").rglob("*")}
    result = _run(pytester, "--gpu-shading-generate-all")
    result.assert_outcomes(passed=STORED + ORACLE, xfailed=XFAIL)
    assert result.stdout.str().count("generated: baseline/") == STORED + 1
    # Same renders, same bytes (fixed dates in the G-buffer's zip), files untouched.
    assert _files(folder / "baseline") == before
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps


# ---------------------------------------------------------------- a suite of its own

SMALL = """
from gpu_shading import AmbientLight, DirectionalLight, Material, MeshSpec, Object
from gpu_shading import Output, Scene

def scene(kd):
    return Scene(
        lights=(AmbientLight(0.2), DirectionalLight(direction=(1, 1, 2))),
        objects=(Object(MeshSpec("icosphere", {"subdivisions": 1}), Material(kd=kd)),),
        output=Output(width=32, height=32),
    )

def test_ball(gpu_shading_image):
    gpu_shading_image(scene(KD), backend="reference")
"""


def test_an_environment_mismatch_is_named_not_a_pixel_failure(pytester):
    pytester.makepyfile(test_env=SMALL.replace("KD", "(0.6, 0.3, 0.2)"))
    _run(pytester, "--gpu-shading-generate").assert_outcomes(passed=1)
    side = pytester.path / "baseline" / "test_env" / "test_ball.json"
    meta = json.loads(side.read_text())
    assert meta["environment"]["adapter"] is None  # the oracle needs no adapter
    meta["environment"]["numpy"] = "0.0.1"
    side.write_text(json.dumps(meta))
    # Same pixels from another environment: passes, the difference noted.
    _run(pytester).assert_outcomes(passed=1)
    (entry,) = _report(pytester.path)["entries"]
    assert entry["status"] == "passed"
    assert entry["env_differences"] == [
        f"numpy: '0.0.1' (baseline) vs '{np.__version__}' (here)"
    ]
    # Other pixels and another environment: a mismatch, named as such...
    pytester.makepyfile(test_env=SMALL.replace("KD", "(0.2, 0.3, 0.6)"))
    result = _run(pytester)
    result.assert_outcomes(failed=1)
    out = result.stdout.str()
    assert "test_ball: environment mismatch: the baseline was rendered elsewhere" in out
    assert "numpy: '0.0.1' (baseline)" in out and "worst pixel" in out
    assert "--gpu-shading-mismatch=skip" in out
    assert _report(pytester.path)["entries"][0]["status"] == "mismatch"
    # ... and skipped on request, with the same reason.
    result = _run(pytester, "--gpu-shading-mismatch=skip", "-rs")
    result.assert_outcomes(skipped=1)
    result.stdout.fnmatch_lines(["*SKIPPED*environment mismatch*numpy*"])
    # The same environment again: an ordinary pixel failure.
    meta["environment"]["numpy"] = np.__version__
    side.write_text(json.dumps(meta))
    result = _run(pytester)
    result.assert_outcomes(failed=1)
    assert "environment mismatch" not in result.stdout.str()


BAD = """
import pytest
from gpu_shading import MeshSpec, Object, Output, Scene

BALL = Scene(objects=(Object(MeshSpec("icosphere")),), output=Output(width=8, height=8))

def test_missing_file(gpu_shading_image):
    gpu_shading_image("no/such/scene.toml")

def test_negative_atol(gpu_shading_image):
    gpu_shading_image(BALL, backend="reference", atol=-1)

def test_fraction_over_one(gpu_shading_image):
    gpu_shading_image(BALL, backend="reference", fraction=2)

def test_atol_over_the_pipeline_ceiling(gpu_shading_image):
    gpu_shading_image.against_oracle(BALL, backend="pipeline", atol=9)

@pytest.mark.gpu_shading_image(tolerance=3)
def test_unknown_marker_argument(gpu_shading_image):
    gpu_shading_image(BALL, backend="reference")

def test_bad_shading(gpu_shading_image):
    gpu_shading_image(BALL, backend="reference", shading="toon")

def test_bad_backend(gpu_shading_image):
    gpu_shading_image(BALL, backend="raytracer")

def test_not_a_scene(gpu_shading_image):
    gpu_shading_image(42)

def test_name_twice(gpu_shading_image):
    gpu_shading_image(BALL, backend="reference", name="a")
    gpu_shading_image(BALL, backend="reference", name="a")

def test_broken_baseline(gpu_shading_image):
    gpu_shading_image(BALL, backend="reference")
"""


def test_bad_input_fails_with_one_clear_line(pytester):
    pytester.makepyfile(test_bad=BAD)
    broken = pytester.path / "baseline" / "test_bad" / "test_broken_baseline.png"
    broken.parent.mkdir(parents=True)
    broken.write_bytes(b"not a png")
    result = _run(pytester, "--gpu-shading-generate")
    result.assert_outcomes(failed=10)
    out = result.stdout.str()
    for expected in (
        "test_missing_file: scene file 'no/such/scene.toml' not found (looked for",
        "test_negative_atol: atol = -1: must be a whole number of 8-bit levels",
        "test_fraction_over_one: fraction = 2: must be a number in [0, 1]",
        "atol = 9 is above the pipeline default max_lsb = 3: give max_lsb as well",
        "unknown argument(s) tolerance (known: backend, shading, size",
        "test_bad_shading: shading = 'toon': must be one of",
        "test_bad_backend: backend = 'raytracer': must be one of",
        "test_not_a_scene: scene = 42: must be a gpu_shading.Scene or the path",
        "image 'a' compared twice in one test: give each call its own name=",
        "test_broken_baseline.png: cannot read the baseline image",
    ):
        assert expected in out, expected
    # No traceback through the package: the message is the whole story.
    assert "Traceback" not in out
    assert "pytest_plugin.py" not in out and "imagetest.py:" not in out


def test_a_suite_that_does_not_use_it_is_untouched(pytester):
    pytester.makepyfile(test_plain="def test_one():\n    assert 1 + 1 == 2\n")
    result = _run(pytester)
    result.assert_outcomes(passed=1)
    out = result.stdout.str()
    assert "plugins: gpu-shading" in out  # loaded through the entry point ...
    assert "gpu-shading image tests" not in out and "images compared" not in out
    assert not (pytester.path / "gpu-shading-report").exists()
    assert not (pytester.path / "baseline").exists()
    # Its options and marker are there, and do not clash (pytest would refuse).
    help_text = _run(pytester, "--help").stdout.str()
    for flag in ("--gpu-shading-generate\n", "--gpu-shading-generate-all",
                 "--gpu-shading-update-failed", "--gpu-shading-report=DIR",
                 "--gpu-shading-mismatch"):  # fmt: skip
        assert flag in help_text, flag
    assert "gpu_shading_image(backend=" in _run(pytester, "--markers").stdout.str()


def test_the_report_folder_option_and_a_shared_folder(pytester):
    """``--gpu-shading-report DIR`` is read from where pytest starts; a later run
    removes only what the earlier one wrote there."""
    pytester.makepyfile(test_small=SMALL.replace("KD", "(0.6, 0.3, 0.2)"))
    shared = pytester.path / "out"
    shared.mkdir()
    (shared / "notes.txt").write_text("kept")
    _run(pytester, "--gpu-shading-generate", "--gpu-shading-report", "out")
    assert (shared / "index.html").is_file() and (shared / "report.json").is_file()
    pytester.makepyfile(test_small=SMALL.replace("KD", "(0.2, 0.3, 0.6)"))
    _run(pytester, "--gpu-shading-report=out").assert_outcomes(failed=1)
    listed = json.loads((shared / "report.json").read_text())["files"]
    assert all((shared / f).is_file() for f in listed) and len(listed) == 3
    assert (shared / "notes.txt").read_text() == "kept"
    assert not (pytester.path / "gpu-shading-report").exists()
    # A report folder that cannot be made: one clear line, and no internal error.
    (pytester.path / "taken").write_text("a file")
    result = _run(pytester, "--gpu-shading-report=taken")
    result.assert_outcomes(failed=1)
    out = result.stdout.str()
    assert "the image report cannot be written: report folder" in out
    assert "INTERNALERROR" not in out
    # A summary that cannot be written at the end: said, and the outcomes stand.
    pytester.makepyfile(
        test_small=SMALL.replace("KD", "(0.6, 0.3, 0.2)")
        + "    import os; os.makedirs('out/index.html')\n"
    )
    result = _run(pytester, "--gpu-shading-report=out")
    result.assert_outcomes(passed=1)
    result.stdout.fnmatch_lines(["summary not written: *index.html*"])
    assert "INTERNALERROR" not in result.stdout.str()


# ------------------------------------------------------------ a fresh virtualenv

USER_SUITE = {
    "scene.toml": """
[output]
size = [64, 64]

[camera]
eye = [0.0, 0.6, 4.0]
fov_deg = 35

[[lights]]
type = "ambient"
intensity = 0.25

[[lights]]
type = "point"
position = [2.0, 3.0, 4.0]

[[objects]]
mesh = { primitive = "torus", major_sections = 24, minor_sections = 12 }
material = { kd = [0.2, 0.5, 0.7], ks = 0.4, shininess = 30 }
rotate_deg = [50.0, 0.0, 0.0]
""",
    "test_user.py": """
from gpu_shading import AmbientLight, Material, MeshSpec, Object, Output, PointLight
from gpu_shading import Scene

def test_scene_file(gpu_shading_image):
    gpu_shading_image("scene.toml", backend="compute")

def test_scene_file_gouraud(gpu_shading_image):
    gpu_shading_image("scene.toml", backend="compute", shading="gouraud")

def test_python_scene(gpu_shading_image):
    scene = Scene(
        lights=(AmbientLight(0.2), PointLight(position=(1, 2, 4))),
        objects=(Object(MeshSpec("box"), Material(kd=(0.8, 0.4, 0.1))),),
        output=Output(width=48, height=48),
    )
    gpu_shading_image(scene, backend="reference")
""",
}


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The wheel, built from a clean copy, in a fresh venv outside the repository."""
    tmp = tmp_path_factory.mktemp("plugin-wheel")
    return install_in_fresh_venv(build_wheel(tmp), tmp / "venv")


def test_a_fresh_virtualenv_runs_a_suite_of_its_own(installed, tmp_path):
    suite = tmp_path / "user-suite"
    suite.mkdir()
    for name, text in USER_SUITE.items():
        (suite / name).write_text(text.lstrip())
    py = str(installed.python)
    env = {**os.environ, "GPU_SHADING_ADAPTER": "cpu", "PYTHONDONTWRITEBYTECODE": "1"}
    env.pop("PYTEST_ADDOPTS", None)

    def pytest_(*args):
        # hypothesis's plugin reaches the venv through deps.pth, not through the
        # wheel; a user's suite would not load it (and it costs a second a run).
        return subprocess.run(
            [
                py,
                "-m",
                "pytest",
                "-q",
                "-p",
                "no:cacheprovider",
                "-p",
                "no:hypothesispytest",
                *args,
            ],  # fmt: skip
            cwd=suite,
            env=env,
            capture_output=True,
            text=True,
        )

    # The plugin comes from the installed wheel, through its entry point.
    where = subprocess.run(
        [py, "-c", "import importlib.metadata as m, gpu_shading.pytest_plugin as p; "
         "print(p.__file__); print(sorted(e.value for e in "
         "m.entry_points(group='pytest11') if e.name == 'gpu_shading'))"],
        cwd=suite, env=env, capture_output=True, text=True, check=True,
    ).stdout.splitlines()  # fmt: skip
    assert Path(where[0]).resolve().is_relative_to(installed.site.resolve())
    assert "gpu_shading.pytest_plugin" in where[1]
    run = pytest_("--gpu-shading-generate")
    assert run.returncode == 0 and "3 passed" in run.stdout, run.stdout + run.stderr
    assert len(list((suite / "baseline" / "test_user").glob("*.png"))) == 3
    run = pytest_()
    assert run.returncode == 0 and "3 passed" in run.stdout, run.stdout
    # The scene changes: both tests of the file fail, with their report.
    toml = suite / "scene.toml"
    toml.write_text(toml.read_text().replace("[0.2, 0.5, 0.7]", "[0.7, 0.5, 0.2]"))
    run = pytest_()
    assert run.returncode == 1 and "2 failed, 1 passed" in run.stdout, run.stdout
    assert "worst pixel (x=" in run.stdout
    report = suite / "gpu-shading-report"
    html = (report / "index.html").read_text()
    failures = html.split("<h2>Failures</h2>")[1].split("<h2>")[0]
    assert "test_user.py::test_scene_file</a>" in failures
    assert "test_scene_file_gouraud" in failures and "test_python_scene" not in failures
    for test in ("test_scene_file", "test_scene_file_gouraud"):
        folder = report / "images" / f"test_user.py.{test}"
        assert {p.name for p in folder.iterdir()} == {
            "result.png",
            "baseline.png",
            "diff.png",
        }
    run = pytest_("--gpu-shading-update-failed")
    assert run.returncode == 0 and "3 passed" in run.stdout, run.stdout
    assert run.stdout.count("updated: baseline/test_user/") == 2
    run = pytest_()
    assert run.returncode == 0 and "3 passed" in run.stdout, run.stdout
