"""The docs and the code's comments name only what exists.

Read as a maintainer would: a file path (``gpu_shading/scene/validate.py``,
``compute/raster.wgsl``), a dotted name (``gpu_shading.gpu.inputs.FrameInputs``,
``benchmarks.speed``) or an identifier in backticks (``FrameInputs``,
``MAX_TRIANGLES``) in the README, in ``docs/`` or in a comment or docstring of the
package, the benchmarks, the WGSL, the scripts, the demos or the tests must name a file
of the repository or a name its code defines. A rename that leaves a stale reference
fails here.
"""

from __future__ import annotations

import importlib
import io
import re
import tokenize
from functools import cache
from pathlib import Path

import pytest

from support import ROOT

#: Folders whose files are read for references (and whose code defines names).
CODE_DIRS = ("gpu_shading", "benchmarks", "wgsl", "scripts", "demos", "tests")
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]

#: A path of the repository: a top-level folder, then the rest.
PATH = re.compile(
    r"(?<![\w./-])((?:gpu_shading|wgsl|tests|docs|demos|scripts|benchmarks|\.ci)"
    r"/[\w./-]*\w)"
)
#: A WGSL file named relative to wgsl/ (as the WGSL comments and includes do).
WGSL = re.compile(r"(?<![\w./-])((?:common|compute|pipeline)/\w+\.wgsl)\b")
#: A dotted name in the package or the benchmarks.
DOTTED = re.compile(r"(?<![\w.])((?:gpu_shading|benchmarks)(?:\.\w+)+)")
#: An identifier in backticks (one or two) that looks like a code name: snake_case
#: with an underscore, CamelCase, or UPPER_CASE.
TICKED = re.compile(r"`{1,2}~?\.?([A-Za-z_]\w*)(?:\(\)|\([^`]*\))?`{1,2}")


#: Names from outside the repository that the comments cite: WebGPU's and wgpu-py's.
EXTERNAL = {"GPUVertexBufferLayout", "COPY_BYTES_PER_ROW_ALIGNMENT", "arrayLength"}
#: A formula's symbol with a subscript (``k_a``, ``I_a``, ``E_k``, ``N_v``).
SYMBOL = re.compile(r"[A-Za-z]{1,2}_[A-Za-z0-9]{1,3}")


def _looks_like_code(word: str) -> bool:
    if word in EXTERNAL or SYMBOL.fullmatch(word):
        return False
    return (
        "_" in word.strip("_")
        or word.startswith("_")
        or (re.search(r"[a-z][A-Z]", word) is not None)
        or (word.isupper() and len(word) > 3)
    )


def code_files() -> list[Path]:
    out = []
    for d in CODE_DIRS:
        for p in sorted((ROOT / d).rglob("*")):
            if p.suffix in (".py", ".wgsl") and "__pycache__" not in p.parts:
                out.append(p)
    return out


@cache
def defined_names() -> frozenset[str]:
    """Every identifier the code uses outside comments and strings (Python NAME
    tokens, WGSL words), the scene files' keys, and the Makefile's targets: what a
    backticked name may be."""
    names: set[str] = set()
    for p in code_files():
        text = p.read_text(encoding="utf-8")
        if p.suffix == ".py":
            try:
                for tok in tokenize.generate_tokens(io.StringIO(text).readline):
                    if tok.type == tokenize.NAME:
                        names.add(tok.string)
                    elif tok.type == tokenize.STRING:
                        # Keys and names given as strings ("shade_quads", "RECORD_ALL"):
                        # one word, not prose (a docstring names nothing by itself).
                        body = tok.string.strip("rbfRBF").strip("\"'")
                        if re.fullmatch(r"[\w.-]+", body):
                            names.update(re.findall(r"[A-Za-z_]\w*", body))
            except tokenize.TokenError:
                pass
        else:
            code = re.sub(r"//[^\n]*", "", text)
            names.update(re.findall(r"[A-Za-z_]\w*", code))
    for p in (ROOT / "demos").rglob("*.toml"):
        names.update(re.findall(r"^\s*\[*\s*([A-Za-z_]\w*)", p.read_text(), re.M))
    names.update(re.findall(r"^([\w-]+):", (ROOT / "Makefile").read_text(), re.M))
    return frozenset(names)


def comments_and_docstrings(path: Path) -> list[tuple[int, str]]:
    """(line, text) of every comment and docstring-like string of a Python file, and
    every comment of a WGSL file."""
    text = path.read_text(encoding="utf-8")
    if path.suffix == ".wgsl":
        return [
            (i, line.split("//", 1)[1])
            for i, line in enumerate(text.splitlines(), 1)
            if "//" in line
        ]
    out = []
    prev = None
    try:
        for tok in tokenize.generate_tokens(io.StringIO(text).readline):
            if tok.type == tokenize.COMMENT:
                out.append((tok.start[0], tok.string))
            elif tok.type == tokenize.STRING:
                # Docstrings are read whole; other strings (messages, help texts) for
                # what they name too, unless a placeholder makes the name.
                docstring = prev is None or prev in (
                    tokenize.INDENT,
                    tokenize.NEWLINE,
                    tokenize.DEDENT,
                )
                if docstring or "{" not in tok.string:
                    out.append((tok.start[0], tok.string))
            if tok.type not in (tokenize.NL, tokenize.COMMENT):
                prev = tok.type
    except tokenize.TokenError:
        pass
    return out


def _resolves(dotted: str) -> bool:
    """Whether ``a.b.c`` is a module, or an attribute chain on the longest module
    prefix (a trailing ``.py`` or ``.wgsl`` is a file name, checked as a path)."""
    parts = dotted.rstrip(".").split(".")
    for n in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:n]))
        except ImportError:
            continue
        for attr in parts[n:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


def problems_in(where: str, text: str, ticked: bool) -> list[str]:
    out = []
    for m in PATH.finditer(text):
        path = m.group(1).rstrip(".")
        if "*" in path or path.endswith("/"):
            continue
        # The WGSL ships in the wheel as gpu_shading/wgsl/: the repository's wgsl/.
        on_disk = re.sub(r"^gpu_shading/wgsl\b", "wgsl", path)
        if not (ROOT / on_disk).exists():
            out.append(f"{where}: no such file {path}")
    for m in WGSL.finditer(text):
        if not (ROOT / "wgsl" / m.group(1)).exists():
            out.append(f"{where}: no such WGSL file {m.group(1)}")
    for m in DOTTED.finditer(text):
        name = m.group(1)
        if name.endswith((".py", ".wgsl", ".md")) or "/" in text[m.end() : m.end() + 1]:
            continue
        if not _resolves(name):
            out.append(f"{where}: {name} does not exist")
    if ticked:
        names = defined_names()
        for m in TICKED.finditer(text):
            word = m.group(1)
            if _looks_like_code(word) and word not in names:
                out.append(f"{where}: `{word}` is named nowhere in the code")
    return out


@pytest.mark.parametrize("doc", DOCS, ids=[str(d.relative_to(ROOT)) for d in DOCS])
def test_docs_name_only_what_exists(doc):
    text = doc.read_text(encoding="utf-8")
    # Code blocks of shell output and scene files are prose for this purpose too.
    problems = problems_in(str(doc.relative_to(ROOT)), text, ticked=True)
    assert not problems, "\n".join(problems)


def test_comments_name_only_what_exists():
    problems = []
    for p in code_files():
        rel = p.relative_to(ROOT)
        if p == Path(__file__).resolve():
            continue  # its own examples of stale names
        for line, text in comments_and_docstrings(p):
            problems += problems_in(f"{rel}:{line}", text, ticked=True)
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize(
    "text, stale",
    [
        ("see `gpu_shading/backends/compute.py`", "no such file"),
        ("in `_RASTER_BINDINGS`", "named nowhere"),
        ("the ``PipelineRenderer`` class", "named nowhere"),
        ('opt in: ``PipelineRenderer(screen_varyings="linear")``', "named nowhere"),
        (":func:`gpu_shading.reference.view_vectors`", "does not exist"),
        ("// #include compute/nothing.wgsl", "no such WGSL file"),
        ("gpu_shading.scene.validate.no_such_function", "does not exist"),
    ],
)
def test_a_stale_reference_is_found(text, stale):
    problems = problems_in("x", text, ticked=True)
    assert problems and stale in problems[0], problems


def test_live_references_pass():
    text = (
        "`gpu_shading/scene/validate.py` :func:`gpu_shading.scene.validate.validate` "
        "``FrameInputs`` `compute/raster.wgsl` benchmarks.speed `MAX_TRIANGLES`"
    )
    assert problems_in("x", text, ticked=True) == []
