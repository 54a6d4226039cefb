"""benchmarks.speed: the speed targets' scenes and table (no timing here;
``python -m benchmarks --targets`` measures)."""

import io

import numpy as np
import pytest

from benchmarks import speed


def test_scanned_mesh_is_a_scan_ordered_surface():
    pos, faces = speed.scanned_mesh()
    assert faces.shape == (71_318, 3) and 50_000 <= len(faces) <= 100_000
    assert faces.min() == 0 and faces.max() == len(pos) - 1
    # Every edge shared by two faces except along the two pole rings.
    e = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    assert set(np.unique(counts)) <= {1, 2}
    # Not in strip order: consecutive faces rarely share a vertex.
    pairs = zip(faces[:500], faces[1:501], strict=True)
    shared = [len(set(a) & set(b)) > 0 for a, b in pairs]
    assert np.mean(shared) < 0.1


def test_scanned_scene_loads_the_same_mesh(tmp_path):
    from gpu_shading.mesh import prepare

    draw = prepare(speed.scanned_scene(tmp_path))
    assert draw.n_faces == 71_318


def test_targets_table_says_met_and_missed():
    rows = [
        speed.Target("a", "1 ms", 1.1, 1.15),
        speed.Target("b", "2 ms", 3.0, 4.0, at_most=False, note="why"),
        speed.Target("c", "-", None, 2.0),
        speed.Target("d", "5 ms", 2.0, float("inf")),
    ]
    assert [t.met for t in rows] == [True, False, None, True]
    out = io.StringIO()
    speed.print_table(rows, out)
    text = out.getvalue()
    assert "| met |" in text and "| MISSED |" in text and "not measured" in text
    assert "(report)" in text and "- b: why" in text


def test_unknown_section_is_refused():
    with pytest.raises(SystemExit):
        speed.main(["--sections", "nope"])


def test_repeated_runs_report_the_median_run_and_the_range():
    runs = [
        [speed.Target("a", f"{r} ms", r, 1.15), speed.Target("b", "-", None, 2.0)]
        for r in (1.3, 1.0, 1.1)
    ]
    a, b = speed.merge_runs(runs)
    assert a.ratio == 1.1 and a.figure == "1.1 ms" and "1.00-1.30x" in a.note
    assert b.ratio is None


def test_an_even_number_of_runs_reports_the_worse_middle_run():
    """Of two runs the one that is worse for the target is shown: the higher ratio
    for a bound from above, the lower for a bound from below."""

    def runs(at_most):
        return [
            [speed.Target("a", f"{r}", r, 1.5, at_most=at_most)] for r in (1.2, 1.4)
        ]

    (upper,) = speed.merge_runs(runs(True))
    (lower,) = speed.merge_runs(runs(False))
    assert upper.ratio == 1.4 and "1.20-1.40x" in upper.note
    assert lower.ratio == 1.2


def test_targets_file_keeps_one_table_per_cpu(tmp_path):
    """docs/targets.json: a run's table goes under its CPU's label and the other
    CPUs' tables stay; a file of the old format (a list of rows) is the Intel Xeon's
    table."""
    import json

    path = tmp_path / "targets.json"
    path.write_text(json.dumps([{"target": "t", "ratio": 1.0}]))
    speed.write_table(path, "AMD EPYC, AVX2, llvmpipe 256 bits", {"rows": []})
    speed.write_table(path, "AMD EPYC, AVX2, llvmpipe 128 bits", {"rows": [1]})
    speed.write_table(path, "AMD EPYC, AVX2, llvmpipe 256 bits", {"rows": [2]})
    tables = speed.read_tables(path)
    assert sorted(tables) == [
        "AMD EPYC, AVX2, llvmpipe 128 bits",
        "AMD EPYC, AVX2, llvmpipe 256 bits",
        "Intel Xeon, ISA not recorded, llvmpipe 256 bits",
    ]
    assert tables["AMD EPYC, AVX2, llvmpipe 256 bits"]["rows"] == [2]
    xeon = tables["Intel Xeon, ISA not recorded, llvmpipe 256 bits"]
    assert xeon["rows"] == [{"target": "t", "ratio": 1.0}]


def test_machine_names_the_vector_isa_and_llvmpipe_width():
    from benchmarks import machine

    class Gpu:
        info = {"device": "llvmpipe (LLVM 15.0.6, 128 bits)"}

    assert machine.vector_bits(Gpu()) == 128
    assert machine.vector_bits(None) is None
    assert machine.vector_isa() in ("AVX-512", "AVX2", "AVX", "SSE4.1", "NEON", "none")
    assert machine.cpu_label(Gpu()).endswith(", llvmpipe 128 bits")
