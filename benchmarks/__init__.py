"""Studies and benchmarks beside the renderer: accuracy against the exact surface,
frame times, peers, scaling. The renderer never imports this package
(tests/unit/test_layout.py checks it); ``python -m benchmarks`` runs it.

* :mod:`.study` -- the accuracy-vs-time study (orchestration and its command line),
  :mod:`.design` (points and configurations), :mod:`.scenes`, :mod:`.runners` (every
  call into the backends), :mod:`.metrics`, :mod:`.precision`, :mod:`.sweeps`,
  :mod:`.targets`, :mod:`.report`, :mod:`.machine`.
* :mod:`.bench` -- backend and specialisation benchmarks, and the ``bench`` command.
* :mod:`.timing` -- interleaved frame timing, pass timers, the empty-frame floor, peak
  memory, growth exponents.
* :mod:`.analytic` -- the exact ray-cast sphere and torus; :mod:`.peers` -- pygfx and
  PyVista timed in child processes.

Measurements and the decisions they led to: docs/measurements.md, docs/decisions.md.
"""

from pathlib import Path

#: The repository's root: the benchmarks read its demo scenes and meshes.
ROOT = Path(__file__).resolve().parents[1]
