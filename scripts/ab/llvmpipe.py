"""What llvmpipe skips for lanes that are off: the shade pass with code behind a
condition no lane meets.

    python scripts/wgsl_ab.py large scripts/ab/llvmpipe.py


The first two variants add 40 lines of sin / cos arithmetic to every pixel, behind a
condition no invocation meets and behind one every invocation meets; the next two put
the whole body of the shade pass (shade_quads: an unsplit mesh is shaded by quads of
four pixels) behind a condition no invocation meets, or replace it by one store. The
table in docs/performance.md was measured on the per-pixel pass of the round before.
The results (docs/performance.md, "How llvmpipe runs a compute
shader"): arithmetic runs whatever the lanes' mask, loads and stores of lanes that are
off are skipped."""

from pathlib import Path

S = "compute/shade.wgsl"
_TEXT = (Path(__file__).resolve().parents[2] / "wgsl" / S).read_text()
# The body of shade_quads, the pass an unsplit mesh's pixels are shaded by.
_START = _TEXT.index("    let q = pixels[i];\n")
BODY = _TEXT[_START : _TEXT.index("\n}\n", _START)]
HEAVY = "".join(
    f"        c = sin(c * {1.0 + k / 7.0:.4f} + cos(c.yzx));\n" for k in range(40)
)
LIT = "    return Shaded(shade_point(P, N, C, d.material), B);"


def _guarded(condition: str, code: str) -> str:
    return f"    if ({condition}) {{\n{code}    }}\n"


def _heavy(condition: str) -> str:
    return (
        "    var c = shade_point(P, N, C, d.material);\n"
        + _guarded(condition, HEAVY)
        + "    return Shaded(c, B);"
    )


VARIANTS = {
    "arithmetic, no lane": [(S, LIT, _heavy("pix >= 100000000u"))],
    "arithmetic, every lane": [(S, LIT, _heavy("pix < 100000000u"))],
    "body, no lane": [(S, BODY, _guarded("i >= 100000000u", BODY + "\n"))],
    "one store": [
        (S, BODY, "    let q = pixels[i];\n    put_rgb_words(q, vec3<u32>(0xff0u));")
    ],
}
