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
