"""Image tests without pytest: a render compared with a stored baseline image or with
the float64 oracle, the baseline's files, and the report a reviewer reads.

:mod:`gpu_shading.pytest_plugin` is the front end (the ``gpu_shading_image``
fixture); this module holds what it does:

* :class:`Tolerance` and the two tables of defaults: :data:`BASELINE_TOLERANCES`
  (a render against a stored image of the same backend) and
  :data:`ORACLE_TOLERANCES` (a GPU render against the oracle of the same scene, the
  project's own figures; the test suite's table reads them from here);
* :class:`Baseline`: ``NAME.png`` (the 8-bit image), ``NAME.json`` (the sidecar: the
  environment that rendered it, its size, a hash of its pixels) and
  ``NAME.gbuffer.npz`` (coverage and triangle ids, for the report's coverage images);
* :func:`environment` and :func:`environment_differences`: what rendered an image,
  and how two environments differ;
* :func:`compare_with_baseline` and :func:`compare_with_oracle`: one
  :class:`ImageComparison` each, with the failure message (the worst pixel, both
  values, the fraction over tolerance);
* :class:`ReportFolder`: the images of each comparison and the static HTML summary.

>>> Tolerance(atol=1, fraction=1e-3, max_lsb=3).describe()
'at most 0.1 % of pixels more than 1 level off, none more than 3'
>>> safe_name("test_modes[flat-64x64]")
'test_modes-flat-64x64'
"""

from __future__ import annotations

import hashlib
import html
import io
import json
import math
import os
import platform
import re
import zipfile
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import __version__, color, compare
from .compare import EDGE_DISTANCE_PX, CompareReport
from .frame import RenderResult, png_bytes


class ImageTestError(ValueError):
    """Bad input to an image test (a tolerance, a name) or a baseline file that cannot
    be read; the message names the value or the file."""


# ----------------------------------------------------------------------- tolerances


def _is_int(x) -> bool:
    return isinstance(x, (int, np.integer)) and not isinstance(x, (bool, np.bool_))


@dataclass(frozen=True)
class Tolerance:
    """How far an image may be from what it is compared with, in 8-bit levels (of the
    output image against a stored baseline; of ``color.quantize(linear)``, the index
    into the gamma LUT, against the oracle).

    ``atol``: int in [0, 255], the largest channel difference a pixel may have and
    still count as equal; ``fraction``: float in [0, 1], the share of the compared
    pixels allowed to differ by more than ``atol``; ``max_lsb``: int in [atol, 255] or
    None, the largest difference allowed anywhere (None: no limit for the ``fraction``
    of pixels over ``atol``).
    """

    atol: int = 0
    fraction: float = 0.0
    max_lsb: int | None = None

    def __post_init__(self):
        if not _is_int(self.atol) or not 0 <= self.atol <= 255:
            raise ImageTestError(
                f"atol = {self.atol!r}: must be a whole number of 8-bit levels in "
                "[0, 255]"
            )
        f = self.fraction
        if (
            isinstance(f, (bool, np.bool_))
            or not isinstance(f, (int, float, np.integer, np.floating))
            or not math.isfinite(f)
            or not 0.0 <= f <= 1.0
        ):
            raise ImageTestError(
                f"fraction = {f!r}: must be a number in [0, 1] (the share of pixels "
                "allowed to differ by more than atol)"
            )
        if self.max_lsb is not None and (
            not _is_int(self.max_lsb) or not self.atol <= self.max_lsb <= 255
        ):
            raise ImageTestError(
                f"max_lsb = {self.max_lsb!r}: must be None or a whole number of "
                f"levels in [atol, 255] = [{self.atol}, 255]"
            )
        object.__setattr__(self, "atol", int(self.atol))
        object.__setattr__(self, "fraction", float(f))
        if self.max_lsb is not None:
            object.__setattr__(self, "max_lsb", int(self.max_lsb))

    @property
    def ceiling(self) -> int:
        """The largest difference any pixel may have: ``max_lsb``, ``atol`` when no
        pixel may exceed it, else 255."""
        if self.max_lsb is not None:
            return self.max_lsb
        return self.atol if self.fraction == 0.0 else 255

    def problems(self, report: CompareReport, levels: str = "levels") -> list[str]:
        """What in ``report`` exceeds this tolerance (pixel values only), [] if
        nothing; ``levels`` names the unit in the messages."""
        out = []
        over = report.fraction_over(self.atol)
        if over > self.fraction:
            out.append(
                f"{_percent(over)} of {report.compared} pixels differ by more than "
                f"{self.atol} {levels} (allowed {_percent(self.fraction)})"
            )
        if report.max_abs > self.ceiling and self.ceiling < 255:
            out.append(f"max {report.max_abs} {levels} (allowed {self.ceiling})")
        return out

    def describe(self) -> str:
        """The tolerance in words (the report's)."""
        lvl = "level" if self.atol == 1 else "levels"
        if self.fraction == 0.0:
            return (
                "exact" if self.atol == 0 else f"every pixel within {self.atol} {lvl}"
            )
        text = (
            f"at most {_percent(self.fraction)} of pixels more than {self.atol} {lvl}"
        )
        text += " off"
        if self.ceiling < 255:
            text += f", none more than {self.ceiling}"
        return text

    def as_dict(self) -> dict:
        return {"atol": self.atol, "fraction": self.fraction, "max_lsb": self.max_lsb}


def _percent(x: float) -> str:
    """A fraction as a percentage, three significant digits (``0.1 %``)."""
    return "0 %" if x == 0.0 else f"{100.0 * x:.3g} %"


def _levels_text(n: int) -> str:
    return f"{n} level" if n == 1 else f"{n} levels"


#: A render against a stored baseline of the same backend, in the output image's
#: 8-bit levels (the only levels a PNG has).
BASELINE_TOLERANCES: dict[str, Tolerance] = {
    # The oracle is float64 numpy and the compute backend rasterises with the
    # package's own integer edge functions: on one environment (the sidecar's) both
    # give the same bits every time, and lavapipe gives the same bits on Intel and
    # AMD CPUs (docs/image-tests.md) -- so any difference is a change.
    "reference": Tolerance(),
    "compute": Tolerance(),
    # The pipeline is what the driver's fixed-function rasteriser and interpolators
    # make of the triangles, outside what the package controls: it keeps the margin
    # the project gives the pipeline against the oracle (below).
    "pipeline": Tolerance(atol=1, fraction=1e-3, max_lsb=3),
}

#: A GPU render against the float64 oracle of the same scene, in linear8 levels
#: (``color.quantize(linear)``, before the gamma LUT, which stretches one index step
#: into up to 13 output levels at the dark end), on the pixels both cover with the
#: same triangle; coverage and triangle-id mismatches are allowed only on knife-edge
#: pixels (:data:`ORACLE_EDGE_DISTANCE_PX`). The project's own tests use these figures
#: (tests/support/tolerances.py reads them from here).
ORACLE_TOLERANCES: dict[str, Tolerance] = {
    "reference": Tolerance(),  # the oracle against itself
    # Pipeline: float32 interpolation on lavapipe + approximate reciprocals
    # (DESIGN.md: llvmpipe can differ by 2-3 levels between CPU vendors) + one
    # quantisation step bound the largest difference by 3; more than 1 level must be
    # rare (>= 99.9 % of the common pixels within 1): those are values on a rounding
    # boundary of the 8-bit quantiser, which float32 crosses either way.
    "pipeline": Tolerance(atol=1, fraction=1e-3, max_lsb=3),
    # Compute: float32 barycentrics from the exact integer edge functions + float32
    # lighting move a value across a quantiser boundary only where it sits within
    # ~1e-6 of one: >= 99.99 % within 1 level, at most 3.
    "compute": Tolerance(atol=1, fraction=1e-4, max_lsb=3),
}

#: Coverage and triangle ids may differ from the oracle's only where a pixel centre
#: lies within this distance (pixels) of a triangle edge: one step of the 1/256 px
#: sub-pixel grid, where the driver's snapping/fill rule and the oracle's may disagree.
ORACLE_EDGE_DISTANCE_PX = EDGE_DISTANCE_PX


def tolerance_for(
    backend: str,
    table: dict[str, Tolerance],
    atol: int | None = None,
    fraction: float | None = None,
    max_lsb: int | None = None,
) -> Tolerance:
    """``table[backend]`` with the given fields replaced (None keeps the default)."""
    base = table[backend]
    given = {"atol": atol, "fraction": fraction, "max_lsb": max_lsb}
    fields = {k: (getattr(base, k) if v is None else v) for k, v in given.items()}
    if (
        max_lsb is None
        and atol is not None
        and base.max_lsb is not None
        and _is_int(atol)
        and atol > base.max_lsb
    ):
        raise ImageTestError(
            f"atol = {atol!r} is above the {backend} default max_lsb = {base.max_lsb}: "
            "give max_lsb as well"
        )
    return Tolerance(**fields)


# ------------------------------------------------------------------ the environment

#: What an image depends on beyond the scene: compared between a baseline's sidecar
#: and the run. The CPU is recorded but not compared: lavapipe's images do not
#: depend on it (docs/image-tests.md, "Across machines").
ENVIRONMENT_FIELDS = (
    "backend",
    "adapter",
    "adapter_type",
    "driver",
    "gpu_shading",
    "wgpu",
    "numpy",
)


def cpu_model() -> str:
    """The host CPU's model name (``/proc/cpuinfo``; else ``platform.processor()``)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            for line in f:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def environment(backend: str) -> dict[str, str | None]:
    """What renders an image on ``backend`` here: a dict over
    :data:`ENVIRONMENT_FIELDS` (the adapter fields are None for the oracle, which
    runs on numpy alone)."""
    env: dict[str, str | None] = dict.fromkeys(ENVIRONMENT_FIELDS)
    env.update(backend=backend, gpu_shading=__version__, numpy=np.__version__)
    if backend != "reference":
        # Imported by name when a GPU backend is asked about, as api._auto_choice
        # does: an oracle-only test run does not pay for wgpu.
        import importlib

        device = importlib.import_module("gpu_shading.gpu.device")
        wgpu = importlib.import_module("wgpu")
        info = device.get_gpu().info
        env.update(
            adapter=str(info.get("device", "?")),
            adapter_type=str(info.get("adapter_type", "?")),
            driver=str(info.get("description", "?")),
            wgpu=str(getattr(wgpu, "__version__", "?")),
        )
    return env


def environment_differences(recorded: dict, here: dict) -> list[str]:
    """``field: 'recorded' (baseline) vs 'here' (here)`` for each field of
    :data:`ENVIRONMENT_FIELDS` that differs; a field the sidecar lacks counts."""
    out = []
    for key in ENVIRONMENT_FIELDS:
        if key not in recorded:
            out.append(f"{key}: not recorded (baseline) vs {here.get(key)!r} (here)")
        elif recorded[key] != here.get(key):
            out.append(
                f"{key}: {recorded[key]!r} (baseline) vs {here.get(key)!r} (here)"
            )
    return out


# -------------------------------------------------------------------- the baselines


def safe_name(name: str, limit: int = 120) -> str:
    """A test id or name as a file name: ``::`` -> ``.``, ``[`` -> ``-``, ``]``
    dropped, anything else outside ``[A-Za-z0-9_.-]`` -> ``_``; longer than ``limit``:
    cut, with 8 hex digits of its hash so that cut names stay apart."""
    s = name.replace("::", ".").replace("[", "-").replace("]", "")
    s = re.sub(r"[^A-Za-z0-9_.-]", "_", s).strip(".") or "_"
    if len(s) > limit:
        digest = hashlib.sha256(name.encode("utf-8")).hexdigest()[:8]
        s = f"{s[: limit - 9]}-{digest}"
    return s


def default_name(test: str) -> str:
    """The name of a test's image when the test gives none: its id after the file
    (``Class::test_x[param]``)."""
    return test.split("::", 1)[1] if "::" in test else test


def is_default_name(test: str, name: str) -> bool:
    return default_name(test) == name


def _pixel_hash(image: np.ndarray) -> str:
    """sha256 of an image's shape and RGB bytes (what the manifest hashes, and the
    shape, so that a reshaped image does not match)."""
    a = np.ascontiguousarray(image[..., :3], dtype=np.uint8)
    return hashlib.sha256(f"{a.shape}".encode() + a.tobytes()).hexdigest()


@dataclass(frozen=True)
class StoredBaseline:
    """A baseline as read back. image: uint8 [H, W, 3]; meta: the sidecar (None when
    there is none); coverage: bool [H, W] and triangle_id: int32 [H, W] (-1 empty), or
    None without a G-buffer file; notes: what the reader noticed (a stale sidecar)."""

    image: np.ndarray
    meta: dict | None
    coverage: np.ndarray | None
    triangle_id: np.ndarray | None
    notes: tuple[str, ...] = ()


def _zip_entry(name: str) -> zipfile.ZipInfo:
    # A fixed date: numpy's savez stamps the current time, so a regenerated but
    # unchanged G-buffer file would differ byte for byte and show up in a diff.
    info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
    info.compress_type = zipfile.ZIP_DEFLATED
    return info


def _npy_bytes(a: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, a, allow_pickle=False)
    return buf.getvalue()


def _write_if_changed(path: Path, data: bytes) -> bool:
    """Write ``data`` unless the file holds it already (an unchanged baseline keeps
    its time stamp); True when written."""
    if path.is_file() and path.read_bytes() == data:
        return False
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)
    return True


@dataclass(frozen=True)
class Baseline:
    """The files of one baseline: ``image`` (``NAME.png``), :attr:`sidecar`
    (``NAME.json``) and :attr:`gbuffer` (``NAME.gbuffer.npz``)."""

    image: Path

    @property
    def sidecar(self) -> Path:
        return self.image.with_suffix(".json")

    @property
    def gbuffer(self) -> Path:
        return self.image.with_suffix(".gbuffer.npz")

    @property
    def files(self) -> tuple[Path, Path, Path]:
        return (self.image, self.sidecar, self.gbuffer)

    def exists(self) -> bool:
        return self.image.is_file()

    def load(self) -> StoredBaseline:
        """Read the three files (the image must exist; the others may be missing)."""
        try:
            image = compare.load_image(self.image)[..., :3]
        except Exception as exc:  # PIL and imageio raise many kinds for a bad file
            raise ImageTestError(
                f"{self.image}: cannot read the baseline image ({exc})"
            ) from None
        notes = []
        meta = None
        if self.sidecar.is_file():
            try:
                meta = json.loads(self.sidecar.read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
                raise ImageTestError(
                    f"{self.sidecar}: cannot read the baseline's sidecar ({exc})"
                ) from None
            if not isinstance(meta, dict) or not isinstance(
                meta.get("environment"), dict
            ):
                raise ImageTestError(
                    f"{self.sidecar}: not a gpu-shading baseline sidecar (no "
                    "'environment' table)"
                )
            if meta.get("image_sha256") != _pixel_hash(image):
                notes.append(
                    f"{self.sidecar.name} does not describe {self.image.name} (its "
                    "pixel hash differs): the image was replaced without it, so its "
                    "environment is unknown"
                )
                meta = None
        else:
            notes.append(f"no sidecar {self.sidecar.name}: environment unknown")
        coverage = triangle_id = None
        if self.gbuffer.is_file():
            try:
                with np.load(self.gbuffer, allow_pickle=False) as z:
                    coverage = np.asarray(z["coverage"], dtype=bool)
                    triangle_id = np.asarray(z["triangle_id"], dtype=np.int32)
            except Exception as exc:  # zipfile, numpy and KeyError alike
                raise ImageTestError(
                    f"{self.gbuffer}: cannot read the baseline's G-buffer ({exc})"
                ) from None
            if coverage.shape != image.shape[:2] or triangle_id.shape != coverage.shape:
                notes.append(f"{self.gbuffer.name}: not the image's size, not used")
                coverage = triangle_id = None
        return StoredBaseline(image, meta, coverage, triangle_id, tuple(notes))

    def save(
        self, result: RenderResult, env: dict, test: str, scene=None
    ) -> list[Path]:
        """Write ``result`` (its image and, where it has one, its G-buffer) and the
        sidecar; returns the files written (unchanged ones are left alone)."""
        image = np.ascontiguousarray(result.image[..., :3], dtype=np.uint8)
        h, w = image.shape[:2]
        meta = {
            "format": "gpu-shading-baseline/1",
            # The id without its folders: pytest's ids depend on the rootdir.
            "test": f"{Path(test.split('::', 1)[0]).name}::{default_name(test)}",
            "size": [w, h],
            "environment": {k: env.get(k) for k in ENVIRONMENT_FIELDS},
            "recorded_on": {"cpu": cpu_model()},
            "image_sha256": _pixel_hash(image),
        }
        if scene is not None:
            source = str(scene.source)
            if os.path.isabs(source):  # a file: relative, so the sidecar can move
                source = Path(os.path.relpath(source, self.image.parent)).as_posix()
            meta["scene"] = {
                "source": source,
                "shading": str(scene.shading.mode),
                "interpolation": str(scene.shading.interpolation),
            }
        written = []
        if _write_if_changed(self.image, png_bytes(image)):
            written.append(self.image)
        text = json.dumps(meta, indent=1, sort_keys=True) + "\n"
        if _write_if_changed(self.sidecar, text.encode("utf-8")):
            written.append(self.sidecar)
        g = result.gbuffer
        if g is not None:
            buf = io.BytesIO()
            with zipfile.ZipFile(buf, "w") as z:
                z.writestr(_zip_entry("coverage.npy"), _npy_bytes(g.coverage))
                tid = np.asarray(g.triangle_id, dtype=np.int32)
                z.writestr(_zip_entry("triangle_id.npy"), _npy_bytes(tid))
            if _write_if_changed(self.gbuffer, buf.getvalue()):
                written.append(self.gbuffer)
        elif self.gbuffer.is_file():
            self.gbuffer.unlink()  # a stale one would describe another render
        return written


def baseline_for(test_file: str | Path, name: str) -> Baseline:
    """The baseline of image ``name`` of a test in ``test_file``:
    ``<test folder>/baseline/<module>/<safe_name(name)>.png``."""
    test_file = Path(test_file)
    folder = test_file.parent / "baseline" / test_file.stem
    return Baseline(folder / f"{safe_name(name)}.png")


# -------------------------------------------------------------------- comparisons


@dataclass(frozen=True)
class WorstPixel:
    """The pixel with the largest difference: ``x`` (column), ``y`` (row), the
    difference ``levels`` and both values (``got``: the render, ``want``: what it is
    compared with), as 8-bit levels of the comparison's space."""

    x: int
    y: int
    levels: int
    got: tuple[int, int, int]
    want: tuple[int, int, int]

    def describe(self, want_label: str) -> str:
        return (
            f"worst pixel (x={self.x}, y={self.y}): {_levels_text(self.levels)} off, "
            f"render {self.got}, {want_label} {self.want}"
        )


def worst_pixel(
    report: CompareReport, got: np.ndarray, want: np.ndarray
) -> WorstPixel | None:
    """The compared pixel that differs most (the first in row-major order among
    equals); ``got``, ``want``: int [H, W, 3] levels in the report's space. None when
    nothing differs."""
    if report.max_abs == 0:
        return None
    flat = int(np.argmax(report.diff))
    y, x = divmod(flat, report.shape[1])
    return WorstPixel(
        x=int(x),
        y=int(y),
        levels=int(report.diff[y, x]),
        got=tuple(int(v) for v in got[y, x, :3]),
        want=tuple(int(v) for v in want[y, x, :3]),
    )


@dataclass(frozen=True)
class GBufferDifference:
    """Coverage and triangle ids of two renders, where both have them.
    only_got / only_want: bool [H, W], covered by one only; triangles: bool [H, W],
    covered by both with different ids (None where ids are missing); on_edge: bool
    [H, W] knife-edge pixels (oracle comparisons) or None."""

    only_got: np.ndarray
    only_want: np.ndarray
    triangles: np.ndarray | None
    on_edge: np.ndarray | None = None

    def summary(self) -> str:
        text = (
            f"coverage: {int(self.only_got.sum() + self.only_want.sum())} pixels "
            "covered in one image only"
        )
        if self.triangles is not None:
            text += f", triangle id: {int(self.triangles.sum())} pixels differ"
        return text

    @property
    def any(self) -> bool:
        t = self.triangles is not None and bool(self.triangles.any())
        return bool(self.only_got.any() or self.only_want.any() or t)


def gbuffer_difference(
    got_cov, got_tid, want_cov, want_tid, on_edge=None
) -> GBufferDifference:
    """:class:`GBufferDifference` of two coverages (bool [H, W]) and triangle ids
    (int [H, W], -1 empty; a pipeline render without ``primitive-index`` has -1
    everywhere, and then ids are not compared)."""
    both = got_cov & want_cov
    tri = None
    if compare.ids_comparable(got_cov, got_tid, want_cov, want_tid):
        tri = both & (got_tid != want_tid)
    return GBufferDifference(got_cov & ~want_cov, want_cov & ~got_cov, tri, on_edge)


@dataclass
class ImageComparison:
    """One image of a test, compared: what the ``gpu_shading_image`` fixture returns.

    ``kind``: ``"baseline"`` or ``"oracle"``; ``status``: ``passed``, ``failed``
    (pixels or size), ``mismatch`` (the images differ and so does the environment),
    ``missing`` (no baseline), ``generated`` or ``updated`` (a baseline written);
    ``result``: the render; ``expected``: the baseline image (uint8 [H, W, 3]) or the
    oracle's :class:`~gpu_shading.frame.RenderResult`; ``report``: the
    :class:`~gpu_shading.compare.CompareReport` (None where the sizes differ or
    nothing was compared); ``message``: why it failed ("" when it passed).
    """

    test: str
    name: str
    kind: str
    status: str
    result: RenderResult
    tolerance: Tolerance
    expected: np.ndarray | RenderResult | None = None
    report: CompareReport | None = None
    baseline: Baseline | None = None
    message: str = ""
    worst: WorstPixel | None = None
    env_differences: list[str] = field(default_factory=list)
    gbuffer: GBufferDifference | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return self.status in ("passed", "generated", "updated")

    @property
    def backend(self) -> str:
        return self.result.backend


def _levels(image: np.ndarray) -> np.ndarray:
    return np.asarray(image[..., :3], dtype=np.int16)


def compare_with_baseline(
    test: str,
    name: str,
    result: RenderResult,
    baseline: Baseline,
    tolerance: Tolerance,
    here: dict,
) -> ImageComparison:
    """Compare ``result.image`` with the stored ``baseline`` in the output image's
    levels (every pixel). The environment decides only how a failure is named: a
    difference beyond ``tolerance`` where the sidecar's environment differs from
    ``here`` is a ``mismatch``, not a pixel failure; within tolerance it passes."""
    c = ImageComparison(test, name, "baseline", "passed", result, tolerance)
    c.baseline = baseline
    if not baseline.exists():
        c.status = "missing"
        c.message = f"{name}: no baseline {baseline.image}"
        return c
    stored = baseline.load()
    c.expected = stored.image
    c.notes.extend(stored.notes)
    if stored.meta is not None:
        c.env_differences = environment_differences(stored.meta["environment"], here)
    got = np.ascontiguousarray(result.image[..., :3])
    if got.shape != stored.image.shape:
        (h, w), (bh, bw) = got.shape[:2], stored.image.shape[:2]
        c.status = "failed"
        c.message = f"{name}: the render is {w}x{h}, the baseline {bw}x{bh}"
        return c
    c.report = compare.compare_images(got, stored.image, space="image")
    g = result.gbuffer
    if g is not None and stored.coverage is not None:
        c.gbuffer = gbuffer_difference(
            g.coverage, g.triangle_id, stored.coverage, stored.triangle_id
        )
    problems = tolerance.problems(c.report, "levels")
    if not problems:
        return c
    c.worst = worst_pixel(c.report, _levels(got), _levels(stored.image))
    details = "; ".join(problems)
    if c.worst is not None:
        details += "; " + c.worst.describe("baseline")
    if c.gbuffer is not None and c.gbuffer.any:
        details += "; " + c.gbuffer.summary()
    if c.env_differences:
        c.status = "mismatch"
        c.message = (
            f"{name}: environment mismatch: the baseline was rendered elsewhere "
            f"({'; '.join(c.env_differences)}) and the images differ: {details}"
        )
    else:
        c.status = "failed"
        c.message = f"{name}: {details}"
    return c


def compare_with_oracle(
    test: str,
    name: str,
    result: RenderResult,
    oracle: RenderResult,
    edge_mask: np.ndarray,
    tolerance: Tolerance,
) -> ImageComparison:
    """Compare a render (with ``linear`` and ``gbuffer``) with the oracle's render of
    the same scene, the way the project checks its backends: shading in linear8
    levels on the pixels both cover with the same triangle, within ``tolerance``;
    coverage and triangle-id mismatches only on the knife-edge pixels ``edge_mask``
    (bool [H, W], :func:`gpu_shading.compare.oracle_edge_mask`)."""
    c = ImageComparison(test, name, "oracle", "passed", result, tolerance)
    c.expected = oracle
    report = compare.compare_images(result, oracle, edge_mask=edge_mask)
    c.report = report
    ga, gb = result.gbuffer, oracle.gbuffer
    c.gbuffer = gbuffer_difference(
        ga.coverage, ga.triangle_id, gb.coverage, gb.triangle_id, edge_mask
    )
    problems = tolerance.problems(report, "linear8 levels")
    if report.coverage_mismatch_off_edge:
        problems.append(
            f"{report.coverage_mismatch_off_edge} pixels covered in one image only, "
            "off the knife edges"
        )
    if report.triangle_mismatch_off_edge:
        problems.append(
            f"{report.triangle_mismatch_off_edge} pixels with another triangle, off "
            "the knife edges"
        )
    if not problems:
        return c
    c.worst = worst_pixel(
        report,
        color.quantize(result.linear).astype(np.int16),
        color.quantize(oracle.linear).astype(np.int16),
    )
    details = "; ".join(problems)
    if c.worst is not None:
        details += "; " + c.worst.describe("oracle")
    c.status = "failed"
    c.message = f"{name}: against the oracle ({result.backend}): {details}"
    return c


# ------------------------------------------------------------------------ the report

#: Grey levels per level of difference in a difference image: one level shows.
DIFF_GAIN = 32
#: Difference and coverage images are magnified to at least this many pixels across.
MAGNIFIED_PX = 256


def _magnify(img: np.ndarray) -> np.ndarray:
    k = max(1, MAGNIFIED_PX // max(img.shape[:2]))
    return np.kron(img, np.ones((k, k, 1), np.uint8)) if k > 1 else img


def difference_picture(report: CompareReport, tolerance: Tolerance) -> np.ndarray:
    """uint8 [kH, kW, 3], magnified: each pixel's largest channel difference times
    :data:`DIFF_GAIN` (one level shows, eight saturate), grey where it is within
    ``tolerance.atol`` and red where it is over (at least dark red, so that a one-level
    failure shows); pixels not compared in blue
    (:func:`gpu_shading.compare.difference_image`)."""
    img = compare.difference_image(report, DIFF_GAIN)
    over = report.diff > tolerance.atol
    red = np.maximum(img[..., 0], 96)
    img[over] = np.stack([red, red // 5, red // 5], axis=-1)[over]
    return _magnify(img)


def coverage_picture(d: GBufferDifference) -> np.ndarray:
    """uint8 [kH, kW, 3]: covered by the render only in red, by the other image only
    in green, by both with different triangle ids in yellow; knife-edge pixels at half
    brightness; magnified."""
    img = np.zeros((*d.only_got.shape, 3), np.uint8)
    img[d.only_got] = (255, 60, 60)
    img[d.only_want] = (60, 255, 60)
    if d.triangles is not None:
        img[d.triangles] = (255, 220, 0)
    if d.on_edge is not None:
        img[d.on_edge] //= 2
    return _magnify(img)


#: Statuses in the order the summary counts them.
STATUSES = ("failed", "mismatch", "missing", "updated", "generated", "passed")


@dataclass
class ReportEntry:
    """What the summary keeps of an :class:`ImageComparison` (no arrays)."""

    test: str
    name: str
    kind: str
    status: str
    backend: str
    tolerance: str
    message: str
    size: tuple[int, int]
    baseline: str | None
    images: dict[str, str]
    stats: str
    env_differences: list[str]
    notes: list[str]
    outcome: str | None = None

    def as_dict(self) -> dict:
        return dict(self.__dict__)


class ReportFolder:
    """The report of a run: ``images/<entry>/*.png`` per comparison, ``index.html``
    (the summary) and ``report.json`` (the same, and the files written, so that the
    next run removes exactly those and nothing else in the folder)."""

    def __init__(self, path: str | Path, root: str | Path | None = None):
        self.path = Path(path)
        #: Baseline paths are shown relative to this folder (the rootdir) below it.
        self.root = None if root is None else Path(root)
        self.entries: list[ReportEntry] = []
        self.files: list[str] = []
        self._started = False
        self._folders: set[str] = set()

    @property
    def index(self) -> Path:
        return self.path / "index.html"

    def _start(self) -> None:
        """Remove what the previous run listed in its ``report.json`` (only that: the
        folder may be shared), then empty folders it leaves."""
        self._started = True
        root = self.path.resolve()
        try:
            old = json.loads((root / "report.json").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            old = None
        if isinstance(old, dict) and old.get("format") == "gpu-shading-report/1":
            dirs = set()
            for rel in [*old.get("files", []), "index.html", "report.json"]:
                p = (root / str(rel)).resolve()
                if p == root or not p.is_relative_to(root):
                    continue  # an edited listing must not reach outside
                if p.is_file():
                    p.unlink()
                dirs.update(
                    q for q in p.parents if q != root and q.is_relative_to(root)
                )
            for d in sorted(dirs, key=lambda q: len(q.parts), reverse=True):
                if d.is_dir() and not any(d.iterdir()):
                    d.rmdir()
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ImageTestError(
                f"report folder {self.path}: cannot be created ({exc.strerror or exc})"
            ) from None

    def _folder_for(self, c: ImageComparison) -> Path:
        """``images/<test>/<name>/``, made unique within the run (two ids may
        come out as the same safe name)."""
        key = safe_name(c.test, 100)
        if not is_default_name(c.test, c.name):
            key += "/" + safe_name(c.name, 100)
        k, n = key, 2
        while k in self._folders:
            k, n = f"{key}-{n}", n + 1
        self._folders.add(k)
        return self.path / "images" / k

    def _png(self, folder: Path, name: str, image: np.ndarray) -> str:
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(png_bytes(np.ascontiguousarray(image, dtype=np.uint8)))
        rel = path.relative_to(self.path).as_posix()
        self.files.append(rel)
        return rel

    def add(self, c: ImageComparison) -> ReportEntry:
        """Write ``c``'s images (the render always; on failure the other image, the
        difference and the coverage pictures) and keep its entry."""
        if not self._started:
            self._start()
        folder = self._folder_for(c)
        images = {"render": self._png(folder, "result.png", c.result.image[..., :3])}
        other = "baseline" if c.kind == "baseline" else "oracle"
        if not c.passed and c.expected is not None:
            exp = (
                c.expected.image if isinstance(c.expected, RenderResult) else c.expected
            )
            images[other] = self._png(folder, f"{other}.png", exp[..., :3])
            if c.report is not None:
                images["difference"] = self._png(
                    folder, "diff.png", difference_picture(c.report, c.tolerance)
                )
            if c.gbuffer is not None and c.gbuffer.any:
                images["coverage"] = self._png(
                    folder, "coverage.png", coverage_picture(c.gbuffer)
                )
        h, w = c.result.image.shape[:2]
        stats = ""
        if c.report is not None:
            r = c.report
            stats = (
                f"max {_levels_text(r.max_abs)} ({r.space}), "
                f"{_percent(r.fraction_over(c.tolerance.atol))} over {c.tolerance.atol}"
            )
            if c.gbuffer is not None and c.gbuffer.any:
                stats += "; " + c.gbuffer.summary()
        entry = ReportEntry(
            test=c.test,
            name=c.name,
            kind=c.kind,
            status=c.status,
            backend=c.backend,
            tolerance=c.tolerance.describe(),
            message=c.message,
            size=(w, h),
            baseline=None if c.baseline is None else self._shown(c.baseline.image),
            images=images,
            stats=stats,
            env_differences=list(c.env_differences),
            notes=list(c.notes),
        )
        self.entries.append(entry)
        return entry

    def _shown(self, path: Path) -> str:
        if self.root is not None:
            try:
                return path.resolve().relative_to(self.root.resolve()).as_posix()
            except ValueError:
                pass
        return str(path)

    def folder_of(self, entry: ReportEntry) -> Path:
        """The folder holding ``entry``'s images."""
        return self.path / Path(entry.images["render"]).parent

    def counts(self) -> dict[str, int]:
        out = {s: 0 for s in STATUSES}
        for e in self.entries:
            out[e.status] = out.get(e.status, 0) + 1
        return {s: n for s, n in out.items() if n}

    def write_summary(self, header: Iterable[tuple[str, str]] = ()) -> Path:
        """Write ``index.html`` and ``report.json``; returns the HTML's path."""
        if not self._started:
            self._start()
        header = list(header)
        listing = {
            "format": "gpu-shading-report/1",
            "header": dict(header),
            "counts": self.counts(),
            "entries": [e.as_dict() for e in self.entries],
            "files": sorted(set(self.files)),
        }
        (self.path / "report.json").write_text(
            json.dumps(listing, indent=1) + "\n", encoding="utf-8"
        )
        self.index.write_text(render_html(self.entries, header), encoding="utf-8")
        return self.index


_CSS = """
body { font: 14px/1.4 system-ui, sans-serif; margin: 1.5em; color: #222; }
h1 { font-size: 1.4em; } h2 { font-size: 1.15em; margin-top: 1.5em; }
table.env td { padding: 0 1em 0 0; vertical-align: top; }
section { border-top: 1px solid #ccc; padding: 0.6em 0; }
.badge { display: inline-block; padding: 0 0.5em; border-radius: 3px; color: #fff;
  font-size: 0.85em; margin-right: 0.5em; }
.failed .badge, .mismatch .badge, .missing .badge { background: #c0392b; }
.passed .badge { background: #27ae60; } .generated .badge, .updated .badge
{ background: #2c7fb8; }
pre { white-space: pre-wrap; background: #f6f6f6; padding: 0.5em; }
figure { display: inline-block; margin: 0 0.8em 0.5em 0; text-align: center; }
img { image-rendering: pixelated; border: 1px solid #ddd; }
small { color: #666; }
"""


def render_html(entries: list[ReportEntry], header: list[tuple[str, str]]) -> str:
    """The static summary: the run's header, the failures first as links, then every
    comparison with its images (paths relative to the report folder)."""
    esc = html.escape
    counts: dict[str, int] = {}
    for e in entries:
        counts[e.status] = counts.get(e.status, 0) + 1
    count_text = ", ".join(f"{counts[s]} {s}" for s in STATUSES if s in counts)
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        "<title>gpu-shading image tests</title>",
        f"<style>{_CSS}</style></head><body>",
        "<h1>gpu-shading image tests</h1>",
        f"<p>{len(entries)} images compared: {esc(count_text or 'none')}</p>",
        '<table class="env">',
    ]
    for key, value in header:
        out.append(f"<tr><td>{esc(key)}</td><td>{esc(value)}</td></tr>")
    out.append("</table>")
    bad = [(i, e) for i, e in enumerate(entries) if e.status in STATUSES[:3]]
    if bad:
        out.append("<h2>Failures</h2><ul>")
        for i, e in bad:
            first = e.message.splitlines()[0] if e.message else e.status
            named = "" if is_default_name(e.test, e.name) else f" &mdash; {esc(e.name)}"
            out.append(
                f'<li><a href="#e{i}">{esc(e.test)}{named}</a>: {esc(first)}</li>'
            )
        out.append("</ul>")
    out.append("<h2>Every comparison</h2>")
    for i, e in enumerate(entries):
        outcome = f" <small>(test {esc(e.outcome)})</small>" if e.outcome else ""
        against = "the oracle" if e.kind == "oracle" else esc(e.baseline or "?")
        out.append(f'<section id="e{i}" class="{esc(e.status)}">')
        named = "" if is_default_name(e.test, e.name) else f" &mdash; {esc(e.name)}"
        out.append(
            f'<h3><span class="badge">{esc(e.status)}</span>{esc(e.test)}{named}'
            f"{outcome}</h3>"
        )
        w, h = e.size
        out.append(
            f"<p><small>backend {esc(e.backend)} &middot; {w}x{h} &middot; tolerance: "
            f"{esc(e.tolerance)} &middot; against {against}"
            + (f" &middot; {esc(e.stats)}" if e.stats else "")
            + "</small></p>"
        )
        if e.message:
            out.append(f"<pre>{esc(e.message)}</pre>")
        for note in [*e.env_differences, *e.notes]:
            out.append(f"<p><small>{esc(note)}</small></p>")
        for label, rel in e.images.items():
            # Small renders are shown at least 192 px wide, pixels kept square.
            shown = "" if label in ("difference", "coverage") else max(w, 192)
            width = f' width="{shown}"' if shown else ""
            out.append(
                f'<figure><a href="{esc(rel)}"><img src="{esc(rel)}"{width} '
                f'alt="{esc(label)}"></a><figcaption><small>{esc(label)}</small>'
                "</figcaption></figure>"
            )
        out.append("</section>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"


__all__ = [
    "BASELINE_TOLERANCES",
    "ENVIRONMENT_FIELDS",
    "ORACLE_EDGE_DISTANCE_PX",
    "ORACLE_TOLERANCES",
    "Baseline",
    "GBufferDifference",
    "ImageComparison",
    "ImageTestError",
    "ReportEntry",
    "ReportFolder",
    "StoredBaseline",
    "Tolerance",
    "WorstPixel",
    "baseline_for",
    "compare_with_baseline",
    "compare_with_oracle",
    "cpu_model",
    "default_name",
    "environment",
    "environment_differences",
    "gbuffer_difference",
    "is_default_name",
    "safe_name",
    "tolerance_for",
    "worst_pixel",
]
