"""Measuring what a frame costs: wall-clock frame times, GPU pass times from timestamp
queries, the empty-frame floor, peak memory and the growth exponent of a cost curve.

* :func:`time_interleaved` -- seconds per call of several frame functions called in
  turn (a, b, a, b, ...), after warm-up calls, so that load from elsewhere on the
  machine weighs on each alike: the basis of every ratio the studies report.
  :func:`time_frames` is the same for one function. :func:`frame_stats` and
  :func:`merge_frame_stats` turn the times into the records the studies keep.
* :class:`PassTimer` -- GPU seconds per pass from ``timestamp-query``.
* :class:`EmptyFrame` -- the floor: clear an ``rgba32float`` target (the render
  pipeline's colour format) in a render pass and read it back, nothing drawn.
* :class:`PeakRss` -- the largest resident set size seen while a block runs.
* :func:`growth_exponent` -- the log-log least-squares slope ``k`` of ``t ~ c n^k``.
"""

from __future__ import annotations

import resource
import sys
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from typing import TypeVar

import numpy as np
import wgpu

from gpu_shading.gpu import readback
from gpu_shading.gpu.device import Gpu

COLOR_FORMAT = "rgba32float"

K = TypeVar("K")


def time_interleaved(
    frames_by_name: Mapping[K, Callable[[], object]], frames: int = 10, warmup: int = 2
) -> dict[K, np.ndarray]:
    """Call every frame function ``warmup`` times untimed, then ``frames`` times each,
    in turn (a, b, a, b, ...), each call timed with ``time.perf_counter``. Returns
    name -> float64 [frames] seconds."""
    if frames < 1:
        raise ValueError(f"frames = {frames}: must be >= 1")
    if warmup < 0:
        raise ValueError(f"warmup = {warmup}: must be >= 0")
    for _ in range(warmup):
        for fn in frames_by_name.values():
            fn()
    out = {k: np.empty(frames) for k in frames_by_name}
    for i in range(frames):
        for k, fn in frames_by_name.items():
            t0 = time.perf_counter()
            fn()
            out[k][i] = time.perf_counter() - t0
    return out


def time_frames(
    frame: Callable[[], object], frames: int = 10, warmup: int = 2
) -> np.ndarray:
    """:func:`time_interleaved` of one frame function: float64 [frames] seconds."""
    return time_interleaved({"frame": frame}, frames, warmup)["frame"]


def frame_stats(t_s) -> dict:
    """Median (the reported time), min and quartiles of frame times ``t_s`` (seconds),
    in ms, and every frame."""
    t = 1e3 * np.asarray(t_s, np.float64)
    return {
        "median_ms": float(np.median(t)),
        "min_ms": float(t.min()),
        "p25_ms": float(np.percentile(t, 25)),
        "p75_ms": float(np.percentile(t, 75)),
        "frames_ms": [round(float(v), 4) for v in t],
    }


def merge_frame_stats(a: dict, b: dict) -> dict:
    """One timing record from two runs of the same frame (e.g. before and after the
    peers ran): statistics over both runs' frames, stage medians averaged."""
    out = a | frame_stats(1e-3 * np.array(a["frames_ms"] + b["frames_ms"]))
    out["runs"] = 2
    for key in ("stages_ms", "gpu_passes_ms"):
        if key in a and key in b:
            out[key] = {k: 0.5 * (v + b[key].get(k, v)) for k, v in a[key].items()}
    return out


def stage_medians(log: list[dict]) -> dict:
    """Median ms of every numeric entry of a list of per-frame timings (seconds)."""
    if not log:
        return {}
    keys = [k for k in log[0] if isinstance(log[0][k], (int, float))]
    return {k: 1e3 * float(np.median([r.get(k, 0.0) for r in log])) for k in keys}


def growth_exponent(n: Sequence[float], t: Sequence[float]) -> float:
    """Slope ``k`` of the least-squares line through ``(log n, log t)``: the exponent
    of ``t ~ c n^k`` (1 = linear growth). ``n``, ``t``: positive, at least two distinct
    ``n``.

    >>> round(growth_exponent([1, 2, 4, 8], [3, 6, 12, 24]), 6)
    1.0
    """
    x = np.asarray(n, np.float64)
    y = np.asarray(t, np.float64)
    if x.shape != y.shape or x.ndim != 1:
        raise ValueError(f"n {x.shape} and t {y.shape}: must be 1-d of equal length")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError("n and t must be finite")
    if np.any(x <= 0) or np.any(y <= 0):
        raise ValueError("n and t must be positive (log-log fit)")
    if len(np.unique(x)) < 2:
        raise ValueError("n must hold at least two distinct values")
    lx, ly = np.log(x), np.log(y)
    lx0 = lx - lx.mean()
    return float(np.sum(lx0 * (ly - ly.mean())) / np.sum(lx0 * lx0))


class PassTimer:
    """GPU time per pass of one submitted encoder (``timestamp-query``): pass
    descriptors carry ``timestamp_writes`` (beginning and end of the pass), the query
    set is resolved into a buffer at the end of the encoder and read back after the
    submit; wgpu-native reports nanoseconds.

    Use: ``desc = timer.writes("clear")`` in each ``begin_*_pass(...,
    timestamp_writes=desc)``, ``timer.resolve(encoder)`` before ``finish()``, submit,
    then :meth:`seconds`. ``passes`` bounds the passes one encoder may time.
    Raises ValueError when the device lacks ``timestamp-query``.
    """

    def __init__(self, gpu: Gpu, passes: int = 8):
        if not gpu.has("timestamp-query"):
            raise ValueError("the device has no 'timestamp-query' feature")
        self.device = gpu.device
        self.capacity = passes
        n = 2 * passes
        self.query_set = self.device.create_query_set(type="timestamp", count=n)
        U = wgpu.BufferUsage
        self._resolve = self.device.create_buffer(
            size=8 * n, usage=U.QUERY_RESOLVE | U.COPY_SRC
        )
        self._staging = self.device.create_buffer(
            size=8 * n, usage=U.MAP_READ | U.COPY_DST
        )
        self.names: list[str] = []

    def writes(self, name: str) -> dict:
        """``timestamp_writes`` for the next pass (named ``name``)."""
        i = len(self.names)
        if i >= self.capacity:
            raise ValueError(f"more than {self.capacity} timed passes in one encoder")
        self.names.append(name)
        return {
            "query_set": self.query_set,
            "beginning_of_pass_write_index": 2 * i,
            "end_of_pass_write_index": 2 * i + 1,
        }

    def resolve(self, encoder) -> None:
        """Record the query resolve and its copy to the staging buffer."""
        n = 2 * len(self.names)
        if n:
            encoder.resolve_query_set(self.query_set, 0, n, self._resolve, 0)
            encoder.copy_buffer_to_buffer(self._resolve, 0, self._staging, 0, 8 * n)

    def seconds(self) -> dict[str, float]:
        """Seconds per pass name (summed over passes of the same name) of the frame
        just submitted; clears the names for the next encoder."""
        n = 2 * len(self.names)
        out: dict[str, float] = {}
        if n:
            t = np.frombuffer(readback.map_read(self._staging, 8 * n), np.uint64)
            t = t.astype(np.int64)
            for i, name in enumerate(self.names):
                dt = max(0, int(t[2 * i + 1] - t[2 * i])) * 1e-9
                out[name] = out.get(name, 0.0) + dt
        self.names = []
        return out


class EmptyFrame:
    """The floor of every frame: clear a ``width x height`` ``rgba32float`` target in a
    render pass, copy it to a staging buffer and map it (``__call__`` returns the
    float32 [H, W, 4] image). ``pass_seconds`` holds the clear pass's GPU time of the
    last call when the device has ``timestamp-query``."""

    def __init__(self, gpu: Gpu, width: int, height: int):
        self.device = gpu.device
        self.width, self.height = width, height
        use = wgpu.TextureUsage.RENDER_ATTACHMENT | wgpu.TextureUsage.COPY_SRC
        self.texture = self.device.create_texture(
            size=(width, height, 1), format=COLOR_FORMAT, usage=use
        )
        self.view = self.texture.create_view()
        self.pitch = readback.texture_rows(width, 16)
        self.staging = readback.staging_buffer(self.device, self.pitch * height)
        self.timer = PassTimer(gpu, 1) if gpu.has("timestamp-query") else None
        self.pass_seconds: dict[str, float] = {}

    def __call__(self) -> np.ndarray:
        enc = self.device.create_command_encoder()
        desc = {
            "color_attachments": [
                {
                    "view": self.view,
                    "clear_value": (0.0, 0.0, 0.0, 0.0),
                    "load_op": "clear",
                    "store_op": "store",
                }
            ]
        }
        if self.timer is not None:
            desc["timestamp_writes"] = self.timer.writes("clear")
        enc.begin_render_pass(**desc).end()
        readback.copy_texture(
            enc, self.texture, self.staging, self.width, self.height, 16
        )
        if self.timer is not None:
            self.timer.resolve(enc)
        self.device.queue.submit([enc.finish()])
        img = readback.unpad_rows(
            readback.map_read(self.staging, self.pitch * self.height),
            self.width,
            self.height,
            np.float32,
            4,
        )
        if self.timer is not None:
            self.pass_seconds = self.timer.seconds()
        return img


def _rss_now() -> int | None:
    try:
        import psutil
    except ImportError:
        return None
    return int(psutil.Process().memory_info().rss)


def _rss_lifetime_peak() -> int:
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(peak if sys.platform == "darwin" else peak * 1024)  # kB on Linux


class PeakRss:
    """Context manager: ``peak`` (bytes), the largest RSS seen inside the block, and
    ``before`` (bytes, RSS on entry). With psutil a thread samples every
    ``interval`` s; without it ``peak`` is the process-lifetime maximum
    (``resource.getrusage``) and ``method`` says so."""

    def __init__(self, interval: float = 0.01):
        self.interval = interval
        self.before: int | None = None
        self.peak: int | None = None
        self.method = "psutil" if _rss_now() is not None else "ru_maxrss"
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def _sample(self):
        while not self._stop.wait(self.interval):
            self.peak = max(self.peak or 0, _rss_now() or 0)

    def __enter__(self) -> PeakRss:
        if self.method == "psutil":
            self.before = self.peak = _rss_now()
            self._thread = threading.Thread(target=self._sample, daemon=True)
            self._thread.start()
        else:
            self.before = _rss_lifetime_peak()
        return self

    def __exit__(self, *exc) -> None:
        if self._thread is not None:
            self._stop.set()
            self._thread.join()
            self.peak = max(self.peak or 0, _rss_now() or 0)
        else:
            self.peak = _rss_lifetime_peak()
