"""``python -m benchmarks ...``: the benchmarks' command
(:func:`benchmarks.bench.main`), run from the repository's root with the package
installed."""

import sys

from .bench import main

sys.exit(main())
