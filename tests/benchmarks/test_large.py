"""The large-mesh benchmark's machinery: the subdivided meshes it writes, and one
quick row (the figures themselves are `make bench`'s)."""

from __future__ import annotations

from benchmarks import large


def test_meshes_are_written_once_with_the_stated_sizes(tmp_path):
    path = large.mesh_file(tmp_path, "69k")
    assert large.triangles(path) == 69_120
    mtime = path.stat().st_mtime_ns
    assert large.mesh_file(tmp_path, "69k").stat().st_mtime_ns == mtime  # kept
    assert large.triangles(large.mesh_file(tmp_path, "276k")) == 4 * 69_120


def test_one_row_prints_first_image_memory_and_warm_frame(tmp_path, capsys, gpu):
    argv = ["--sizes", "69k", "--large-backends", "compute", "--no-peer"]
    argv += ["--size", "64", "--frames", "1", "--meshes", str(tmp_path)]
    assert large.main(argv) == 0
    out = capsys.readouterr().out
    assert out.startswith("CPU: ") and "adapter: " in out.splitlines()[0]
    row = next(line for line in out.splitlines() if line.strip().startswith("compute"))
    assert "first image" in row and "B/triangle" in row and "error" not in row, out
