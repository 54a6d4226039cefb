"""The base of the package's enums: a named choice that is also its name."""

from __future__ import annotations

from enum import StrEnum


class Choice(StrEnum):
    """A string enum whose members compare equal to (and hash like) the names a
    scene file uses, and print as them: ``ShadingMode("phong") == "phong"``,
    ``repr(ShadingMode.PHONG) == "'phong'"``."""

    def __repr__(self) -> str:
        return repr(self.value)

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """Every member's name, in definition order."""
        return tuple(m.value for m in cls)
