"""The package's layers: each module imports only from the layers below its own, and
no import, at module level or inside a function, closes a cycle.

Imports are read statically with ``ast``: ``import x``, ``from x import y``, relative
``from .x import y``, ``importlib.import_module("x")`` with a literal name, and any
string constant that is exactly the dotted name of one of the package's modules (a
table of modules imported by name) -- anywhere in a module: inside functions and under
``if TYPE_CHECKING`` too, where an import that dodges a cycle would hide. ``from pkg
import sub`` counts as an import of the module ``pkg.sub``, not of ``pkg``'s
``__init__``. Every module must be in :data:`LAYERS`, so a new one is placed on purpose.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import gpu_shading

PACKAGE_DIR = Path(gpu_shading.__file__).parent
TESTS_DIR = Path(__file__).resolve().parents[1]

#: The layers, lowest first: module names relative to the package ("" is the
#: package's own ``__init__``; "gpu.*" every module below ``gpu/``). A module may
#: import from its own layer (without a cycle) and from the layers below.
LAYERS: list[tuple[str, tuple[str, ...]]] = [
    ("errors, enums and colour", ("errors", "enums", "shading", "color", "png")),
    ("the scene model", ("scene", "scene.model")),
    (
        "formulas, meshes, limits and shader keys",
        (
            "camera",
            "lighting",
            "primitives",
            "materials",
            "meshfiles",
            "meshfiles.*",
            "limits",
            "mesh",
            "features",
            "frame",
        ),
    ),
    (
        "the oracle's raster core, scene files, framing and diagnosis",
        ("raster", "scene.validate", "diagnose", "framing", "fileinfo", "scene.toml"),
    ),
    ("the GPU and the backends", ("gpu", "gpu.*", "backends", "backends.*")),
    ("the public API", ("api", "")),
    (
        "front ends",
        (
            "options",
            "viewstate",
            "animate",
            "compare",
            "perception",
            "notebook",
            "viewer",
            "testing",
            "imagetest",
            "pytest_plugin",
            "batch",
            "cli",
        ),
    ),
]

#: What the renderer (every layer up to the public API) must never reach.
NOT_RENDERER = (
    "options",
    "viewstate",
    "animate",
    "compare",
    "perception",
    "notebook",
    "viewer",
    "testing",
    "batch",
    "cli",
)


def module_files(package_dir: Path, package: str) -> dict[str, Path]:
    """Every module of the package: dotted name -> file (``__init__.py`` for a
    package)."""
    out = {}
    for path in sorted(package_dir.rglob("*.py")):
        rel = path.relative_to(package_dir).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join([package, *parts])] = path
    return out


def _is_package(path: Path) -> bool:
    return path.name == "__init__.py"


def imported_names(path: Path, name: str, modules: dict[str, Path]) -> set[str]:
    """Absolute dotted names ``path`` (module ``name``) imports anywhere in its
    source (see the module docstring for what counts)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    here = name if _is_package(path) else name.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            subs = {f"{mod}.{a.name}" for a in node.names} & set(modules)
            out |= subs
            if len(subs) < len(node.names):  # some name comes from mod itself
                out.add(mod)
        elif (
            isinstance(node, ast.Call)
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and isinstance(node.args[0].value, str)
            and (
                (
                    isinstance(node.func, ast.Attribute)
                    and node.func.attr == "import_module"
                )
                or (isinstance(node.func, ast.Name) and node.func.id == "__import__")
            )
        ):
            out.add(node.args[0].value)
        elif (
            isinstance(node, ast.Constant)
            and isinstance(node.value, str)
            and node.value in modules
        ):
            out.add(node.value)
    return out


def layer_of(name: str, package: str, layers) -> int | None:
    """The index in ``layers`` of module ``name``, or None when it is in none."""
    rel = name.removeprefix(package).removeprefix(".")
    for i, (_, members) in enumerate(layers):
        for m in members:
            if rel == m or (m.endswith(".*") and rel.startswith(m[:-1])):
                return i
    return None


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """One cycle per strongly connected component of more than one module (or a
    module importing itself), as a path that returns to its start."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out = []

    def strong(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in edges:
                continue
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in edges.get(v, ()):
                out.append(_cycle_in(sorted(comp), edges))

    for v in sorted(edges):
        if v not in index:
            strong(v)
    return out


def _cycle_in(comp: list[str], edges) -> list[str]:
    """A path from comp[0] back to itself within the component (breadth-first)."""
    members, start = set(comp), comp[0]
    queue, seen = [(start, [start])], {start}
    while queue:
        v, path = queue.pop(0)
        for w in sorted(edges.get(v, ())):
            if w == start:
                return [*path, start]
            if w in members and w not in seen:
                seen.add(w)
                queue.append((w, [*path, w]))
    return [start, start]


def layer_problems(
    package_dir: Path, package: str, layers, support_names: set[str] = frozenset()
) -> list[str]:
    """Every module outside the layers, every import that runs upward, every cycle,
    and every module of the package that imports test support."""
    modules = module_files(package_dir, package)
    edges = {
        name: {
            t
            for t in imported_names(path, name, modules)
            if t in modules or t.split(".")[0] in support_names
        }
        for name, path in modules.items()
    }
    problems = []
    for name in sorted(modules):
        mine = layer_of(name, package, layers)
        if mine is None:
            problems.append(f"{name}: in no layer (add it to LAYERS)")
            continue
        for target in sorted(edges[name]):
            if target.split(".")[0] in support_names:
                problems.append(
                    f"{name} -> {target}: the package imports test support or code "
                    "outside the wheel"
                )
                continue
            theirs = layer_of(target, package, layers)
            if theirs is not None and theirs > mine:
                problems.append(
                    f"{name} ({layers[mine][0]}) -> {target} ({layers[theirs][0]}): "
                    "an upward import"
                )
    for cycle in _cycles(edges):
        problems.append("cycle: " + " -> ".join(cycle))
    return problems


def support_names() -> set[str]:
    """Top-level names under which tests/ code can be imported: the helper package,
    and every test module (pytest puts each test folder on the path)."""
    names = {"tests", "conftest"}
    for p in TESTS_DIR.rglob("*.py"):
        names.add(p.stem)
    for p in TESTS_DIR.iterdir():
        if p.is_dir() and (p / "__init__.py").exists():
            names.add(p.name)
    return names


#: Top-level packages of the repository that the installed package must not import:
#: they are not in the wheel.
OUTSIDE = {"benchmarks", "demos", "scripts"}


def test_every_import_runs_down_the_layers():
    problems = layer_problems(
        PACKAGE_DIR, "gpu_shading", LAYERS, support_names() | OUTSIDE
    )
    assert not problems, "the layers do not hold:\n" + "\n".join(problems)


def test_the_renderer_reaches_no_front_end():
    """Up to the public API, no chain of imports reaches a front end (the layers
    imply it; this names the chain when a layer table edit would let one through)."""
    modules = module_files(PACKAGE_DIR, "gpu_shading")
    api_layer = next(i for i, (_, m) in enumerate(LAYERS) if "api" in m)
    renderer = {
        n for n in modules if (layer_of(n, "gpu_shading", LAYERS) or 0) <= api_layer
    }
    assert {"gpu_shading", "gpu_shading.api", "gpu_shading.backends"} <= renderer
    front = tuple(f"gpu_shading.{n}" for n in NOT_RENDERER)
    for start in sorted(renderer):
        seen, queue = {start}, [start]
        while queue:
            mod = queue.pop(0)
            for t in imported_names(modules[mod], mod, modules):
                assert not (
                    t in front or t.startswith(tuple(f + "." for f in front))
                ), f"{start} reaches {t}"
                if t in modules and t not in seen:
                    seen.add(t)
                    queue.append(t)


TOY_LAYERS = [("low", ("low", "sub.*")), ("mid", ("mid", "sub")), ("top", ("top", ""))]


@pytest.mark.parametrize(
    "module, source, expect",
    [
        ("low", "from . import mid\n", "pkg.low (low) -> pkg.mid (mid): an upward"),
        ("low", "def f():\n    from .top import g\n", "pkg.low (low) -> pkg.top"),
        (
            "low",
            "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import pkg.mid\n",
            "pkg.low (low) -> pkg.mid",
        ),
        (
            "low",
            "import importlib\ndef f():\n    importlib.import_module('pkg.top')\n",
            "pkg.low (low) -> pkg.top",
        ),
        ("low", "TABLE = {'x': 'pkg.mid'}\n", "pkg.low (low) -> pkg.mid"),
        ("sub.leaf", "from .. import top\n", "pkg.sub.leaf (low) -> pkg.top"),
        ("low", "from pkg import thing\n", "pkg.low (low) -> pkg (top)"),
        ("mid", "from support.twin import run_twin\n", "imports test support"),
        ("new", "x = 1\n", "pkg.new: in no layer"),
        ("mid", "def f():\n    from . import top\n", "cycle: pkg.mid -> pkg.top"),
    ],
)
def test_the_check_finds_every_kind_of_upward_import(tmp_path, module, source, expect):
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from .top import thing\n")
    (pkg / "sub" / "__init__.py").write_text("from . import leaf\n")
    (pkg / "sub" / "leaf.py").write_text("from .. import low\n")  # allowed: same layer
    (pkg / "low.py").write_text("")
    (pkg / "mid.py").write_text("from . import low\n")  # allowed: downward
    (pkg / "top.py").write_text("from . import mid\nthing = 1\n")
    target = pkg / (module.replace(".", "/") + ".py")
    target.write_text(target.read_text() + source if target.exists() else source)
    problems = layer_problems(pkg, "pkg", TOY_LAYERS, {"support"})
    assert any(expect in p for p in problems), problems


def test_the_toy_package_passes_as_written(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from .top import thing\n")
    (pkg / "sub" / "__init__.py").write_text("from . import leaf\n")
    (pkg / "sub" / "leaf.py").write_text("from .. import low\n")
    (pkg / "low.py").write_text("")
    (pkg / "mid.py").write_text("from . import low\nfrom .sub import leaf\n")
    (pkg / "top.py").write_text("from . import mid\nthing = 1\n")
    assert layer_problems(pkg, "pkg", TOY_LAYERS, {"support"}) == []
