"""Why a render would come out as background only, from the geometry alone.

A blank image says nothing; this module names the cause, in numpy, the same for every
backend and cheap next to a render (one transform of the vertices, the oracle's
clipping and set-up, no rasterization):

- the scene has no objects, or its objects have no faces;
- every face lies outside the view frustum (beside, above or below the view);
- every face is behind the camera, nearer than ``near`` or beyond ``far``;
- every face in view is back-facing and ``cull_backfaces = true``;
- the faces in view are all degenerate or too small to cover a pixel centre.

Warnings are :class:`RenderWarning` subclasses (``warnings.warn``), so a test can catch
them with ``pytest.warns`` and the command line prints each as one line
``warning: ...`` on stderr.
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the scene module imports this one for its warning class
    from .mesh import DrawData
    from .reference import RenderResult
    from .scene import Scene


class RenderWarning(UserWarning):
    """A scene or a render that is legal but will not show what was probably meant."""


class NoLightsWarning(RenderWarning):
    """A scene with objects but no lights: every object renders black."""


class BackgroundOnlyWarning(RenderWarning):
    """A render in which no pixel is covered; the message names the cause."""


def _counted(n: int, what: str) -> str:
    return f"{n:,} {what}" + ("" if n == 1 else "s")


def background_only_cause(scene: Scene, draw: DrawData | None = None) -> str | None:
    """Why no pixel of ``scene`` can be covered, or None when some face reaches the
    raster stage with a pixel centre inside its bounding box (the render then
    normally covers something; a sliver between pixel centres can still miss).

    ``draw``: the scene's :func:`~gpu_shading.mesh.prepare` output, when at hand.
    """
    from . import camera as cam_mod
    from .mesh import prepare
    from .reference import SUBPIXEL, setup

    if not scene.objects:
        return "the scene has no objects"
    draw = draw if draw is not None else prepare(scene)
    n = draw.n_faces
    if n == 0:
        return "the objects have no faces"
    W, H = scene.output.width, scene.output.height
    cam = scene.camera
    clip = (
        np.c_[draw.positions, np.ones(len(draw.positions))]
        @ cam_mod.clip_from_world(cam, W, H).T
    )[draw.faces]  # [M, 3, 4]
    x, y, z, w = (clip[..., k] for k in range(4))
    # A face is outside a frustum plane when all three corners are (WebGPU clip
    # space: -w <= x, y <= w and 0 <= z <= w).
    behind = (w <= 0).all(1)
    near = (z < 0).all(1) & ~behind
    far = (z > w).all(1) & ~behind & ~near
    sides = (x < -w).all(1) | (x > w).all(1) | (y < -w).all(1) | (y > w).all(1)
    beside = sides & ~behind & ~near & ~far
    where = (
        f"camera at {np.round(cam.eye, 6).tolist()} looking at "
        f"{np.round(cam.target, 6).tolist()}"
    )
    hint = "set [camera] fit = true (or leave out eye and target) to frame the objects"
    if (behind | near | far | beside).all():
        dist = np.linalg.norm(draw.positions - np.asarray(cam.eye), axis=1)
        span = f"the vertices are {dist.min():.4g} to {dist.max():.4g} from the eye"
        all_n = f"all {_counted(n, 'face')}"
        if behind.all():
            return f"{all_n} are behind the camera ({where}); {hint}"
        if near.all():
            return f"{all_n} are nearer than near = {cam.near:g} ({span}); {hint}"
        if far.all():
            return f"{all_n} are beyond far = {cam.far:g} ({span}); {hint}"
        if beside.all():
            return f"{all_n} lie outside the view frustum ({where}); {hint}"
        return (
            f"{all_n} are outside the view volume: {int(behind.sum()):,} behind the "
            f"camera, {int(near.sum()):,} nearer than near = {cam.near:g}, "
            f"{int(far.sum()):,} beyond far = {cam.far:g}, {int(beside.sum()):,} "
            f"beside the view ({where}; {span}); {hint}"
        )
    tris = setup(draw, scene.with_shading(cull_backfaces=False))
    small = (
        f"too small to cover a pixel centre at {W}x{H} (move the camera closer, or "
        f"{hint})"
    )
    if len(tris.face) == 0:
        in_view = ~(behind | near | far | beside)
        flat = np.linalg.norm(draw.face_normals, axis=1) == 0
        if flat[in_view].all():
            return f"the {_counted(int(in_view.sum()), 'face')} in view have no area"
        # Snapped to the 1/256 px grid, every corner of every face fell together.
        return f"the {_counted(int(in_view.sum()), 'face')} in view are {small}"
    if scene.shading.cull_backfaces and len(setup(draw, scene).face) == 0:
        return (
            f"all {_counted(len(np.unique(tris.face)), 'face')} in view face away "
            "from the camera and cull_backfaces = true (is the mesh wound "
            "clockwise, inside out?)"
        )
    if scene.shading.cull_backfaces:
        tris = setup(draw, scene)
    # Pixel centres sit at (i + 0.5) * SUBPIXEL in snapped units.
    half = SUBPIXEL // 2

    def first_centre(lo):  # smallest i with a centre >= lo
        return -((half - lo) // SUBPIXEL)

    def last_centre(hi):  # largest i with a centre <= hi
        return (hi - half) // SUBPIXEL

    i0 = np.maximum(first_centre(tris.X.min(1)), 0)
    i1 = np.minimum(last_centre(tris.X.max(1)), W - 1)
    j0 = np.maximum(first_centre(tris.Y.min(1)), 0)
    j1 = np.minimum(last_centre(tris.Y.max(1)), H - 1)
    if not ((i0 <= i1) & (j0 <= j1)).any():
        return f"the {_counted(len(np.unique(tris.face)), 'face')} in view are {small}"
    return None


def warn_if_background_only(scene: Scene, result: RenderResult) -> str | None:
    """Warn (:class:`BackgroundOnlyWarning`) when ``result`` covers no pixel, naming
    the cause; returns the message, or None when something was drawn.

    With a G-buffer its coverage decides; without one the geometry does
    (:func:`background_only_cause`), but only when every pixel equals the background,
    so a normal render pays for one comparison of the 8-bit image.
    """
    if result.gbuffer is not None:
        if result.gbuffer.coverage.any():
            return None
    else:
        from . import color

        bg = np.asarray(scene.output.background, np.float64).reshape(1, 1, 3)
        lut = color.gamma_lut(scene.output.gamma)
        bg8 = color.apply_lut(np.clip(bg, 0.0, 1.0), lut)
        if not (result.image == bg8).all():
            return None
    cause = background_only_cause(scene)
    if cause is None:
        if result.gbuffer is None:  # drawn, only as dark as the background
            return None
        cause = "the faces in view fall between the pixel centres"
    message = f"{scene.source}: the image is background only: {cause}"
    warnings.warn(BackgroundOnlyWarning(message), stacklevel=3)
    return message
