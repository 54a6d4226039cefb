"""The shading modes of lecture 6.4 as one object: where the illumination model is
evaluated and what is interpolated.

==========  ==============================  ===================================
mode        illumination model evaluated    interpolated across the triangle
==========  ==============================  ===================================
flat        once per face, at its sample    nothing (one colour per face)
            point with the face normal
gouraud     at the vertices                 the vertex colours
phong       at every pixel                  position, normal (renormalised), colour
==========  ==============================  ===================================

Every backend asks a :class:`ShadingMode` instead of comparing mode names; the scene
model turns a name into one (:class:`gpu_shading.scene.Shading`). Where flat shading
samples a face (:class:`FlatSample`) and how attributes are interpolated across the
screen (:class:`Interpolation`) are enums of the same kind.
"""

from __future__ import annotations

import numpy as np

from .enums import Choice


class ShadingMode(Choice):
    FLAT = "flat"
    GOURAUD = "gouraud"
    PHONG = "phong"

    @property
    def index(self) -> int:
        """The WGSL ``MODE`` override constant (compute_shade.wgsl): 0, 1, 2."""
        return _INDEX[self]

    @property
    def per_face(self) -> bool:
        """Lit once per face (flat)."""
        return self is ShadingMode.FLAT

    @property
    def per_vertex(self) -> bool:
        """Lit at the vertices, colours interpolated (Gouraud)."""
        return self is ShadingMode.GOURAUD

    @property
    def per_pixel(self) -> bool:
        """Lit at every pixel from interpolated normals (Phong)."""
        return self is ShadingMode.PHONG

    @property
    def uses_vertex_normals(self) -> bool:
        """Reads the mesh's vertex normals (Gouraud and Phong); flat uses the face
        normal."""
        return self is not ShadingMode.FLAT


_INDEX = {ShadingMode.FLAT: 0, ShadingMode.GOURAUD: 1, ShadingMode.PHONG: 2}
SHADING_MODES = ShadingMode.names()


class FlatSample(Choice):
    """Where flat shading evaluates the illumination model on a face."""

    CENTROID = "centroid"
    FIRST_VERTEX = "first_vertex"


FLAT_SAMPLES = FlatSample.names()


class Interpolation(Choice):
    """How vertex attributes are interpolated across a triangle on screen:
    ``perspective``-correct (barycentrics in the original triangle, divided by w) or
    in ``screen`` space (the lecture's scanline interpolation, affine on screen)."""

    PERSPECTIVE = "perspective"
    SCREEN = "screen"


INTERPOLATIONS = Interpolation.names()


def flat_samples(
    positions: np.ndarray, colors: np.ndarray, faces: np.ndarray, sample: str
) -> tuple[np.ndarray, np.ndarray]:
    """The point and colour at which flat shading lights each face.

    positions, colors: float64 [N, 3]; faces: int [M, 3]; sample: a
    :class:`FlatSample`. Returns (P, C) float64 [M, 3]: the mean of the corners
    (``centroid``, in float64) or corner 0 (``first_vertex``).
    In WGSL: ``light_faces`` in compute/shade.wgsl (``FLAT_CENTROID``), from the
    same corners.
    """
    if FlatSample(sample) is FlatSample.CENTROID:
        return positions[faces].mean(axis=1), colors[faces].mean(axis=1)
    return positions[faces[:, 0]], colors[faces[:, 0]]
