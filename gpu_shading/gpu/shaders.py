"""Load WGSL sources shipped with the package, resolving their includes.

The files live in the repository's top-level ``wgsl/`` folder (``common/``,
``pipeline/``, ``compute/``) and are installed as the data package
``gpu_shading.wgsl``; ``importlib.resources`` finds them in both editable and normal
installs. Running from a source tree that was never installed (PYTHONPATH) falls back
to the ``wgsl/`` folder beside the package. Code outside the package with WGSL of its
own (the benchmarks' precision kernel) passes its folder as ``root``: its files are
found there first, then in the package's.

Every file is valid WGSL by itself and names what it needs, one comment line each,
with paths relative to ``wgsl/``::

    // #include common/lighting.wgsl
    // #include compute/wide32.wgsl | compute/wide64.wgsl

The second form names interchangeable files (the same declarations, different
implementations): the include is satisfied by whichever of them the module already
holds, else by the first. A module's entry file includes the variant it wants before
the files that name the alternatives, so each backend asks for one entry file
(``load("compute/shade_wide64.wgsl")``) and specialisation stays whole-file choice.
The loader includes every file once, its includes first (WGSL declarations may come
in any order; ``enable`` / ``requires`` directives move to the top, where WGSL wants
them).
"""

from __future__ import annotations

import functools
import importlib.resources
import re
from pathlib import Path

_INCLUDE = re.compile(r"^//[ \t]*#include[ \t]+(\S[^\n]*?)[ \t]*$", re.MULTILINE)
# Global directives: WGSL requires them before every declaration.
_DIRECTIVE = re.compile(r"^[ \t]*(?:enable|requires)\b[^;\n]*;[ \t]*$", re.MULTILINE)


class WgslIncludeError(ValueError):
    """An include names a missing file, closes a cycle, or picks two alternatives."""


def _wgsl_root():
    try:
        root = importlib.resources.files("gpu_shading.wgsl")
        if root.joinpath("common").joinpath("lighting.wgsl").is_file():
            return root
    except ModuleNotFoundError:
        pass
    return Path(__file__).resolve().parents[2] / "wgsl"


def _resource(name: str, root: str | None = None):
    for base in ([Path(root)] if root is not None else []) + [_wgsl_root()]:
        path = base
        for part in name.split("/"):
            path = path.joinpath(part)
        if path.is_file():
            return path
    return None


def _where(root: str | None) -> str:
    return f"{root} or {_wgsl_root()}" if root is not None else str(_wgsl_root())


@functools.cache
def wgsl_source(name: str, root: str | None = None) -> str:
    """The text of ``wgsl/<name>`` alone, includes unresolved
    (e.g. ``"common/lighting.wgsl"``); with ``root``, a file there comes first."""
    path = _resource(name, root)
    if path is None:
        raise FileNotFoundError(f"WGSL file {name!r} not found in {_where(root)}")
    return path.read_text(encoding="utf-8")


def wgsl_origin() -> str:
    """Where WGSL files are loaded from (for tests and ``gpu-shading info``)."""
    return str(_wgsl_root())


def wgsl_files(root: str | None = None) -> list[str]:
    """Every ``.wgsl`` file shipped (with ``root``: every one in that folder), as
    names relative to the folder, sorted."""
    found = []

    def walk(folder, prefix: str) -> None:
        for entry in folder.iterdir():
            if entry.is_dir():
                walk(entry, f"{prefix}{entry.name}/")
            elif entry.name.endswith(".wgsl"):
                found.append(prefix + entry.name)

    walk(Path(root) if root is not None else _wgsl_root(), "")
    return sorted(found)


def declared_includes(source: str) -> list[tuple[str, ...]]:
    """The includes a WGSL text declares, in order; each a tuple of alternatives
    (one name for a plain include)."""
    return [
        tuple(alt.strip() for alt in m.group(1).split("|"))
        for m in _INCLUDE.finditer(source)
    ]


def module_files(*entries: str, root: str | None = None) -> list[str]:
    """The files of the module of ``entries``, each after the files it includes: each
    entry in turn with its includes resolved recursively, every file once (a later
    entry's alternatives are satisfied by what the earlier ones chose, so a module can
    be composed of whole files: a backend's entry file, then one that adds entry
    points to it).

    Raises :class:`WgslIncludeError` for an include of a missing file (naming the
    file that includes it), for a cycle (naming the chain) and for two alternatives of
    one include in the same module; FileNotFoundError for a missing ``entry``.
    """
    order: list[str] = []
    done: set[str] = set()
    # file -> the alternatives it was named with, and by which file
    rivals: dict[str, tuple[tuple[str, ...], str]] = {}

    def conflict(name: str, other: str, alts: tuple[str, ...], by: str):
        return WgslIncludeError(
            f"{name!r} and {other!r} are alternatives ({' | '.join(alts)} in {by!r}) "
            "and both are included: include one, before the files that name them"
        )

    def visit(name: str, chain: tuple[str, ...]) -> None:
        if name in chain:
            cycle = (*chain[chain.index(name) :], name)
            raise WgslIncludeError(f"WGSL include cycle: {' -> '.join(cycle)}")
        if name in done:
            return
        if name in rivals:
            alts, by = rivals[name]
            for other in alts:
                if other != name and (other in done or other in chain):
                    raise conflict(name, other, alts, by)
        try:
            text = wgsl_source(name, root)
        except FileNotFoundError:
            if not chain:
                raise
            raise WgslIncludeError(
                f"{chain[-1]!r} includes {name!r}, which is not a WGSL file in "
                f"{_where(root)}"
            ) from None
        for alts in declared_includes(text):
            present = [a for a in alts if a in done or a in chain]
            if len(present) > 1:
                raise conflict(present[1], present[0], alts, name)
            for a in alts:
                rivals.setdefault(a, (alts, name))
            visit(present[0] if present else alts[0], (*chain, name))
        done.add(name)
        order.append(name)

    for entry in entries:
        visit(entry, ())
    return order


def load(*entries: str, root: str | None = None) -> str:
    """``wgsl/<entry>`` (or several, composed: :func:`module_files`) with the
    includes resolved, as one WGSL module; its ``enable`` / ``requires`` directives
    come first. ``root``: another folder searched first (see the module
    docstring)."""
    directives: list[str] = []
    parts: list[str] = []
    for name in module_files(*entries, root=root):
        text = wgsl_source(name, root)
        for d in _DIRECTIVE.findall(text):
            if d.strip() not in directives:
                directives.append(d.strip())
        parts.append(_DIRECTIVE.sub("", text))
    return "\n".join([*directives, *parts])
