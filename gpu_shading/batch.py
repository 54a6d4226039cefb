"""Collections: many mesh and scene files rendered in one go, resumably, on this
machine's cores or on a Dask cluster.

``gpu-shading batch INPUT... -o DIR`` (or :func:`run` in Python). Inputs are mesh
files, scene files, folders (searched recursively), globs, or manifests (``.jsonl``
or ``.csv``: a ``path`` and per-item overrides ``size``, ``shading``, ``compare``,
``views``, ``backend``). A mesh file gets its default scene (framing, the default
rig, the file's own materials); a scene file is rendered as it says.

How it runs:

* **Workers.** ``workers`` processes (default: the cores), each with one kept
  :class:`~gpu_shading.Renderer` -- device, pipelines and buffers live across items.
  The pool is pebble's ``ProcessPool``: an item that runs past ``timeout`` seconds,
  or crashes its process (a segfault in a driver), costs that worker, which is
  replaced; the batch goes on. Each worker gets its share of llvmpipe's threads
  (``LP_NUM_THREADS``), so two workers on two cores do not oversubscribe them.
* **Dask.** With a ``distributed.Client`` (``--scheduler tcp://HOST:PORT``) the same
  items run on the cluster's workers, one renderer per worker (a worker plugin); a
  timeout there ends the worker process (its nanny starts a new one) and the item is
  logged as timed out; an item that kills its worker is logged as crashed once the
  scheduler gives up on it (``distributed.scheduler.allowed-failures``).
* **The log.** ``DIR/batch.jsonl``: one line per item as it finishes (input,
  outputs, status, error, warnings, triangles, seconds, worker, run), appended and
  flushed, so an interrupted batch loses nothing. ``resume`` skips every item whose
  latest line says ``ok`` and whose outputs exist.
* **Something to look at.** ``DIR/contact_sheet.png`` (a grid of thumbnails with
  their names; failed items in red) and ``DIR/index.html`` (every item's images,
  status and error; no external resources, usable offline).

Outputs: ``DIR/NAME.png``, or ``DIR/NAME_v000.png``... with ``views`` > 1 (evenly
spaced turntable views); ``compare`` puts the shading modes side by side in each.
``NAME`` is the input's path relative to the folder or glob it came from, without its
suffix.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import glob
import html
import json
import os
import time
import uuid
import warnings
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import animate
from .api import AUTO, Renderer, effective_scene
from .errors import SceneError, one_line, short_repr
from .framing import MESH_SUFFIXES
from .mesh import scene_triangles
from .options import parse_size
from .png import write_png
from .shading import SHADING_MODES

#: What a batch reads: mesh files and scene files.
SUFFIXES = (*MESH_SUFFIXES, ".toml")
#: Manifest files: one item per line (JSONL) or row (CSV).
MANIFEST_SUFFIXES = (".jsonl", ".csv")
#: Thumbnail size when an item says none (width, height).
DEFAULT_SIZE = (256, 256)
#: Item fields a manifest may set, besides ``path``.
OVERRIDES = ("size", "shading", "compare", "views", "backend", "name")
LOG_NAME = "batch.jsonl"
STATUSES = ("ok", "failed", "timeout", "crashed")


@dataclass(frozen=True)
class Item:
    """One input to render: ``path`` (absolute), ``name`` (the outputs' stem,
    ``/``-separated, unique in a batch), and its overrides (None: the batch's)."""

    path: str
    name: str
    size: tuple[int, int] | None = None
    shading: str | None = None
    compare: tuple[str, ...] | None = None
    views: int = 1
    backend: str | None = None

    def outputs(self, out_dir: str | Path) -> list[Path]:
        """The PNG files this item writes in ``out_dir``."""
        out = Path(out_dir)
        if self.views == 1:
            return [out / f"{self.name}.png"]
        return [out / f"{self.name}_v{k:03d}.png" for k in range(self.views)]


@dataclass
class Result:
    """What became of one item: ``status`` is ``ok``, ``failed`` (``error`` says
    why, one line), ``timeout`` or ``crashed``; ``outputs`` the files written
    (relative to the batch's folder); ``warnings`` what the render warned about."""

    name: str
    input: str
    status: str
    outputs: list[str] = field(default_factory=list)
    error: str | None = None
    warnings: list[str] = field(default_factory=list)
    triangles: int | None = None
    seconds: float = 0.0
    worker: str = ""
    run: str = ""

    def to_json(self) -> str:
        return json.dumps(dataclasses.asdict(self), ensure_ascii=False)


# ------------------------------------------------------------------- the items


def _check_item(item: Item, where: str) -> Item:
    """An item's overrides checked (clear errors naming ``where``)."""
    if item.shading is not None and item.shading not in SHADING_MODES:
        raise SceneError(
            f"{where}: shading = {item.shading!r}: must be one of "
            f"{', '.join(SHADING_MODES)}"
        )
    if (
        isinstance(item.views, bool)
        or not isinstance(item.views, int)
        or not (1 <= item.views <= 360)
    ):
        raise SceneError(f"{where}: views = {item.views!r}: a whole number in [1, 360]")
    if item.backend is not None and item.backend != AUTO:
        from .api import BACKENDS

        if item.backend not in BACKENDS:
            raise SceneError(
                f"{where}: backend = {item.backend!r}: must be one of "
                f"{', '.join([AUTO, *BACKENDS])}"
            )
    return item


def _manifest_items(path: Path) -> list[tuple[str, dict]]:
    """(path, overrides) of each line of a JSONL manifest or row of a CSV one;
    relative paths are relative to the manifest."""
    rows = []
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(
            f"{path}: cannot read the manifest ({one_line(exc)})"
        ) from None
    if path.suffix.lower() == ".jsonl":
        for n, line in enumerate(text.splitlines(), 1):
            if not line.strip():
                continue
            try:
                row = json.loads(line)
            except json.JSONDecodeError as exc:
                raise SceneError(f"{path}: line {n}: not JSON ({exc.msg})") from None
            if not isinstance(row, dict) or not isinstance(row.get("path"), str):
                raise SceneError(f"{path}: line {n}: needs an object with a 'path'")
            rows.append((n, row))
    else:
        reader = csv.DictReader(text.splitlines())
        if not reader.fieldnames or "path" not in reader.fieldnames:
            raise SceneError(f"{path}: a CSV manifest needs a 'path' column")
        for n, row in enumerate(reader, 2):
            rows.append((n, {k: v for k, v in row.items() if v not in (None, "")}))
    out = []
    for n, row in rows:
        unknown = sorted(set(row) - {"path", *OVERRIDES})
        if unknown:
            raise SceneError(
                f"{path}: line {n}: unknown key {unknown[0]!r} (known: path, "
                f"{', '.join(OVERRIDES)})"
            )
        over = {}
        where = f"{path}: line {n}"
        if "size" in row:
            v = row["size"]
            try:
                over["size"] = (
                    parse_size(v) if isinstance(v, str) else (int(v[0]), int(v[1]))
                )
            except (ValueError, TypeError, IndexError, argparse.ArgumentTypeError):
                raise SceneError(f"{where}: size = {v!r}: must be WxH") from None
        if "shading" in row:
            over["shading"] = str(row["shading"])
        if "compare" in row:
            over["compare"] = animate.parse_modes(row["compare"])
        if "views" in row:
            try:
                over["views"] = int(row["views"])
            except (TypeError, ValueError):
                raise SceneError(
                    f"{where}: views = {row['views']!r}: a number"
                ) from None
        if "backend" in row:
            over["backend"] = str(row["backend"])
        if "name" in row:
            over["name"] = str(row["name"])
        p = Path(row["path"])
        out.append((str(p if p.is_absolute() else path.parent / p), over, where))
    return out


def _stem(path: Path, base: Path | None) -> str:
    """The output name of ``path``: relative to ``base`` (its folder or glob root)
    when inside it, without the suffix, ``/``-separated."""
    rel = path
    if base is not None:
        try:
            rel = path.resolve().relative_to(base.resolve())
        except ValueError:
            rel = Path(path.name)
    else:
        rel = Path(path.name)
    return rel.with_suffix("").as_posix()


def collect(
    inputs: Iterable[str | os.PathLike],
    *,
    size: tuple[int, int] | None = None,
    shading: str | None = None,
    compare: str | Iterable[str] | None = None,
    views: int = 1,
    backend: str | None = None,
) -> list[Item]:
    """The items of ``inputs`` (files, folders, globs, manifests), in order, each
    with the given defaults unless its manifest line overrides them; duplicates
    dropped, names made unique (``name``, ``name-2``, ...). A path that names
    nothing is an error naming it; a folder without mesh or scene files too."""
    modes = animate.parse_modes(compare)
    found: list[tuple[str, str, dict, str]] = []  # (path, name, overrides, where)
    for raw in inputs:
        text = os.fspath(raw)
        p = Path(text)
        if any(c in text for c in "*?["):
            root = Path(text.split("*")[0].split("?")[0].split("[")[0])
            base = root if root.is_dir() else root.parent
            matches = sorted(glob.glob(text, recursive=True))
            files = [Path(m) for m in matches if Path(m).suffix.lower() in SUFFIXES
                     and Path(m).is_file()]  # fmt: skip
            if not files:
                raise SceneError(f"{text}: the pattern matches no mesh or scene file")
            found += [(str(f.resolve()), _stem(f, base), {}, text) for f in files]
        elif p.is_dir():
            files = sorted(f for f in p.rglob("*") if f.suffix.lower() in SUFFIXES
                           and f.is_file())  # fmt: skip
            if not files:
                raise SceneError(
                    f"{text}: a folder without mesh or scene files "
                    f"({', '.join(SUFFIXES)})"
                )
            found += [(str(f.resolve()), _stem(f, p), {}, text) for f in files]
        elif p.suffix.lower() in MANIFEST_SUFFIXES:
            if not p.is_file():
                raise SceneError(f"{text}: no such manifest")
            for path, over, where in _manifest_items(p):
                name = over.pop("name", None) or _stem(Path(path), p.parent)
                found.append((str(Path(path).resolve()), name, over, where))
        elif p.exists():
            found.append((str(p.resolve()), _stem(p, None), {}, text))
        else:
            raise SceneError(
                f"{short_repr(text, 200)}: no such file, folder or pattern"
            )
    items, seen, names = [], set(), set()
    for path, name, over, where in found:
        key = (path, tuple(sorted(over.items())))
        if key in seen:
            continue
        seen.add(key)
        unique, k = name, 2
        while unique in names:
            unique, k = f"{name}-{k}", k + 1
        names.add(unique)
        item = Item(
            path=path,
            name=unique,
            size=over.get("size", size),
            shading=over.get("shading", shading),
            compare=over.get("compare", modes),
            views=over.get("views", views),
            backend=over.get("backend", backend),
        )
        items.append(_check_item(item, where))
    return items


def shard(items: list[Item], index: int, count: int) -> list[Item]:
    """The ``index``-th of ``count`` shards (0-based; items by name, every
    ``count``-th from ``index``): disjoint, together all of them."""
    if not (isinstance(count, int) and count >= 1 and 0 <= index < count):
        raise SceneError(f"shard = {index}/{count}: needs 0 <= I < N")
    return sorted(items, key=lambda it: it.name)[index::count]


def parse_shard(text: str) -> tuple[int, int]:
    """``"I/N"`` -> (I, N)."""
    try:
        i, n = (int(x) for x in text.split("/"))
    except ValueError:
        raise SceneError(f"--shard {text!r}: write I/N (0 <= I < N)") from None
    shard([], i, n)  # checks the range
    return i, n


# -------------------------------------------------------------- one item, rendered


def render_item(renderer: Renderer, item: Item, out_dir: str | Path) -> Result:
    """Render ``item`` with ``renderer`` and write its PNGs into ``out_dir``. Never
    raises for bad input: a file that cannot be loaded or rendered is a ``failed``
    result naming the cause."""
    t0 = time.perf_counter()
    out = Path(out_dir)
    res = Result(name=item.name, input=item.path, status="ok", worker=str(os.getpid()))
    caught: list[warnings.WarningMessage] = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            scene = effective_scene(item.path, item.shading, item.size or DEFAULT_SIZE)
            res.triangles = scene_triangles(scene)
            if item.views == 1 and item.compare is None:
                frames = renderer.render(scene).image[None]
            else:
                frames = animate.turntable(
                    scene, item.views, modes=item.compare, renderer=renderer
                )
        for path, frame in zip(item.outputs(out), frames, strict=True):
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(path.name + ".part")
            write_png(tmp, frame[..., :3])
            os.replace(tmp, path)  # a finished file or none: resume trusts them
            res.outputs.append(path.relative_to(out).as_posix())
    except Exception as exc:  # noqa: BLE001 (every cause becomes the item's error)
        res.status = "failed"
        res.error = f"{type(exc).__name__}: {one_line(exc, 500)}"
    res.warnings = [one_line(w.message, 300) for w in caught if w.category]
    res.seconds = time.perf_counter() - t0
    return res


# ----------------------------------------------------------------- local workers

_RENDERER: Renderer | None = None


def _init_worker(backend: str, threads: int | None) -> None:
    """A worker process's set-up: its share of llvmpipe's threads, then its one
    renderer (device, pipelines and buffers kept for every item it renders)."""
    global _RENDERER
    if threads:
        os.environ.setdefault("LP_NUM_THREADS", str(threads))
    warnings.simplefilter("ignore")  # each item records its own
    _RENDERER = Renderer(backend)


def worker_renderer() -> Renderer | None:
    """This worker's kept renderer -- a local worker process's, or a Dask
    worker's -- or None outside a batch worker."""
    if _RENDERER is not None:
        return _RENDERER
    try:
        from distributed import get_worker

        return getattr(get_worker(), "gpu_shading_renderer", None)
    except (ImportError, ValueError):  # no dask, or not on a worker
        return None


def _work(item: Item, out_dir: str) -> Result:
    renderer = _RENDERER
    if item.backend not in (None, renderer.requested, renderer.backend):
        renderer = Renderer(item.backend)
    return render_item(renderer, item, out_dir)


def _local(items, out_dir, backend, workers, timeout, work) -> Iterator[Result]:
    import multiprocessing

    from pebble import ProcessExpired, ProcessPool

    cores = os.cpu_count() or 1
    threads = max(1, cores // workers) if "LP_NUM_THREADS" not in os.environ else None
    # spawn: a fresh interpreter per worker (a forked wgpu device is not usable).
    ctx = multiprocessing.get_context("spawn")
    with ProcessPool(
        max_workers=workers,
        initializer=_init_worker,
        initargs=(backend, threads),
        context=ctx,
    ) as pool:
        futures = {
            pool.schedule(work, args=(item, str(out_dir)), timeout=timeout): item
            for item in items
        }
        pending = set(futures)
        import concurrent.futures as cf

        while pending:
            done, pending = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
            for fut in done:
                item = futures[fut]
                try:
                    yield fut.result()
                except TimeoutError:
                    yield Result(
                        item.name, item.path, "timeout",
                        error=f"ran past the timeout of {timeout:g} s; its worker "
                        "was replaced",
                        seconds=float(timeout or 0),
                    )  # fmt: skip
                except ProcessExpired as exc:
                    yield Result(
                        item.name, item.path, "crashed",
                        error=f"its worker process died (exit code {exc.exitcode}); "
                        "the worker was replaced",
                    )  # fmt: skip
                except Exception as exc:  # noqa: BLE001 (the worker's own start)
                    yield Result(
                        item.name, item.path, "failed",
                        error=f"{type(exc).__name__}: {one_line(exc, 500)}",
                    )  # fmt: skip


# --------------------------------------------------------------------------- Dask


#: The name the renderer's Dask worker plugin is registered under.
PLUGIN_NAME = "gpu-shading-renderer"


def renderer_plugin(backend: str = AUTO):
    """A Dask worker plugin (a ``distributed.WorkerPlugin``) that gives each worker
    one kept renderer when it starts. Made here, not at import: importing
    distributed costs every local worker process a second it does not need."""
    from distributed import WorkerPlugin

    class RendererPlugin(WorkerPlugin):
        name = PLUGIN_NAME

        def __init__(self, backend: str):
            self.backend = backend

        def setup(self, worker) -> None:
            warnings.simplefilter("ignore")
            worker.gpu_shading_renderer = Renderer(self.backend)

        def teardown(self, worker) -> None:
            worker.gpu_shading_renderer = None

    return RendererPlugin(backend)


def _dask_work(item: Item, out_dir: str, timeout: float | None, work=None) -> Result:
    """Render ``item`` on this Dask worker's renderer (or run ``work``); past
    ``timeout`` the worker process ends (its nanny starts a new one), after leaving
    a note the batch reads."""
    import threading

    renderer = worker_renderer()
    if item.backend not in (None, renderer.requested, renderer.backend):
        renderer = Renderer(item.backend)
    watchdog = None
    if timeout:
        note = Path(out_dir) / ".timeouts" / item.name

        def expire():
            note.parent.mkdir(parents=True, exist_ok=True)
            note.write_text(str(timeout))
            os._exit(70)

        watchdog = threading.Timer(timeout, expire)
        watchdog.daemon = True
        watchdog.start()
    try:
        if work is not None:
            return work(item, out_dir)
        return render_item(renderer, item, out_dir)
    finally:
        if watchdog is not None:
            watchdog.cancel()


def _dask(items, out_dir, backend, client, timeout, work) -> Iterator[Result]:
    from distributed import as_completed

    client.register_plugin(renderer_plugin(backend), name=PLUGIN_NAME)
    futures = client.map(
        _dask_work,
        items,
        out_dir=str(out_dir),
        timeout=timeout,
        work=work,
        pure=False,
        key=[f"gpu-shading-{uuid.uuid4().hex}" for _ in items],
    )
    by_key = {f.key: item for f, item in zip(futures, items, strict=True)}
    for fut in as_completed(futures):
        item = by_key[fut.key]
        try:
            yield fut.result()
        except Exception as exc:  # noqa: BLE001 (KilledWorker and the like)
            note = Path(out_dir) / ".timeouts" / item.name
            if note.exists():
                note.unlink()
                yield Result(
                    item.name, item.path, "timeout",
                    error=f"ran past the timeout of {timeout:g} s; its worker was "
                    "restarted",
                    seconds=float(timeout),
                )  # fmt: skip
            else:
                yield Result(
                    item.name, item.path, "crashed",
                    error=f"{type(exc).__name__}: {one_line(exc, 300)} (the worker "
                    "running it died)",
                )  # fmt: skip
        finally:
            fut.release()


# ------------------------------------------------------------------ the log, resume


def read_log(out_dir: str | Path) -> dict[str, dict]:
    """The latest log line of every item in ``out_dir``'s log (by name)."""
    path = Path(out_dir) / LOG_NAME
    latest: dict[str, dict] = {}
    if not path.exists():
        return latest
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue  # a line cut by a kill: the item is simply rendered again
        if isinstance(row, dict) and "name" in row:
            latest[row["name"]] = row
    return latest


def finished(items: list[Item], out_dir: str | Path) -> set[str]:
    """Names of the items a resumed batch skips: their latest log line says ok and
    every output it lists exists."""
    latest = read_log(out_dir)
    out = Path(out_dir)
    done = set()
    for item in items:
        row = latest.get(item.name)
        if row and row.get("status") == "ok" and row.get("outputs"):
            if all((out / p).is_file() for p in row["outputs"]):
                done.add(item.name)
    return done


def iter_results(
    items: list[Item],
    out_dir: str | Path,
    *,
    backend: str = AUTO,
    workers: int | None = None,
    timeout: float | None = None,
    resume: bool = False,
    client=None,
    log: bool = True,
    work=None,
) -> Iterator[Result]:
    """Render ``items`` into ``out_dir`` and yield each :class:`Result` as it
    finishes (not in input order), each appended to the log first. ``workers``:
    local processes (default the cores; 0 renders in this process, one renderer);
    ``client``: a ``distributed.Client`` to run on instead; ``resume``: skip what
    :func:`finished` says is done; ``work``: what a worker (local or Dask) runs per
    item, ``(item, out_dir) -> Result`` (default: :func:`render_item` on the
    worker's renderer; a module-level function, as the workers are spawned)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if resume:
        skip = finished(items, out)
        items = [it for it in items if it.name not in skip]
    if timeout is not None and not timeout > 0:
        raise SceneError(f"timeout = {timeout!r}: must be > 0 seconds")
    if workers is None:
        workers = min(os.cpu_count() or 1, max(1, len(items)))
    run_id = time.strftime("%Y%m%dT%H%M%S") + "-" + uuid.uuid4().hex[:6]
    if client is not None:
        results = _dask(items, out, backend, client, timeout, work)
    elif workers == 0:
        renderer = Renderer(backend)
        results = (render_item(renderer, it, out) for it in items)
    else:
        results = _local(items, out, backend, workers, timeout, work or _work)
    with open(out / LOG_NAME, "a", encoding="utf-8") as f:
        for res in results:
            res.run = run_id
            if log:
                f.write(res.to_json() + "\n")
                f.flush()
                os.fsync(f.fileno())
            yield res


@dataclass
class Summary:
    """A batch's outcome: its results, and where the log, contact sheet and page
    are."""

    results: list[Result]
    skipped: int
    log: Path
    contact_sheet: Path | None
    index: Path | None

    def counts(self) -> dict[str, int]:
        return {s: sum(r.status == s for r in self.results) for s in STATUSES}

    def causes(self) -> dict[str, int]:
        """Failures by cause: the error's type (``MeshError``), ``timeout``,
        ``crashed``."""
        out: dict[str, int] = {}
        for r in self.results:
            if r.status == "ok":
                continue
            cause = r.status if r.status != "failed" else (r.error or "?").split(":")[0]
            out[cause] = out.get(cause, 0) + 1
        return dict(sorted(out.items(), key=lambda kv: -kv[1]))

    def lines(self, slowest: int = 3) -> list[str]:
        c = self.counts()
        n = len(self.results)
        head = f"{n} item{'s' * (n != 1)} rendered: {c['ok']} ok"
        bad = n - c["ok"]
        if bad:
            head += (
                f", {bad} not ("
                + ", ".join(f"{k} {v}" for k, v in self.causes().items())
                + ")"
            )
        if self.skipped:
            head += f"; {self.skipped} skipped (done before, --resume)"
        out = [head]
        ok = sorted((r for r in self.results if r.status == "ok"),
                    key=lambda r: -r.seconds)[:slowest]  # fmt: skip
        if ok:
            out.append(
                "slowest: " + ", ".join(f"{r.name} {r.seconds:.2f} s" for r in ok)
            )
        for r in self.results:
            if r.status != "ok":
                out.append(f"{r.status}: {r.name}: {r.error}")
        out.append(f"log: {self.log}")
        for what, p in (("contact sheet", self.contact_sheet), ("gallery", self.index)):
            if p is not None:
                out.append(f"{what}: {p}")
        return out


def run(
    items: list[Item],
    out_dir: str | Path,
    *,
    backend: str = AUTO,
    workers: int | None = None,
    timeout: float | None = None,
    resume: bool = False,
    client=None,
    progress: bool = False,
    pages: bool = True,
    work=None,
) -> Summary:
    """Render ``items`` into ``out_dir`` (see :func:`iter_results`), then write the
    contact sheet and ``index.html`` over every item the log knows (this run's and
    earlier ones'). ``progress``: a progress bar on stderr."""
    out = Path(out_dir)
    total = len(items)
    skipped = len(finished(items, out)) if resume else 0
    bar = animate.Progress(total - skipped, desc="items", enabled=progress)
    results = []
    try:
        for res in iter_results(
            items, out, backend=backend, workers=workers, timeout=timeout,
            resume=resume, client=client, work=work,
        ):  # fmt: skip
            results.append(res)
            bar.update()
    finally:
        bar.close()
    sheet = index = None
    if pages:
        latest = read_log(out)
        rows = [latest[it.name] for it in items if it.name in latest]
        sheet = contact_sheet(rows, out)
        index = write_index(rows, out)
    return Summary(results, skipped, out / LOG_NAME, sheet, index)


# -------------------------------------------------- contact sheet and gallery page


def contact_sheet(rows: list[dict], out_dir: str | Path, cell: int = 160,
                  columns: int | None = None) -> Path | None:  # fmt: skip
    """``DIR/contact_sheet.png``: each item's first image scaled into a ``cell`` x
    ``cell`` square, its name under it; failed items as a red square with their
    status. None when there are no items."""
    if not rows:
        return None
    import imageio.v3 as iio
    from PIL import Image, ImageDraw

    out = Path(out_dir)
    columns = columns or max(1, min(8, int(np.ceil(np.sqrt(len(rows))))))
    label = 14
    n_rows = int(np.ceil(len(rows) / columns))
    sheet = Image.new("RGB", (columns * cell, n_rows * (cell + label)), (24, 24, 28))
    draw = ImageDraw.Draw(sheet)
    for k, row in enumerate(rows):
        x, y = (k % columns) * cell, (k // columns) * (cell + label)
        thumb = None
        if row.get("status") == "ok" and row.get("outputs"):
            try:
                img = Image.fromarray(iio.imread(out / row["outputs"][0])[..., :3])
                img.thumbnail((cell - 4, cell - 4))
                thumb = img
            except (OSError, ValueError):
                thumb = None
        if thumb is not None:
            sheet.paste(thumb, (x + (cell - thumb.width) // 2,
                                y + (cell - thumb.height) // 2))  # fmt: skip
        else:
            draw.rectangle(
                [x + 2, y + 2, x + cell - 3, y + cell - 3], fill=(110, 20, 20)
            )
            draw.text((x + 8, y + cell // 2 - 6), str(row.get("status")), fill="white")
        name = str(row.get("name"))
        if len(name) > cell // 6:
            name = "..." + name[-(cell // 6 - 3) :]
        draw.text((x + 4, y + cell), name, fill=(220, 220, 220))
    path = out / "contact_sheet.png"
    sheet.save(path)
    return path


_PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<title>gpu-shading batch: {title}</title>
<style>
body {{ font-family: sans-serif; background: #1c1c20; color: #ddd; margin: 1em; }}
.grid {{ display: flex; flex-wrap: wrap; gap: 12px; }}
.item {{ background: #2a2a30; padding: 8px; width: 272px; }}
.item img {{ max-width: 256px; max-height: 256px; display: block; }}
.failed, .timeout, .crashed {{ border-left: 4px solid #c33; }}
.ok {{ border-left: 4px solid #3a3; }}
.status {{ font-weight: bold; }} .error {{ color: #f99; font-size: 90%; }}
.meta {{ color: #999; font-size: 85%; }}
</style></head><body>
<h1>gpu-shading batch</h1>
<p id="summary">{summary}</p>
<div class="grid">
{items}
</div></body></html>
"""


def write_index(rows: list[dict], out_dir: str | Path) -> Path:
    """``DIR/index.html``: one card per item (its images, status, error, triangles,
    seconds); images by relative path, no external resources."""
    out = Path(out_dir)
    cards = []
    for row in rows:
        status = str(row.get("status"))
        imgs = "".join(
            f'<img src="{html.escape(p)}" alt="{html.escape(str(row.get("name")))}">'
            for p in (row.get("outputs") or [])
        )
        err = row.get("error")
        meta = []
        if row.get("triangles") is not None:
            meta.append(f"{row['triangles']:,} triangles")
        meta.append(f"{row.get('seconds', 0):.2f} s")
        cards.append(
            f'<div class="item {html.escape(status)}" '
            f'data-name="{html.escape(str(row.get("name")))}" '
            f'data-status="{html.escape(status)}">'
            f"<div>{html.escape(str(row.get('name')))}</div>{imgs}"
            f'<div class="status">{html.escape(status)}</div>'
            + (f'<div class="error">{html.escape(str(err))}</div>' if err else "")
            + f'<div class="meta">{html.escape(", ".join(meta))}</div></div>'
        )
    counts = {s: sum(r.get("status") == s for r in rows) for s in STATUSES}
    summary = f"{len(rows)} items: " + ", ".join(
        f"{v} {k}" for k, v in counts.items() if v
    )
    path = out / "index.html"
    path.write_text(
        _PAGE.format(title=html.escape(out.name), summary=html.escape(summary),
                     items="\n".join(cards)),
        encoding="utf-8",
    )  # fmt: skip
    return path


__all__ = [
    "Item",
    "renderer_plugin",
    "Result",
    "Summary",
    "collect",
    "contact_sheet",
    "finished",
    "iter_results",
    "parse_shard",
    "read_log",
    "render_item",
    "run",
    "shard",
    "write_index",
]
