"""Compiled pipelines, kept by key, with the time each took to compile.

Both GPU backends key their shading pipelines on a
:class:`~gpu_shading.features.FeatureKey` (plus what else changes the shader: the
varyings file, the wide-integer kind, ...). A :class:`PipelineCache` builds an entry
once per key and records every shader module and pipeline it creates as a
:class:`Compilation` -- label, key, the override constants passed and the seconds the
``create_*`` call took -- so ``gpu-shading render --explain`` can list them and tests
can count recompilations.

What the seconds measure: naga's translation and the driver's pipeline creation. On
lavapipe, llvmpipe generates the machine code for the state it is used with at the
first draw or dispatch, so a first frame costs a few milliseconds more than the next.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True, eq=False)
class Compilation:
    """One shader module or pipeline created: ``kind`` is ``"module"`` or
    ``"pipeline"``; ``constants``: the override values passed (pipelines)."""

    backend: str
    kind: str
    label: str
    key: Any
    seconds: float
    constants: dict = field(default_factory=dict)


class PipelineCache:
    """Entries by key, built once; every compilation is appended to
    :attr:`compilations` (in order)."""

    def __init__(self) -> None:
        self._entries: dict = {}
        self.compilations: list[Compilation] = []

    def get(self, key, build: Callable[[], Any]):
        """The entry for ``key``, built by ``build()`` the first time."""
        if key not in self._entries:
            self._entries[key] = build()
        return self._entries[key]

    def timed(
        self,
        backend: str,
        kind: str,
        label: str,
        key,
        create: Callable[[], Any],
        constants: dict | None = None,
    ):
        """Run ``create()`` (a ``device.create_*`` call) and record how long it took."""
        t0 = time.perf_counter()
        out = create()
        seconds = time.perf_counter() - t0
        self.compilations.append(
            Compilation(backend, kind, label, key, seconds, dict(constants or {}))
        )
        return out

    def count(self, backend: str | None = None, kind: str = "pipeline") -> int:
        """How many pipelines (or modules) were compiled so far."""
        return sum(
            1
            for c in self.compilations
            if c.kind == kind and (backend is None or c.backend == backend)
        )


@functools.cache
def device_cache(device) -> PipelineCache:
    """The :class:`PipelineCache` shared by everything rendering on ``device`` (like
    :func:`~gpu_shading.gpu.device.get_gpu`, one per device for the process)."""
    return PipelineCache()


def describe(compilations: list[Compilation]) -> list[str]:
    """One line per compilation: ``pipeline  compute shade  12.3 ms  N_SPOT=0 ...``."""
    lines = []
    for c in compilations:
        consts = " ".join(f"{k}={v}" for k, v in sorted(c.constants.items()))
        lines.append(
            f"{c.kind:8s} {c.backend:8s} {c.label:28s} {1e3 * c.seconds:7.1f} ms"
            + (f"  {consts}" if consts else "")
        )
    return lines
