"""gpu_shading.gpu.device: the adapter choice and the cheap first use of C types."""

import re
from pathlib import Path

import pytest

wgpu = pytest.importorskip("wgpu")


def _type_strings() -> list[str]:
    """Every literal C type string wgpu-py's wgpu-native backend hands to cffi."""
    from wgpu.backends.wgpu_native import _api, _helpers

    found = set()
    for mod in (_api, _helpers):
        text = Path(mod.__file__).read_text()
        found |= set(re.findall(r'ffi\.(?:new|cast|typeof)\(\s*"([^"]+)"', text))
        found |= set(re.findall(r'new_struct(?:_p)?\(\s*"([^"]+)"', text))
    return sorted(found)


def test_fast_type_parsing_gives_the_same_types():
    """The cut preamble parses every type string wgpu-py uses to the same cffi type
    (and quals) as cffi's full preamble of every typedef."""
    from wgpu.backends.wgpu_native._ffi import ffi

    from gpu_shading.gpu.device import _fast_ffi_types

    _fast_ffi_types()
    parser = ffi._parser
    assert parser._gpu_shading_fast
    strings = _type_strings()
    assert len(strings) > 50
    fast = {s: parser.parse_type_and_quals(s) for s in strings}
    parser._parse, cut = parser._gpu_shading_full_parse, parser._parse
    try:
        full = {s: parser.parse_type_and_quals(s) for s in strings}
    finally:
        parser._parse = cut
    assert fast == full


# The header's syntax tree kept on disk: each case in a fresh interpreter (this one
# imported wgpu-py's backend long ago), with its own cache folder.
_LAYOUT = """
import json, sys
import pycparser
from gpu_shading.gpu import device

header_parses = 0
parse = pycparser.CParser.parse

def counted(self, text, *args, **kwargs):  # pycparser's parses of the whole header
    global header_parses
    header_parses += len(text) > 100_000
    return parse(self, text, *args, **kwargs)

pycparser.CParser.parse = counted
device.get_gpu()  # the path every renderer takes: import_wgpu_native first
pycparser.CParser.parse = parse
from cffi import FFI
from wgpu.backends.wgpu_native._ffi import ffi, get_wgpu_header

def model(t):
    # cffi's model of a declaration: its C name and, for a struct, union or enum,
    # every field's name, C type and bit size, or every value (a constant: its value).
    if not hasattr(t, "_get_c_name"):
        return repr(t)
    out = [type(t).__name__, t._get_c_name()]
    for attr in ("fldnames", "fldbitsize", "enumerators", "enumvalues"):
        out.append(repr(getattr(t, attr, None)))
    out.append([x._get_c_name() for x in getattr(t, "fldtypes", None) or ()])
    return out

def models(f):
    return {k: [model(t), q] for k, (t, q) in f._parser._declarations.items()}

plain = FFI()
plain.cdef(get_wgpu_header())
ours, theirs = models(ffi), models(plain)
same = ours == theirs
names = [k for k in theirs if k.startswith("typedef ")]
print(json.dumps({"same": same, "typedefs": len(names),
                  "size": ffi.sizeof("WGPUColor"), "parses": header_parses}))
"""


def _layout_run(tmp_path, cache_home: str) -> dict:
    import json
    import os
    import subprocess
    import sys

    env = {**os.environ, "XDG_CACHE_HOME": cache_home}
    out = subprocess.run(
        [sys.executable, "-c", _LAYOUT],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def _kept(cache_home: Path) -> list[Path]:
    return sorted((cache_home / "gpu-shading").glob("wgpu-h-*.pickle"))


def test_header_parse_kept_on_disk_gives_the_same_types(tmp_path):
    """The first process parses wgpu.h and keeps its syntax tree; the second reads it
    back. Both give every declaration of the header the model (C type, fields and
    their types, enum values) that cffi's own parse of the header gives."""
    home = tmp_path / "cache"
    first = _layout_run(tmp_path, str(home))
    kept = _kept(home)
    assert len(kept) == 1 and kept[0].stat().st_size > 100_000
    second = _layout_run(tmp_path, str(home))
    assert first["same"] and second["same"]
    assert first["typedefs"] > 400 and first["size"] == 32
    assert first["parses"] == 1 and second["parses"] == 0
    assert not list((home / "gpu-shading").glob("*.tmp"))


def test_a_broken_or_unwritable_header_cache_is_parsed_again(tmp_path):
    """A kept file cut short (a full disk) or of garbage is parsed again and replaced;
    a cache folder that cannot be made leaves the import as it was."""
    home = tmp_path / "cache"
    _layout_run(tmp_path, str(home))
    (kept,) = _kept(home)
    whole = kept.read_bytes()
    for broken in (whole[: len(whole) // 2], b"\x80\x05garbage"):
        kept.write_bytes(broken)
        again = _layout_run(tmp_path, str(home))
        assert again["same"] and again["parses"] == 1
        assert kept.read_bytes() == whole
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    unkept = _layout_run(tmp_path, str(blocker))
    assert unkept["same"] and unkept["parses"] == 1
