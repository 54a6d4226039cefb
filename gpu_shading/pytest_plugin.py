"""The pytest plugin: image tests that render a scene and compare it with a baseline
image beside the test, or with the float64 oracle of the same scene.

Registered through the package's ``pytest11`` entry point, so installing the package
is enough. It stays inert for a suite that does not use it: its options are all
``--gpu-shading-*``, and nothing is read, rendered or written until a test calls the
``gpu_shading_image`` fixture. docs/image-tests.md is the manual::

    def test_sphere(gpu_shading_image):
        gpu_shading_image("scenes/sphere.toml")   # baseline/<module>/test_sphere.png

    @pytest.mark.gpu_shading_image(backend="pipeline", atol=2)
    def test_modes(gpu_shading_image):
        for mode in ("flat", "gouraud", "phong"):
            gpu_shading_image("scenes/sphere.toml", shading=mode, name=mode)

    def test_against_the_oracle(gpu_shading_image):
        gpu_shading_image.against_oracle("scenes/sphere.toml", backend="compute")

Options: ``--gpu-shading-generate`` (write missing baselines),
``--gpu-shading-generate-all`` (rewrite every baseline the run uses),
``--gpu-shading-update-failed`` (rewrite those that fail), ``--gpu-shading-report DIR``
(default ``gpu-shading-report/`` in the rootdir) and ``--gpu-shading-mismatch
fail|skip`` (what a baseline from another environment that no longer matches does).
The logic without pytest is :mod:`gpu_shading.imagetest`.
"""

from __future__ import annotations

import datetime
import os
import platform
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from . import __version__, api, compare
from .errors import DeviceError, MeshError, SceneError, short_repr
from .imagetest import (
    BASELINE_TOLERANCES,
    ORACLE_EDGE_DISTANCE_PX,
    ORACLE_TOLERANCES,
    Baseline,
    ImageComparison,
    ImageTestError,
    ReportEntry,
    ReportFolder,
    Tolerance,
    baseline_for,
    compare_with_baseline,
    compare_with_oracle,
    cpu_model,
    default_name,
    environment,
    is_default_name,
    tolerance_for,
)
from .scene import Scene

#: The marker (per-test defaults for the fixture's keyword arguments) and the
#: fixture share this name.
MARKER = "gpu_shading_image"
#: What the marker may set, and what each fixture call may override.
SETTINGS = (
    "backend",
    "shading",
    "size",
    "interpolation",
    "atol",
    "fraction",
    "max_lsb",
)
#: The errors that mean bad input or a missing adapter: reported as one clear line.
USER_ERRORS = (SceneError, MeshError, DeviceError, ImageTestError)


# ------------------------------------------------------------------ options, state


def pytest_addoption(parser):
    group = parser.getgroup("gpu-shading", "gpu-shading image tests")
    group.addoption(
        "--gpu-shading-generate",
        action="store_true",
        help="write the baselines that are missing (the others are compared)",
    )
    group.addoption(
        "--gpu-shading-generate-all",
        action="store_true",
        help="rewrite every baseline the selected tests use, without comparing",
    )
    group.addoption(
        "--gpu-shading-update-failed",
        action="store_true",
        help="compare, and rewrite the baselines that fail (or are missing)",
    )
    group.addoption(
        "--gpu-shading-report",
        metavar="DIR",
        default=None,
        help="folder for the images and the HTML summary of the image tests "
        "(default: gpu-shading-report/ in the rootdir)",
    )
    group.addoption(
        "--gpu-shading-mismatch",
        choices=("fail", "skip"),
        default="fail",
        help="a baseline rendered in another environment (backend, adapter, driver, "
        "versions) that no longer matches: fail (default) or skip the test",
    )


@dataclass
class _Run:
    """The session's image tests: the options, the report, and what was written."""

    generate: str | None  # None, "missing" or "all"
    update_failed: bool
    mismatch: str
    report: ReportFolder
    invocation_dir: Path
    #: Baselines written in this run: each is written at most once per run.
    written: set[Path] = field(default_factory=set)
    #: Baseline -> the test that uses it under its default name (a clash of two
    #: test ids that come out as one file name is an error, not a silent overwrite).
    owners: dict[Path, str] = field(default_factory=dict)
    by_test: dict[str, list[ReportEntry]] = field(default_factory=dict)
    adapters: set[str] = field(default_factory=set)
    #: Why the HTML summary could not be written, if it could not.
    summary_error: str | None = None

    def show(self, path: Path) -> str:
        """``path`` relative to where pytest was started, where it lies below it."""
        try:
            return str(Path(path).resolve().relative_to(self.invocation_dir.resolve()))
        except ValueError:
            return str(path)


_RUN = pytest.StashKey[_Run]()


def pytest_configure(config):
    config.addinivalue_line(
        "markers",
        f"{MARKER}(backend=, shading=, size=, interpolation=, atol=, fraction=, "
        "max_lsb=): defaults for the gpu_shading_image fixture in this test",
    )
    opt = config.option
    generate = (
        "all"
        if getattr(opt, "gpu_shading_generate_all", False)
        else "missing"
        if getattr(opt, "gpu_shading_generate", False)
        else None
    )
    where = getattr(opt, "gpu_shading_report", None)
    invocation = Path(config.invocation_params.dir)
    folder = (
        invocation / where
        if where is not None
        else config.rootpath / "gpu-shading-report"
    )
    config.stash[_RUN] = _Run(
        generate=generate,
        update_failed=bool(getattr(opt, "gpu_shading_update_failed", False)),
        mismatch=getattr(opt, "gpu_shading_mismatch", "fail"),
        report=ReportFolder(folder, config.rootpath),
        invocation_dir=invocation,
    )


# ------------------------------------------------------------------------ fixture


def _fail(nodeid: str, message: str):
    """Fail the test with ``message`` alone: bad input gets one clear line, not a
    traceback through the plugin."""
    __tracebackhide__ = True
    pytest.fail(f"{nodeid}: {message}", pytrace=False)


class ImageCheck:
    """The ``gpu_shading_image`` fixture of one test.

    Call it with a scene (a :class:`~gpu_shading.Scene`, or the path of a scene or
    mesh file; a relative path is read from the test file's folder) to compare the
    render with the test's baseline; :meth:`against_oracle` compares with the float64
    oracle instead. Keyword arguments: ``backend`` (default ``auto``), ``shading``,
    ``size`` (width, height), ``interpolation`` as for :func:`gpu_shading.render`;
    ``atol``, ``fraction``, ``max_lsb`` as for :class:`~gpu_shading.imagetest.Tolerance`
    (default: the backend's row of the table); ``name``: the image's name (default:
    the test's id), needed when one test compares several images. The marker
    ``@pytest.mark.gpu_shading_image(...)`` sets defaults for all but ``name``.
    Each call returns an :class:`~gpu_shading.imagetest.ImageComparison`.
    """

    def __init__(self, request: pytest.FixtureRequest, run: _Run):
        self._node = request.node
        self._run = run
        self._names: set[str] = set()

    @property
    def _nodeid(self) -> str:
        return self._node.nodeid

    def __repr__(self) -> str:  # what pytest shows for the fixture in a failure
        return f"gpu_shading_image({self._nodeid})"

    # ---- arguments

    def _settings(self, given: dict) -> dict:
        """The marker's defaults under the call's arguments (None: not given)."""
        out = dict.fromkeys(SETTINGS)
        marker = self._node.get_closest_marker(MARKER)
        if marker is not None:
            if marker.args:
                raise ImageTestError(
                    f"@pytest.mark.{MARKER}{short_repr(marker.args, 60)}: takes "
                    f"keyword arguments only ({', '.join(SETTINGS)})"
                )
            unknown = sorted(set(marker.kwargs) - set(SETTINGS))
            if unknown:
                raise ImageTestError(
                    f"@pytest.mark.{MARKER}: unknown argument(s) {', '.join(unknown)} "
                    f"(known: {', '.join(SETTINGS)})"
                )
            out.update(marker.kwargs)
        out.update({k: v for k, v in given.items() if v is not None})
        if out["backend"] is None:
            out["backend"] = api.AUTO
        return out

    def _scene(self, scene) -> Scene | Path:
        if isinstance(scene, Scene):
            return scene
        if isinstance(scene, (str, os.PathLike)):
            path = Path(scene)
            if not path.is_absolute():
                path = self._node.path.parent / path
            if not path.is_file():
                raise ImageTestError(
                    f"scene file {str(scene)!r} not found (looked for {path}; a "
                    "relative path is read from the test file's folder)"
                )
            return path
        raise ImageTestError(
            f"scene = {short_repr(scene, 80)}: must be a gpu_shading.Scene or the "
            "path of a scene file (.toml) or a mesh file"
        )

    def _name(self, name: str | None) -> tuple[str, Baseline]:
        """The image's name and its baseline; a name used twice in one test, or two
        tests whose ids come out as one file name, is an error."""
        default = name is None
        if default:
            name = default_name(self._nodeid)
        elif not isinstance(name, str) or not name.strip():
            raise ImageTestError(
                f"name = {short_repr(name, 60)}: must be a non-empty str"
            )
        baseline = baseline_for(self._node.path, name)
        key = baseline.image.name
        if key in self._names:
            raise ImageTestError(
                f"image {name!r} compared twice in one test: give each call its own "
                "name= (each name is one baseline file)"
            )
        self._names.add(key)
        if default:
            owner = self._run.owners.setdefault(baseline.image, self._nodeid)
            if owner != self._nodeid:
                raise ImageTestError(
                    f"this test and {owner} both map to the baseline {baseline.image}: "
                    "give one of them a name="
                )
        return name, baseline

    def _tolerance(self, settings: dict, table: dict) -> Tolerance:
        """The tolerance for the backend the settings resolve to (checked before
        anything is rendered)."""
        backend = api.resolve_backend(settings["backend"])
        return tolerance_for(
            backend, table, settings["atol"], settings["fraction"], settings["max_lsb"]
        )

    def _render(self, scene, settings: dict, outputs: tuple[str, ...]):
        effective = api.effective_scene(
            self._scene(scene),
            settings["shading"],
            settings["size"],
            settings["interpolation"],
        )
        result = api.render(effective, backend=settings["backend"], outputs=outputs)
        if result.backend != "reference":
            info = environment(result.backend)
            self._run.adapters.add(f"{info['adapter']} ({info['driver']})")
        return effective, result

    def _may_write(self, baseline: Baseline) -> bool:
        """An expected failure never writes (its baseline may be another test's), and
        no baseline is written twice in one run (the second test compares with it)."""
        if self._node.get_closest_marker("xfail") is not None:
            return False
        return baseline.image not in self._run.written

    def _write(self, baseline: Baseline, result, scene, here: dict) -> None:
        baseline.save(result, here, self._nodeid, scene)
        self._run.written.add(baseline.image)

    # ---- the two comparisons

    def __call__(
        self,
        scene: Scene | str | os.PathLike,
        *,
        name: str | None = None,
        backend: str | None = None,
        shading: str | None = None,
        size: tuple[int, int] | None = None,
        interpolation: str | None = None,
        atol: int | None = None,
        fraction: float | None = None,
        max_lsb: int | None = None,
    ) -> ImageComparison:
        """Render ``scene`` and compare it with its baseline (see the class)."""
        __tracebackhide__ = True
        run = self._run
        given = dict(
            backend=backend,
            shading=shading,
            size=size,
            interpolation=interpolation,
            atol=atol,
            fraction=fraction,
            max_lsb=max_lsb,
        )
        try:
            s = self._settings(given)
            name, baseline = self._name(name)
            tol = self._tolerance(s, BASELINE_TOLERANCES)
            effective, result = self._render(scene, s, ("image", "gbuffer"))
            here = environment(result.backend)
            if run.generate == "all" and self._may_write(baseline):
                c = ImageComparison(
                    self._nodeid, name, "baseline", "generated", result, tol
                )
                c.baseline = baseline
                self._write(baseline, result, effective, here)
            else:
                c = compare_with_baseline(
                    self._nodeid, name, result, baseline, tol, here
                )
                fix = run.update_failed or (c.status == "missing" and run.generate)
                if not c.passed and fix and self._may_write(baseline):
                    was = c.status
                    c.notes.append(f"was {was}: {c.message}")
                    c.status = "generated" if was == "missing" else "updated"
                    c.message = ""
                    self._write(baseline, result, effective, here)
        except USER_ERRORS as exc:
            _fail(self._nodeid, str(exc))
        return self._conclude(c)

    def against_oracle(
        self,
        scene: Scene | str | os.PathLike,
        *,
        name: str | None = None,
        backend: str | None = None,
        shading: str | None = None,
        size: tuple[int, int] | None = None,
        interpolation: str | None = None,
        atol: int | None = None,
        fraction: float | None = None,
        max_lsb: int | None = None,
    ) -> ImageComparison:
        """Render ``scene`` on a GPU backend and compare it with the float64 oracle of
        the same scene, with the project's own tolerances
        (:data:`~gpu_shading.imagetest.ORACLE_TOLERANCES`) and knife-edge rule. No
        baseline file is involved; ``name`` only labels the report."""
        __tracebackhide__ = True
        given = dict(
            backend=backend,
            shading=shading,
            size=size,
            interpolation=interpolation,
            atol=atol,
            fraction=fraction,
            max_lsb=max_lsb,
        )
        outputs = ("image", "linear", "gbuffer")
        try:
            s = self._settings(given)
            if name is None:
                name = default_name(self._nodeid)
            if (
                s["backend"] == api.AUTO
                and api.resolve_backend(api.AUTO) == "reference"
            ):
                raise DeviceError(
                    "against_oracle: backend 'auto' chose the oracle itself "
                    f"({api.auto_reason()}): there is no GPU render to compare"
                )
            tol = self._tolerance(s, ORACLE_TOLERANCES)
            effective, result = self._render(scene, s, outputs)
            oracle = api.render(effective, backend="reference", outputs=outputs)
            edges = compare.oracle_edge_mask(effective, None, ORACLE_EDGE_DISTANCE_PX)
            c = compare_with_oracle(self._nodeid, name, result, oracle, edges, tol)
        except USER_ERRORS as exc:
            _fail(self._nodeid, str(exc))
        return self._conclude(c)

    def _conclude(self, c: ImageComparison) -> ImageComparison:
        """Report ``c``; fail (or skip a mismatch, with ``--gpu-shading-mismatch
        skip``) with the message and where its images are."""
        __tracebackhide__ = True
        run = self._run
        try:
            entry = run.report.add(c)
        except (ImageTestError, OSError) as exc:
            _fail(self._nodeid, f"the image report cannot be written: {exc}")
        run.by_test.setdefault(self._nodeid, []).append(entry)
        if c.passed:
            return c
        folder = run.show(run.report.folder_of(entry))
        files = ", ".join(Path(p).name for p in entry.images.values())
        where = f"images in {folder}/ ({files}); summary {run.show(run.report.index)}"
        if c.baseline is not None and c.status != "missing":
            where = f"against {run.show(c.baseline.image)}; {where}"
        if c.status == "missing":
            message = (
                f"{c.message}: run pytest with --gpu-shading-generate to write it "
                f"({where})"
            )
        elif c.status == "mismatch":
            message = (
                f"{c.message}\n{where}\nRegenerate the baseline here with "
                "--gpu-shading-update-failed, or skip such tests with "
                "--gpu-shading-mismatch=skip"
            )
            if run.mismatch == "skip":
                pytest.skip(message)
        else:
            message = f"{c.message}\n{where}"
            if c.kind == "baseline":
                message += "\nIf the change is intended: --gpu-shading-update-failed"
        raise AssertionError(message)


@pytest.fixture
def gpu_shading_image(request) -> ImageCheck:
    """Render a scene and compare it with the test's baseline image (or, through
    ``.against_oracle``, with the float64 oracle): see :class:`ImageCheck`."""
    return ImageCheck(request, request.config.stash[_RUN])


# ---------------------------------------------------------------- outcome, report


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item, call):
    report = yield
    run = item.config.stash.get(_RUN, None)
    entries = run.by_test.get(item.nodeid) if run is not None else None
    if entries:
        if report.when == "call":
            outcome = report.outcome
            if hasattr(report, "wasxfail"):
                outcome = "xfailed" if report.skipped else "xpassed"
            for e in entries:
                e.outcome = outcome
        elif report.failed:
            for e in entries:
                e.outcome = f"error in {report.when}"
    return report


def _header(config, run: _Run) -> list[tuple[str, str]]:
    opts = [
        flag
        for flag, on in (
            ("--gpu-shading-generate", run.generate == "missing"),
            ("--gpu-shading-generate-all", run.generate == "all"),
            ("--gpu-shading-update-failed", run.update_failed),
            ("--gpu-shading-mismatch=skip", run.mismatch == "skip"),
        )
        if on
    ]
    rows = [
        ("rootdir", str(config.rootpath)),
        ("when", datetime.datetime.now().isoformat(timespec="seconds")),
        ("options", " ".join(opts) or "(none: compare only)"),
        ("gpu-shading", __version__),
        ("python", platform.python_version()),
        ("CPU", cpu_model()),
    ]
    rows += [("adapter", a) for a in sorted(run.adapters)]
    return rows


def pytest_sessionfinish(session):
    run = session.config.stash.get(_RUN, None)
    if run is not None and run.report.entries:
        try:
            run.report.write_summary(_header(session.config, run))
        except (ImageTestError, OSError) as exc:
            # Said in the terminal summary: the tests' outcomes stand without it.
            run.summary_error = str(exc)


def pytest_terminal_summary(terminalreporter, config):
    run = config.stash.get(_RUN, None)
    if run is None or not run.report.entries:
        return
    counts = run.report.counts()
    total = sum(counts.values())
    tr = terminalreporter
    tr.write_sep("-", "gpu-shading image tests")
    parts = ", ".join(f"{n} {s}" for s, n in counts.items())
    tr.write_line(f"{total} images compared: {parts}")
    for e in run.report.entries:
        if e.status in ("generated", "updated"):
            tr.write_line(f"{e.status}: {e.baseline}")
        elif e.status != "passed":
            folder = run.show(run.report.folder_of(e))
            named = "" if is_default_name(e.test, e.name) else f" ({e.name})"
            outcome = f" [test {e.outcome}]" if e.outcome else ""
            tr.write_line(f"{e.status.upper()} {e.test}{named}{outcome}: {folder}/")
    if run.summary_error is not None:
        tr.write_line(f"summary not written: {run.summary_error}", red=True)
    else:
        tr.write_line(f"summary: {run.show(run.report.index)}")
