"""Option types the ``gpu-shading`` command and the viewer's ``gpu-shading view``
share (argparse ``type=`` functions: a bad value is one line naming the option)."""

from __future__ import annotations

import argparse

from .scene.validate import MAX_SIZE


def parse_size(text: str) -> tuple[int, int]:
    """``WxH`` -> (width, height), for ``--size`` options."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--size {text!r}: expected WxH, e.g. 640x480"
        ) from None
    if not (1 <= w <= MAX_SIZE and 1 <= h <= MAX_SIZE):
        raise argparse.ArgumentTypeError(
            f"--size {text!r}: width and height must be in [1, {MAX_SIZE}]"
        )
    return w, h
