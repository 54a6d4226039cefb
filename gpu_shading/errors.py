"""What bad input and surprising scenes raise and warn: the bottom layer of the package,
imported by every other.

Errors are ValueError/RuntimeError subclasses so callers can catch them generically;
warnings are :class:`RenderWarning` subclasses (``warnings.warn``), so a test can catch
them with ``pytest.warns`` and the command line prints each as one line
``warning: ...`` on stderr.
"""

from __future__ import annotations

from typing import Any


class SceneError(ValueError):
    """A scene file or Scene is invalid; the message names file, key path and value."""


class MeshError(ValueError):
    """Mesh data is invalid (NaN/Inf, index out of range); names the first bad index."""


class DeviceError(RuntimeError):
    """No usable wgpu adapter, or the request exceeds what the device allows."""


class RenderWarning(UserWarning):
    """A scene or a render that is legal but will not show what was probably meant."""


class NoLightsWarning(RenderWarning):
    """A scene with objects but no lights: every object renders black."""


class BackgroundOnlyWarning(RenderWarning):
    """A render in which no pixel is covered; the message names the cause."""


class InsideOutWarning(RenderWarning):
    """A closed mesh wound clockwise seen from outside: its normals point inwards."""


class FileFeatureWarning(RenderWarning):
    """A mesh file uses what this renderer does not simulate (textures, opacity,
    skins, ...) or names a file that is missing (an OBJ's .mtl): rendering goes on
    without it. One warning per file and feature."""


def one_line(message: Any, limit: int = 2000) -> str:
    """An exception's (or warning's) message on one line, cut to ``limit``
    characters: errors are one line on stderr and in a batch's log."""
    msg = " ".join(str(message).split("\n"))
    return msg if len(msg) <= limit else msg[: limit - 3] + "..."


def short_repr(value: Any, limit: int = 120) -> str:
    """``repr(value)`` cut to ``limit`` characters, for one-line error messages (an
    inline mesh or a 5,000-digit integer must not flood the terminal)."""
    try:
        s = repr(value)
    except ValueError:  # int too long for str() (sys.set_int_max_str_digits)
        return f"<an integer of about {int(value.bit_length() * 0.30103):,} digits>"
    if len(s) <= limit:
        return s
    return f"{s[: limit - 20]}... ({len(s):,} characters)"
