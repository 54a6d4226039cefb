"""Fuzz: every bad scene file and mesh file ends in an image or a clear error.

Each case (tests/support/fuzz.py, seeded) goes through the command line in-process
(``gpu_shading.cli.main``) and must end, within :data:`TIME_LIMIT_S`, in either

* exit status 0 and an image -- and not a "silent empty" one: an image of a scene
  with objects whose meshes gave no triangles at all; or
* exit status 2 and one line on stderr that names the file and a key path, a line
  or an index (``... = value``, ``line N``, ``[i]``).

Anything else -- an exception escaping ``main`` (a traceback), exit status 3 (an
internal error), more than one line, or the time limit -- fails. `make test` runs a
sample of :data:`SAMPLE` cases; `make bench` runs :data:`N_SCENES` scenes and
:data:`N_MESHES` mesh files and prints the counts per outcome. Outputs larger than
48x48 are rendered at 48x48 (``--size``) after the file's own size has been
validated, so the fuzz stays fast; the size limits have their own tests.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import signal
import time
from collections import Counter
from pathlib import Path

import pytest

from gpu_shading import MeshError, SceneError, load_scene
from gpu_shading.cli import main
from gpu_shading.mesh import prepare

from support.fuzz import Case, base_meshes, mesh_scene, mutate_mesh, mutate_scene

#: The issue's measure of a stall: no answer within a minute.
TIME_LIMIT_S = 60
#: The full run (make bench); GPU_SHADING_FUZZ_SCALE=3 triples it.
_SCALE = int(os.environ.get("GPU_SHADING_FUZZ_SCALE", "1"))
N_SCENES, N_MESHES = 1200 * _SCALE, 150 * _SCALE
SAMPLE_SCENES, SAMPLE_MESHES = 70, 30
SAMPLE = SAMPLE_SCENES + SAMPLE_MESHES
MAX_PIXELS = 48 * 48
NAMES_SOMETHING = re.compile(r" = |line \d+|\[\d+\]|\w+\.\w+:")


class Stall(Exception):
    pass


def _alarm(signum, frame):
    raise Stall


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


@pytest.fixture(scope="module")
def bases(folder):
    return base_meshes(folder / "base")


def run_case(case: Case, out: Path) -> tuple[str, str, float]:
    """``(outcome, detail, seconds)``; outcome is ``image``, ``background`` (an image
    of nothing but the background: a legal scene, e.g. the camera looking away),
    ``error``, or a failure: ``silent-empty``, ``vague-error``, ``internal``,
    ``traceback``, ``stall``."""
    t0 = time.perf_counter()
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(TIME_LIMIT_S + 5)
    err = io.StringIO()
    try:
        scene = None
        with contextlib.suppress(SceneError, MeshError):
            scene = load_scene(case.path)
        args = ["render", str(case.path), "-o", str(out)]
        if scene is not None and scene.output.width * scene.output.height > MAX_PIXELS:
            w, h = min(scene.output.width, 48), min(scene.output.height, 48)
            args += ["--size", f"{w}x{h}"]
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            try:
                rc = main(args)
            except SystemExit as e:  # argparse usage errors
                rc = e.code
        msg = err.getvalue()
        if rc == 0:
            import imageio.v3 as iio

            img = iio.imread(out)
            draw = prepare(scene.with_output(width=img.shape[1], height=img.shape[0]))
            if scene.objects and draw.n_faces == 0:
                outcome = "silent-empty"
            elif (img == img[0, 0]).all():
                outcome = "background"
            else:
                outcome = "image"
            detail = f"{draw.n_faces} faces"
        elif rc == 2:
            line = msg.strip()
            ok = (
                msg.count("\n") == 1
                and line.startswith("gpu-shading: error: ")
                and (str(case.path) in line or "--size" in line or "mesh.file" in line)
                and NAMES_SOMETHING.search(line) is not None
                and (
                    case.key is None
                    or case.key in line
                    or "mesh.file" in line
                    # a material table broken or gone: named where it is used
                    or (case.key == "materials" and ".material = " in line)
                )
            )
            outcome, detail = ("error" if ok else "vague-error"), line
        else:
            outcome, detail = "internal", f"exit {rc}: {msg.strip()}"
    except Stall:
        outcome, detail = "stall", f"killed after {TIME_LIMIT_S + 5} s"
    except BaseException as exc:  # noqa: BLE001 - a traceback is what we count
        outcome, detail = "traceback", f"{type(exc).__name__}: {exc}"[:300]
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    dt = time.perf_counter() - t0
    if dt > TIME_LIMIT_S and outcome != "stall":
        outcome, detail = "stall", f"{dt:.1f} s > {TIME_LIMIT_S} s ({detail})"
    return outcome, detail, dt


FAILURES = {"silent-empty", "vague-error", "internal", "traceback", "stall"}


def _case(i: int, folder: Path, bases: list[Path], n_scenes: int) -> Case:
    if i < n_scenes:
        return mutate_scene(i, folder, bases)
    j = i - n_scenes
    return mesh_scene(j, folder, mutate_mesh(j, folder, bases))


@pytest.mark.parametrize("i", range(SAMPLE))
def test_fuzz_sample(i, folder, bases):
    # Every 17th scene and every 5th mesh of the full run: a spread of mutation kinds.
    if i < SAMPLE_SCENES:
        case = mutate_scene(17 * i, folder, bases)
    else:
        j = 5 * (i - SAMPLE_SCENES)
        case = mesh_scene(j, folder, mutate_mesh(j, folder, bases))
    outcome, detail, dt = run_case(case, folder / f"out_{i}.png")
    assert outcome not in FAILURES, f"{case.name} ({case.path}): {outcome}: {detail}"


@pytest.mark.slow
def test_fuzz_full(folder, bases, capsys):
    counts, failures, background, slowest = Counter(), [], [], (0.0, "")
    for i in range(N_SCENES + N_MESHES):
        case = _case(i, folder, bases, N_SCENES)
        outcome, detail, dt = run_case(case, folder / "out.png")
        counts[outcome] += 1
        slowest = max(slowest, (dt, case.name))
        if outcome in FAILURES:
            failures.append(f"{case.name} ({case.path}): {outcome}: {detail}")
        elif outcome == "background":
            background.append(f"{case.name} ({case.what}): {detail}")
    with capsys.disabled():
        print(
            f"\nfuzz: {N_SCENES} scenes + {N_MESHES} mesh files: "
            + ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
            + f"; slowest {slowest[0]:.2f} s ({slowest[1]})"
        )
        # Background-only images are legal (camera turned away, lights gone, black
        # material): listed for review, not failures -- their meshes have faces.
        for line in background:
            print(f"  background only: {line}")
    assert not failures, f"{len(failures)} failures:\n" + "\n".join(failures[:30])


def test_generators_are_deterministic(folder, bases):
    a = mutate_scene(5, folder, bases).path.read_bytes()
    b = mutate_scene(5, folder, bases).path.read_bytes()
    assert a == b
    m1 = mutate_mesh(3, folder, bases).read_bytes()
    m2 = mutate_mesh(3, folder, bases).read_bytes()
    assert m1 == m2
