"""Camera matrices (float64), named destination-from-source.

WebGPU conventions: right-handed view space looking down -z, clip-space depth in
[0, w] (NDC z in [0, 1]), NDC y up. All backends receive these matrices as input.
"""

from __future__ import annotations

import math

import numpy as np

from .scene.model import Camera, Projection


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` of two 3-vectors, the same products and differences (np.cross
    spends most of a call on its axis handling, and a viewer makes a camera every
    frame)."""
    x = a[1] * b[2] - a[2] * b[1]
    y = a[2] * b[0] - a[0] * b[2]
    return np.array([x, y, a[0] * b[1] - a[1] * b[0]])


def view_from_world(cam: Camera) -> np.ndarray:
    """Look-at matrix ``float64 [4, 4]``."""
    eye = np.asarray(cam.eye, dtype=np.float64)
    f = np.asarray(cam.target, dtype=np.float64) - eye
    f /= np.linalg.norm(f)
    # up is scaled to a unit max-component first: its length is irrelevant, and a
    # huge or tiny one must not overflow or underflow the cross product.
    up = np.asarray(cam.up, dtype=np.float64)
    s = _cross(f, up / np.max(np.abs(up)))
    s /= np.linalg.norm(s)
    u = _cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def clip_from_view(cam: Camera, aspect: float) -> np.ndarray:
    """Projection ``float64 [4, 4]``: view depth [-near, -far] to z_ndc [0, 1]."""
    n, f = cam.near, cam.far
    m = np.zeros((4, 4))
    if cam.projection == Projection.PERSPECTIVE:
        t = 1.0 / np.tan(np.radians(cam.fov_deg) / 2.0)
        m[0, 0], m[1, 1] = t / aspect, t
        m[2, 2], m[2, 3] = f / (n - f), n * f / (n - f)
        m[3, 2] = -1.0
    else:
        h = cam.height
        m[0, 0], m[1, 1] = 2.0 / (h * aspect), 2.0 / h
        m[2, 2], m[2, 3] = 1.0 / (n - f), n / (n - f)
        m[3, 3] = 1.0
    return m


def clip_from_world(cam: Camera, width: int, height: int) -> np.ndarray:
    return clip_from_view(cam, width / height) @ view_from_world(cam)


def view_direction(cam: Camera) -> np.ndarray:
    """Unit vector from the target towards the eye: V for an orthographic camera,
    whose viewer is at infinity."""
    v = np.subtract(cam.eye, cam.target).astype(np.float64)
    return v / np.linalg.norm(v)


def pixel_rays(
    cam: Camera, width: int, height: int, x: np.ndarray, y: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """World-space rays through window points: the inverse of ``clip_from_world``.

    ``x``, ``y``: float64 [...] window coordinates in pixels (x right, y down; the
    centre of pixel (i, j) is (i + 0.5, j + 0.5)). Returns (origins, directions),
    float64 [..., 3] each: the origin on the near plane (NDC z = 0), the direction
    unit length towards the far plane.
    """
    world_from_clip = np.linalg.inv(clip_from_world(cam, width, height))
    ndc_x = np.asarray(x, np.float64) / width * 2.0 - 1.0
    ndc_y = 1.0 - np.asarray(y, np.float64) / height * 2.0

    def unproject(z: float) -> np.ndarray:
        p = np.stack([ndc_x, ndc_y, np.full_like(ndc_x, z), np.ones_like(ndc_x)], -1)
        q = p @ world_from_clip.T
        return q[..., :3] / q[..., 3:]

    o = unproject(0.0)
    d = unproject(1.0) - o
    return o, d / np.linalg.norm(d, axis=-1, keepdims=True)


def camera_degeneracy(cam: Camera) -> tuple[str, str] | None:
    """``(field, why)`` when the look-at frame of ``cam`` is undefined, else None.

    Both tests are relative, so they do not depend on the scene's scale: the eye must
    differ from the target by more than float64 rounding of their coordinates
    (``|target - eye| > 1e-12 max(|eye|, |target|)``), and the angle between ``up``
    and the view direction must exceed ~1e-9 rad (both vectors normalised first).
    ``cam``'s eye, target and up must be finite. Plain floats: a viewer validates a
    new camera every frame, and numpy's calls on 3-vectors cost more than the
    arithmetic.
    """
    eye, target, up = cam.eye, cam.target, cam.up
    view = [t - e for t, e in zip(target, eye, strict=True)]
    scale = max(max(abs(x) for x in eye), max(abs(x) for x in target))
    dist = max(abs(x) for x in view)
    if dist == 0.0 or dist <= 1e-12 * scale:
        return "target", "must differ from eye (relative to their size)"
    up_max = max(abs(x) for x in up)
    if up_max == 0.0:
        return "up", "must not be the zero vector"
    f = [x / dist for x in view]
    u = [x / up_max for x in up]
    nf, nu = math.sqrt(sum(x * x for x in f)), math.sqrt(sum(x * x for x in u))
    f, u = [x / nf for x in f], [x / nu for x in u]
    c = (
        f[1] * u[2] - f[2] * u[1],
        f[2] * u[0] - f[0] * u[2],
        f[0] * u[1] - f[1] * u[0],
    )
    if math.sqrt(sum(x * x for x in c)) < 1e-9:
        return "up", "must not be parallel to the view direction"
    return None
