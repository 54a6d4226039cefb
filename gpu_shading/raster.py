"""The oracle's raster core (rules 1-7 of :mod:`gpu_shading.backends.reference`):
transform, clip, snap, orient, rasterize exactly in int64 with an exact integer depth,
and the G-buffer. Every value the visibility of a pixel depends on is defined to the
bit, so the compute backend computes the same ones (``wgsl/compute/rule_exact.wgsl``).
"""

from __future__ import annotations

import numpy as np

from . import camera
from .frame import SUBPIXEL, GBuffer, ScreenTriangles, guard, plane_distances
from .mesh import DrawData
from .scene import Scene

#: Pixels expanded per raster batch (bounds peak memory).
BATCH_PIXELS = 1 << 21
#: Fractional bits of the fixed-point depth (raster rule 7): Z = floor(2^28 z_ndc).
#: 28 keeps every product of the exact tests below 2^53 (see vertex_depth).
DEPTH_BITS = 28
DEPTH_ONE = 1 << DEPTH_BITS


# --------------------------------------------------------------------------- rule 1


def clip_from_eye(scene: Scene) -> np.ndarray:
    """``clip_from_world @ translate(eye)`` float64 [4, 4]: the camera matrix for
    positions relative to the eye (the compute backend uploads the same, rounded to
    float32, as ``gpu.packing.clip_from_gpu``)."""
    W, H = scene.output.width, scene.output.height
    world_from_eye = np.eye(4)
    world_from_eye[:3, 3] = np.asarray(scene.camera.eye, np.float64)
    return camera.clip_from_world(scene.camera, W, H) @ world_from_eye


def transform(p32: np.ndarray, m32: np.ndarray) -> np.ndarray:
    """Raster rule 1: clip-space vertices float64 [N, 4] holding float32 values.

    p32: float32 [N, 3] positions relative to the eye; m32: float32 [4, 4]. Each
    coordinate is ``((m_j0 x + m_j1 y) + m_j2 z) + m_j3`` in float64 -- every product
    of two float32 values is exact in float64, so fused or not the sums round the
    same -- then rounded to float32. Elementwise, in this order (no matmul: BLAS may
    sum in another order)."""
    p = p32.astype(np.float64)
    m = m32.astype(np.float64)
    out = np.empty((len(p), 4))
    for j in range(4):
        out[:, j] = ((m[j, 0] * p[:, 0] + m[j, 1] * p[:, 1]) + m[j, 2] * p[:, 2]) + m[
            j, 3
        ]
    return out.astype(np.float32).astype(np.float64)


# --------------------------------------------------------------------------- geometry


def _clip_polygons(clip: np.ndarray, bary: np.ndarray, g: tuple[float, float]):
    """Sutherland-Hodgman on a batch of triangles, vectorised over the batch: against
    each plane in turn, in float64, the new vertices rounded to float32 after each.

    clip: [K, 3, 4], bary: [K, 3, 3]. Returns polygons [K, 9, 4], [K, 9, 3], counts [K].
    """
    K = len(clip)
    n_planes = 6
    cap = 3 + n_planes
    poly = np.zeros((K, cap, 4))
    pb = np.zeros((K, cap, 3))
    poly[:, :3], pb[:, :3] = clip, bary
    count = np.full(K, 3)
    rows = np.arange(K)
    for p in range(n_planes):
        d = plane_distances(poly, g)[..., p]
        out = np.zeros_like(poly)
        ob = np.zeros_like(pb)
        oc = np.zeros(K, dtype=np.int64)
        for i in range(cap):
            active = i < count
            j = np.where(i + 1 < count, i + 1, 0)
            di, dj = d[:, i], d[rows, j]
            vi, vj = poly[:, i], poly[rows, j]
            bi, bj = pb[:, i], pb[rows, j]
            keep = active & (di >= 0)
            out[rows[keep], oc[keep]] = vi[keep]
            ob[rows[keep], oc[keep]] = bi[keep]
            oc += keep
            cross = active & ((di >= 0) != (dj >= 0))
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.where(cross, di / np.where(cross, di - dj, 1.0), 0.0)
            vx = vi + t[:, None] * (vj - vi)
            bx = bi + t[:, None] * (bj - bi)
            out[rows[cross], oc[cross]] = vx[cross]
            ob[rows[cross], oc[cross]] = bx[cross]
            oc += cross
        poly, pb, count = out.astype(np.float32).astype(np.float64), ob, oc
    return poly, pb, count


def clip_triangles(clip_v: np.ndarray, faces: np.ndarray, width: int, height: int):
    """Cull and clip the scene's triangles in clip space.

    clip_v: float64 [N, 4]; faces: int64 [M, 3]. Returns (clip [T, 3, 4],
    bary [T, 3, 3], face [T]) of triangles that lie inside every clip plane.
    """
    g = guard(width, height)
    tri = clip_v[faces]  # [M, 3, 4]
    d = plane_distances(tri, g)  # [M, 3, 6]
    outside_all = (d < 0).all(axis=1).any(axis=1)
    needs_clip = (d < 0).any(axis=(1, 2)) & ~outside_all
    inside = ~outside_all & ~needs_clip
    eye3 = np.broadcast_to(np.eye(3), (int(inside.sum()), 3, 3))
    clip_l, bary_l, face_l = [tri[inside]], [eye3], [np.nonzero(inside)[0]]
    idx = np.nonzero(needs_clip)[0]
    if len(idx):
        poly, pb, count = _clip_polygons(
            tri[idx], np.broadcast_to(np.eye(3), (len(idx), 3, 3)).copy(), g
        )
        for k in range(1, poly.shape[1] - 1):  # fan from vertex 0
            ok = count >= k + 2
            if not ok.any():
                break
            sel = [0, k, k + 1]
            clip_l.append(poly[ok][:, sel])
            bary_l.append(pb[ok][:, sel])
            face_l.append(idx[ok])
    return (
        np.concatenate(clip_l),
        np.concatenate(bary_l),
        np.concatenate(face_l).astype(np.int64),
    )


def _floor_ratio(num: np.ndarray, w: np.ndarray, s: float) -> np.ndarray:
    """floor(s (num / w + 1) / 2 + 1/2) exactly, for float32 values num, w > 0 and
    s = 256 size (so 128 size (num/w + 1) + 1/2: rules 3-4). A float64 candidate,
    then one exact test each way: X is right iff (2X - 1 - s) w <= s num <
    (2X + 1 - s) w, products of a < 2^26 integer and a float32 (exact in float64)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        X = np.floor((num / w + 1.0) * (0.5 * s) + 0.5)
    X = np.where(np.isfinite(X), X, 0.0)
    sn = s * num
    X = np.where((2.0 * X - 1.0 - s) * w > sn, X - 1.0, X)
    X = np.where((2.0 * X + 1.0 - s) * w <= sn, X + 1.0, X)
    return X.astype(np.int64)


def vertex_depth(z: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Raster rule 7: Z = floor(2^28 z / w), clamped to [0, 2^28], exactly (int64),
    for float32 values z, w > 0: a float64 candidate (clamped to [-1, 2^28 + 1]),
    then one exact test each way, q w <= 2^28 z < (q + 1) w (|q| <= 2^28 + 2, so
    q w has at most 53 bits)."""
    one = float(DEPTH_ONE)
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.floor(z / w * one)
    q = np.clip(np.where(np.isnan(q), 0.0, q), -1.0, one + 1.0)
    zs = z * one
    q = np.where(q * w > zs, q - 1.0, np.where((q + 1.0) * w <= zs, q + 1.0, q))
    return np.clip(q, 0.0, one).astype(np.int64)


def snap(clip: np.ndarray, width: int, height: int):
    """Viewport and snapping of clip-space vertices [..., 4] (float32 values, w > 0):
    rules 3-4 and 7, exact.

    Returns (X, Y int64 in 1/256 px, z float64: the fixed-point depth Z / 2^28)."""
    x, y, z, w = clip[..., 0], clip[..., 1], clip[..., 2], clip[..., 3]
    X = _floor_ratio(x, w, float(SUBPIXEL * width))
    Y = _floor_ratio(-y, w, float(SUBPIXEL * height))
    return X, Y, vertex_depth(z, w) / float(DEPTH_ONE)


def setup(draw: DrawData, scene: Scene) -> ScreenTriangles:
    """Transform, clip, snap and orient the scene's triangles (steps 1-5)."""
    W, H = scene.output.width, scene.output.height
    eye = np.asarray(scene.camera.eye, np.float64)
    p32 = (np.asarray(draw.positions, np.float64) - eye).astype(np.float32)
    clip_v = transform(p32, clip_from_eye(scene).astype(np.float32))
    clip, bary, face = clip_triangles(clip_v, draw.faces, W, H)
    X, Y, z = snap(clip, W, H)
    return orient(X, Y, z, clip[..., 3], face, bary, scene.shading.cull_backfaces)


def signed_area(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Twice the signed area in window coordinates (int64 [T]); front faces < 0."""
    return (X[:, 1] - X[:, 0]) * (Y[:, 2] - Y[:, 0]) - (Y[:, 1] - Y[:, 0]) * (
        X[:, 2] - X[:, 0]
    )


def orient(X, Y, z, w, face, bary, cull_backfaces: bool) -> ScreenTriangles:
    """Drop degenerate (and, when culling, back-facing) triangles; reorder the rest
    to positive signed area."""
    area = signed_area(X, Y)
    keep = (area < 0) if cull_backfaces else (area != 0)
    flip = area[keep] < 0
    order = np.where(flip[:, None], [0, 2, 1], [0, 1, 2])

    def take(a):
        a = a[keep]
        return np.take_along_axis(
            a, order.reshape(order.shape + (1,) * (a.ndim - 2)), axis=1
        )

    return ScreenTriangles(take(X), take(Y), take(z), take(w), face[keep], take(bary))


# --------------------------------------------------------------------------- raster


def _top_left(dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
    return ((dy == 0) & (dx > 0)) | (dy < 0)


def fixed_depth(z: np.ndarray) -> np.ndarray:
    """The fixed-point vertex depths Z int64 [..., 3] of screen triangles whose z
    (float64) came from :func:`snap` (exactly Z / 2^28); other given depths are
    quantised the same way, floor(2^28 z) clamped to [0, 2^28]."""
    return np.clip(np.floor(np.asarray(z) * DEPTH_ONE), 0, DEPTH_ONE).astype(np.int64)


def pixel_depth(E: np.ndarray, Z: np.ndarray, area: np.ndarray) -> np.ndarray:
    """Raster rule 7: D = floor((E_0 Z_0 + E_1 Z_1 + E_2 Z_2) / A) exactly, int64 [n].

    E: int64 [n, 3] edge functions of pixel centres inside (0 <= E_k <= A < 2^48);
    Z: int64 [n, 3] fixed-point vertex depths (<= 2^28); area: int64 [n] (A > 0).
    As Z_0 + floor((E_1 dZ_1 + E_2 dZ_2) / A) (sum E_k = A), the numerator split as
    h 2^24 + l (E_k = (E_k >> 24) 2^24 + (E_k & (2^24 - 1))) and divided by long
    division in int64: no product exceeds 2^60."""
    dZ1, dZ2 = Z[:, 1] - Z[:, 0], Z[:, 2] - Z[:, 0]
    mask = (1 << 24) - 1
    h = (E[:, 1] >> 24) * dZ1 + (E[:, 2] >> 24) * dZ2  # |h| <= 2^5 A
    lo = (E[:, 1] & mask) * dZ1 + (E[:, 2] & mask) * dZ2  # |lo| < 2^53
    q1, r1 = np.divmod(h, area)  # h = q1 A + r1, 0 <= r1 < A
    q2, r2 = np.divmod(r1 << 12, area)
    q3, r3 = np.divmod(r2 << 12, area)  # r1 2^24 = (q2 2^12 + q3) A + r3
    q4 = (r3 + lo) // area
    return Z[:, 0] + (q1 << 24) + (q2 << 12) + q3 + q4


def rasterize(tris: ScreenTriangles, width: int, height: int):
    """Exact integer rasterization with the top-left rule and an exact depth test.

    Returns (tri_index int64 [H, W] into ``tris`` (-1 empty), depth float64 [H, W]
    (the winner's fixed-point depth D / 2^28, inf where empty), b float64 [H, W, 3]
    screen-space barycentrics in the winning screen triangle).
    """
    X, Y = tris.X, tris.Y
    T = len(X)
    best_d = np.full(width * height, np.iinfo(np.int64).max, dtype=np.int64)
    best_t = np.full(width * height, -1, dtype=np.int64)
    best_key = np.full(width * height, np.iinfo(np.int64).max, dtype=np.int64)
    best_b = np.zeros((width * height, 3))

    def result():
        depth = np.where(best_t >= 0, best_d / float(DEPTH_ONE), np.inf)
        return (
            best_t.reshape(height, width),
            depth.reshape(height, width),
            best_b.reshape(height, width, 3),
        )

    if T == 0:
        return result()
    half = SUBPIXEL // 2
    # Pixel index ranges whose centres (256 i + 128) lie inside the bounding box.
    x0 = np.maximum(0, -((half - X.min(axis=1)) // SUBPIXEL))
    x1 = np.minimum(width - 1, (X.max(axis=1) - half) // SUBPIXEL)
    y0 = np.maximum(0, -((half - Y.min(axis=1)) // SUBPIXEL))
    y1 = np.minimum(height - 1, (Y.max(axis=1) - half) // SUBPIXEL)
    nx = np.maximum(0, x1 - x0 + 1)
    ny = np.maximum(0, y1 - y0 + 1)
    live = np.nonzero((nx > 0) & (ny > 0))[0]
    # Work items: (triangle, first row, rows) with at most BATCH_PIXELS pixels each.
    band = np.maximum(1, BATCH_PIXELS // np.maximum(nx[live], 1))
    n_bands = -(-ny[live] // band)
    item_t = np.repeat(live, n_bands)
    k = np.arange(len(item_t)) - np.repeat(np.cumsum(n_bands) - n_bands, n_bands)
    item_band = np.repeat(band, n_bands)
    item_y0 = y0[item_t] + k * item_band
    item_ny = np.minimum(item_band, y1[item_t] - item_y0 + 1)
    item_px = nx[item_t] * item_ny

    area_i = signed_area(X, Y)
    area = area_i.astype(np.float64)
    Z = fixed_depth(tris.z)
    edges = [(1, 2), (2, 0), (0, 1)]  # w_k is the edge opposite vertex k
    dX = np.stack([X[:, b] - X[:, a] for a, b in edges], axis=1)
    dY = np.stack([Y[:, b] - Y[:, a] for a, b in edges], axis=1)
    bias = np.where(_top_left(dX, dY), 0, -1)  # E + bias >= 0 <=> inside

    start = 0
    cum = np.cumsum(item_px)
    while start < len(item_t):
        stop = int(
            np.searchsorted(
                cum, (cum[start - 1] if start else 0) + BATCH_PIXELS, side="right"
            )
        )
        stop = max(stop, start + 1)
        it = slice(start, stop)
        t_i, cnt = item_t[it], item_px[it]
        t = np.repeat(t_i, cnt)
        local = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        ncols = nx[t]
        px = x0[t] + local % ncols
        py = np.repeat(item_y0[it], cnt) + local // ncols
        PX = px * SUBPIXEL + half
        PY = py * SUBPIXEL + half
        inside = np.ones(len(t), dtype=bool)
        E = np.empty((len(t), 3), dtype=np.int64)
        for e, (a, _) in enumerate(edges):
            E[:, e] = dX[t, e] * (PY - Y[t, a]) - dY[t, e] * (PX - X[t, a])
            inside &= E[:, e] + bias[t, e] >= 0
        t, px, py, E = t[inside], px[inside], py[inside], E[inside]
        b = E / area[t, None]
        # The exact fixed-point depth: coplanar triangles of one constant depth tie
        # exactly, and every tie goes to the lower (face, index).
        d = pixel_depth(E, Z[t], area_i[t])
        pix = py * width + px
        key = tris.face[t]
        # Within the batch: lowest depth, then lowest (face, index), per pixel.
        o = np.lexsort((t, key, d, pix))
        pix, d, key, t, b = pix[o], d[o], key[o], t[o], b[o]
        first = np.ones(len(pix), dtype=bool)
        first[1:] = pix[1:] != pix[:-1]
        pix, d, key, t, b = pix[first], d[first], key[first], t[first], b[first]
        bd, bk = best_d[pix], best_key[pix]
        better = (d < bd) | (
            (d == bd) & ((key < bk) | ((key == bk) & (t < best_t[pix])))
        )
        p = pix[better]
        best_d[p], best_key[p], best_t[p], best_b[p] = (
            d[better],
            key[better],
            t[better],
            b[better],
        )
        start = stop
    return result()


def gbuffer(
    draw: DrawData, scene: Scene, tris: ScreenTriangles | None = None
) -> GBuffer:
    """Rasterize the scene: coverage, depth, original triangle id and barycentrics."""
    W, H = scene.output.width, scene.output.height
    if tris is None:
        tris = setup(draw, scene)
    t, depth, b = rasterize(tris, W, H)
    cov = t >= 0
    tc = t[cov]
    bc = b[cov]
    if scene.shading.interpolation == "perspective":
        # Perspective-correct: interpolate attribute/w and 1/w linearly on screen.
        q = bc / tris.w[tc]
        bc = q / np.sum(q, axis=1, keepdims=True)
    # Map the screen triangle's barycentrics to the original triangle's.
    B = np.einsum("pk,pkj->pj", bc, tris.bary[tc])
    tri_id = np.full((H, W), -1, dtype=np.int64)
    tri_id[cov] = tris.face[tc]
    bary = np.zeros((H, W, 3))
    bary[cov] = B
    return GBuffer(coverage=cov, depth=depth, triangle_id=tri_id, bary=bary)
