"""Why a render would come out as background only, from the geometry alone.

A blank image says nothing; this module names the cause, in numpy, the same for every
backend (one transform of the vertices, the oracle's clipping and set-up, no
rasterization). It runs only when a render covered no pixel, so a normal render pays
for one ``coverage.any()``:

- the scene has no objects, or its objects have no faces;
- every face lies outside the view frustum (beside, above or below the view);
- every face is behind the camera, nearer than ``near`` or beyond ``far``;
- every face in view is back-facing and ``cull_backfaces = true``;
- the faces in view are degenerate, too small or edge-on: they cover no pixel centre.

It also finds a closed mesh wound inside out (negative signed volume): framed and lit
from the front, its normals point away from the lights.

The warnings are :mod:`gpu_shading.errors`' :class:`~gpu_shading.errors.RenderWarning`
subclasses (``warnings.warn``), so a test can catch them with ``pytest.warns`` and the
command line prints each as one line ``warning: ...`` on stderr.
"""

from __future__ import annotations

import warnings

import numpy as np

from . import camera as cam_mod
from . import color
from .errors import BackgroundOnlyWarning, InsideOutWarning
from .frame import SUBPIXEL, RenderResult
from .mesh import FACE_BLOCK, DrawData, prepare
from .raster import setup
from .scene import Scene

__all__ = [
    "background_only_cause",
    "closed_and_oriented",
    "signed_volume",
    "warn_if_background_only",
    "warn_if_inside_out",
]


def signed_volume(positions: np.ndarray, faces: np.ndarray) -> float | None:
    """The signed volume of a closed, consistently wound mesh, or None when it is
    not one (some edge not shared by exactly two faces in opposite directions).

    positions: float64 [N, 3]; faces: int64 [M, 3]. Divergence theorem: the sum of
    ``p0 . (p1 x p2) / 6`` over the faces; negative when the faces wind clockwise
    seen from outside, so that the vertex normals computed from them point inwards.
    Vertices at identical positions count as one.
    """
    if len(faces) == 0:
        return None
    return _closed_volume(positions, faces, _volume(positions, faces))


def _closed_volume(positions, faces, volume: float) -> float | None:
    """``volume`` when the mesh is closed and consistently wound, else None."""
    return volume if closed_and_oriented(positions, faces) else None


def _volume(positions: np.ndarray, faces: np.ndarray, geometry=None, centre=None):
    """Sum of p0 . (p1 x p2) / 6 about the bounding box's centre c: the sum does not
    depend on the origin, but its rounding does (a 1e-3 mesh at 1e4 from the origin
    has triple products of 1e12 that would cancel to a volume of 4e-9). With the
    faces' unit normals and areas at hand (``geometry``, as
    :meth:`~gpu_shading.mesh.MeshData.face_geometry` gives them), the same sum is
    ``(p0 - c) . cross`` with ``cross = 2 area N = (p1 - p0) x (p2 - p0)``: one
    gather of the faces instead of three, a block of faces at a time (the terms
    are the same, summed once). ``centre``: c, if at hand."""
    if centre is None:
        used = np.zeros(len(positions), bool)
        used[faces.ravel()] = True
        c = 0.5 * (positions[used].min(axis=0) + positions[used].max(axis=0))
    else:
        c = centre
    if geometry is not None:
        fn, area = geometry
        t = np.empty(len(faces))
        for s in range(0, len(faces), FACE_BLOCK):
            e = s + FACE_BLOCK
            cross = fn[s:e] * (2.0 * area[s:e])[:, None]
            p0 = np.take(positions, faces[s:e, 0], axis=0) - c
            t[s:e] = p0[:, 0] * cross[:, 0] + p0[:, 1] * cross[:, 1]
            t[s:e] += p0[:, 2] * cross[:, 2]
        return float(t.sum() / 6.0)
    p = positions - c  # once per vertex, then gathered per face
    p0, p1, p2 = (p[faces[:, k]] for k in range(3))
    # p0 . (p1 x p2) by components (numpy's cross shuffles axes, see mesh._cross).
    t = p0[:, 0] * (p1[:, 1] * p2[:, 2] - p1[:, 2] * p2[:, 1])
    t += p0[:, 1] * (p1[:, 2] * p2[:, 0] - p1[:, 0] * p2[:, 2])
    t += p0[:, 2] * (p1[:, 0] * p2[:, 1] - p1[:, 1] * p2[:, 0])
    return float(t.sum() / 6.0)


def _weld_equal(positions: np.ndarray) -> np.ndarray:
    """For each vertex, the index of the first vertex at the same position (a
    lexsort of the coordinates: np.unique(axis=0) sorts structured rows, twice as
    slow (docs/performance.md, "Figures behind the code"))."""
    p = positions + 0.0  # -0.0 == 0.0
    order = np.lexsort(p.T[::-1])
    sp = p[order]
    new = np.ones(len(sp), bool)
    new[1:] = (sp[1:] != sp[:-1]).any(axis=1)
    label = np.empty(len(p), np.int64)
    label[order] = order[new][np.cumsum(new) - 1]
    return label


def closed_and_oriented(positions: np.ndarray, faces: np.ndarray) -> bool:
    """Every edge shared by exactly two faces that run along it in opposite
    directions (vertices at identical positions welded first: STL files repeat
    them for every face)."""
    weld = _weld_equal(positions)
    e = weld[faces][:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    # One int64 key per edge: sorting keys is much faster than unique rows.
    n = np.int64(len(positions))
    lo, hi = np.minimum(e[:, 0], e[:, 1]), np.maximum(e[:, 0], e[:, 1])
    k = np.sort(lo * n + hi)
    # Closed: every undirected edge exactly twice (each key equals exactly one
    # neighbour in the sorted list, pairwise).
    if len(k) % 2 or (k[0::2] != k[1::2]).any() or (k[2::2] == k[1:-1:2]).any():
        return False
    directed = np.sort(e[:, 0] * n + e[:, 1])
    return not (directed[1:] == directed[:-1]).any()


def warn_if_inside_out(
    positions, faces, where: str, geometry=None, centre=None
) -> float | None:
    """Warn (:class:`InsideOutWarning`) when the mesh is closed and wound inside out;
    returns its signed volume when negative (None otherwise). The volume comes first:
    the closedness test (a sort of the edges) runs only for a negative one.
    ``geometry``: the faces' unit normals and areas, ``centre``: the bounding box
    centre of the vertices the faces use, if at hand (see :func:`_volume`)."""
    if len(faces) == 0:
        return None
    volume = _volume(positions, faces, geometry, centre)
    if volume >= 0:
        return None  # outwards or open: cheap, and the usual case
    v = _closed_volume(positions, faces, volume)
    if v is not None and v < 0:
        warnings.warn(
            InsideOutWarning(
                f"{where}: a closed mesh wound inside out (signed volume {v:.4g} < 0): "
                "its normals point inwards, so the lights reach it from behind; "
                "reverse the winding of its faces (trimesh: mesh.invert())"
            ),
            stacklevel=4,
        )
    return v


def _faces(n: int, which: str = "all") -> tuple[str, str]:
    """The subject and its verb: ('the only face', 'is') or ('all 12 faces', 'are')."""
    return ("the only face", "is") if n == 1 else (f"{which} {n:,} faces", "are")


def background_only_cause(scene: Scene, draw: DrawData | None = None) -> str | None:
    """Why no pixel of ``scene`` can be covered, or None when some face reaches the
    raster stage with a pixel centre inside its bounding box (the render then
    normally covers something; a sliver between pixel centres can still miss).

    ``draw``: the scene's :func:`~gpu_shading.mesh.prepare` output, when at hand.
    """
    if not scene.objects:
        return "the scene has no objects"
    draw = draw if draw is not None else prepare(scene)
    n = draw.n_faces
    if n == 0:
        return (
            "the mesh has no faces"
            if len(scene.objects) == 1
            else ("the objects have no faces")
        )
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
        all_n, are = _faces(n)
        if behind.all():
            return f"{all_n} {are} behind the camera ({where}); {hint}"
        if near.all():
            return f"{all_n} {are} nearer than near = {cam.near:g} ({span}); {hint}"
        if far.all():
            return f"{all_n} {are} beyond far = {cam.far:g} ({span}); {hint}"
        if beside.all():
            return f"{all_n} {are} outside the view frustum ({where}); {hint}"
        return (
            f"{all_n} {are} outside the view volume: {int(behind.sum()):,} behind the "
            f"camera, {int(near.sum()):,} nearer than near = {cam.near:g}, "
            f"{int(far.sum()):,} beyond far = {cam.far:g}, {int(beside.sum()):,} "
            f"beside the view ({where}; {span}); {hint}"
        )
    tris = setup(draw, scene.with_shading(cull_backfaces=False))
    small = (
        f"too small or seen edge-on: {{}} no pixel centre at {W}x{H} (move the "
        f"camera closer, or {hint})"
    )
    if len(tris.face) == 0:
        in_view = ~(behind | near | far | beside)
        faces, are = _faces(int(in_view.sum()), "the")
        if (np.linalg.norm(draw.face_normals, axis=1) == 0)[in_view].all():
            return f"{faces} in view {are} degenerate (zero area)"
        # Snapped to the 1/256 px grid, the corners of every face fell on a line.
        cover = "it covers" if are == "is" else "they cover"
        return f"{faces} in view {are} {small.format(cover)}"
    if scene.shading.cull_backfaces and len(setup(draw, scene).face) == 0:
        faces, are = _faces(len(np.unique(tris.face)))
        return (
            f"{faces} in view {are} facing away from the camera and "
            "cull_backfaces = true (is the mesh wound clockwise, inside out?)"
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
        faces, are = _faces(len(np.unique(tris.face)), "the")
        cover = "it covers" if are == "is" else "they cover"
        return f"{faces} in view {are} {small.format(cover)}"
    return None


def warn_if_background_only(scene: Scene, result: RenderResult) -> str | None:
    """Warn (:class:`BackgroundOnlyWarning`) when ``result`` covers no pixel, naming
    the cause; returns the message, or None when something was drawn.

    With a G-buffer its coverage decides; without one the geometry does
    (:func:`background_only_cause`), but only when every pixel equals the background,
    so a normal render pays for one comparison of the 8-bit image.
    """
    gbuffer = result.loaded("gbuffer")  # never renders again to get one
    if gbuffer is not None:
        if gbuffer.coverage.any():
            return None
    else:
        bg = np.asarray(scene.output.background, np.float64).reshape(1, 1, 3)
        lut = color.gamma_lut(scene.output.gamma)
        bg8 = color.apply_lut(np.clip(bg, 0.0, 1.0), lut)
        # A sparse sample first: a drawn image almost always differs there, and
        # the full comparison (a pass over every pixel) is then never made.
        if not (result.image[::7, ::7] == bg8).all():
            return None
        if not (result.image == bg8).all():
            return None
    cause = background_only_cause(scene)
    if cause is None:
        if gbuffer is None:  # drawn, only as dark as the background
            return None
        cause = "the faces in view fall between the pixel centres"
    message = f"{scene.source}: the image is background only: {cause}"
    warnings.warn(BackgroundOnlyWarning(message), stacklevel=4)  # the caller of render
    return message
