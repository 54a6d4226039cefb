"""The package layout: the renderer never imports the studies, the CLI, the viewer or
test support.

"Renderer" is every module under ``gpu_shading/`` except ``studies/``, ``cli.py``,
``viewer.py``, ``verify.py`` (the verification hooks) and ``__main__.py``, discovered
by walking the folder (so renames and new modules are covered without editing this
file). Imports are read statically with ``ast``: ``import x``, ``from x import y``,
relative ``from .x import y`` and ``importlib.import_module("x")`` with a literal name,
anywhere in a module (inside functions too, where lazy imports hide), followed from
module to module.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import gpu_shading

PACKAGE_DIR = Path(gpu_shading.__file__).parent
TESTS_DIR = Path(__file__).parent

#: Modules and packages of gpu_shading that are not the renderer. ``notebook`` is a
#: front end like the viewer (whose view state it reuses): the renderer must not
#: import it either.
NOT_RENDERER = ("studies", "cli", "viewer", "notebook", "verify", "__main__")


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


def is_renderer(name: str) -> bool:
    """Whether module ``name`` (``package.sub...``) is part of the renderer."""
    parts = name.split(".")
    return not (len(parts) > 1 and parts[1] in NOT_RENDERER)


def _is_package(path: Path) -> bool:
    return path.name == "__init__.py"


def imported_names(path: Path, name: str, modules: dict[str, Path]) -> set[str]:
    """Absolute dotted names ``path`` (module ``name``) imports anywhere in its
    source; ``from pkg import sub`` counts as ``pkg.sub`` where that is a module."""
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
            out.add(mod)
            for alias in node.names:
                if f"{mod}.{alias.name}" in modules:
                    out.add(f"{mod}.{alias.name}")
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
    return out


def support_names() -> set[str]:
    """Top-level names under which tests/ code can be imported."""
    names = {"tests", "conftest"}
    for p in TESTS_DIR.iterdir():
        if p.suffix == ".py":
            names.add(p.stem)
        elif p.is_dir() and (p / "__init__.py").exists():
            names.add(p.name)
    return names


def forbidden_reach(
    package_dir: Path, package: str, support_names: set[str]
) -> tuple[list[str], dict[str, Path]]:
    """Chains ``renderer module -> ... -> forbidden`` for every renderer module that
    reaches the studies, the CLI, the viewer or test support; and the modules."""
    modules = module_files(package_dir, package)
    forbidden_prefixes = tuple(f"{package}.{n}" for n in NOT_RENDERER)

    def forbidden(name: str) -> bool:
        top = name.split(".")[0]
        return top in support_names or any(
            name == p or name.startswith(p + ".") for p in forbidden_prefixes
        )

    edges = {
        name: imported_names(path, name, modules)
        for name, path in modules.items()
        if is_renderer(name)
    }
    problems = []
    for start in edges:
        # Breadth-first over the renderer's own modules, keeping the path.
        seen, queue = {start}, [(start, [start])]
        while queue:
            mod, chain = queue.pop(0)
            for target in sorted(edges.get(mod, ())):
                if forbidden(target):
                    problems.append(" -> ".join([*chain, target]))
                elif target in edges and target not in seen:
                    seen.add(target)
                    queue.append((target, [*chain, target]))
    return sorted(set(problems)), modules


def test_renderer_imports_no_study_cli_viewer_or_test_support():
    problems, modules = forbidden_reach(PACKAGE_DIR, "gpu_shading", support_names())
    renderer = {m for m in modules if is_renderer(m)}
    # The walk covers what the public API stands on.
    assert {"gpu_shading", "gpu_shading.api"} <= renderer
    assert any(m.startswith("gpu_shading.backends.") for m in renderer)
    assert not any(m.startswith("gpu_shading.studies") for m in renderer)
    assert not problems, "the renderer imports what it must not:\n" + "\n".join(
        problems
    )


def test_cli_imports_the_studies_only_inside_functions():
    tree = ast.parse((PACKAGE_DIR / "cli.py").read_text(encoding="utf-8"))
    for node in tree.body:  # module level only
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            names = [node.module or ""] + [a.name for a in node.names]
        else:
            continue
        assert not any("studies" in n for n in names), ast.unparse(node)


@pytest.mark.parametrize(
    "source, expect",
    [
        ("from .studies import bench\n", "pkg.studies"),
        ("def f():\n    from .studies.study import main\n", "pkg.studies"),
        ("import pkg.viewer\n", "pkg.viewer"),
        (
            "def f():\n    import importlib\n    importlib.import_module('pkg.cli')\n",
            "pkg.cli",
        ),
        ("from support.twin import run_twin\n", "support"),
        ("from . import helper\n", "pkg.studies"),  # through another module
    ],
)
def test_the_walk_finds_every_kind_of_import(tmp_path, source, expect):
    pkg = tmp_path / "pkg"
    (pkg / "studies").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "studies" / "__init__.py").write_text("")
    (pkg / "studies" / "bench.py").write_text("from .. import api\n")  # allowed
    (pkg / "helper.py").write_text("def g():\n    from .studies import bench\n")
    (pkg / "api.py").write_text(source)
    (pkg / "cli.py").write_text("from .studies import bench\n")  # allowed
    problems, _ = forbidden_reach(pkg, "pkg", {"support"})
    mine = [p for p in problems if p.startswith("pkg.api ")]
    assert mine and mine[0].split(" -> ")[-1].startswith(expect), problems
    # helper.py itself is caught too; cli.py and studies/ are not the renderer.
    assert any(p.startswith("pkg.helper ") for p in problems)
    assert not any(p.startswith(("pkg.cli", "pkg.studies")) for p in problems)
