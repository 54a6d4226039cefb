"""Batches: collections in (files, folders, globs, manifests), every good item
rendered and every broken one logged with its cause, workers that survive crashes and
hangs, resuming after a kill, the same on a Dask cluster, and a gallery page that a
real headless browser shows."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from gpu_shading import batch
from gpu_shading.errors import SceneError

from support import ROOT
from support.batch_cases import misbehaving, mixed_folder

MODELS = ROOT / "demos" / "models"


def _log(out: Path) -> list[dict]:
    return [json.loads(x) for x in (out / "batch.jsonl").read_text().splitlines()]


# ------------------------------------------------------------------------ inputs


def test_collect_files_folders_globs_and_manifests(tmp_path):
    folder = tmp_path / "in"
    mixed_folder(folder)
    items = batch.collect([folder])
    names = [it.name for it in items]
    assert "good/knot" in names and "truncated" in names and len(names) == 9
    # A glob: names relative to where the pattern's fixed part ends.
    globbed = batch.collect([str(folder / "good" / "*.obj")])
    assert sorted(it.name for it in globbed) == ["cube-vertexcol", "knot"]
    # A JSONL manifest with per-item overrides, and a CSV one.
    m = tmp_path / "list.jsonl"
    m.write_text(
        json.dumps({"path": "in/good/knot.obj", "size": "64x48", "views": 3}) + "\n"
        + json.dumps({"path": str(folder / "good" / "Box.gltf"), "shading": "flat",
                      "compare": "flat,phong", "name": "box"}) + "\n"
    )  # fmt: skip
    a, b = batch.collect([m], size=(32, 32))
    assert (a.name, a.size, a.views) == ("in/good/knot", (64, 48), 3)
    assert (b.name, b.size, b.shading, b.compare) == ("box", (32, 32), "flat",
                                                      ("flat", "phong"))  # fmt: skip
    assert [p.name for p in a.outputs(tmp_path)] == [
        f"knot_v00{k}.png" for k in range(3)
    ]
    c = tmp_path / "list.csv"
    c.write_text("path,size,backend\nin/good/Box.gltf,20x10,compute\n")
    (only,) = batch.collect([c])
    assert (only.size, only.backend) == ((20, 10), "compute")
    # The same file twice is one item; two files of one name get distinct names.
    (tmp_path / "b").mkdir()
    shutil.copy(folder / "good" / "knot.obj", tmp_path / "b" / "knot.obj")
    twice = batch.collect(
        [folder / "good" / "knot.obj"] * 2 + [tmp_path / "b" / "knot.obj"]
    )
    assert [it.name for it in twice] == ["knot", "knot-2"]


@pytest.mark.parametrize(
    "content, message",
    [
        ('{"path": "a.obj"}\nnot json\n', "line 2: not JSON"),
        ('{"file": "a.obj"}\n', "line 1: needs an object with a 'path'"),
        ('{"path": "a.obj", "colour": 1}\n', "line 1: unknown key 'colour'"),
        ('{"path": "a.obj", "shading": "toon"}\n', "line 1: shading = 'toon'"),
        ('{"path": "a.obj", "views": 0}\n', "line 1: views = 0"),
        ('{"path": "a.obj", "size": "big"}\n', "line 1: size = 'big': must be WxH"),
    ],
)
def test_bad_manifests_name_the_line(tmp_path, content, message):
    m = tmp_path / "bad.jsonl"
    m.write_text(content)
    with pytest.raises(SceneError) as e:
        batch.collect([m])
    assert str(e.value).startswith(str(m)) and message in str(e.value)


def test_missing_inputs_and_shards(tmp_path):
    with pytest.raises(SceneError, match="nope': no such file, folder or pattern"):
        batch.collect([tmp_path / "nope"])
    (tmp_path / "txt").mkdir()
    (tmp_path / "txt" / "a.txt").write_text("x")
    with pytest.raises(SceneError, match="a folder without mesh or scene files"):
        batch.collect([tmp_path / "txt"])
    items = batch.collect([MODELS])
    shards = [batch.shard(items, i, 3) for i in range(3)]
    assert sorted(it.name for s in shards for it in s) == sorted(
        it.name for it in items
    )
    assert not set(shards[0]) & set(shards[1])
    with pytest.raises(SceneError, match="0 <= I < N"):
        batch.parse_shard("3/3")


# -------------------------------------------------------------------- rendering


def test_a_mixed_folder_renders_every_good_item_and_logs_every_broken_one(tmp_path):
    want = mixed_folder(tmp_path / "in")
    out = tmp_path / "out"
    summary = batch.run(batch.collect([tmp_path / "in"]), out, workers=2, timeout=120)
    by = {r.name: r for r in summary.results}
    assert set(by) == set(want)
    for name, expect in want.items():
        r = by[name]
        if expect == "ok":
            assert r.status == "ok", (name, r.error)
            img = iio.imread(out / r.outputs[0])
            assert img.shape == (256, 256, 3) and img.std() > 5
            assert r.triangles and r.triangles > 0
        else:
            assert r.status == "failed" and expect in r.error, (name, r.error)
    # The log has one line per item, as the summary; the warnings are kept.
    rows = _log(out)
    assert sorted(x["name"] for x in rows) == sorted(want)
    cube = next(x for x in rows if x["name"] == "good/cube-vertexcol")
    assert any("cube.mtl" in w for w in cube["warnings"])
    lines = summary.lines()
    assert lines[0].startswith("9 items rendered: 4 ok, 5 not (")
    # The contact sheet: a cell per item, failed ones red.
    sheet = iio.imread(summary.contact_sheet)
    assert sheet.shape[0] >= 3 * 160 and sheet.shape[1] == 3 * 160
    assert (sheet[..., 0] > 100).any() and summary.index.exists()


def test_workers_survive_crashes_and_hangs(tmp_path):
    """An item that segfaults its worker, one that hangs past the timeout: both
    logged (crashed, timeout), their workers replaced, every other item rendered."""
    src = MODELS / "gltf" / "Box.gltf"
    folder = tmp_path / "in"
    folder.mkdir()
    for name in ("a", "crash", "b", "hang", "c", "d"):
        shutil.copy(src, folder / f"{name}.gltf")
    out = tmp_path / "out"
    t0 = time.perf_counter()
    summary = batch.run(
        batch.collect([folder], size=(32, 32)),
        out,
        workers=2,
        timeout=8,
        work=misbehaving,
    )
    by = {r.name: r.status for r in summary.results}
    assert by == {"a": "ok", "b": "ok", "c": "ok", "d": "ok", "crash": "crashed",
                  "hang": "timeout"}  # fmt: skip
    assert time.perf_counter() - t0 < 50  # the hang cost its timeout, not a minute
    assert "crashed 1" in summary.lines()[0] and "timeout 1" in summary.lines()[0]


def test_kill_half_way_then_resume_renders_only_what_is_missing(tmp_path):
    """The command line, killed (SIGKILL) once some items are logged; rerun with
    --resume: only the items not logged ok are rendered, and the outputs of the
    first run stay."""
    folder = tmp_path / "in"
    folder.mkdir()
    for k in range(12):
        shutil.copy(MODELS / "obj" / "cube-vertexcol.obj", folder / f"m{k:02d}.obj")
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "gpu_shading.cli", "batch", str(folder), "-o",
           str(out), "--size", "48x48", "--workers", "1", "--quiet"]  # fmt: skip
    p = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)  # fmt: skip
    log = out / "batch.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline:
        if log.exists() and len(log.read_text().splitlines()) >= 4:
            break
        time.sleep(0.05)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    first = {x["name"] for x in _log(out) if x["status"] == "ok"}
    assert 4 <= len(first) < 12
    r = subprocess.run([*cmd, "--resume"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    rows = _log(out)
    runs = sorted({x["run"] for x in rows})
    assert len(runs) == 2
    second = {x["name"] for x in rows if x["run"] == runs[1]}
    assert second == {f"m{k:02d}" for k in range(12)} - first  # only what was missing
    assert "skipped (done before, --resume)" in r.stdout
    assert all((out / f"m{k:02d}.png").is_file() for k in range(12))


def test_views_and_compare_write_side_by_side_turntables(tmp_path):
    items = batch.collect([MODELS / "gltf" / "Box.gltf"], size=(40, 30), views=3,
                          compare="flat,phong")  # fmt: skip
    s = batch.run(items, tmp_path, workers=0)
    (r,) = s.results
    assert r.status == "ok" and r.outputs == [f"Box_v00{k}.png" for k in range(3)]
    frames = [iio.imread(tmp_path / p) for p in r.outputs]
    assert all(f.shape == (30, 80, 3) for f in frames)
    assert (frames[0] != frames[1]).any()  # the views turn


# --------------------------------------------------------------------------- Dask


@contextlib.contextmanager
def _dask_client():
    """A client of a local cluster of two worker processes, one thread each; a task
    whose worker dies is not retried (a crash costs its item, as locally). Each
    worker is handed one task at a time (worker-saturation 1.0; the default 1.1
    hands a one-thread worker a second one to hold, which its crash would count as
    a failure of that task too)."""
    distributed = pytest.importorskip("distributed")
    import dask

    config = {
        "distributed.scheduler.allowed-failures": 0,
        "distributed.scheduler.worker-saturation": 1.0,
    }
    with dask.config.set(config):
        with (
            distributed.LocalCluster(
                n_workers=2,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
            ) as cluster,
            distributed.Client(cluster) as client,
        ):
            yield client


def test_the_same_batch_on_a_dask_cluster(tmp_path):
    items = batch.collect([MODELS / "gltf", MODELS / "obj" / "cube-vertexcol.obj"],
                          size=(40, 40))  # fmt: skip
    with _dask_client() as client:
        s = batch.run(items, tmp_path / "out", client=client, timeout=60)
        assert all(r.status == "ok" for r in s.results), s.lines()
        workers = {r.worker for r in s.results}
        # The same log and resume semantics: nothing left to do the second time.
        again = batch.run(items, tmp_path / "out", client=client, resume=True)
    assert again.results == [] and again.skipped == len(items)
    assert len(_log(tmp_path / "out")) == len(items) and len(workers) >= 1
    local = batch.run(items, tmp_path / "local", workers=0)
    for r in s.results:  # the cluster's images are the local ones
        np.testing.assert_array_equal(
            iio.imread(tmp_path / "out" / r.outputs[0]),
            iio.imread(tmp_path / "local" / r.outputs[0]),
        )
    assert len(local.results) == len(items)


# ------------------------------------------------------------ the gallery page


def _browser() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def test_the_gallery_page_shows_every_item_in_a_real_browser(tmp_path):
    """index.html opened by headless Chromium (through Playwright): every ok item's
    image is decoded, every failed item shows its error, nothing is fetched from
    the network."""
    playwright = pytest.importorskip("playwright.sync_api")
    exe = _browser()
    if exe is None:
        pytest.skip("no Chromium: scripts/ensure_browser.sh installs it")
    want = mixed_folder(tmp_path / "in")
    s = batch.run(batch.collect([tmp_path / "in"], size=(64, 64)), tmp_path / "out",
                  workers=0)  # fmt: skip
    requests = []
    with playwright.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=exe, args=["--no-sandbox"])
        page = browser.new_page()
        page.on("request", lambda r: requests.append(r.url))
        page.goto(s.index.as_uri())
        page.wait_for_load_state("load")
        cards = page.eval_on_selector_all(
            ".item",
            """els => els.map(e => ({
                 name: e.dataset.name, status: e.dataset.status,
                 images: [...e.querySelectorAll('img')].map(
                     i => i.complete && i.naturalWidth),
                 error: (e.querySelector('.error') || {}).textContent}))""",
        )
        summary = page.text_content("#summary")
        browser.close()
    by = {c["name"]: c for c in cards}
    assert set(by) == set(want)
    for name, expect in want.items():
        c = by[name]
        if expect == "ok":
            assert c["status"] == "ok" and c["images"] == [64], c
        else:
            assert c["status"] == "failed" and expect in (c["error"] or ""), c
    assert summary.startswith("9 items: 4 ok, 5 failed")
    assert all(u.startswith("file://") for u in requests), requests


def test_a_dask_worker_that_crashes_or_hangs_costs_one_item(tmp_path):
    folder = tmp_path / "in"
    folder.mkdir()
    for name in ("a", "crash", "hang", "b"):
        shutil.copy(MODELS / "gltf" / "Box.gltf", folder / f"{name}.gltf")
    items = batch.collect([folder], size=(32, 32))
    with _dask_client() as client:
        s = batch.run(items, tmp_path / "out", client=client, timeout=5,
                      work=misbehaving)  # fmt: skip
    by = {r.name: r.status for r in s.results}
    assert by == {"a": "ok", "b": "ok", "crash": "crashed", "hang": "timeout"}, (
        s.lines()
    )
