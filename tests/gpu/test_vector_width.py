"""Every backend at llvmpipe's 128-bit vector width: no crash, the same images as at
256 bits.

llvmpipe JIT-compiles shaders for the vector width it uses (256 bits with AVX2, 128
without, or as ``LP_NATIVE_VECTOR_WIDTH`` says) and keeps the machine code in Mesa's
on-disk shader cache, whose keys do not hold that width (Mesa 22.3.6): a process at
128 bits that finds code cached at 256 bits runs it and corrupts its heap (issue 30;
``scripts/repro_llvmpipe_128.py``). ``gpu_shading.gpu.device`` gives each forced width
a cache folder of its own. This test renders one sequence -- every backend (the oracle
on one scene, where it is cheap), every shading mode, both interpolations, scenes of
several kinds, modes alternating in one kept renderer as a viewer or a notebook does
-- in a child process at 256 bits and then in one at 128 bits that shares its cache
folder, so the 128-bit child meets a cache filled at 256 bits as on any machine that
has rendered before. A child killed by a signal (a negative returncode) or aborted
(134, 139) fails the test with the last render it started; then the 8-bit images of
both widths must be equal, hash for hash.

The sequence and the child are in ``tests/support/vector_width.py`` (run it alone
to see a child's output).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from support import vector_width
from support.vector_width import MODES, SCENES, SEQUENCE_SCENES, sequence
from support.wgsl_compute import requires_gpu

pytestmark = requires_gpu

ROOT = Path(__file__).resolve().parents[2]
#: Return codes of a process that died: SIGABRT / SIGSEGV as a shell reports them.
CRASH_CODES = (134, 139)


def _run(width: int, cache: Path) -> dict[str, str]:
    env = dict(os.environ, GPU_SHADING_ADAPTER="cpu")
    env["LP_NATIVE_VECTOR_WIDTH"] = str(width)
    env["MESA_SHADER_CACHE_DIR"] = str(cache)
    env.pop("MESA_SHADER_CACHE_DISABLE", None)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(ROOT / "tests"), *filter(None, [env.get("PYTHONPATH")])]
    )
    proc = subprocess.run(
        [sys.executable, vector_width.__file__],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )
    lines = proc.stdout.splitlines()
    started = [s.split(" ", 1)[1] for s in lines if s.startswith("render ")]
    if proc.returncode < 0 or proc.returncode in CRASH_CODES:
        stderr = "\n".join(proc.stderr.strip().splitlines()[-5:])
        pytest.fail(
            f"LP_NATIVE_VECTOR_WIDTH={width}: the render process crashed (return code "
            f"{proc.returncode}) during {started[-1] if started else 'start-up'}, "
            f"after {max(0, len(started) - 1)} renders; stderr ends:\n{stderr}",
            pytrace=False,
        )
    if proc.returncode != 0:
        pytest.fail(
            f"LP_NATIVE_VECTOR_WIDTH={width}: the render process failed (return code "
            f"{proc.returncode}):\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}",
            pytrace=False,
        )
    return json.loads(lines[-1])


def test_sequence_covers_backends_modes_and_interpolations():
    keys = sequence()
    assert {k[1] for k in keys} == {"pipeline", "compute", "reference"}
    assert {k[2] for k in keys} == set(MODES)
    assert {k[3] for k in keys} == {"perspective", "screen"}
    assert all((SCENES / f"{s}.toml").is_file() for s in SEQUENCE_SCENES)


def test_128_bit_vectors_do_not_crash_and_match_256(tmp_path):
    # One cache folder for both children, filled at 256 bits first: the state every
    # machine that has rendered before is in.
    cache = tmp_path / "mesa-cache"
    cache.mkdir()
    wide = _run(256, cache)
    narrow = _run(128, cache)
    assert len(wide) == len(set(sequence()))
    differ = sorted(k for k in wide if narrow.get(k) != wide[k])
    assert not differ, (
        f"{len(differ)} of {len(wide)} images differ between 128 and 256 bits: "
        + ", ".join(differ[:10])
    )
