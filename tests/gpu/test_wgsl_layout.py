"""The WGSL layout (gpu_shading/gpu/shaders.py, wgsl/ and the benchmarks' own
benchmarks/wgsl/): every file compiles alone with the includes it declares, the include
graph has no cycle, the backends' entry files exist, and the loader's include rules
(once each, alternatives, errors)."""

from __future__ import annotations

from pathlib import Path

import pytest
import wgpu

from gpu_shading.backends import compute, pipeline
from gpu_shading.gpu import shaders
from gpu_shading.gpu.shaders import (
    WgslIncludeError,
    declared_includes,
    load,
    module_files,
    wgsl_files,
    wgsl_origin,
    wgsl_source,
)

#: Files that need an adapter feature to compile (and every file that includes one).
NEEDS = {
    "compute/wide64.wgsl": "shader-int64",
    "compute/vis64.wgsl": "shader-int64-atomic-min-max",
    "pipeline/fragment_id.wgsl": "primitive-index",
    "real_f64.wgsl": "shader-f64",  # benchmarks/wgsl
    "compute/rule_exact.wgsl": "shader-f64",
}

FILES = wgsl_files()
#: The benchmarks' WGSL (outside the package): loaded with ``root=BENCH``.
BENCH = str(Path(__file__).resolve().parents[2] / "benchmarks" / "wgsl")
BENCH_FILES = wgsl_files(BENCH)


def _graph() -> dict[str, list[str]]:
    """file -> every file it may include (all alternatives)."""
    return {
        f: [a for alts in declared_includes(wgsl_source(f)) for a in alts]
        for f in FILES
    }


def test_every_file_is_found_and_opens_with_its_header():
    on_disk = sorted(
        p.relative_to(wgsl_origin()).as_posix()
        for p in Path(wgsl_origin()).rglob("*.wgsl")
    )
    assert FILES == on_disk
    assert {f.split("/")[0] for f in FILES} == {"common", "pipeline", "compute"}
    for f in FILES:
        assert wgsl_source(f).startswith("// Provides"), f
    assert BENCH_FILES and all("/" not in f for f in BENCH_FILES)
    for f in BENCH_FILES:
        assert wgsl_source(f, BENCH).startswith("// Provides"), f


@pytest.mark.parametrize(
    "name, root", [(f, None) for f in FILES] + [(f, BENCH) for f in BENCH_FILES]
)
def test_every_file_compiles_alone_with_its_includes(gpu, name, root):
    """Compiling each file with only what it declares proves the declared includes are
    all that it needs."""
    files = module_files(name, root=root)
    missing = {NEEDS[f] for f in files if f in NEEDS} - gpu.features
    if missing:
        pytest.skip(f"the device lacks {sorted(missing)}")
    module = gpu.device.create_shader_module(label=name, code=load(name, root=root))
    assert not [m for m in module.get_compilation_info() if m.type == "error"]


def test_a_compile_error_raises(gpu):
    """What makes the test above able to fail: wgpu-py raises on invalid WGSL."""
    with pytest.raises(wgpu.GPUValidationError, match="unknown identifier"):
        gpu.device.create_shader_module(code="fn f() -> u32 { return x; }")


def test_include_graph_has_no_cycle_and_names_existing_files():
    graph = _graph()
    for f, targets in graph.items():
        for t in targets:
            assert t in graph, f"{f} includes {t}, which does not exist"
    state: dict[str, str] = {}

    def walk(f: str, chain: list[str]) -> None:
        if state.get(f) == "done":
            return
        assert state.get(f) != "open", f"cycle: {' -> '.join([*chain, f])}"
        state[f] = "open"
        for t in graph[f]:
            walk(t, [*chain, f])
        state[f] = "done"

    for f in FILES:
        walk(f, [])


def test_common_files_need_no_variant():
    """The shared formulas compile with no backend-specific file, except the light
    loop, which reads its backend's bindings (named as alternatives)."""
    for f in ("common/camera.wgsl", "common/color.wgsl", "common/lighting.wgsl"):
        assert module_files(f) == [f]
    loop = declared_includes(wgsl_source("common/lighting_loop.wgsl"))
    assert ("pipeline/bindings.wgsl", "compute/shade_bindings.wgsl") in loop


def test_backends_entry_files_exist():
    entries = [
        pipeline.shader_file(v, tid)
        for v in ("perspective", "screen", "screen-linear")
        for tid in (False, True)
    ]
    entries += [compute.raster_entry(w, v) for w in ("i64", "i32")
                for v in ("atomic64", "two-pass")]  # fmt: skip
    entries += [compute.raster_entry("i64", v, "exact")
                for v in ("atomic64", "two-pass")]  # fmt: skip
    entries += [compute.shade_entry(w) for w in ("i64", "i32")]
    assert set(entries) <= set(FILES)
    assert {"precision_f32.wgsl", "precision_f64.wgsl"} <= set(BENCH_FILES)
    # Each picks its variants: the i32 shading module holds no i64 file.
    assert "compute/wide64.wgsl" not in module_files(compute.shade_entry("i32"))
    assert "compute/shade_bindings.wgsl" in module_files(compute.shade_entry("i64"))
    assert "pipeline/bindings.wgsl" not in module_files(compute.shade_entry("i64"))
    screen = module_files(pipeline.shader_file("screen", True))
    assert "pipeline/varyings_screen.wgsl" in screen
    assert "pipeline/varyings_perspective.wgsl" not in screen


def test_enable_directive_comes_first():
    src = load(pipeline.shader_file("perspective", True))
    assert src.startswith("enable primitive_index;\n")
    assert src.count("enable primitive_index;") == 1


# ------------------------------------------------------------ loader rules, temp files


@pytest.fixture
def wgsl_dir(tmp_path, monkeypatch):
    """A temporary WGSL root: write(name, text) adds a file."""
    monkeypatch.setattr(shaders, "_wgsl_root", lambda: tmp_path)
    shaders.wgsl_source.cache_clear()

    def write(name: str, text: str) -> None:
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)

    yield write
    shaders.wgsl_source.cache_clear()


def test_each_file_once_after_its_includes(wgsl_dir):
    wgsl_dir("d.wgsl", "// Provides d\nconst D = 1;\n")
    wgsl_dir("x/b.wgsl", "// Provides b\n// #include d.wgsl\nconst B = D;\n")
    wgsl_dir("x/c.wgsl", "// Provides c\n// #include d.wgsl\nconst C = D;\n")
    wgsl_dir("a.wgsl", "// Provides a\n// #include x/b.wgsl\n// #include x/c.wgsl\n")
    assert module_files("a.wgsl") == ["d.wgsl", "x/b.wgsl", "x/c.wgsl", "a.wgsl"]
    assert load("a.wgsl").count("const D = 1;") == 1
    assert shaders.wgsl_files() == ["a.wgsl", "d.wgsl", "x/b.wgsl", "x/c.wgsl"]


def test_a_cycle_is_an_error_naming_the_chain(wgsl_dir):
    wgsl_dir("a.wgsl", "// #include b.wgsl\n")
    wgsl_dir("b.wgsl", "// #include c.wgsl\n")
    wgsl_dir("c.wgsl", "// #include b.wgsl\n")
    with pytest.raises(WgslIncludeError, match="b.wgsl -> c.wgsl -> b.wgsl"):
        load("a.wgsl")


def test_a_missing_include_is_an_error_naming_the_including_file(wgsl_dir):
    wgsl_dir("a.wgsl", "// #include b.wgsl\n")
    wgsl_dir("b.wgsl", "// #include nowhere/gone.wgsl\n")
    with pytest.raises(
        WgslIncludeError, match=r"'b.wgsl' includes 'nowhere/gone.wgsl'"
    ):
        load("a.wgsl")
    with pytest.raises(FileNotFoundError, match="missing.wgsl"):
        load("missing.wgsl")


def test_alternatives_take_the_one_present_else_the_first(wgsl_dir):
    wgsl_dir("v1.wgsl", "alias T = f32;\n")
    wgsl_dir("v2.wgsl", "alias T = i32;\n")
    wgsl_dir("g.wgsl", "// #include v1.wgsl | v2.wgsl\nfn g(t: T) {}\n")
    wgsl_dir("e2.wgsl", "// #include v2.wgsl\n// #include g.wgsl\n")
    assert module_files("g.wgsl") == ["v1.wgsl", "g.wgsl"]
    assert module_files("e2.wgsl") == ["v2.wgsl", "g.wgsl", "e2.wgsl"]
    # The variant after the file that names it: the default is already in.
    wgsl_dir("late.wgsl", "// #include g.wgsl\n// #include v2.wgsl\n")
    with pytest.raises(WgslIncludeError, match="'v2.wgsl' and 'v1.wgsl' are alternat"):
        load("late.wgsl")
    wgsl_dir(
        "both.wgsl", "// #include v1.wgsl\n// #include v2.wgsl\n// #include g.wgsl\n"
    )
    with pytest.raises(WgslIncludeError, match="alternatives"):
        load("both.wgsl")


def test_global_directives_move_to_the_top(wgsl_dir):
    wgsl_dir("b.wgsl", "// Provides b\nconst B = 1;\n")
    wgsl_dir("a.wgsl", "// Provides a\n// #include b.wgsl\nenable f16;\nconst A = B;\n")
    src = load("a.wgsl")
    assert src.startswith("enable f16;\n")
    assert src.count("enable f16;") == 1
