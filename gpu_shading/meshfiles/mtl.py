"""Wavefront MTL, the material library of an OBJ file: what each ``newmtl`` says.

Read: ``Ka``, ``Kd``, ``Ks`` (``r [g b]``: one number is grey), ``Ns``, ``illum``,
and the PBR extension's ``Pr`` and ``Pm``; converted by
:func:`gpu_shading.materials.from_mtl`. Named as not simulated, once per file
(:class:`~gpu_shading.errors.FileFeatureWarning`): texture maps (``map_*``,
``bump``, ``disp``, ``decal``, ``refl``), opacity (``d`` below 1, ``Tr`` above 0),
emission (``Ke`` above 0), the ray-traced illumination models (``illum`` 3-10) and the
other PBR keys (``Ps``, ``Pc``, ``aniso``, ...). Ignored quietly: ``Ni`` (an index of
refraction: only the ray-traced models use it), ``Tf``, ``sharpness``. Errors name the
file and line: a value that is not a number, a colour of 2 or more than 3 numbers, a
negative colour or exponent, a number beyond the float32 reach of the GPU backends.
"""

from __future__ import annotations

import math
import re

from ..errors import MeshError
from ..limits import gpu_range_problem
from ..materials import from_mtl
from . import FileMaterial, Ignored

#: A comment after a statement (``Ka 0 0 0 # black``): a ``#`` after white space, so
#: that a name such as ``mat#2`` stays whole. Exporters and hand edits write them.
INLINE_COMMENT = re.compile(r"\s#.*$")
#: Statements read as colours (r [g b]) and as one number.
COLOURS = ("Ka", "Kd", "Ks", "Ke", "Tf")
NUMBERS = ("Ns", "Ni", "d", "Tr", "illum", "Pr", "Pm", "Ps", "Pc", "Pcr",
           "aniso", "anisor", "sharpness")  # fmt: skip
#: Texture maps and other statements not simulated, by their first word.
MAPS = ("map_", "bump", "disp", "decal", "refl", "norm")
OTHER_PBR = ("Ps", "Pc", "Pcr", "aniso", "anisor")


def read_mtl(data: bytes, where: str, ignored: Ignored) -> list[FileMaterial]:
    """The materials of an MTL file (bytes), in order; ``where``: the file's name for
    messages; what is not simulated goes to ``ignored``."""
    text = data.decode("latin-1")
    out: list[FileMaterial] = []
    name, keys, start = None, {}, 0

    def finish():
        if name is not None:
            material, became = from_mtl(keys)
            given = ", ".join(f"{k} {_words(v)}" for k, v in keys.items())
            out.append(
                FileMaterial(name, material, f"{where} line {start}",
                             f"{given or 'nothing'} -> {became}")
            )  # fmt: skip

    for line_no, raw in enumerate(text.splitlines(), 1):
        line = INLINE_COMMENT.sub("", raw).strip()
        if not line or line.startswith("#"):
            continue
        tok = line.split()
        kw = tok[0]
        here = f"{where}: line {line_no}: {line[:80]!r}"
        if kw == "newmtl":
            finish()
            name = line[len("newmtl") :].strip()
            if not name:
                raise MeshError(f"{here}: newmtl needs a name")
            keys, start = {}, line_no
            continue
        if name is None:
            if kw.startswith(MAPS) or kw in COLOURS or kw in NUMBERS:
                raise MeshError(f"{here}: {kw} before any newmtl")
            continue
        if kw.startswith(MAPS):
            ignored.add(kw, f"{where} line {line_no}", kind="textures")
        elif kw in COLOURS:
            if len(tok) > 1 and tok[1] in ("spectral", "xyz"):
                ignored.add(f"{kw} {tok[1]} colours", f"{where} line {line_no}")
                continue
            nums = _numbers(tok[1:], here)
            if len(nums) not in (1, 3):
                raise MeshError(f"{here}: {kw} needs r g b (or one number for grey)")
            rgb = tuple(nums * 3 if len(nums) == 1 else nums)
            _check(rgb, kw, here)
            keys[kw] = rgb
            if kw == "Ke" and any(rgb):
                ignored.add("emission (Ke)", f"{where} line {line_no}")
        elif kw in NUMBERS:
            nums = _numbers(tok[1:2], here)
            if len(tok) != 2:
                raise MeshError(f"{here}: {kw} needs one number")
            value = nums[0]
            if kw == "illum":
                if value != int(value) or not 0 <= value <= 10:
                    raise MeshError(f"{here}: illum must be an integer in [0, 10]")
                value = int(value)
                if value >= 3:
                    ignored.add(
                        f"illum {value} (ray-traced reflection or refraction; "
                        "shaded as illum 2)",
                        f"{where} line {line_no}",
                    )
            else:
                _check((value,), kw, here)
            keys[kw] = value
            if kw == "d" and value < 1.0:
                ignored.add("opacity (d)", f"{where} line {line_no}")
            elif kw == "Tr" and value > 0.0:
                ignored.add("opacity (Tr)", f"{where} line {line_no}")
            elif kw in OTHER_PBR:
                ignored.add(f"PBR {kw}", f"{where} line {line_no}")
            if kw in ("Pr", "Pm") and value > 1.0:
                raise MeshError(f"{here}: {kw} must be in [0, 1]")
    finish()
    return out


def _words(v) -> str:
    return " ".join(f"{x:g}" for x in v) if isinstance(v, tuple) else f"{v:g}"


def _numbers(tokens, here) -> list[float]:
    try:
        nums = [float(t) for t in tokens]
    except ValueError:
        raise MeshError(f"{here}: not a number") from None
    if not tokens:
        raise MeshError(f"{here}: a value is missing")
    return nums


def _check(values, kw, here) -> None:
    for x in values:
        if not math.isfinite(x):
            raise MeshError(f"{here}: {kw} must be finite")
        if x < 0:
            raise MeshError(f"{here}: {kw} must not be negative")
        why = gpu_range_problem(x)
        if why is not None:
            raise MeshError(f"{here}: {kw} {x:g} is {why}")
