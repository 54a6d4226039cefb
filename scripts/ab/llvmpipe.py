"""What llvmpipe skips for lanes that are off: the shade pass with code behind a
condition no lane meets.

    python scripts/wgsl_ab.py large scripts/ab/llvmpipe.py


The first two variants add 40 lines of sin / cos arithmetic to every pixel, behind a
condition no invocation meets and behind one every invocation meets; the next two put
the whole body of the shade pass behind a condition no invocation meets, or replace
it by one store. The results (docs/performance.md, "How llvmpipe runs a compute
shader"): arithmetic runs whatever the lanes' mask, loads and stores of lanes that are
off are skipped."""

from pathlib import Path

S = "compute/shade.wgsl"
_TEXT = (Path(__file__).resolve().parents[2] / "wgsl" / S).read_text()
_START = _TEXT.index("    let pix = pixels[i];\n")
BODY = _TEXT[_START : _TEXT.index("\n}\n", _START)]
HEAVY = "".join(
    f"        c = sin(c * {1.0 + k / 7.0:.4f} + cos(c.yzx));\n" for k in range(40)
)
STORE = "    image[pix] = pack_rgba8(c);\n    if (EXTRAS) {"


def _guarded(condition: str, code: str) -> str:
    return f"    if ({condition}) {{\n{code}    }}\n"


VARIANTS = {
    "arithmetic, no lane": [
        (S, STORE, _guarded("i >= 100000000u", HEAVY) + STORE),
    ],
    "arithmetic, every lane": [
        (S, STORE, _guarded("i < 100000000u", HEAVY) + STORE),
    ],
    "body, no lane": [(S, BODY, _guarded("i >= 100000000u", BODY + "\n"))],
    "one store": [(S, BODY, "    let pix = pixels[i];\n    image[pix] = 0xff00ff00u;")],
}
